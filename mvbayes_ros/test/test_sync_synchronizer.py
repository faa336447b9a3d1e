# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the ROS-free stamp synchroniser (mvbayes_ros.ros.sync)."""
from mvbayes_ros.ros.sync import NANOSECONDS, StampSynchronizer
import pytest

PERIOD = 0.04  # 25 Hz
CAMS = ('a', 'b', 'c')


def ns(seconds):
    return int(round(seconds * NANOSECONDS))


def make(**kwargs):
    options = {'slop': 0.01, 'queue_depth': 10, 'max_delay': 0.1, 'camera_timeout': 1.0,
               'jump_threshold': 1.0}
    options.update(kwargs)
    return StampSynchronizer(CAMS, **options)


def feed(sync, events):
    """Feed (camera, stamp s, now s) triples; return all emitted groups."""
    groups = []
    for camera, stamp, now in events:
        groups += sync.add(camera, ns(stamp), (camera, stamp), now)
    return groups


def frame(k, cams=CAMS, jitter=0.0):
    """Events of frame k, every camera arriving 1 ms apart with the given stamp jitter."""
    return [(c, k * PERIOD + jitter * i, k * PERIOD + 0.001 * i) for i, c in enumerate(cams)]


def test_complete_groups_in_order():
    sync = make()
    groups = feed(sync, sum((frame(k, jitter=0.003) for k in range(5)), []))
    assert [g.reason for g in groups] == ['complete'] * 5
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(5)]
    assert all(set(g.messages) == set(CAMS) and g.complete for g in groups)
    assert groups[2].stamps_ns['c'] == ns(2 * PERIOD + 0.006)
    assert sync.stats.groups_complete == 5 and sync.stats.groups_partial == 0
    assert sum(sync.stats.dropped.values()) == 0
    assert sync.pending() == {'a': 0, 'b': 0, 'c': 0}


def test_slop_separates_groups():
    sync = make(slop=0.005, max_delay=10.0)
    groups = feed(sync, [('a', 1.0, 0.0), ('b', 1.004, 0.0), ('c', 1.02, 0.0)])
    # c is outside the slop: with ordered delivery it skipped frame 1.0.
    assert len(groups) == 1
    assert set(groups[0].messages) == {'a', 'b'}
    assert groups[0].missing == ('c',) and groups[0].reason == 'skipped'
    assert sync.pending()['c'] == 1


def test_reordering_across_cameras():
    """Cameras arrive with different latencies, so their frames interleave out of order."""
    latency = {'a': 0.0, 'b': 0.09, 'c': 0.05}  # b runs more than two frames behind a
    events = sorted(((c, k * PERIOD, k * PERIOD + latency[c]) for k in range(20) for c in CAMS),
                    key=lambda e: e[2])
    assert [e[0] for e in events[:5]] == ['a', 'a', 'c', 'a', 'b']
    sync = make(max_delay=0.2)
    groups = feed(sync, events)
    assert [g.reason for g in groups] == ['complete'] * 20
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(20)]
    assert sum(sync.stats.dropped.values()) == 0


def test_reordering_within_camera_waits_when_not_assumed_ordered():
    sync = make(assume_ordered=False)
    groups = feed(sync, [('a', 0.0, 0.0), ('b', 0.0, 0.0),
                         ('c', 0.04, 0.01), ('c', 0.0, 0.02)])  # c delivers frames swapped
    assert [g.reason for g in groups] == ['complete']
    assert groups[0].stamps_ns['c'] == 0
    groups = feed(sync, [('a', 0.04, 0.05), ('b', 0.04, 0.05)])
    assert [g.reason for g in groups] == ['complete']
    assert sync.stats.dropped['late'] == 0


def test_reordering_within_camera_with_ordered_assumption_drops_late():
    sync = make(assume_ordered=True)
    groups = feed(sync, [('a', 0.0, 0.0), ('b', 0.0, 0.0),
                         ('c', 0.04, 0.01), ('c', 0.0, 0.02)])
    assert [g.reason for g in groups] == ['skipped']
    assert groups[0].missing == ('c',)
    assert sync.stats.dropped['late'] == 1


def test_late_message_after_timeout_is_dropped():
    sync = make(assume_ordered=False)
    assert feed(sync, [('a', 0.0, 0.0), ('b', 0.0, 0.0)]) == []
    assert sync.poll(0.05) == []
    groups = sync.poll(0.1)
    assert [g.reason for g in groups] == ['timeout'] and groups[0].missing == ('c',)
    assert feed(sync, [('c', 0.005, 0.11)]) == []
    assert sync.stats.dropped['late'] == 1
    assert sync.stats.missed['c'] == 1


def test_camera_dropping_frames():
    """Camera c loses every third frame: those frames are tracked with a and b."""
    sync = make()
    events = []
    for k in range(12):
        cams = ('a', 'b') if k % 3 == 1 else CAMS
        events += frame(k, cams)
    groups = feed(sync, events)
    groups += sync.poll(100.0)
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(12)]
    for k, group in enumerate(groups):
        if k % 3 == 1:
            assert group.missing == ('c',) and group.reason in ('skipped', 'timeout')
        else:
            assert group.complete
    assert sync.stats.missed['c'] == 4
    assert sync.stats.emitted['c'] == 8


def test_dropped_frame_waits_at_most_max_delay_without_later_stamp():
    sync = make(max_delay=0.1)
    assert feed(sync, [('a', 0.0, 0.0), ('b', 0.0, 0.001)]) == []
    assert sync.poll(0.099) == []
    [group] = sync.poll(0.1)
    assert group.reason == 'timeout' and group.missing == ('c',)


def test_camera_dies_and_comes_back():
    sync = make(camera_timeout=0.5)
    groups = feed(sync, frame(0))
    assert groups[0].complete
    now = 0.0
    partial = []
    for k in range(1, 40):  # c dies after frame 0
        now = k * PERIOD
        partial += feed(sync, [('a', k * PERIOD, now), ('b', k * PERIOD, now + 0.001)])
        partial += sync.poll(now + 0.002)
    events = sync.drain_events()
    assert [e.kind for e in events] == ['camera_dead'] and events[0].camera == 'c'
    assert sync.dead_cameras == ('c',)
    # Once dead, frames are emitted on arrival of a and b without waiting for max_delay.
    dead_since = 0.5
    after = [g for g in partial if g.stamp > dead_since + PERIOD]
    assert after and all(g.reason == 'skipped' and g.missing == ('c',) for g in after)
    assert len(partial) == 39
    # c comes back: its first frame arrives after a and b were grouped without it (late);
    # from then on it is waited for again.
    groups = feed(sync, frame(40))
    assert len(groups) == 1 and groups[0].missing == ('c',)
    assert sync.stats.dropped['late'] == 1
    assert [e.kind for e in sync.drain_events()] == ['camera_alive']
    groups = feed(sync, frame(41))
    assert len(groups) == 1 and groups[0].complete
    assert sync.dead_cameras == ()


def test_all_cameras_stopping_together_is_one_event_not_one_per_camera():
    # A recording ends: every camera stops at once. One 'all_silent' note for the input
    # (the node logs it at info level), not a 'camera dead' warning for each camera.
    sync = make(camera_timeout=0.5)
    for k in range(5):
        feed(sync, frame(k))
    sync.drain_events()
    last = 4 * PERIOD + 0.002
    sync.poll(last + 0.4)
    assert sync.drain_events() == []
    sync.poll(last + 0.6)
    events = sync.drain_events()
    assert [e.kind for e in events] == ['all_silent'], events
    assert set(sync.dead_cameras) == set(CAMS)
    feed(sync, frame(40))   # the input comes back: each camera is alive again
    assert sorted(e.camera for e in sync.drain_events() if e.kind == 'camera_alive') == \
        sorted(CAMS)


def test_camera_never_heard_from_is_waited_for_then_declared_dead():
    sync = make(camera_timeout=0.3, max_delay=0.1)
    groups = []
    for k in range(12):
        now = k * PERIOD
        groups += feed(sync, [('a', now, now), ('b', now, now)])
        groups += sync.poll(now)
    kinds = [e.kind for e in sync.drain_events()]
    assert kinds == ['camera_dead']
    # The first frames waited for c (timeout), later ones did not (skipped).
    assert groups[0].reason == 'timeout'
    assert groups[-1].reason == 'skipped'
    assert all(g.missing == ('c',) for g in groups)


def test_duplicates_are_dropped_and_counted():
    sync = make(max_delay=10.0)
    groups = feed(sync, [('a', 0.0, 0.0), ('a', 0.0, 0.001), ('b', 0.0, 0.002),
                         ('c', 0.0, 0.003), ('c', 0.0, 0.004), ('b', 0.0, 0.005)])
    assert len(groups) == 1 and groups[0].complete
    assert groups[0].messages['a'] == ('a', 0.0)
    assert sync.stats.dropped['duplicate'] == 3
    assert sync.stats.accepted == {'a': 1, 'b': 1, 'c': 1}


def test_backward_jump_resets_and_warns():
    """A looping bag: stamps restart at 0 on every camera, one after the other."""
    sync = make()
    groups = feed(sync, sum((frame(k) for k in range(50)), []))
    assert len(groups) == 50
    # Frame 50 is in flight when the loop restarts: a and b arrive on the old timeline,
    # then a's first looped message comes, before b's and c's.
    assert feed(sync, [('a', 50 * PERIOD, 2.0), ('b', 50 * PERIOD, 2.001)]) == []
    assert feed(sync, [('a', 0.0, 2.04)]) == []
    # One camera alone does not reset everyone: frame 50 is still completed by c.
    assert sync.drain_events() == [] and sync.stats.time_jumps == 0
    groups = feed(sync, [('c', 50 * PERIOD, 2.041)])
    assert [g.stamp_ns for g in groups] == [ns(50 * PERIOD)] and groups[0].complete
    # b follows a onto the new timeline: a majority, so the synchroniser resets.
    groups = feed(sync, [('b', 0.0, 2.042)])
    events = sync.drain_events()
    assert [e.kind for e in events] == ['time_jump'] and events[0].camera == 'b'
    assert 'jumped back 2.000 s' in events[0].detail and 'bag loop' in events[0].detail
    assert sync.stats.time_jumps == 1
    # c is still on the old timeline until its first looped message; a's is kept.
    groups += feed(sync, [('c', 51 * PERIOD, 2.043), ('c', 0.0, 2.044)])
    assert sync.stats.dropped['reset'] == 1
    assert [g.reason for g in groups] == ['complete']
    assert groups[0].stamp_ns == 0
    groups = feed(sync, sum((frame(k) for k in range(1, 5)), []))
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(1, 5)]
    assert all(g.complete for g in groups)
    assert sync.stats.time_jumps == 1
    assert sync.stats.dropped['late'] == 0 and sync.stats.dropped['quarantined'] == 0
    assert sync.drain_events() == [] and sync.quarantined == {}


def run_rig(sync, frames, camera_stamp, start=0, poll=True):
    """Play frames start..start+frames-1 at 25 Hz; camera_stamp(cam, k) gives a stamp or None.

    Return the groups; a, b, c arrive 1 ms apart with their given stamps.
    """
    groups = []
    for k in range(start, start + frames):
        now = k * PERIOD
        for i, cam in enumerate(CAMS):
            stamp = camera_stamp(cam, k)
            if stamp is not None:
                groups += sync.add(cam, ns(stamp), (cam, k), now + 0.001 * i)
        if poll:
            groups += sync.poll(now + 0.01)
    return groups


def test_one_camera_jumping_back_is_quarantined_while_the_others_are_tracked():
    sync = make(announce_delay=0.2)
    groups = run_rig(sync, 50, lambda cam, k: k * PERIOD)
    assert len(groups) == 50 and all(g.complete for g in groups)
    # c's clock restarts at 0 for 2 s (50 frames), then comes back.
    groups = run_rig(sync, 50, lambda cam, k: (k - 50) * PERIOD if cam == 'c' else k * PERIOD,
                     start=50)
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(50, 100)]
    assert all(g.missing == ('c',) for g in groups)
    # c is not waited for: a and b form their frame at once (not after max_delay).
    assert all(g.reason == 'skipped' for g in groups[1:])
    assert sync.stats.time_jumps == 0 and sync.stats.dropped['reset'] == 0
    assert sync.stats.dropped['late'] == 0
    events = sync.drain_events()
    assert [e.kind for e in events] == ['quarantined'] and events[0].camera == 'c'
    assert '2.000 s behind the other cameras' in events[0].detail
    assert list(sync.quarantined) == ['c']
    groups = run_rig(sync, 10, lambda cam, k: k * PERIOD, start=100)
    # Released by its third agreeing message (too late for that frame, which a and b formed
    # without waiting); from then on c is in every frame again.
    assert [g.missing for g in groups] == [('c',)] * 3 + [()] * 7
    assert [e.kind for e in sync.drain_events()] == ['quarantine_ended']
    assert sync.quarantined == {}
    assert sync.stats.dropped['quarantined'] == 52 and sync.stats.quarantines['c'] == 1


def test_far_future_stamp_does_not_move_the_horizon():
    sync = make(announce_delay=0.2)
    run_rig(sync, 20, lambda cam, k: k * PERIOD)
    # c sends one stamp an hour ahead, then goes quiet for 3 s.
    groups = run_rig(sync, 1, lambda cam, k: k * PERIOD + (3600.0 if cam == 'c' else 0.0),
                     start=20)
    groups += run_rig(sync, 75, lambda cam, k: None if cam == 'c' else k * PERIOD, start=21)
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(20, 96)]
    assert sync.stats.dropped['late'] == 0 and sync.stats.time_jumps == 0
    assert [e.kind for e in sync.drain_events()] == ['quarantined', 'camera_dead']
    assert 'ahead of the other cameras' in sync.quarantined['c']
    # c comes back with a sane clock: released and tracked again.
    groups = run_rig(sync, 6, lambda cam, k: k * PERIOD, start=96)
    assert [g.missing for g in groups][-3:] == [(), (), ()]
    assert [e.kind for e in sync.drain_events()] == ['camera_alive', 'quarantine_ended']


def test_camera_alternating_between_two_clocks_never_resets():
    sync = make(announce_delay=0.2)
    run_rig(sync, 10, lambda cam, k: k * PERIOD)

    def alternating(cam, k):
        if cam == 'c' and k % 2:
            return 1000.0 + k * PERIOD  # a second clock, 1000 s ahead
        return k * PERIOD
    groups = run_rig(sync, 200, alternating, start=10)
    assert sync.stats.time_jumps == 0
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(10, 210)]
    # Quarantined once and kept there: its good-clock messages never make three in a row.
    assert [e.kind for e in sync.drain_events()] == ['quarantined']
    assert sync.stats.quarantines['c'] == 1
    assert all(g.missing == ('c',) for g in groups[5:])


def test_two_camera_rig_resets_only_when_both_jump():
    sync = StampSynchronizer(['a', 'b'], slop=0.01, queue_depth=10, max_delay=0.1,
                             announce_delay=0.2)
    groups = []
    for k in range(30):
        groups += sync.add('a', ns(k * PERIOD), k, k * PERIOD)
        groups += sync.add('b', ns(k * PERIOD), k, k * PERIOD + 0.001)
    for k in range(30, 60):  # b jumps back alone: quarantined, a goes on
        groups += sync.add('a', ns(k * PERIOD), k, k * PERIOD)
        groups += sync.add('b', ns((k - 30) * PERIOD), k, k * PERIOD + 0.001)
        groups += sync.poll(k * PERIOD + 0.01)
    assert sync.stats.time_jumps == 0 and len(groups) == 60
    assert 'b' in sync.quarantined
    # Now a jumps onto b's clock as well: both agree, so it is a reset, and b is released.
    groups = []
    for k in range(60, 70):
        groups += sync.add('a', ns((k - 30) * PERIOD), k, k * PERIOD)
        groups += sync.add('b', ns((k - 30) * PERIOD), k, k * PERIOD + 0.001)
    assert sync.stats.time_jumps == 1 and sync.quarantined == {}
    # b's held messages start the new timeline; from a's first stamp on, frames are complete.
    assert [g.stamp_ns for g in groups if g.complete] == [ns(k * PERIOD) for k in range(30, 40)]


def test_single_camera_loop_resets_at_once():
    sync = StampSynchronizer(['only'], slop=0.01, queue_depth=2, max_delay=1.0)
    for k in range(50):
        assert len(sync.add('only', ns(k * PERIOD), k, k * PERIOD)) == 1
    [group] = sync.add('only', ns(0.0), 'loop', 2.0)
    assert group.messages == {'only': 'loop'} and sync.stats.time_jumps == 1


def test_camera_left_on_the_old_timeline_is_quarantined_after_the_grace():
    sync = make(announce_delay=0.2)
    run_rig(sync, 100, lambda cam, k: k * PERIOD)
    # a and b loop back to 0, c keeps its old clock.
    groups = run_rig(sync, 30, lambda cam, k: k * PERIOD if cam == 'c' else (k - 100) * PERIOD,
                     start=100)
    assert sync.stats.time_jumps == 1
    assert [e.kind for e in sync.drain_events()] == ['time_jump', 'quarantined']
    assert list(sync.quarantined) == ['c'] and 'ahead of' in sync.quarantined['c']
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD) for k in range(30)]


def test_busy_caller_does_not_kill_cameras_or_time_out_groups():
    sync = make(max_service_gap=0.05, camera_timeout=0.5, max_delay=0.1)
    groups = run_rig(sync, 10, lambda cam, k: k * PERIOD)
    assert len(groups) == 10
    # a and b of frame 10 arrive, then the caller is busy for 3 s before c's message.
    groups = feed(sync, [('a', 10 * PERIOD, 0.4), ('b', 10 * PERIOD, 0.401)])
    groups += sync.poll(3.4)
    assert groups == [] and sync.dead_cameras == ()
    groups = feed(sync, [('c', 10 * PERIOD, 3.401)])
    assert len(groups) == 1 and groups[0].complete
    assert sync.drain_events() == []
    # Without the bound the same pause declares every camera dead.
    sync = make(camera_timeout=0.5)
    run_rig(sync, 10, lambda cam, k: k * PERIOD)
    sync.poll(3.4)
    assert sync.dead_cameras == CAMS


def test_small_backward_step_is_late_not_a_jump():
    sync = make()
    feed(sync, frame(10))
    feed(sync, [('a', 9 * PERIOD, 1.0)])
    assert sync.stats.time_jumps == 0
    assert sync.stats.dropped['late'] == 1


def test_queue_overflow_drops_oldest():
    sync = make(queue_depth=3, max_delay=100.0, camera_timeout=100.0, assume_ordered=False)
    feed(sync, [('c', 0.0, 0.0)])
    sync.add('c', ns(0.0), None, 0.0)  # duplicate keeps c alive but adds nothing
    groups = feed(sync, [('a', k * PERIOD, 0.01 * k) for k in range(1, 6)])
    # c's frame 0 forms a group alone only after max_delay; meanwhile a overflows.
    assert groups == []
    assert sync.pending()['a'] == 3
    assert sync.stats.dropped['overflow'] == 2
    groups = sync.poll(1000.0)
    assert groups[0].stamp_ns == 0 and set(groups[0].messages) == {'c'}
    assert [g.stamp_ns for g in groups[1:]] == [ns(k * PERIOD) for k in (3, 4, 5)]


def test_unknown_camera_is_counted():
    sync = make()
    assert sync.add('z', ns(0.0), None, 0.0) == []
    assert sync.stats.dropped['unknown_camera'] == 1
    assert sync.pending() == {'a': 0, 'b': 0, 'c': 0}


def test_second_message_in_window_is_superseded():
    sync = make(slop=0.01)
    groups = feed(sync, [('a', 0.0, 0.0), ('a', 0.005, 0.001), ('b', 0.0, 0.002),
                         ('c', 0.002, 0.003)])
    assert len(groups) == 1 and groups[0].stamps_ns['a'] == 0
    assert sync.stats.dropped['superseded'] == 1
    assert sync.pending()['a'] == 0


def test_single_camera_emits_immediately():
    sync = StampSynchronizer(['only'], slop=0.01, queue_depth=2, max_delay=1.0)
    [group] = sync.add('only', 5, 'm', 0.0)
    assert group.complete and group.messages == {'only': 'm'} and group.stamp_ns == 5


@pytest.mark.parametrize('kwargs', [
    {'cameras': []}, {'cameras': ['a', 'a']}, {'slop': -1.0}, {'slop': float('nan')},
    {'queue_depth': 0}, {'max_delay': float('inf')}, {'camera_timeout': -0.1},
])
def test_invalid_configuration(kwargs):
    options = {'cameras': CAMS, 'slop': 0.01, 'queue_depth': 3, 'max_delay': 0.1}
    options.update(kwargs)
    with pytest.raises(ValueError):
        StampSynchronizer(**options)


def test_no_camera_is_declared_dead_before_any_message():
    sync = make(camera_timeout=0.3)
    assert sync.poll(0.0) == [] and sync.poll(10.0) == []
    assert sync.drain_events() == [] and sync.dead_cameras == ()
    feed(sync, [('a', 0.0, 10.0)])
    sync.poll(10.2)
    assert sync.dead_cameras == ()
    feed(sync, [('a', 0.04, 10.25)])
    sync.poll(10.31)
    assert sync.dead_cameras == ('b', 'c')


def replay_loops(monitor, loops=4, frames=150, rate=2.0):
    """Loop a single-clock bag of 3 cameras at `rate` (c lags a frame); return the events."""
    events = []
    lag = {'a': 0.0, 'b': 0.004, 'c': 0.02}
    for loop in range(loops):
        for k in range(frames):
            for camera in CAMS:
                now = (loop * frames + k) * PERIOD / rate + lag[camera]
                event = monitor.observe(camera, ns(k * PERIOD), now)
                if event is not None:
                    events.append(event)
    return events


def test_clock_offset_monitor_restarts_on_a_bag_loop():
    from mvbayes_ros.ros.sync import ClockOffsetMonitor
    monitor = ClockOffsetMonitor(CAMS, tolerance=0.1)
    assert replay_loops(monitor) == []
    assert monitor.restarts == {'a': 3, 'b': 3, 'c': 3}
    # Without restarting, the loops mix two timelines in the medians: false alarms.
    assert replay_loops(ClockOffsetMonitor(CAMS, tolerance=0.1, jump_threshold=0.0))
    # reset() forgets everything (the node calls it on a time jump).
    monitor.reset()
    assert monitor.offsets() == {}


def test_rig_wide_skip_ahead_is_followed_without_a_reset():
    sync = make(announce_delay=0.2)
    groups = run_rig(sync, 30, lambda cam, k: k * PERIOD)
    # Every camera's stamps skip 5 s ahead at once (a recording paused and resumed).
    groups += run_rig(sync, 30, lambda cam, k: k * PERIOD + 5.0, start=30)
    assert sync.stats.time_jumps == 0
    assert [e.kind for e in sync.drain_events()] == ['time_skip']
    # The first camera's skipped frame waited in quarantine and was then tracked with the rest.
    assert [g.stamp_ns for g in groups] == [ns(k * PERIOD + (5.0 if k >= 30 else 0.0))
                                            for k in range(60)]
    assert all(g.complete for g in groups)


def test_slow_caller_sees_stamps_advance_in_real_time_without_events():
    sync = make(max_service_gap=0.05, camera_timeout=0.5)
    groups = run_rig(sync, 20, lambda cam, k: k * PERIOD)
    # The caller is busy for 5 s; the cameras' next frames are 5 s later, stamps too.
    groups += run_rig(sync, 20, lambda cam, k: k * PERIOD, start=145)
    assert len(groups) == 40 and all(g.complete for g in groups)
    assert sync.drain_events() == [] and sync.stats.quarantines == {}
