# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Launch the tracker node with the shipped parameters of a dataset.

    ros2 launch mvbayes_ros tracker.launch.py dataset:=shelf
    ros2 launch mvbayes_ros tracker.launch.py dataset:=campus namespace:=robot1 \
        use_sim_time:=true world_parent_frame:=map config:=/path/to/mine.yaml

Parameter files, later ones winning: config/default.yaml, config/<dataset>.yaml (dataset:=''
for none) and `config` (a file of your own: cameras, calibration_file, ...). Topics resolve in
`namespace` (/<namespace>/skeletons, /<namespace>/cam0/part_fields, ...).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

ARGUMENTS = (
    ('dataset', 'shelf', 'Shipped dataset parameters config/<dataset>.yaml: shelf, campus, '
                         "or '' for none."),
    ('config', '', 'Your own parameter file, applied last (empty: none).'),
    ('namespace', '', 'Namespace of the node and of its topics.'),
    ('node_name', 'mvbayes_tracker', 'Name of the node.'),
    ('use_sim_time', 'false', 'Use /clock (bag replay with a clock) instead of wall time.'),
    ('world_frame', 'world', 'Frame of the calibration: frame_id of skeletons and markers.'),
    ('world_parent_frame', '', 'If set (e.g. map), publish world_frame in it at world_pose.'),
    ('publish_markers', 'true', 'Publish visualization_msgs/MarkerArray on markers.'),
    ('log_level', 'info', 'Logger level of the node.'),
    ('dds_profile', '', 'Fast DDS profile (large-data shared memory); empty: the shipped '
                        'config/fastdds_large_data.xml.'),
)


def _truth(text: str) -> bool:
    return text.strip().lower() in ('1', 'true', 'yes', 'on')


def tracker_node(context, extra_parameter_files=()):
    """Return the tracker Node action, parameter files and values resolved from arguments."""
    def value(name):
        return LaunchConfiguration(name).perform(context)

    share = FindPackageShare('mvbayes_ros').perform(context)
    files = [f'{share}/config/default.yaml']
    if value('dataset'):
        files.append(f"{share}/config/{value('dataset')}.yaml")
    files += list(extra_parameter_files)
    if value('config'):
        files.append(value('config'))
    overrides = {
        'use_sim_time': _truth(value('use_sim_time')),
        'world_frame': value('world_frame'),
        'world_parent_frame': value('world_parent_frame'),
        'publish_markers': _truth(value('publish_markers')),
    }
    return Node(package='mvbayes_ros', executable='tracker', name=value('node_name'),
                namespace=value('namespace'), output='screen', emulate_tty=True,
                parameters=files + [overrides],
                ros_arguments=['--log-level', value('log_level')])


def dds_profile_actions(context):
    """Give every process the shipped large-data Fast DDS profile (part fields are 0.5 MB)."""
    profile = LaunchConfiguration('dds_profile').perform(context) or (
        FindPackageShare('mvbayes_ros').perform(context) + '/config/fastdds_large_data.xml')
    return [SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', profile),
            SetEnvironmentVariable('FASTDDS_DEFAULT_PROFILES_FILE', profile)]


def declare_arguments(arguments=ARGUMENTS):
    """Return the declarations of (name, default, description) triples."""
    return [DeclareLaunchArgument(name, default_value=default, description=description)
            for name, default, description in arguments]


def generate_launch_description():
    """Arguments, the DDS profile and the tracker node."""
    return LaunchDescription(declare_arguments() + [
        OpaqueFunction(function=dds_profile_actions),
        OpaqueFunction(function=lambda context: [tracker_node(context)]),
    ])
