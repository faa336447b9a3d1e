# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Shipped weights, weight files and the training command."""
import json
import os

from mvbayes_ros.core.skeleton import NUM_JOINTS
from mvbayes_ros.data.paths import find_mocap_file
from mvbayes_ros.models import loading, mocap, train
from mvbayes_ros.models.motion_gru import evaluate_forecast, forecast_windows, MotionGRU
from mvbayes_ros.models.pose_generator import PoseGeneratorNet
import numpy as np
import pytest
import torch


def _held_out_clips():
    """S11 (test subject) clips: the bundled copy, else the full Human3.6M file."""
    try:
        from mvbayes_ros.data.synthetic import load_motion_clips
        return load_motion_clips()
    except (ImportError, FileNotFoundError):
        source = find_mocap_file()
        if source is None:
            pytest.skip('no held-out motion capture available')
        return list(mocap.load_positions(str(source), ['S11']).values())


def test_shipped_weights_load_and_are_small():
    total = sum(os.path.getsize(p) for p in loading.DEFAULT_WEIGHTS.values())
    assert total < 20e6
    generator = torch.Generator().manual_seed(0)
    motion = loading.load_motion_model(generator=generator)
    poses = torch.randn(300, NUM_JOINTS, 3)
    forecast, state = motion.predict(poses, motion.initial_state(poses))
    assert forecast.shape == poses.shape and state.shape[0] == 300
    samples = loading.load_pose_generator(generator=generator).sample(
        poses[0], torch.ones(NUM_JOINTS, dtype=torch.bool), 50)
    assert samples.shape == (50, NUM_JOINTS, 3)
    conf = torch.rand(2, NUM_JOINTS, 30, 40)
    out = loading.load_subtractor().subtract(conf, torch.rand(2, 20, NUM_JOINTS, 2) * 200,
                                             torch.tensor([8.0, 8.0]))
    assert out.shape == conf.shape
    for name, path in loading.DEFAULT_WEIGHTS.items():
        saved = loading.read_weights(path, name)
        assert saved['metrics'] and saved['training']['steps'] > 0


def test_shipped_gru_beats_zero_velocity_on_held_out_motion():
    clips = _held_out_clips()
    windows = forecast_windows(clips, warmup=25, horizon=10, spacing=25)
    network = loading.load_network(loading.DEFAULT_WEIGHTS['motion_gru'], 'motion_gru')
    result = evaluate_forecast(network, windows, warmup=25, num_samples=4)
    for horizon in ('40', '200', '400'):
        assert result['gru_mm'][horizon] < 0.9 * result['zero_velocity_mm'][horizon]


def test_missing_and_mismatched_weights_fail_clearly(tmp_path):
    with pytest.raises(FileNotFoundError, match='motion_gru weights file not found'):
        loading.load_motion_model(str(tmp_path / 'nope.pt'))
    path = str(tmp_path / 'gru.pt')
    loading.save_weights(path, 'motion_gru', MotionGRU(width=16), {}, {})
    with pytest.raises(ValueError, match="holds 'motion_gru' weights, expected 'pose_generator'"):
        loading.load_pose_generator(path)
    saved = torch.load(path, weights_only=True)
    saved['hparams']['width'] = 32
    torch.save(saved, path)
    with pytest.raises(ValueError, match='do not match'):
        loading.load_motion_model(path)
    saved['hparams'] = {'depth': 3}
    torch.save(saved, path)
    with pytest.raises(ValueError, match='hyper-parameters'):
        loading.load_motion_model(path)
    (tmp_path / 'junk.pt').write_bytes(b'not a torch file')
    with pytest.raises(ValueError, match='not a readable weights file'):
        loading.load_motion_model(str(tmp_path / 'junk.pt'))
    with pytest.raises(ValueError, match='cannot save'):
        loading.save_weights(path, 'motion_gru', PoseGeneratorNet(8), {}, {})


def _tiny_positions(tmp_path):
    rng = np.random.default_rng(0)
    base = rng.normal(scale=0.3, size=(1, NUM_JOINTS, 3))
    sequences = {f'{group}/seq{i}': (base + 0.01 * rng.normal(size=(60, NUM_JOINTS, 3))
                                     + np.linspace(0, 1, 60)[:, None, None])
                 for group in ('A', 'B') for i in range(2)}
    path = str(tmp_path / 'tiny.npz')
    mocap.save_positions(path, sequences)
    return path


def test_training_command_is_reproducible_and_resumes(tmp_path):
    data = _tiny_positions(tmp_path)
    common = ['generator', '--steps', '30', '--width', '16', '--batch', '16', '--quiet',
              '--data', data, '--train-groups', 'A', '--val-groups', 'B',
              '--checkpoint-every', '10']
    train.run(common + ['--out', str(tmp_path / 'full')])
    train.run(common + ['--out', str(tmp_path / 'cut'), '--stop-after', '20'])
    assert not os.path.exists(tmp_path / 'cut' / 'pose_generator.pt')
    train.run(common + ['--out', str(tmp_path / 'cut'), '--resume'])
    full = loading.read_weights(str(tmp_path / 'full' / 'pose_generator.pt'), 'pose_generator')
    cut = loading.read_weights(str(tmp_path / 'cut' / 'pose_generator.pt'), 'pose_generator')
    for key, value in full['state_dict'].items():
        torch.testing.assert_close(cut['state_dict'][key], value, rtol=0, atol=0)
    assert set(full['metrics']['generator_mm']) == {'0', '3', '6'}
    longer = common[:2] + ['40'] + common[3:]
    with pytest.raises(ValueError, match='was written with'):
        train.run(longer + ['--out', str(tmp_path / 'cut'), '--resume'])


def test_training_command_motion_and_subtraction_run(tmp_path):
    data = _tiny_positions(tmp_path)
    results = train.run(['motion', '--steps', '3', '--width', '8', '--batch', '4', '--quiet',
                         '--data', data, '--train-groups', 'A', '--val-groups', 'A',
                         '--warmup', '5', '--free-steps', '5', '--out', str(tmp_path)])
    assert set(results['motion']['gru_mm']) == {'40', '200', '400'}
    results = train.run(['subtraction', '--steps', '3', '--width', '2', '--batch', '4',
                         '--quiet', '--out', str(tmp_path)])
    assert 0 <= results['subtraction']['removed_fraction'] <= 1


def test_evaluate_models_writes_the_figures(tmp_path):
    from mvbayes_ros.models.subtraction_net import SubtractionNet
    from mvbayes_ros.tools import evaluate_models
    data = _tiny_positions(tmp_path)
    paths = {name: str(tmp_path / f'{name}.pt') for name in loading.NETWORKS}
    loading.save_weights(paths['motion_gru'], 'motion_gru', MotionGRU(8), {}, {})
    loading.save_weights(paths['pose_generator'], 'pose_generator', PoseGeneratorNet(8), {}, {})
    loading.save_weights(paths['subtraction'], 'subtraction', SubtractionNet(2), {}, {})
    out = tmp_path / 'eval.json'
    evaluate_models.run(['--motion', paths['motion_gru'], '--generator', paths['pose_generator'],
                         '--subtraction', paths['subtraction'], '--data', data,
                         '--test-groups', 'B', '--shelf', '', '--json', str(out)])
    figures = json.loads(out.read_text())
    for key in ('gru_mm', 'zero_velocity_mm'):
        assert set(figures[key]) == {'40', '200', '400'}
    assert set(figures['generator_mm']) == {'0', '3', '6'}
    assert set(figures['generator_spread_mm']) == {'0', '3', '6'}
    assert 0 <= figures['subtraction']['removed_fraction'] <= 1
    assert 0 <= figures['subtraction']['kept_fraction'] <= 1
