# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The new-person families do what they say, and convergence_benchmark scores them right."""
from types import SimpleNamespace

from mvbayes_ros.core.skeleton import JOINT_INDEX, NUM_JOINTS
from mvbayes_ros.data.families import load_family
from mvbayes_ros.data.families.entering_hidden import HIDDEN_PARTS
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
from mvbayes_ros.tools import convergence_benchmark
import numpy as np
import pytest

WRIST = JOINT_INDEX['right_wrist']


def test_hiding_some_joints_hides_only_those_in_both_detection_models():
    rig = make_ring_rig(3)
    for model in ('synthetic', 'shelf_measured'):
        scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=4,
                                                detection_model=model), seed=1)
        legs = HIDDEN_PARTS['lower']
        scene.hide(0, [1, 2], range(1, 3), legs)
        frame = scene.frame(1)
        assert not frame.visible[1:, 0, list(legs)].any()
        if model == 'synthetic':
            assert frame.visible[0, 0].all() and frame.visible[1:, 0, WRIST].all()
        else:
            # The measured model reports what is not hidden (and misses some on its own).
            counts = [sum(len(c) for c in frame.body25[cam].joints) for cam in range(3)]
            hidden = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=4,
                                                     detection_model=model), seed=1)
            hidden.hide(0, [1, 2], range(1, 3))
            empty = [sum(len(c) for c in hidden.frame(1).body25[cam].joints)
                     for cam in range(3)]
            assert counts[1] > empty[1] and counts[2] > empty[2]
        assert scene.frame(3).visible[1:, 0, list(legs)].any()


def test_entering_people_start_partly_hidden_from_most_cameras():
    family = load_family('entering_hidden')
    scene = family.make_scene(family.TUNE_SEEDS[0], detection_model='synthetic', num_frames=60)
    assert len(scene.hidden_entries) == 3
    for person, part, first, frames, seeing in scene.hidden_entries:
        assert first == scene.presence[person, 0] > 0 and frames >= 1
        assert 1 <= len(seeing) <= 2
        blind = [c for c in range(len(scene.rig)) if c not in seeing]
        joints = list(HIDDEN_PARTS[part])
        frame = scene.frame(first)
        row = int(np.flatnonzero(frame.person_ids == person)[0])
        assert not frame.visible[blind][:, row, joints].any()


def test_reaching_arms_keep_their_length_and_end_past_the_neighbour():
    family = load_family('reaching_past')
    scene = family.make_scene(family.TUNE_SEEDS[0], detection_model='synthetic')
    clips = SyntheticScene(scene.rig, scene.config, seed=scene.seed,
                           clips=family.standing_clips()).trajectories
    assert any(first == scene.presence[p, 0] > 0 for p, _, _, first, _ in scene.reaches)
    for person, side, neighbour, first, frames in scene.reaches:
        shoulder, elbow, wrist = family.ARMS[side]
        span = slice(first, first + frames)
        for a, b in ((shoulder, elbow), (elbow, wrist)):
            before = np.linalg.norm(clips[person, span, a] - clips[person, span, b], axis=-1)
            after = np.linalg.norm(scene.trajectories[person, span, a]
                                   - scene.trajectories[person, span, b], axis=-1)
            np.testing.assert_allclose(after, before.mean(), atol=2e-3)
        middle = first + frames // 2
        hand = scene.trajectories[person, middle, wrist]
        neck = JOINT_INDEX['neck']
        # Mid-reach the hand is nearer the neighbour's neck than its own shoulder is.
        assert np.linalg.norm(hand - scene.trajectories[neighbour, middle, neck]) < \
            np.linalg.norm(scene.trajectories[person, middle, shoulder]
                           - scene.trajectories[neighbour, middle, neck])


class _GroundTruthTracker:
    """Reports every present person at its true pose, `offset` added to the right wrist."""

    def __init__(self, scene, offset):
        self.scene, self.offset, self.t = scene, np.asarray(offset, float), 0

    def step(self, fields):
        people = self.scene.present(self.t)
        out = []
        for p in people:
            joints = self.scene.trajectories[p, self.t].copy()
            joints[WRIST] += self.offset
            out.append(SimpleNamespace(track_id=int(p), joints=joints,
                                       std=np.zeros(NUM_JOINTS), state='confirmed'))
        self.t += 1
        return out


@pytest.mark.parametrize('offset,converged', [((0, 0, 0), 1.0), ((0.3, 0, 0), 0.0)])
def test_the_benchmark_scores_a_perfect_and_a_broken_wrist(monkeypatch, offset, converged):
    family = load_family('entering_hidden')
    scene = family.make_scene(family.TUNE_SEEDS[0], detection_model='synthetic', num_frames=80)
    monkeypatch.setattr(convergence_benchmark, 'make_tracker',
                        lambda rig, params: _GroundTruthTracker(scene, offset))
    result = convergence_benchmark.run_scene(scene, {'base': {}})['base']
    record = convergence_benchmark.convergence_dict(result['convergence'])
    entering = int((scene.presence[:, 0] > 0).sum())
    assert len(record['person_ids']) == entering
    assert record['per_joint']['right_wrist']['converged'] == converged
    assert record['per_joint']['nose']['converged'] == 1.0
    assert record['per_joint']['nose']['median_frames'] == 0.0
