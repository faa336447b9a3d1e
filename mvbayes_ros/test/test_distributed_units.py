# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Units of the distributed pipeline: wire encodings, downsampling, the clock-offset monitor."""
import re

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402, I100
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.data.render import render_confidence, render_paf  # noqa: E402
from mvbayes_ros.ros.conversions import part_fields_from_msg  # noqa: E402
from mvbayes_ros.ros.part_fields_node import (downsample_fields, encode_fields,  # noqa: E402
                                              message_bytes)
from mvbayes_ros.ros.sync import ClockOffsetMonitor  # noqa: E402
from mvbayes_ros.tools.part_fields_bandwidth import (bandwidth_rows,  # noqa: E402
                                                     parse_encodings, wire_sizes)

IMAGE_SIZE = (480, 360)
JOINT_PX = (203.0, 117.0)


def scene_fields(stride=8.0):
    empty_c, empty_p = np.zeros((0, 3)), np.zeros((0, 5))
    conf = render_confidence([np.array([[*JOINT_PX, 0.9]])] + [empty_c] * 13, IMAGE_SIZE,
                             stride, 7.0)
    paf = render_paf([np.array([[40.0, 40.0, 400.0, 300.0, 0.8]])] + [empty_p] * 13,
                     IMAGE_SIZE, stride, stride)
    return PartFields(conf.astype(np.float32), paf.astype(np.float32), stride)


@pytest.mark.parametrize('factor', [1, 2, 3, 4])
def test_downsampled_fields_keep_the_geometry_and_the_peak(factor):
    fields = scene_fields()
    small = downsample_fields(fields, factor)
    small.validate()
    assert small.stride == 8.0 * factor
    rows, cols = small.conf.shape[1:]
    assert (rows, cols) == (int(np.ceil(IMAGE_SIZE[1] / small.stride)),
                            int(np.ceil(IMAGE_SIZE[0] / small.stride)))
    # The peak keeps its height and stays within one coarse cell of the joint.
    r, c = np.unravel_index(small.conf[0].argmax(), (rows, cols))
    assert small.conf[0].max() == pytest.approx(fields.conf[0].max())
    assert abs(c * small.stride - JOINT_PX[0]) <= small.stride
    assert abs(r * small.stride - JOINT_PX[1]) <= small.stride
    # The limb band survives (plain subsampling of a band one cell wide could miss it).
    norms = np.linalg.norm(small.paf[0], axis=0)
    assert norms.max() <= 1.0 + 1e-6 and (norms > 0.5).sum() >= 300 / small.stride
    assert np.abs(small.paf[1:]).max() == 0.0


def test_encodings_round_trip_through_the_trackers_decoder():
    fields = scene_fields()
    sizes = {}
    for encoding, factor, tolerance in (('float32', 1, 1e-7), ('uint8', 1, 0.5 / 127),
                                        ('uint8', 2, 0.5 / 127)):
        msg = encode_fields(fields, IMAGE_SIZE, None, encoding, factor)
        assert msg.encoding == {'float32': PartFieldsMsg.ENCODING_FLOAT32,
                                'uint8': PartFieldsMsg.ENCODING_UINT8}[encoding]
        back = part_fields_from_msg(msg)
        reference = downsample_fields(fields, factor)
        assert back.stride == reference.stride
        assert np.abs(back.conf - reference.conf).max() <= tolerance
        assert np.abs(back.paf - reference.paf).max() <= tolerance + 1e-6
        sizes[(encoding, factor)] = message_bytes(msg)
    cells = 45 * 60 * 42
    assert sizes[('float32', 1)] > 4 * cells
    assert cells < sizes[('uint8', 1)] < cells + 2000
    assert sizes[('uint8', 2)] < sizes[('uint8', 1)] / 3.5


def test_wire_sizes_are_the_serialised_message():
    fields = scene_fields()
    wire, compressed, back = wire_sizes(fields, IMAGE_SIZE, ('uint8', 1))
    assert wire >= 45 * 60 * 42 and compressed < wire / 5
    rows = bandwidth_rows({('uint8', 1): [wire]}, {('uint8', 1): [compressed]})
    row = rows['uint8']
    assert row['MB_per_s_5_cameras'] == pytest.approx(wire * 25 * 5 / 1e6)
    assert row['Mbit_per_s_8_cameras'] == pytest.approx(wire * 25 * 8 * 8 / 1e6)
    assert parse_encodings('float32,uint8/2') == [('float32', 1), ('uint8', 2)]
    with pytest.raises(ValueError):
        parse_encodings('png')
    with pytest.raises(ValueError):
        downsample_fields(fields, 0)


def test_clock_offset_monitor_warns_once_and_recovers():
    monitor = ClockOffsetMonitor(['a', 'b', 'c'], tolerance=0.1)
    events = []
    offset = {'a': 0.0, 'b': 0.002, 'c': 0.35}     # camera c's machine runs 0.35 s behind

    def play(frames):
        for k in frames:
            stamp = k * 0.04
            for camera in 'abc':
                event = monitor.observe(camera, int((stamp - offset[camera]) * 1e9),
                                        now=100.0 + stamp + 0.01)
                if event:
                    events.append(event)

    play(range(40))
    assert [(e.kind, e.camera) for e in events] == [('clock_offset', 'c')]
    assert 'camera c' in events[0].detail and '0.348 s behind' in events[0].detail  # the median: b
    assert 'chrony' in events[0].detail
    assert monitor.exceeded['c'] == 1
    offsets = monitor.offsets()
    assert offsets['c'] == pytest.approx(0.348, abs=1e-6) and abs(offsets['a']) < 0.01
    offset['c'] = 0.0                               # clocks fixed
    play(range(40, 80))
    assert [(e.kind, e.camera) for e in events[1:]] == [('clock_offset_ok', 'c')]


def test_clock_offset_monitor_off_and_single_camera():
    off = ClockOffsetMonitor(['a', 'b'], tolerance=0.0)
    alone = ClockOffsetMonitor(['a'], tolerance=0.1)
    for k in range(20):
        assert off.observe('a', k * 40_000_000, now=float(k)) is None
        assert off.observe('b', k * 40_000_000, now=float(k) + 5.0) is None
        assert alone.observe('a', k * 40_000_000, now=float(k) + 5.0) is None
    with pytest.raises(ValueError):
        ClockOffsetMonitor(['a'], tolerance=-1.0)


def test_tracker_node_warns_about_a_camera_whose_clock_is_off(tmp_path):
    """In the node: camera 2's machine stamps 0.3 s behind; one warning, tracking goes on."""
    import rclpy
    from rclpy.parameter import Parameter
    from std_msgs.msg import Header
    from distributed_helpers import IMAGE_SIZE as SCENE_SIZE, Scene
    from mvbayes_ros.ros.conversions import part_fields_to_msg
    from mvbayes_ros.ros.tracker_node import TrackerNode

    scene = Scene(tmp_path, 30)
    context = rclpy.Context()
    rclpy.init(context=context)
    overrides = [Parameter('cameras', value=scene.names),
                 Parameter('calibration_file', value=str(scene.calibration)),
                 Parameter('motion_model', value='constant_velocity'),
                 Parameter('pose_generator', value='gaussian'),
                 Parameter('tracker.num_samples', value=50),
                 Parameter('tracker.refine_samples', value=10),
                 Parameter('num_threads', value=1), Parameter('publish_markers', value=False),
                 Parameter('clock_offset_tolerance', value=0.1)]
    node = TrackerNode(context=context, parameter_overrides=overrides)
    log = []

    class Recorder:
        def warning(self, message):
            log.append(('warning', message))

        def info(self, message):
            log.append(('info', message))

    node.get_logger = Recorder
    node.warnings.logger = Recorder()  # the node's throttled warnings
    published = []
    node.skeleton_pub.publish = published.append
    try:
        for k, frame in enumerate(scene.frames):
            for c, name in enumerate(scene.names):
                header = Header()
                ns = int(round((k / 25.0 - (0.3 if c == 2 else 0.0) + 10.0) * 1e9))
                header.stamp.sec, header.stamp.nanosec = divmod(ns, 1_000_000_000)
                fields = PartFields(frame.fields.conf[c], frame.fields.paf[c], 8.0)
                node._on_part_fields(name, part_fields_to_msg(fields, SCENE_SIZE, header))
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
    warnings = [m for level, m in log if level == 'warning' and 'header stamps run' in m]
    assert len(warnings) == 1, log
    # The offset is a median of arrival times: 0.3 s give or take a few milliseconds.
    assert re.match(rf'camera {scene.names[2]}: header stamps run 0\.(29|30|31)\d s',
                    warnings[0]), warnings[0]
    assert 'chrony' in warnings[0]
    assert len(published) >= 20     # frames are still tracked (from the cameras in slop)
