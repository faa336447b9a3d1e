# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Initialisation's multi-view joints: pairwise points merged by the peaks they share."""
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.multiview_joints import consolidate_joint, project_linear
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.core.triangulation import triangulate_dlt
from mvbayes_ros.data.synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene
import numpy as np
import pytest

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'constant_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic',
        'multiview_joints': True, 'limbs_by_all_views': True}


def _pairwise(projections, uv, cams):
    """All pairwise DLT points of same-joint peaks (uv (P, 2), cams (P,)) of distinct views."""
    points, generators = [], []
    for i in range(len(uv)):
        for k in range(i + 1, len(uv)):
            if cams[i] == cams[k]:
                continue
            xyz, _ = triangulate_dlt(projections[cams[i]], projections[cams[k]],
                                     uv[i:i + 1], uv[k:k + 1])
            points.append(np.r_[xyz[0], 1.0])
            generators.append((i, k))
    return np.array(points), np.array(generators)


def _first_frame_candidates(rig, scene):
    """Return the scene's first frame and its initialisation candidates above the trigger."""
    tracker = build_tracker(rig, FAST)
    frame = scene.frame(0)
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device,
                           tracker.config.paf_samples, tracker.config.eps)
    return frame, [c for c in tracker.initialiser.candidates(obs, obs.conf)
                   if c.score >= tracker.config.trigger_threshold]


def test_one_point_per_person_and_chance_matches_stay_apart():
    rig = make_ring_rig(5)
    projections = rig.projection_matrices
    truth = np.array([[0.0, 0.0, 1.0], [0.8, 0.3, 1.2]])     # one joint of two people
    uv = project_linear(projections, truth)                    # (C, 2, 2)
    rng = np.random.default_rng(0)
    peak_uv = (uv + rng.normal(0.0, 2.0, uv.shape)).reshape(-1, 2)
    peak_cam = np.repeat(np.arange(5), 2)
    person = np.tile([0, 1], 5)
    points, generators = _pairwise(projections, peak_uv, peak_cam)
    own = person[generators[:, 0]] == person[generators[:, 1]]
    # The two people's own pairwise points, plus one chance match of their peaks.
    chance = np.flatnonzero(~own)[:1]
    keep = np.r_[np.flatnonzero(own), chance]
    merged = consolidate_joint(points[keep], generators[keep], peak_uv, peak_cam, projections,
                               np.ones(5, bool), threshold_px=15.0)
    assert len(merged) == 3                                    # two people and the chance match
    errors = np.linalg.norm(merged[:, None, :3] - truth[None], axis=-1).min(1)
    assert np.sort(errors)[1] < 0.02                           # both people, to 2 cm
    assert np.sort(errors)[2] > 0.1                            # the chance match is not merged in
    pairwise_error = np.linalg.norm(points[own, :3] - truth[person[generators[own, 0]]], axis=1)
    assert np.sort(errors)[:2].mean() < pairwise_error.mean()  # all views beat one pair
    assert np.isclose(merged[:, 3].sum(), len(keep))           # weights add up


@pytest.mark.parametrize('seed', [0, 1])
def test_every_person_is_one_whole_candidate_despite_pixel_noise(seed):
    # 2 px jitter spreads a joint's ten pairwise points beyond eps_j: without the merge the
    # best candidate of a person has 6-13 of its 14 joints, and a wrong arm from g.
    rig = make_ring_rig(5)
    scene = SyntheticScene(rig, SceneConfig(num_people=3, num_frames=1,
                                            noise=NoiseConfig(jitter_px=2.0)), seed=seed)
    frame, candidates = _first_frame_candidates(rig, scene)
    for truth in frame.joints:
        error = [np.linalg.norm(c.joints - truth, axis=1).mean() for c in candidates]
        best = candidates[int(np.argmin(error))]
        assert best.visible.all()
        assert min(error) < 0.02


def test_limbs_go_to_the_person_all_views_support():
    # Detections with the real Shelf statistics (false peaks, cross-person limb scores): a
    # limb to a chance match fits two views' fields as well as the person's own. Ordered by
    # the best two views, these 8 people's best candidates had 20 joints more than 10 cm
    # off; ordered by all views (Eq. 7's limb term), 2.
    rig = make_ring_rig(5)
    wrong = 0
    for seed in (0, 3):
        scene = SyntheticScene(rig, SceneConfig(num_people=4, num_frames=1,
                                                detection_model='shelf_measured'), seed=seed)
        frame, candidates = _first_frame_candidates(rig, scene)
        for truth in frame.joints:
            errors = [np.linalg.norm(c.joints - truth, axis=1) for c in candidates]
            best = errors[int(np.argmin([e.mean() for e in errors]))]
            wrong += int((best > 0.1).sum())
    assert wrong <= 5
