# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The miscalibrated families hand the tracker a rig a little off the truth; the crowd is big."""
from mvbayes_ros.data.families import crowd, load_family
from mvbayes_ros.data.miscalibration import perturbed_rig, reprojection_error
from mvbayes_ros.data.synthetic import BODY25_FROM_JOINTS14, make_ring_rig
from mvbayes_ros.tools import scene_runs, tracking_benchmark
import numpy as np


def _angle_deg(r_a, r_b):
    cos = np.clip(0.5 * (np.trace(r_a @ r_b.T) - 1.0), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def test_perturbed_rig_errs_by_the_asked_angles_and_distances():
    rig = make_ring_rig(3, radius=4.5, height=1.8)
    believed = perturbed_rig(rig, seed=3, rotation_deg=(0.1, 0.2), centre_m=(0.005, 0.015))
    for true, off in zip(rig.cameras, believed.cameras):
        assert 0.1 - 1e-6 <= _angle_deg(true.R, off.R) <= 0.2 + 1e-6
        assert 0.005 - 1e-9 <= np.linalg.norm(true.center - off.center) <= 0.015 + 1e-9
        np.testing.assert_array_equal(true.K, off.K)
    # A few pixels at the studio's distances, never zero and never tens of pixels.
    people = np.random.default_rng(0).uniform([-1.5, -1.5, 0.0], [1.5, 1.5, 1.8], (200, 3))
    error = reprojection_error(rig, believed, people)
    assert 1.0 < np.median(error) < 6.0 and error.max() < 12.0
    again = perturbed_rig(rig, seed=3)
    np.testing.assert_array_equal(again.R, believed.R)   # deterministic per seed


def test_miscalibrated_scene_renders_with_the_true_rig_and_hands_over_the_perturbed_one():
    for name, cameras in (('miscalibrated_three', 3), ('miscalibrated_four', 4)):
        family = load_family(name)
        scene = family.make_scene(family.CHECK_SEEDS[0], num_frames=3)
        assert len(scene.rig) == len(scene.tracker_rig) == cameras
        assert not np.allclose(scene.tracker_rig.R, scene.rig.R)
        metrics = family.extra_metrics(scene, scene.ground_truth(), None)
        assert 1.0 < metrics['calibration_error_px_median'] < 6.0
    # The detections are where the true rig projects the people, not where the believed
    # rig would: jitter is 2 px, the calibration error a few.
    frame = scene.frame(1)
    nearest = {}
    for name, rig in (('true', scene.rig), ('believed', scene.tracker_rig)):
        uv, _ = rig.project(frame.joints)
        gaps = []
        for body25, ours in BODY25_FROM_JOINTS14.items():
            for cam in range(len(rig)):
                detected = frame.body25[cam].joints[body25][:, :2]
                if len(detected):
                    gaps.append(np.linalg.norm(detected[:, None] - uv[cam, :, ours][None],
                                               axis=-1).min(axis=1))
        nearest[name] = np.median(np.concatenate(gaps))
    assert nearest['true'] < 0.8 * nearest['believed']


def test_benchmarks_build_the_tracker_on_the_scenes_tracker_rig(monkeypatch):
    family = load_family('miscalibrated_three')
    scene = family.make_scene(family.TUNE_SEEDS[0], num_frames=1)
    seen = []

    class Recorder:
        def step(self, fields):
            return []

    def fake_make_tracker(rig, params):
        seen.append(rig)
        return Recorder()

    monkeypatch.setattr(scene_runs, 'make_tracker', fake_make_tracker)
    tracking_benchmark.run_tracker(scene, {})
    assert seen == [scene.tracker_rig] and scene.tracker_rig is not scene.rig


def test_crowd_draws_ten_to_sixteen_people_and_keeps_most_in_view():
    sizes = {crowd.crowd_size(seed) for seed in range(40)}
    assert min(sizes) == 10 and max(sizes) == 16
    seed = crowd.CHECK_SEEDS[0]
    scene = crowd.make_scene(seed, num_frames=crowd.DEFAULT_FRAMES)
    assert scene.config.num_people == crowd.crowd_size(seed) and len(scene.rig) == 4
    metrics = crowd.extra_metrics(scene, scene.ground_truth(), None)
    assert metrics['people_in_view_mean'] >= 0.6 * metrics['people']
    assert metrics['people_in_view_max'] >= 0.9 * metrics['people']
    assert scene.tracker_rig is scene.rig    # a crowd, with the true calibration
