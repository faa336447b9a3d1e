# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Track an image bag end to end: the tracker node in image mode, replay in lock step.

Shared by the image-mode bag tests of both 2D front ends (test_vision_bag,
test_vision_movenet_bag): they differ in the scene, the network and a few parameters, not in
how the node, replay and the listener are wired.
"""
import json
import os
from pathlib import Path
import subprocess
import sys
import time

from mvbayes_msgs.msg import TrackedSkeletonArray
from mvbayes_ros.data.bags import camera_namespace, make_typestore, MessageFactory
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parent.parent


def write_calibration(rig, path: Path) -> Path:
    """Write the rig in the Shelf calibration layout the node reads."""
    path.write_text(json.dumps({c.name: {
        'K': c.K.ravel().tolist(), 'RT': np.hstack([c.R, c.t[:, None]]).ravel().tolist(),
        'imgSize': [c.width, c.height]} for c in rig.cameras}))
    return path


def write_image_bag(rig, frames_of_images, fps: float, path: Path) -> Path:
    """MCAP bag with /<ns>/image_raw (rgb8) and /<ns>/camera_info per frame and camera.

    `frames_of_images`: per frame, one (H, W, 3) uint8 RGB image per camera of the rig.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = make_typestore()
    factory = MessageFactory(store)
    image_type = store.types['sensor_msgs/msg/Image']
    names = [camera_namespace(c.name) for c in rig.cameras]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        images = [writer.add_connection(f'/{n}/image_raw', 'sensor_msgs/msg/Image',
                                        typestore=store) for n in names]
        infos = [writer.add_connection(f'/{n}/camera_info', 'sensor_msgs/msg/CameraInfo',
                                       typestore=store) for n in names]
        for k, frame in enumerate(frames_of_images):
            stamp = int(round(k * 1e9 / fps))
            for c, (camera, pixels) in enumerate(zip(rig.cameras, frame)):
                header = factory.header(stamp, f'{names[c]}_optical_frame')
                msg = image_type(header=header, height=pixels.shape[0], width=pixels.shape[1],
                                 encoding='rgb8', is_bigendian=0, step=3 * pixels.shape[1],
                                 data=pixels.reshape(-1))
                writer.write(infos[c], stamp, store.serialize_cdr(
                    factory.camera_info(camera, stamp, header.frame_id),
                    'sensor_msgs/msg/CameraInfo'))
                writer.write(images[c], stamp, store.serialize_cdr(msg, 'sensor_msgs/msg/Image'))
    return path


def track_image_bag(bag: Path, rig, calibration: Path, parameters, listener_name: str,
                    replay_timeout: float = 50.0):
    """Replay `bag` in lock step into a tracker node in image mode; return (messages, output).

    The messages are the TrackedSkeletonArray received, the output the node's log.
    `parameters`: the node's extra `-p name:=value` strings (network, thresholds).
    """
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(PACKAGE_SOURCE_DIR)] + [p for p in [os.environ.get('PYTHONPATH')] if p]))
    command = [sys.executable, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args',
               '-p', f"cameras:=[{', '.join(repr(c.name) for c in rig.cameras)}]",
               '-p', f'calibration_file:={calibration}', '-p', 'input_mode:=images',
               '-p', 'qos_reliability:=reliable', '-p', 'qos_depth:=20',
               '-p', 'tracker.num_samples:=100', '-p', 'tracker.refine_samples:=20',
               '-p', 'motion_model:=constant_velocity', '-p', 'pose_generator:=gaussian',
               '-p', 'num_threads:=1']
    for parameter in parameters:
        command += ['-p', parameter]
    node = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    listener = Node(listener_name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(listener)
    received = []
    listener.create_subscription(TrackedSkeletonArray, '/skeletons', received.append,
                                 QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    replay = None
    try:
        deadline = time.monotonic() + 30
        while listener.count_publishers('/skeletons') == 0:
            assert node.poll() is None, 'node exited: ' + node.communicate()[0][-3000:]
            assert time.monotonic() < deadline, 'tracker node not discovered in time'
            executor.spin_once(timeout_sec=0.1)
        _spin_for(executor, 0.5)
        replay = subprocess.Popen(
            [sys.executable, '-m', 'mvbayes_ros.ros.replay', str(bag), '--rate', '5',
             '--wait-for-subscribers', '1', '--wait-topics', '*/image_raw',
             '--wait-timeout', '30', '--delay', '1.0', '--step-topic', '/skeletons',
             '--step-timeout', '10'],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + replay_timeout
        while replay.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        _spin_for(executor, 1.0)
        assert replay.poll() == 0, replay.communicate()[0][-3000:]
    finally:
        for process in (replay, node):
            if process is not None and process.poll() is None:
                process.terminate()
        node_output = node.communicate(timeout=15)[0]
        executor.shutdown()
        listener.destroy_node()
        rclpy.shutdown(context=context)
    return received, node_output


def stamp_seconds(message) -> float:
    """Header stamp of a message in seconds."""
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


def _spin_for(executor, seconds: float):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
