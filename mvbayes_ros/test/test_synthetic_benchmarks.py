# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The speed and tracking benchmarks on their synthetic scenes (tiny settings)."""
import json

from mvbayes_ros.tools import speed_benchmark, tracking_benchmark
import numpy as np
import pytest
import torch

# The non-learned models: these tests check the benchmarks, not the shipped weights.
FALLBACK_MODELS = ['--param', 'motion_model:=gaussian', '--param', 'pose_generator:=gaussian']


def test_person_slope_is_the_least_squares_line():
    records = [{'people': p, 'cameras': 5, 'median_ms': 12.0 + 7.5 * p}
               for p in (1, 2, 4, 8, 16)]
    records.append({'people': 4, 'cameras': 3, 'median_ms': 99.0})
    fit = speed_benchmark.person_slope(records, 5)
    assert fit['slope_ms_per_person'] == pytest.approx(7.5)
    assert fit['intercept_ms'] == pytest.approx(12.0)
    assert fit['r2'] == pytest.approx(1.0)
    assert fit['slope_low'] == pytest.approx(7.5) and fit['slope_high'] == pytest.approx(7.5)
    assert speed_benchmark.person_slope(records, 3) is None  # one point: no slope
    quadratic = [{'people': p, 'cameras': 5, 'median_ms': float(p * p)} for p in (1, 2, 4, 8)]
    fit = speed_benchmark.person_slope(quadratic, 5)
    assert fit['slope_high'] > 2 * fit['slope_low']


def test_arithmetic_floor_counts_weights_and_lookups():
    class Wrapper:
        def __init__(self):
            self.network = torch.nn.Linear(42, 10)  # 430 weights

    class Config:
        num_samples, paf_samples, refine_samples, refinement = 100, 10, 50, True

    class FakeTracker:
        motion, config = Wrapper(), Config()

    assert speed_benchmark.module_parameters(Wrapper()) == 430
    assert speed_benchmark.module_parameters(object()) == 0
    floor = speed_benchmark.arithmetic_floor(FakeTracker(), 2, 5,
                                             {'gflops': 1.0, 'ns_per_lookup': 1.0})
    samples = 2 * 100
    assert floor['motion_gflop'] == pytest.approx(2 * 430 * samples / 1e9)
    assert floor['lookups'] == samples * 5 * (14 + 2 * 14 * 10) + samples * 5 * 14 * 50
    assert floor['floor_ms'] == pytest.approx(floor['motion_ms'] + floor['lookup_ms'])
    rates = speed_benchmark.measure_throughput(repeats=1)
    assert rates['gflops'] > 0 and rates['ns_per_lookup'] > 0


def test_studio_grows_with_the_crowd():
    small, large = speed_benchmark.studio_layout(4), speed_benchmark.studio_layout(16)
    assert large[0] > small[0] and large[1] > large[0]
    rig, scene = speed_benchmark.make_scene(16, 3, 2)
    frame = scene.frame(0)
    assert len(frame.person_ids) == 16 and frame.fields.conf.shape[-2:] == (97, 129)
    assert frame.in_view.mean() > 0.95


def test_speed_benchmark_runs_and_writes_json(tmp_path, capsys):
    path = tmp_path / 'speed.json'
    speed_benchmark.main(['--people', '1', '2', '--cameras', '3', '--frames', '2',
                          '--warmup', '1', '--json', str(path)] + FALLBACK_MODELS)
    records = json.loads(path.read_text())
    assert [(r['people'], r['cameras']) for r in records] == [(1, 3), (2, 3)]
    for record in records:
        assert {'people', 'cameras', 'samples', 'median_ms', 'stage_ms'} <= set(record)
        assert record['median_ms'] > 0 and record['samples'] > 0
        assert record['floor']['floor_ms'] > 0
        assert all(v >= 0 for v in record['stage_ms'].values())
    out = capsys.readouterr().out
    assert 'cores' in out and 'ms per additional person' in out


def test_tracking_scene_is_crowded_and_changing():
    scene = tracking_benchmark.make_scene(num_frames=300)
    assert len(scene.rig) == 4 and scene.config.num_people == 6
    assert (scene.presence[:, 0] > 0).any() and (scene.presence[:, 1] < 300).any()
    frames = [scene.frame(t) for t in range(60, 240, 20)]
    occluded = sum(f.occluded.sum() for f in frames) / sum(f.in_view.sum() for f in frames)
    assert occluded > 0.08
    single_view = np.concatenate([f.views_per_joint().ravel() for f in frames]) <= 1
    assert single_view.mean() > 0.05


def test_tracking_benchmark_scores_both_runs(tmp_path, capsys):
    path = tmp_path / 'tracking.json'
    tracking_benchmark.main(['--frames', '4', '--people', '2', '--cameras', '3',
                             '--hide-events', '0', '--scenes', '1', '--json', str(path),
                             '--write-dataset', str(tmp_path / 'dataset')] + FALLBACK_MODELS)
    results = json.loads(path.read_text())
    scene = results['scenes']['0']
    for run in ('tracking', 'initialisation only'):
        report = scene[run]
        assert set(report['joints']) == {'nose', 'left_wrist', 'right_wrist', 'left_ankle',
                                         'right_ankle'}
        assert report['person']['objects'] == scene['scene']['person_frames'] == 8
        assert results['summary'][run]['mota'] == report['average']['mota']
    assert (tmp_path / 'dataset' / 'detections' / '0.txt').exists()
    assert 'goal' in capsys.readouterr().out


def test_tracking_benchmark_averages_over_scenes(tmp_path):
    path = tmp_path / 'tracking.json'
    tracking_benchmark.main(['--frames', '3', '--people', '1', '--cameras', '3',
                             '--hide-events', '0', '--scenes', '2', '--seed', '5',
                             '--no-baseline', '--json', str(path)] + FALLBACK_MODELS)
    results = json.loads(path.read_text())
    assert sorted(results['scenes']) == ['5', '6']
    per_scene = [results['scenes'][s]['tracking']['average']['mota'] for s in ('5', '6')]
    assert results['summary']['tracking']['mota_per_scene'] == per_scene
    assert abs(results['summary']['tracking']['mota'] - sum(per_scene) / 2) < 1e-12


def test_the_shelf_like_occluder_leaves_lower_joints_to_two_views():
    rig, scene = speed_benchmark.make_scene(2, 5, 3, detections='synthetic')
    occlusion = speed_benchmark.ShelfOcclusion(rig, 2, hidden_views=3)
    for k in range(3):
        frame = scene.frame(k)
        conf = occlusion.apply(frame).conf
        uv, _ = rig.project(frame.joints.reshape(-1, 3))
        cells = np.round(uv.reshape(5, 2, 14, 2) / frame.fields.stride[:, None, None, None])
        for person in range(2):
            hidden = set(occlusion.hidden[int(frame.person_ids[person])].tolist())
            assert len(hidden) == 3
            for joint in speed_benchmark.LOWER_BODY:
                seen = []
                for camera in range(5):
                    x, y = cells[camera, person, joint].astype(int)
                    if 0 <= y < conf.shape[2] and 0 <= x < conf.shape[3]:
                        seen.append((camera, conf[camera, joint, y, x] > 0.3))
                assert not any(s for c, s in seen if c in hidden)
                assert sum(s for c, s in seen if c not in hidden) <= 2
        upper = [j for j in range(14) if j not in speed_benchmark.LOWER_BODY]
        assert np.array_equal(conf[:, upper], frame.fields.conf[:, upper])   # untouched
