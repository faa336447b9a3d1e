# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node polls its synchroniser fast only while messages wait (in-process).

Polling every 25 ms all the time kept an idle 5-camera tracker node at 4.6% of a core
(ros.poll_timer). The slow timer must still notice silent cameras.
"""
import json
import time

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_ros.core.fields import PartFields  # noqa: E402, I100
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.ros.conversions import part_fields_to_msg  # noqa: E402
import rclpy  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

IMAGE_SIZE = (160, 120)
MAX_DELAY_S = 0.1
CAMERA_TIMEOUT_S = 0.4


def started(tmp_path, camera_timeout: float):
    """Yield (node, executor, send(camera, frame), published skeleton messages)."""
    from mvbayes_ros.ros.tracker_node import TrackerNode
    rig = make_ring_rig(2, image_size=IMAGE_SIZE)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=3), seed=1)
    calibration = tmp_path / 'calibration.json'
    calibration.write_text(json.dumps({c.name: {
        'K': c.K.ravel().tolist(), 'RT': np.hstack([c.R, c.t[:, None]]).ravel().tolist(),
        'imgSize': [c.width, c.height]} for c in rig.cameras}))
    context = rclpy.Context()
    rclpy.init(context=context)
    node = TrackerNode(context=context, parameter_overrides=[
        Parameter('cameras', value=[c.name for c in rig.cameras]),
        Parameter('calibration_file', value=str(calibration)),
        Parameter('motion_model', value='constant_velocity'),
        Parameter('pose_generator', value='gaussian'),
        Parameter('tracker.num_samples', value=50), Parameter('tracker.refine_samples', value=10),
        Parameter('publish_markers', value=False), Parameter('sync_max_delay', value=MAX_DELAY_S),
        Parameter('sync_camera_timeout', value=camera_timeout)])
    published = []
    node.skeleton_pub.publish = published.append
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def send(camera: int, frame: int):
        fields = scene.frame(frame).fields
        header = Header()
        header.stamp.sec = 10 + frame
        msg = part_fields_to_msg(PartFields(fields.conf[camera], fields.paf[camera], 8.0),
                                 IMAGE_SIZE, header)
        node._on_part_fields(rig.cameras[camera].name, msg)

    yield node, executor, send, published
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.fixture
def node(tmp_path):
    yield from started(tmp_path, CAMERA_TIMEOUT_S)


@pytest.fixture
def default_timeout_node(tmp_path):
    yield from started(tmp_path, 1.0)  # sync_camera_timeout's default


def spin(executor, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def test_idle_node_does_not_poll_fast(node):
    node, executor, _, _ = node
    assert not node.sync_poll.fast_armed
    spin(executor, 0.2)
    assert not node.sync_poll.fast_armed


def test_fast_poll_while_a_partial_frame_waits_and_not_after(node):
    node, executor, send, published = node
    send(0, 0)  # camera 1's fields of this stamp do not come
    assert node.sync_poll.fast_armed and not published
    spin(executor, 4 * MAX_DELAY_S)  # the poll tracks the partial frame once max_delay is over
    assert len(published) == 1
    assert not node.sync_poll.fast_armed


def test_full_frame_is_tracked_at_once_without_the_fast_poll(node):
    node, executor, send, published = node
    send(0, 1)
    send(1, 1)
    assert len(published) == 1
    assert not node.sync_poll.fast_armed


def test_silent_cameras_are_noticed_without_messages(node):
    node, executor, send, _ = node
    send(0, 2)
    send(1, 2)
    assert node.sync.dead_cameras == ()
    spin(executor, 2.5 * CAMERA_TIMEOUT_S)  # only the slow timer runs now
    assert set(node.sync.dead_cameras) == set(node.camera_names)


def test_idle_poll_ticks_well_within_the_listening_clocks_service_gap(default_timeout_node):
    # A longer idle gap would count as the node being busy and slow the listening clock.
    node, _, _, _ = default_timeout_node
    assert node.sync_poll.idle.timer_period_ns * 1e-9 <= 0.5 * node.sync.max_service_gap
