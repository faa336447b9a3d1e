# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The synthetic studio written in the Shelf detection layout reads back as the same fields."""
import json

from mvbayes_ros.core.cameras import load_calibration
from mvbayes_ros.core.skeleton import LIMB_JOINT_NAMES
from mvbayes_ros.data import synthetic
from mvbayes_ros.data.body25 import to_part_fields
from mvbayes_ros.data.shelf import read_detections
from mvbayes_ros.data.synthetic import NoiseConfig, SceneConfig, SyntheticScene
import numpy as np


def test_written_layout_reads_back_as_the_rendered_fields(tmp_path):
    rig = synthetic.make_ring_rig(3, image_size=(800, 600))
    noise = NoiseConfig(jitter_px=2.0, miss_rate=0.1, false_peaks=0.5, score_range=(0.6, 1.0),
                        paf_range=(0.6, 1.0), occlusion=True)
    scene = SyntheticScene(rig, SceneConfig(num_people=3, num_frames=4, noise=noise), seed=9)
    synthetic.write_detection_layout(scene, tmp_path, frames=[1, 3])

    loaded = load_calibration(tmp_path / 'calibration.json')
    points = np.random.default_rng(0).uniform(-1, 1, (20, 3)) + [0, 0, 1]
    np.testing.assert_allclose(loaded.project(points)[0], rig.project(points)[0], atol=1e-6)

    truth = json.loads((tmp_path / 'ground_truth.json').read_text())
    assert [t['frame'] for t in truth] == [1, 3]
    np.testing.assert_allclose(truth[1]['joints'], scene.frame(3).joints, atol=1e-5)

    direct = [i for i, (a, b) in enumerate(LIMB_JOINT_NAMES)
              if (a, b) != ('left_hip', 'right_hip')]
    for cam_index, cam in enumerate(rig.cameras):
        frames = read_detections(tmp_path / 'detections' / f'{cam.name}.txt', (800, 600))
        assert len(frames) == 2
        for dets, t in zip(frames, [1, 3]):
            frame = scene.frame(t)
            fields = to_part_fields(dets, (800, 600), stride=8)
            expected = frame.fields
            np.testing.assert_allclose(fields.conf, expected.conf[cam_index], atol=2e-3)
            # Every limb but hip-hip (composed through MidHip by the reader) comes back.
            np.testing.assert_allclose(fields.paf[direct], expected.paf[cam_index, direct],
                                       atol=2e-3)
            counts = [len(c) for c in frame.candidates[cam_index]]
            assert sum(len(dets.joints[j]) for j in (0, 1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 12,
                                                     13, 14)) == sum(counts)
