# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The distributed pipeline on loopback: 3 part_fields producers, the tracker, a consumer.

Every piece is its own process, as on separate machines (distributed_helpers): one
``part_fields`` producer per camera, each with another wire encoding (float32, uint8, uint8 at
twice the stride), the tracker in part-field mode, and this process playing the cameras and
consuming skeletons, diagnostics and part fields. Mid-run the producer of camera 2 is killed
(SIGKILL, as a crashed machine): the tracker goes on with cameras 0 and 1 and keeps both
people and their track IDs; the producer is restarted, its fields reach the tracker again and
the frames are complete again.
"""
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from distributed_helpers import (Child, child_env, confirmed_errors,  # noqa: E402, I100
                                 Player, producer_command, Scene, tracker_command)
from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402

NUM_FRAMES = 260
PERIOD_S = 0.3           # the player publishes at 3.3 Hz (stamps at 25 Hz): five processes
#                          share two cores in CI, the pipeline must keep up with it
BEFORE, OUTAGE, AFTER = 20, 20, 20
STARTUP_TIMEOUT_S = 40.0
RESTART_TIMEOUT_S = 20.0
DRAIN_TIMEOUT_S = 15.0
KILLED = 2


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    scene = Scene(tmp_path_factory.mktemp('distributed'), NUM_FRAMES)
    env = child_env()
    tracker = Child('tracker', tracker_command(scene), env)
    producers = [Child(f'producer {c}', producer_command(scene, c), env) for c in range(3)]
    player = Player(scene)
    children = [tracker] + producers
    result = {'scene': scene, 'player': player}
    try:
        node = player.node
        player.wait_until(
            lambda: all(p.get_subscription_count() for p in player.image_pubs)
            and all(node.count_publishers(f'/{n}/part_fields') for n in scene.namespaces)
            and all(node.count_subscribers(f'/{n}/part_fields') >= 2 for n in scene.namespaces)
            and node.count_publishers('/skeletons'),
            STARTUP_TIMEOUT_S, 'producers and tracker to be discovered', children)
        player.spin_for(0.5)

        def play(frame):
            """Publish one frame, let PERIOD_S pass; return the next frame number."""
            player.publish_frame(frame)
            player.spin_for(PERIOD_S)
            return frame + 1
        k = 0
        for _ in range(BEFORE):
            k = play(k)
        producers[KILLED].kill()
        result['killed_at'] = k
        for _ in range(OUTAGE):
            k = play(k)
        result['restarted_at'] = k
        producers[KILLED] = Child(f'producer {KILLED} (restarted)',
                                  producer_command(scene, KILLED), env)
        children = [tracker] + producers
        first = k

        def back():
            return any(f >= first for f, *_ in player.fields[scene.namespaces[KILLED]])
        while not back():
            assert k < NUM_FRAMES - AFTER, 'restarted producer never delivered'
            assert producers[KILLED].alive(), producers[KILLED].output[-3000:]
            k = play(k)
            assert (k - first) * PERIOD_S < RESTART_TIMEOUT_S, 'restart took too long'
        # A restarted producer starts cold (process start, first network runs) and works off
        # what queued meanwhile: wait until its fields keep up with the player again, which is
        # what recovery means, before the window whose frames must be complete.

        def current():
            latest = max(f for f, *_ in player.fields[scene.namespaces[KILLED]])
            return k - latest <= 2
        while not current():
            assert (k - first) * PERIOD_S < RESTART_TIMEOUT_S, 'restarted producer lags behind'
            k = play(k)

        def incomplete_after_drain(waiting_for):
            """Let the tracker finish the frames played so far, then read the diagnostics."""
            last = k - 1
            player.wait_until(lambda: last in player.tracked([last]), DRAIN_TIMEOUT_S,
                              waiting_for, children)
            player.spin_for(0.7)
            return player.tracking_value('frames_incomplete')

        result['incomplete_before_after'] = incomplete_after_drain('the tracker to catch up')
        result['after_from'] = k
        for _ in range(AFTER):
            k = play(k)
        result['incomplete_at_end'] = incomplete_after_drain('the last frame')
        result['end'] = k
    finally:
        result['codes'] = {c.name: c.stop() for c in children}
        result['outputs'] = {c.name: c.output for c in children}
        player.close()
    return result


def check_tracking(run, frames, ids=None, max_error=0.1):
    """Most frames tracked with both people confirmed (same ids if given), close to truth.

    max_error (m) bounds every frame's mean joint error per person; their mean is < 0.1 m.
    """
    tracked = run['player'].tracked(frames)
    assert len(tracked) >= len(frames) - 2, (sorted(tracked), run['outputs']['tracker'][-3000:])
    seen = set()
    all_errors = []
    for frame, message in sorted(tracked.items()):
        frame_ids, errors = confirmed_errors(run['scene'], message)
        assert len(frame_ids) == 2, (frame, frame_ids)
        assert max(errors) < max_error, (frame, errors)
        seen.add(tuple(frame_ids))
        all_errors += errors
    assert sum(all_errors) / len(all_errors) < 0.1, all_errors
    assert len(seen) == 1, seen
    if ids is not None:
        assert seen == {ids}
    return seen.pop()


def test_tracks_both_people_with_all_producers(run):
    run['ids'] = check_tracking(run, range(10, run['killed_at']))


def test_tracking_continues_without_the_killed_producer(run):
    ids = check_tracking(run, range(10, run['killed_at']))
    # From a camera timeout after the kill on, frames are tracked from cameras 0 and 1.
    outage = range(run['killed_at'] + 12, run['restarted_at'])
    # Two cameras triangulate less well than three: a frame may reach 10-15 cm.
    check_tracking(run, outage, ids, max_error=0.15)
    assert 'camera 2 silent for' in run['outputs']['tracker']
    assert 'tracking without it' in run['outputs']['tracker']


def test_recovers_when_the_producer_returns(run):
    ids = check_tracking(run, range(10, run['killed_at']))
    after = range(run['after_from'], run['end'])
    check_tracking(run, after, ids)
    assert 'camera 2 is delivering again' in run['outputs']['tracker']
    received = {f for f, *_ in run['player'].fields[run['scene'].namespaces[KILLED]]}
    assert set(after) <= received, sorted(set(after) - received)
    # Camera 2 is back in the frames after the recovery: most have all three cameras. Not
    # all: with five processes on two cores a producer drops the oldest image now and then
    # (its queue is bounded), and that frame goes on with two cameras.
    incomplete = int(run['incomplete_at_end']) - int(run['incomplete_before_after'])
    assert incomplete <= AFTER // 2, (incomplete, run['outputs']['tracker'][-3000:])


def test_every_wire_encoding_reaches_the_tracker(run):
    scene = run['scene']
    expected = [(PartFieldsMsg.ENCODING_FLOAT32, 8.0), (PartFieldsMsg.ENCODING_UINT8, 8.0),
                (PartFieldsMsg.ENCODING_UINT8, 16.0)]
    for namespace, wanted in zip(scene.namespaces, expected):
        kinds = {(encoding, stride) for _, encoding, stride, _ in run['player'].fields[namespace]}
        assert kinds == {wanted}, (namespace, kinds)


def test_clean_shutdown(run):
    for name, code in run['codes'].items():
        assert code == 0, (name, run['outputs'][name][-3000:])
        assert 'Traceback' not in run['outputs'][name], run['outputs'][name][-3000:]
