# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Camera poses on /tf_static: the transforms (ROS-free maths) and the latched message."""
import json
import subprocess
import sys
import time

from mvbayes_ros.data.synthetic import make_ring_rig
from mvbayes_ros.ros.tf_static import (camera_frame_names, static_transforms, tf_static_qos,
                                       TF_STATIC_TOPIC)
from node_process import kill_if_running, package_env, PACKAGE_SOURCE_DIR, stop_node
import numpy as np
import pytest
from scipy.spatial.transform import Rotation


def as_matrix(transform):
    """4x4 pose of the child frame in the parent frame."""
    r = transform.transform.rotation
    t = transform.transform.translation
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
    pose[:3, 3] = [t.x, t.y, t.z]
    return pose


def test_camera_frames_are_optical_frames_at_the_calibrated_poses():
    rig = make_ring_rig(3, image_size=(320, 240))
    frames = camera_frame_names({}, ['cam0', 'cam1', 'robot/cam2'])
    assert frames == ['cam0_optical_frame', 'cam1_optical_frame', 'robot_cam2_optical_frame']
    transforms = static_transforms(rig, 'world', frames, stamp=None)
    assert [t.child_frame_id for t in transforms] == frames
    assert all(t.header.frame_id == 'world' for t in transforms)
    points = np.random.default_rng(0).uniform(-2, 2, (10, 3))
    for camera, transform in zip(rig.cameras, transforms):
        pose = as_matrix(transform)
        # A world point, taken into the camera frame through TF, is x_cam = R x + t.
        in_camera = (np.linalg.inv(pose) @ np.c_[points, np.ones(10)].T).T[:, :3]
        np.testing.assert_allclose(in_camera, points @ camera.R.T + camera.t, atol=1e-9)
        # Optical frame: z is the viewing direction, towards the image centre's ray.
        centre_ray = np.linalg.inv(camera.K) @ [camera.width / 2, camera.height / 2, 1.0]
        assert centre_ray[2] > 0 and abs(centre_ray[0]) < 0.2 and abs(centre_ray[1]) < 0.2
        np.testing.assert_allclose(pose[:3, 3], camera.center, atol=1e-9)


@pytest.mark.parametrize('pose', [[1.0, 2.0, 0.5, 0.0, 0.0, np.sin(0.25), np.cos(0.25)],
                                  [1.0, 2.0, 0.5, 0.0, 0.0, 0.5]])
def test_world_is_placed_in_its_parent_frame(pose):
    rig = make_ring_rig(2, image_size=(320, 240))
    transforms = static_transforms(rig, 'world', ['a', 'b'], None, 'map', pose)
    world = transforms[0]
    assert (world.header.frame_id, world.child_frame_id) == ('map', 'world')
    matrix = as_matrix(world)
    np.testing.assert_allclose(matrix[:3, 3], [1.0, 2.0, 0.5])
    # Both forms are a yaw of 0.5 rad about z.
    np.testing.assert_allclose(matrix[:3, :3], Rotation.from_euler('z', 0.5).as_matrix(),
                               atol=1e-12)


def test_qos_is_latched_like_tf2_ros():
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    qos = tf_static_qos()
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.reliability == ReliabilityPolicy.RELIABLE and qos.depth == 1


def test_node_publishes_camera_poses_latched(tmp_path):
    """A subscriber that joins after the node started still gets every camera's transform."""
    tf2_msgs = pytest.importorskip('tf2_msgs.msg', reason='tf2_msgs is not installed')
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    rig = make_ring_rig(2, image_size=(320, 240))
    calibration = tmp_path / 'calibration.json'
    calibration.write_text(json.dumps({c.name: {
        'K': c.K.ravel().tolist(), 'RT': np.hstack([c.R, c.t[:, None]]).ravel().tolist(),
        'imgSize': [c.width, c.height]} for c in rig.cameras}))
    command = [sys.executable, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args',
               '-p', f"cameras:=[{', '.join(repr(c.name) for c in rig.cameras)}]",
               '-p', f'calibration_file:={calibration}', '-p', 'motion_model:=constant_velocity',
               '-p', 'pose_generator:=gaussian', '-p', 'world_parent_frame:=map',
               '-p', "camera_frames:=['left', 'right']", '-r', '__ns:=/robot1']
    process = subprocess.Popen(command, env=package_env(), stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True,
                               cwd=PACKAGE_SOURCE_DIR.parent)
    context = rclpy.Context()
    rclpy.init(context=context)
    listener = Node('tf_listener', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(listener)
    output = ''
    received = []
    try:
        deadline = time.monotonic() + 40.0
        while listener.count_publishers('/robot1/skeletons') == 0:
            assert process.poll() is None, process.stdout.read()
            assert time.monotonic() < deadline, 'node not discovered'
            executor.spin_once(timeout_sec=0.1)
        listener.create_subscription(tf2_msgs.TFMessage, TF_STATIC_TOPIC, received.append,
                                     tf_static_qos())
        while not received and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        output = stop_node(process)
    finally:
        output = kill_if_running(process, output)
        executor.shutdown()
        listener.destroy_node()
        rclpy.shutdown(context=context)
    assert received, output[-2000:]
    transforms = {t.child_frame_id: t for t in received[0].transforms}
    assert set(transforms) == {'world', 'left', 'right'}
    assert transforms['world'].header.frame_id == 'map'
    for camera, frame in zip(rig.cameras, ['left', 'right']):
        np.testing.assert_allclose(as_matrix(transforms[frame])[:3, 3], camera.center,
                                   atol=1e-6)


def test_vendored_tf_message_has_the_real_type_hash():
    """vendor/tf2_msgs (built for ROS from PyPI) must stay wire-compatible with tf2_msgs."""
    built = PACKAGE_SOURCE_DIR.parent / 'install' / 'tf2_msgs' / 'share' / 'tf2_msgs' / 'msg'
    if not (built / 'TFMessage.json').is_file():
        pytest.skip('tf2_msgs comes from the ROS install here, not from vendor/')
    description = json.loads((built / 'TFMessage.json').read_text())
    hashes = {h['type_name']: h['hash_string'] for h in description['type_hashes']}
    # The hash of Jazzy's tf2_msgs/msg/TFMessage, as `ros2 topic info -v /tf` reports it.
    assert hashes['tf2_msgs/msg/TFMessage'] == (
        'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087')
