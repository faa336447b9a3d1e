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
    # No new rejections since the last report: back to OK.
    again = statuses(diagnostics.build(Time(sec=8), now=2.04))
    assert again['mvbayes_tracker: input validation'].level == DiagnosticStatus.OK


def test_silent_and_dead_cameras_warn():
    diagnostics = TrackerDiagnostics(['a', 'b', 'c'], window=1.0)
    for k in range(10):
        diagnostics.record_input('a', k * 0.1)
    diagnostics.record_input('b', 0.0)
    diagnostics.set_sync_state(Counter(), dead_cameras=('c',))
    by_name = statuses(diagnostics.build(Time(), now=2.0))
    assert by_name['mvbayes_tracker: camera b'].level == DiagnosticStatus.WARN
    assert by_name['mvbayes_tracker: camera c'].level == DiagnosticStatus.WARN
    assert 'dead' in by_name['mvbayes_tracker: camera c'].message
    assert by_name['mvbayes_tracker: tracking'].message == 'no frames yet'
    diagnostics.record_failed_frame()
    by_name = statuses(diagnostics.build(Time(), now=2.0))
    assert by_name['mvbayes_tracker: tracking'].level == DiagnosticStatus.WARN
