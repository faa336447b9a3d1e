# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the node diagnostics (mvbayes_ros.ros.diagnostics)."""
from collections import Counter

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from mvbayes_ros.ros.diagnostics import TrackerDiagnostics
import pytest


def statuses(array):
    return {s.name: s for s in array.status}


def values(status):
    return {kv.key: kv.value for kv in status.values}


def test_rates_latency_tracks_and_rejections():
    diagnostics = TrackerDiagnostics(['cam0', 'cam1'], window=2.0)
    for k in range(50):  # 25 Hz for 2 s on cam0, cam1 every other frame
        now = k * 0.04
        diagnostics.record_input('cam0', now)
        if k % 2 == 0:
            diagnostics.record_input('cam1', now)
        diagnostics.record_frame(now, latency=0.02 + 0.001 * (k % 3), tracks=3, confirmed=2,
                                 missing=() if k % 2 == 0 else ('cam1',))
    diagnostics.record_rejected('cam1', 'nan_or_inf')
    diagnostics.record_rejected('cam1', 'nan_or_inf')
    diagnostics.record_rejected(None, 'unknown_camera')
    diagnostics.set_sync_state(Counter(duplicate=4, late=1), dead_cameras=())
    array = diagnostics.build(Time(sec=7), now=2.0)
    assert array.header.stamp.sec == 7
    by_name = statuses(array)
    assert set(by_name) == {'mvbayes_tracker: camera cam0', 'mvbayes_tracker: camera cam1',
                            'mvbayes_tracker: tracking', 'mvbayes_tracker: input validation'}
    cam0 = values(by_name['mvbayes_tracker: camera cam0'])
    cam1 = values(by_name['mvbayes_tracker: camera cam1'])
    assert float(cam0['input_rate_hz']) == pytest.approx(25.0, rel=0.05)
    assert float(cam1['input_rate_hz']) == pytest.approx(12.5, rel=0.1)
    assert cam1['rejected'] == '2' and cam1['rejected_nan_or_inf'] == '2'
    assert cam1['missing_from_frames'] == '25' and cam0['missing_from_frames'] == '0'
    tracking = values(by_name['mvbayes_tracker: tracking'])
    assert tracking['frames'] == '50' and tracking['tracks'] == '3'
    assert tracking['tracks_confirmed'] == '2' and tracking['frames_incomplete'] == '25'
    assert 20.0 <= float(tracking['latency_ms_mean']) <= 22.0
    assert float(tracking['latency_ms_max']) == pytest.approx(22.0)
    assert tracking['dropped_messages'] == '5'
    validation = by_name['mvbayes_tracker: input validation']
    assert validation.level == DiagnosticStatus.WARN
    assert values(validation) == {'rejected_nan_or_inf': '2', 'rejected_unknown_camera': '1',
                                  'dropped_duplicate': '4', 'dropped_late': '1'}
    # Still within the window: still WARN; once the window has passed, back to OK.
    again = statuses(diagnostics.build(Time(sec=8), now=2.04))
    assert again['mvbayes_tracker: input validation'].level == DiagnosticStatus.WARN
    for k in range(51, 110):  # healthy input and frames for another 2.4 s
        diagnostics.record_input('cam0', k * 0.04)
        diagnostics.record_input('cam1', k * 0.04)
        diagnostics.record_frame(k * 0.04, 0.02, tracks=3, confirmed=2)
    diagnostics.set_sync_state(Counter(duplicate=4, late=1), dead_cameras=())
    again = statuses(diagnostics.build(Time(sec=9), now=4.4))
    assert again['mvbayes_tracker: input validation'].level == DiagnosticStatus.OK
    assert all(s.level == DiagnosticStatus.OK for s in again.values())


def test_silent_and_dead_cameras_warn():
    diagnostics = TrackerDiagnostics(['a', 'b', 'c'], window=1.0)
    for k in range(10):
        diagnostics.record_input('a', k * 0.1)
    diagnostics.record_input('b', 0.0)
    diagnostics.set_sync_state(Counter(), dead_cameras=('c',))
    by_name = statuses(diagnostics.build(Time(), now=2.0))
    assert by_name['mvbayes_tracker: camera b'].level == DiagnosticStatus.WARN
    assert by_name['mvbayes_tracker: camera c'].level == DiagnosticStatus.WARN
    # a sent input for 1 s and no frame came out: a stall.
    assert by_name['mvbayes_tracker: tracking'].message.startswith('no frames yet; stalled')
    assert by_name['mvbayes_tracker: camera c'].message == 'silent: nothing received'
    assert by_name['mvbayes_tracker: camera b'].message == 'silent for 2.0 s'
    assert by_name['mvbayes_tracker: camera a'].message == 'silent for 1.1 s'


def healthy(diagnostics, start, count, cameras=('a', 'b', 'c'), frames=True):
    """25 Hz input with a frame each tick; return the time after the last tick."""
    for k in range(start, start + count):
        now = k * 0.04
        for camera in cameras:
            diagnostics.record_input(camera, now, stamp_ns=k * 40_000_000)
        if frames:
            diagnostics.record_frame(now, 0.01, tracks=2, confirmed=2)
    return (start + count) * 0.04


def test_one_failed_frame_warns_then_recovers():
    diagnostics = TrackerDiagnostics(['a', 'b', 'c'], window=2.0)
    now = healthy(diagnostics, 0, 50)
    diagnostics.record_failed_frame(now)
    tracking = statuses(diagnostics.build(Time(), now))['mvbayes_tracker: tracking']
    assert tracking.level == DiagnosticStatus.WARN and '1 of 51 frames' in tracking.message
    now = healthy(diagnostics, 51, 60)
    tracking = statuses(diagnostics.build(Time(), now))['mvbayes_tracker: tracking']
    assert tracking.level == DiagnosticStatus.OK, tracking.message
    assert values(tracking)['frames_failed'] == '1'
    # Every frame failing is an error.
    for k in range(111, 170):
        diagnostics.record_input('a', k * 0.04)
        diagnostics.record_failed_frame(k * 0.04)
    tracking = statuses(diagnostics.build(Time(), 170 * 0.04))['mvbayes_tracker: tracking']
    assert tracking.level == DiagnosticStatus.ERROR and 'failing' in tracking.message


def test_stall_is_an_error_and_recovers():
    diagnostics = TrackerDiagnostics(['a', 'b'], window=2.0, silence_timeout=0.5)
    now = healthy(diagnostics, 0, 50, cameras=('a', 'b'))
    now = healthy(diagnostics, 50, 75, cameras=('a', 'b'), frames=False)  # 3 s, no output
    tracking = statuses(diagnostics.build(Time(), now))['mvbayes_tracker: tracking']
    assert tracking.level == DiagnosticStatus.ERROR and 'stalled' in tracking.message
    assert values(tracking)['stalled'] == 'true'
    now = healthy(diagnostics, 125, 5, cameras=('a', 'b'))
    tracking = statuses(diagnostics.build(Time(), now))['mvbayes_tracker: tracking']
    assert tracking.level == DiagnosticStatus.OK, tracking.message
    # All cameras stopping is silence, not a stall.
    later = statuses(diagnostics.build(Time(), now + 5.0))
    assert later['mvbayes_tracker: tracking'].level == DiagnosticStatus.OK
    assert later['mvbayes_tracker: camera a'].message.startswith('silent for')


def test_long_frame_does_not_make_cameras_silent():
    diagnostics = TrackerDiagnostics(['a', 'b'], window=5.0, silence_timeout=1.0)
    now = healthy(diagnostics, 0, 25, cameras=('a', 'b'))
    # One frame takes 3 s; the diagnostics run right after it, before the queued input.
    diagnostics.record_frame(now + 3.0, latency=3.0, tracks=2, confirmed=2, busy=3.0)
    by_name = statuses(diagnostics.build(Time(), now + 3.01))
    assert by_name['mvbayes_tracker: camera a'].level == DiagnosticStatus.OK, \
        by_name['mvbayes_tracker: camera a'].message
    # Without the busy time the same gap would be silence.
    other = TrackerDiagnostics(['a', 'b'], window=5.0, silence_timeout=1.0)
    now = healthy(other, 0, 25, cameras=('a', 'b'))
    other.record_frame(now + 3.0, latency=3.0, tracks=2, confirmed=2)
    assert statuses(other.build(Time(), now + 3.01))['mvbayes_tracker: camera a'].level \
        == DiagnosticStatus.WARN


def test_camera_sending_only_invalid_messages_is_rejecting_not_silent():
    diagnostics = TrackerDiagnostics(['a', 'b'], window=2.0)
    for k in range(60):
        now = k * 0.04
        diagnostics.record_input('a', now)
        diagnostics.record_input('b', now)
        diagnostics.record_rejected('b', 'nan_or_inf', now)
    diagnostics.set_sync_state(Counter(), dead_cameras=('b',))  # the synchroniser saw none
    camera_b = statuses(diagnostics.build(Time(), 60 * 0.04))['mvbayes_tracker: camera b']
    assert camera_b.level == DiagnosticStatus.ERROR
    assert camera_b.message.startswith('rejecting: all 50 messages') and 'nan_or_inf 50' \
        in camera_b.message
    # Partly invalid: a warning that says how many.
    diagnostics.record_input('b', 2.44)
    diagnostics.record_input('b', 2.48)
    camera_b = statuses(diagnostics.build(Time(), 2.5))['mvbayes_tracker: camera b']
    assert camera_b.level == DiagnosticStatus.WARN and '47 of 49' in camera_b.message


def test_quarantined_camera_is_an_error_until_released():
    diagnostics = TrackerDiagnostics(['a', 'b', 'c'], window=2.0)
    now = healthy(diagnostics, 0, 50)
    diagnostics.set_sync_state(Counter(quarantined=20), (), quarantined={'c': 'stamps behind'},
                               time_jumps=0, now=now)
    by_name = statuses(diagnostics.build(Time(), now))
    assert by_name['mvbayes_tracker: camera c'].level == DiagnosticStatus.ERROR
    assert by_name['mvbayes_tracker: camera c'].message == 'quarantined: stamps behind'
    assert by_name['mvbayes_tracker: tracking'].level == DiagnosticStatus.WARN
    assert 'quarantined camera(s) c' in by_name['mvbayes_tracker: tracking'].message
    assert by_name['mvbayes_tracker: input validation'].level == DiagnosticStatus.WARN
    now = healthy(diagnostics, 50, 60)
    diagnostics.set_sync_state(Counter(quarantined=20), (), quarantined={}, now=now)
    assert all(s.level == DiagnosticStatus.OK
               for s in diagnostics.build(Time(), now).status)


def test_stamp_gaps_count_lost_messages():
    diagnostics = TrackerDiagnostics(['a'], window=2.0)
    stamps = [k for k in range(40) if k not in (20, 21, 30)] + [30]  # 30 comes late
    for i, k in enumerate(stamps):
        diagnostics.record_input('a', i * 0.04, stamp_ns=k * 40_000_000)
    assert diagnostics.lost('a') == 2
    camera = statuses(diagnostics.build(Time(), 40 * 0.04))['mvbayes_tracker: camera a']
    assert camera.level == DiagnosticStatus.WARN and '2 messages lost' in camera.message
    assert values(camera)['lost_stamp_gaps'] == '2'
    # A bag loop or an outage is not a loss.
    diagnostics.record_input('a', 1.7, stamp_ns=0)
    diagnostics.record_input('a', 9.0, stamp_ns=5 * 1_000_000_000)
    assert diagnostics.lost('a') == 2


class RecordingLogger:
    def __init__(self):
        self.messages = []

    def warning(self, message):
        self.messages.append(message)

    def info(self, message):
        self.messages.append('info: ' + message)


def test_throttle_is_keyed_by_content_class():
    from mvbayes_ros.ros.node_common import ThrottledWarnings
    logger = RecordingLogger()
    warnings = ThrottledWarnings(logger, period=5.0)
    assert warnings.warn(('cam0', 'wrong_size'), 'confidence has 10 values, expected 20', 0.0)
    # The same problem with other numbers is throttled ...
    assert not warnings.warn(('cam0', 'wrong_size'), 'confidence has 11 values, expected 20', 1)
    # ... a different problem under the same (camera, reason) is not.
    assert warnings.warn(('cam0', 'wrong_size'), 'pafs has 7 values, expected 40', 2.0)
    assert warnings.warn(('cam0', 'wrong_size'), 'confidence has 9 values, expected 20', 5.0)
    assert logger.messages == ['confidence has 10 values, expected 20',
                               'pafs has 7 values, expected 40',
                               'confidence has 9 values, expected 20 (1 similar in the last 5 s)']
    assert warnings.info(('cam0', 'ok'), 'back', 6.0) and logger.messages[-1] == 'info: back'


def test_throttle_memory_is_bounded():
    from mvbayes_ros.ros.node_common import ThrottledWarnings
    warnings = ThrottledWarnings(RecordingLogger(), period=60.0, max_keys=8)
    for i in range(100):
        warnings.warn('key', f'problem {chr(65 + i % 26)}{chr(65 + i // 26)}', float(i))
    assert len(warnings._last) == 8


def test_throttle_logs_both_levels_through_an_rclpy_logger():
    """Log both levels: rclpy refuses two severities from one call site."""
    from rclpy.logging import get_logger
    from mvbayes_ros.ros.node_common import ThrottledWarnings
    warnings = ThrottledWarnings(get_logger('mvbayes_throttle_test'), period=0.0)
    for now in range(3):
        assert warnings.warn('a', 'camera quarantined', float(now))
        assert warnings.info('b', 'camera back', float(now))
