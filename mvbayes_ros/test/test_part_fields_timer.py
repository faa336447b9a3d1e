# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The part_fields node's batch timer runs only while a partial batch waits (in-process).

Always running (every 5 ms at the default batch_wait) it kept an idle node at 17% of a core
on the 2-core machine, the core the tracker needs when both share a machine. The network is
the field-codec model of the image-mode tests (vision.field_codec).
"""
import time

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_ros.ros.part_fields_node import PartFieldsNode  # noqa: E402, I100
from mvbayes_ros.vision import field_codec  # noqa: E402
import rclpy  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import Image  # noqa: E402

WIDTH, HEIGHT = 96, 64
BATCH_WAIT_S = 0.05


def image(stamp_sec: int) -> Image:
    msg = Image(width=WIDTH, height=HEIGHT, step=3 * WIDTH, encoding='rgb8',
                data=np.zeros((HEIGHT, WIDTH, 3), np.uint8).tobytes())
    msg.header.stamp.sec = stamp_sec
    return msg


@pytest.fixture
def node(tmp_path):
    model = field_codec.write_decoder(tmp_path / 'codec.onnx', WIDTH)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = PartFieldsNode(context=context, parameter_overrides=[
        Parameter('cameras', value=['0', '1']),
        Parameter('part_network_model_path', value=str(model)),
        Parameter('input_width', value=WIDTH), Parameter('num_threads', value=1),
        Parameter('batch_wait', value=BATCH_WAIT_S)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    yield node, executor
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


def spin(executor, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def test_idle_node_has_no_running_batch_timer(node):
    node, executor = node
    assert node._batch_timer.is_canceled()
    spin(executor, 0.2)
    assert node._batch_timer.is_canceled()


def test_timer_runs_while_a_partial_batch_waits_and_stops_after_it(node):
    node, executor = node
    node._on_image('0', image(1))  # camera 1's image of this stamp has not come
    assert not node._batch_timer.is_canceled()
    assert sum(node.published.values()) == 0
    spin(executor, 6 * BATCH_WAIT_S)  # the timer runs the batch once batch_wait is over
    assert node.published['0'] == 1 and node.published['1'] == 0
    assert node._batch_timer.is_canceled()


def test_full_batch_runs_at_once_without_the_timer(node):
    node, executor = node
    node._on_image('0', image(2))
    node._on_image('1', image(2))
    assert node.published['0'] == node.published['1'] == 1
    assert node._batch_timer.is_canceled()
