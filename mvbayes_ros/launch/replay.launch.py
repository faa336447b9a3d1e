# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Replay a bag through the tracker and record what it tracked, like the Shelf benchmark.

    ros2 launch mvbayes_ros replay.launch.py bag:=out/shelf_bag output:=tracks.jsonl
    ros2 launch mvbayes_ros replay.launch.py bag:=out/campus_bag dataset:=campus \
        namespace:=robot1 rate:=0.5

Three processes: `replay` (the bag on its own topics, in lock step with the tracker's output
unless lock_step:=false), the tracker (tracker.launch.py's node and arguments, plus
config/lock_step.yaml in lock step) and `record` (JSON Lines of the skeletons). With a
namespace, the replayed camera topics of the dataset's cameras are remapped into it.
"""
import importlib.util
from pathlib import Path

from launch import LaunchDescription
from launch.actions import OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def _load_tracker_launch():
    spec = importlib.util.spec_from_file_location(
        'mvbayes_tracker_launch', Path(__file__).with_name('tracker.launch.py'))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


TRACKER = _load_tracker_launch()
ARGUMENTS = TRACKER.ARGUMENTS + (
    ('bag', '', 'rosbag2 folder to replay (required), e.g. from convert_dataset.'),
    ('output', 'tracks.jsonl', 'JSON Lines file the recorder writes.'),
    ('rate', '1.0', 'Replay speed factor.'),
    ('lock_step', 'true', 'Wait for the skeletons of each frame before the next one, so a '
                          'slow machine still tracks every frame.'),
    ('frame_topic', '/dataset/frame', "Frame-number topic of the bag (convert_dataset's); "
                                      "'' for none."),
)


def _camera_topics(context):
    """Absolute camera topics of the dataset's cameras, as the bag names them."""
    import yaml
    from mvbayes_ros.ros.conversions import camera_namespace
    dataset = LaunchConfiguration('dataset').perform(context)
    if not dataset:
        return []
    share = FindPackageShare('mvbayes_ros').perform(context)
    values = {}
    for name in ('default.yaml', f'{dataset}.yaml'):
        document = yaml.safe_load(Path(share, 'config', name).read_text()) or {}
        values.update(document.get('/**', {}).get('ros__parameters', {}))
    namespaces = values.get('camera_namespaces') or [
        camera_namespace(str(c)) for c in values.get('cameras', [])]
    return [f"/{n.strip('/')}/{topic}" for n in namespaces
            for topic in ('part_fields', 'camera_info')]


def _processes(context):
    def value(name):
        return LaunchConfiguration(name).perform(context)

    bag = value('bag')
    if not bag:
        raise RuntimeError('replay.launch.py needs bag:=<rosbag2 folder>')
    namespace = value('namespace').strip('/')
    prefix = f'/{namespace}' if namespace else ''
    skeletons = f'{prefix}/skeletons'
    lock_step = TRACKER._truth(value('lock_step'))
    share = FindPackageShare('mvbayes_ros').perform(context)
    extra = [f'{share}/config/lock_step.yaml'] if lock_step else []
    replay_arguments = [bag, '--rate', value('rate'), '--wait-for-subscribers', '1',
                        '--wait-timeout', '60', '--delay', '1.0']
    if lock_step:
        replay_arguments += ['--step-topic', skeletons]
    remappings = [(topic, prefix + topic) for topic in _camera_topics(context)] if prefix else []
    record_arguments = ['--output', value('output'), '--topic', skeletons]
    if value('frame_topic'):
        record_arguments += ['--frame-topic', value('frame_topic')]
    return [
        TRACKER.tracker_node(context, extra),
        Node(package='mvbayes_ros', executable='record', name='mvbayes_record',
             arguments=record_arguments, output='screen'),
        Node(package='mvbayes_ros', executable='replay', name='mvbayes_replay',
             arguments=replay_arguments, remappings=remappings, output='screen'),
    ]


def generate_launch_description():
    """Arguments, the DDS profile, tracker, recorder and replay."""
    return LaunchDescription(TRACKER.declare_arguments(ARGUMENTS) + [
        OpaqueFunction(function=TRACKER.dds_profile_actions),
        OpaqueFunction(function=_processes),
    ])
