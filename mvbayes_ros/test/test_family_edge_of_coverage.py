# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The edge_of_coverage family: the walker does reach the edge, and its metrics score it."""
from mvbayes_ros.data.families import edge_of_coverage as family
import numpy as np
import pytest


@pytest.mark.parametrize('seed', family.TUNE_SEEDS[:1] + family.CHECK_SEEDS[:1])
def test_the_walker_spends_the_edge_walk_in_two_whole_views(seed):
    scene = family.make_scene(seed)
    whole = family.whole_views(scene)
    uv, depth = scene.rig.project(scene.trajectories[family.WALKER])
    any_joint = (scene.rig.in_image(uv) & (depth > 0.1)).any(-1).sum(0)   # views with a joint
    assert whole[:10].min() == 4                         # starts where every view sees it
    assert len(family.edge_frames(scene)) >= 64          # the 64 edge frames
    assert (any_joint <= 2).sum() >= 20                  # wholly out of two images for a while
    other = family.whole_views(scene, person=1 - family.WALKER)
    assert np.mean(other == 4) > 0.8
    radius = np.linalg.norm(scene.trajectories[family.WALKER, :, 0, :2], axis=-1)
    assert radius.max() > 2.5                            # beyond the studio's 1.3 m floor


def test_extra_metrics_score_the_walker_at_the_edge():
    scene = family.make_scene(family.TUNE_SEEDS[0])
    truth = scene.ground_truth()
    frames = family.edge_frames(scene)
    exact = family.extra_metrics(scene, truth, truth)
    assert exact['edge_frames'] == len(frames) == (family.whole_views(scene) <= 2).sum()
    assert exact['edge_hips_within_10cm'] == 1.0 and exact['edge_worst_hip_m'] == 0.0
    shifted = [(ids, joints + np.array([0.15, 0.0, 0.0])) for ids, joints in truth]
    off = family.extra_metrics(scene, truth, shifted)
    assert off['edge_hips_within_10cm'] == 0.0
    assert off['edge_worst_hip_m'] == pytest.approx(0.15)
    assert off['edge_worst_wrist_m'] == pytest.approx(0.15)
    # Only the walker counts: the other person 0.15 m off changes nothing.
    other_off = [(ids, np.where(ids[:, None, None] == family.WALKER, joints, joints + 0.15))
                 for ids, joints in truth]
    assert family.extra_metrics(scene, truth, other_off)['edge_hips_within_10cm'] == 1.0
    nothing = [(np.zeros(0, int), np.zeros((0, 14, 3))) for _ in truth]
    missed = family.extra_metrics(scene, truth, nothing)
    assert missed['edge_missed_frames'] == len(frames)
    assert missed['edge_hips_within_10cm'] == 0.0
