# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""CLEAR MOT on hand-made cases: perfect tracks, a swap, a missed person, a ghost."""
from mvbayes_ros.core.skeleton import JOINT_INDEX, NUM_JOINTS
from mvbayes_ros.evaluation.mot import clear_mot, evaluate_tracking, predictions_from_estimates
import numpy as np
import pytest

NOSE = JOINT_INDEX['nose']


def _people(num_people, num_frames, seed=0):
    """Skeletons walking in parallel lanes 1 m apart: (frames, people, 14, 3)."""
    rng = np.random.default_rng(seed)
    shape = rng.normal(0.0, 0.3, (num_people, NUM_JOINTS, 3))
    lanes = np.array([[p * 1.0, 0.0, 1.0] for p in range(num_people)])
    drift = np.arange(num_frames)[:, None, None, None] * np.array([0.0, 0.02, 0.0])
    return (lanes[:, None] + shape)[None] + drift


def _frames(poses, ids):
    return [(np.asarray(ids), poses[t]) for t in range(len(poses))]


def test_perfect_tracks():
    poses = _people(3, 20)
    report = evaluate_tracking(_frames(poses, [0, 1, 2]), _frames(poses + 0.01, [7, 8, 9]))
    for scores in list(report.joints.values()) + [report.person]:
        assert scores.mota == 1.0 and scores.precision == 1.0 and scores.recall == 1.0
        assert scores.id_switches == 0 and scores.fragmentations == 0
        assert scores.objects == 60
    assert report.average['mota'] == 1.0
    assert report.average['motp'] == pytest.approx(0.01 * np.sqrt(3))
    assert report.person_ids_per_track == {7: [0], 8: [1], 9: [2]}
    assert 'average' in report.table() and 'nose' in report.table()


def test_swap_counts_one_switch_per_person():
    poses = _people(2, 20)
    tracks = poses.copy()
    tracks[10:] = poses[10:, ::-1]  # from frame 10 track 5 follows person 1 and vice versa
    report = evaluate_tracking(_frames(poses, [0, 1]), _frames(tracks, [5, 6]))
    for scores in list(report.joints.values()) + [report.person]:
        assert scores.id_switches == 2
        assert scores.misses == 0 and scores.false_positives == 0
        assert scores.mota == pytest.approx(1.0 - 2 / 40)
    assert report.person_ids_per_track == {5: [0, 1], 6: [1, 0]}
    assert report.id_switches_per_1000 == pytest.approx(1000 * 2 / 40)


def test_missed_person_then_recovered_is_a_fragmentation_not_a_switch():
    poses = _people(2, 20)
    frames = []
    for t in range(20):
        keep = [0] if 5 <= t < 10 else [0, 1]
        frames.append((np.array([3, 4])[keep], poses[t, keep]))
    report = evaluate_tracking(_frames(poses, [0, 1]), frames)
    nose = report.joints['nose']
    assert nose.misses == 5 and nose.false_positives == 0 and nose.id_switches == 0
    assert nose.recall == pytest.approx(35 / 40) and nose.precision == 1.0
    assert nose.mota == pytest.approx(1 - 5 / 40)
    assert report.person.fragmentations == 1 and report.person.id_switches == 0


def test_recovered_under_a_new_id_is_a_switch_and_a_fragmentation():
    poses = _people(1, 12)
    frames = [(np.array([1 if t < 4 else 2]), poses[t]) if not 4 <= t < 6
              else (np.zeros(0, int), np.zeros((0, NUM_JOINTS, 3))) for t in range(12)]
    report = evaluate_tracking(_frames(poses, [0]), frames)
    assert report.person.id_switches == 1 and report.person.fragmentations == 1
    assert report.person.misses == 2


def test_ghost_is_a_false_positive():
    poses = _people(2, 10)
    ghost = poses[:, :1] + np.array([0.0, 0.0, 5.0])
    predicted = np.concatenate([poses, ghost], axis=1)
    report = evaluate_tracking(_frames(poses, [0, 1]), _frames(predicted, [0, 1, 2]))
    for scores in report.joints.values():
        assert scores.false_positives == 10 and scores.misses == 0
        assert scores.precision == pytest.approx(20 / 30) and scores.recall == 1.0
        assert scores.mota == pytest.approx(1 - 10 / 20)


def test_threshold_is_ten_centimetres_per_joint():
    poses = _people(1, 5)
    off = poses.copy()
    off[:, :, NOSE] += np.array([0.105, 0.0, 0.0])
    off[:, :, JOINT_INDEX['left_wrist']] += np.array([0.0, 0.095, 0.0])
    report = evaluate_tracking(_frames(poses, [0]), _frames(off, [0]))
    assert report.joints['nose'].misses == 5 and report.joints['nose'].false_positives == 5
    assert report.joints['nose'].mota == pytest.approx(-1.0)
    assert report.joints['left_wrist'].matches == 5
    assert report.person.matches == 5  # the mean joint error is small


def test_previous_match_is_kept_while_within_threshold():
    # One object; track 1 follows it at 5 cm, track 2 appears closer at frame 3: no switch.
    truth = [(np.array([0]), np.zeros((1, 3))) for _ in range(6)]
    pred = []
    for t in range(6):
        ids, points = [1], [[0.05, 0.0, 0.0]]
        if t >= 3:
            ids.append(2)
            points.append([0.01, 0.0, 0.0])
        pred.append((np.array(ids), np.array(points)))
    scores = clear_mot(truth, pred, 0.1)
    assert scores.id_switches == 0 and scores.false_positives == 3 and scores.matches == 6
    # Once track 1 drifts beyond the threshold the closer track takes over: one switch.
    pred[4] = (np.array([1, 2]), np.array([[0.3, 0.0, 0.0], [0.01, 0.0, 0.0]]))
    pred[5] = pred[4]
    assert clear_mot(truth, pred, 0.1).id_switches == 1


def test_hungarian_finds_the_global_best_assignment():
    # Greedy nearest-first would pair gt 0 with hyp B (0.04) and leave gt 1 unmatched.
    truth = [(np.array([0, 1]), np.array([[0.0, 0.0, 0.0], [0.12, 0.0, 0.0]]))]
    pred = [(np.array([10, 11]), np.array([[-0.05, 0.0, 0.0], [0.04, 0.0, 0.0]]))]
    scores = clear_mot(truth, pred, 0.1)
    assert scores.matches == 2 and scores.misses == 0


def test_missing_joints_are_not_counted():
    poses = _people(2, 4)
    poses[:, 1, NOSE] = np.nan  # person 1's nose never annotated
    predicted = _people(2, 4)
    predicted[:, 0, NOSE] = np.nan  # person 0's nose never predicted
    report = evaluate_tracking(_frames(poses, [0, 1]), _frames(predicted, [0, 1]))
    nose = report.joints['nose']
    assert nose.objects == 4 and nose.misses == 4 and nose.false_positives == 4
    assert report.person.matches == 8


def test_inputs_and_estimates():
    with pytest.raises(ValueError):
        clear_mot([(np.array([0]), np.zeros((1, 3)))], [], 0.1)

    class Estimate:
        def __init__(self, track_id):
            self.track_id = track_id
            self.joints = np.full((NUM_JOINTS, 3), float(track_id))

    ids, poses = predictions_from_estimates([Estimate(3), Estimate(4)])
    assert list(ids) == [3, 4] and poses.shape == (2, NUM_JOINTS, 3) and poses[1, 0, 0] == 4
    uncertain = Estimate(5)
    uncertain.std = np.full(NUM_JOINTS, 0.02)
    uncertain.std[[2, 7]] = 0.3
    _, poses = predictions_from_estimates([uncertain], max_std=0.1)
    assert np.isnan(poses[0, [2, 7]]).all() and not np.isnan(np.delete(poses[0], [2, 7], 0)).any()
    ids, poses = predictions_from_estimates([])
    assert ids.shape == (0,) and poses.shape == (0, NUM_JOINTS, 3)
    empty = evaluate_tracking([(ids, poses)], [(ids, poses)])
    assert np.isnan(empty.person.mota)
