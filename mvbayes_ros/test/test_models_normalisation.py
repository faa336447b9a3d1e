# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Pose normalisation of the motion model (Eq. 2-5) and the mocap helpers."""
import math

from mvbayes_ros.core.skeleton import JOINT_INDEX, LEFT_HIP, NUM_JOINTS, RIGHT_HIP
from mvbayes_ros.data.paths import find_mocap_file
from mvbayes_ros.models import mocap
from mvbayes_ros.models.normalisation import denormalise, frame_of, normalise
import numpy as np
import pytest
import torch


def _random_poses(*shape, seed=0):
    generator = torch.Generator().manual_seed(seed)
    return torch.randn(*shape, NUM_JOINTS, 3, generator=generator)


def test_eq2_then_eq5_is_identity_batched():
    poses = _random_poses(7, 5)
    reference = _random_poses(7, 5, seed=1)
    root, rotation = frame_of(reference)
    assert root.shape == (7, 5, 3) and rotation.shape == (7, 5, 3, 3)
    back = denormalise(normalise(poses, root, rotation), root, rotation)
    torch.testing.assert_close(back, poses, atol=1e-5, rtol=0)


def test_normalised_reference_has_hips_on_x_and_root_at_origin():
    reference = _random_poses(50)
    root, rotation = frame_of(reference)
    flat = normalise(reference, root, rotation)
    hips = flat[:, RIGHT_HIP] - flat[:, LEFT_HIP]
    torch.testing.assert_close(hips[:, 1], torch.zeros(50), atol=1e-5, rtol=0)
    assert bool((hips[:, 0] > 0).all())
    torch.testing.assert_close(0.5 * (flat[:, RIGHT_HIP] + flat[:, LEFT_HIP]),
                               torch.zeros(50, 3), atol=1e-5, rtol=0)
    # A rotation about z: heights are unchanged, the rotation is orthonormal.
    torch.testing.assert_close(flat[..., 2], reference[..., 2] - root[:, None, 2])
    eye = torch.eye(3).expand(50, 3, 3)
    torch.testing.assert_close(rotation @ rotation.transpose(-1, -2), eye, atol=1e-6, rtol=0)


def test_normalisation_is_invariant_to_global_yaw_and_shift():
    poses = _random_poses(20)
    turned = mocap.augment(poses, torch.Generator().manual_seed(3))
    assert not torch.allclose(turned, poses)
    a = normalise(poses, *frame_of(poses))
    b = normalise(turned, *frame_of(turned))
    torch.testing.assert_close(a, b, atol=1e-4, rtol=0)


def test_bad_shape_is_named():
    with pytest.raises(ValueError, match='reference poses'):
        frame_of(torch.zeros(4, 17, 3))


def test_h36m_mapping_uses_shoulder_midpoint_and_neck_nose():
    source = np.random.default_rng(0).normal(size=(3, 17, 3)).astype(np.float32)
    names = mocap.H36M_JOINT_NAMES
    mapped = mocap.h36m_to_model_joints(source)
    assert mapped.shape == (3, NUM_JOINTS, 3)
    np.testing.assert_allclose(mapped[:, JOINT_INDEX['left_wrist']],
                               source[:, names.index('left_wrist')])
    np.testing.assert_allclose(
        mapped[:, JOINT_INDEX['neck']],
        0.5 * (source[:, names.index('left_shoulder')] + source[:, names.index('right_shoulder')]))
    np.testing.assert_allclose(mapped[:, JOINT_INDEX['nose']], source[:, names.index('neck_nose')])
    with pytest.raises(ValueError, match='17'):
        mocap.h36m_to_model_joints(np.zeros((3, 14, 3)))


def test_positions_format_round_trip_and_resampling(tmp_path):
    rng = np.random.default_rng(0)
    sequences = {'me/walk': rng.normal(size=(50, NUM_JOINTS, 3)).astype(np.float32)}
    path = tmp_path / 'mine.npz'
    mocap.save_positions(path, sequences, fps=50.0)
    loaded = mocap.load_positions(str(path))
    assert list(loaded) == ['me/walk']
    # 50 fps -> 25 fps keeps every second frame.
    np.testing.assert_allclose(loaded['me/walk'], sequences['me/walk'][::2], atol=1e-6)
    assert mocap.resample(np.zeros((4, 2, 3)), 25.0, 25.0).shape == (4, 2, 3)
    assert math.isclose(mocap.resample(np.arange(5.0).reshape(5, 1, 1) * np.ones((5, 1, 3)),
                                       10.0, 20.0)[1, 0, 0], 0.5)


def test_positions_format_errors_are_clear(tmp_path):
    with pytest.raises(FileNotFoundError, match='not found'):
        mocap.load_positions(str(tmp_path / 'missing.npz'))
    bad = tmp_path / 'bad.npz'
    np.savez(bad, joint_names=np.array(['a', 'b']), seq=np.zeros((3, 2, 3)))
    with pytest.raises(ValueError, match='joint_names'):
        mocap.load_positions(str(bad))
    wrong = tmp_path / 'wrong.npz'
    np.savez(wrong, joint_names=np.array(mocap.JOINT_NAMES), seq=np.zeros((3, 13, 3)))
    with pytest.raises(ValueError, match="'seq'"):
        mocap.load_positions(str(wrong))
    with pytest.raises(ValueError, match='groups'):
        mocap.select({'S1/a': np.zeros((5, NUM_JOINTS, 3))}, ['S11'])


def test_window_sampler_is_reproducible():
    sequences = [np.random.default_rng(i).normal(size=(30 + i, NUM_JOINTS, 3)) for i in range(3)]
    sampler = mocap.WindowSampler(sequences, 10)
    a = sampler.sample(8, np.random.default_rng(5))
    b = sampler.sample(8, np.random.default_rng(5))
    assert a.shape == (8, 10, NUM_JOINTS, 3)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match='frames'):
        mocap.WindowSampler(sequences, 100)


@pytest.mark.skipif(find_mocap_file() is None, reason='Human3.6M positions not available '
                    '(data.paths.mocap_file: MVBAYES_MOCAP_FILE or data/mocap/)')
def test_h36m_file_maps_to_plausible_bodies():
    sequences = mocap.load_positions(str(find_mocap_file()), groups=['S11'])
    assert all(k.startswith('S11/') for k in sequences)
    poses = np.concatenate([s[::50] for s in sequences.values()])
    nose_height = poses[:, JOINT_INDEX['nose'], 2] - poses[:, JOINT_INDEX['neck'], 2]
    assert 0.08 < np.median(nose_height) < 0.3  # nose above the neck, head-sized
    hip_width = np.linalg.norm(poses[:, LEFT_HIP] - poses[:, RIGHT_HIP], axis=-1)
    assert 0.15 < np.median(hip_width) < 0.4


def test_perturb_shape_is_constant_in_the_body_frame():
    windows = _random_poses(4, 6)
    frame = frame_of(windows)
    body = normalise(windows, *frame)
    offset_only = mocap.perturb_shape(windows, torch.Generator().manual_seed(0), 0.03, 0.0)
    change = normalise(offset_only, *frame) - body
    assert float(change.abs().max()) > 1e-3
    torch.testing.assert_close(change, change[:, :1].expand_as(change), atol=1e-5, rtol=0)
    scale_only = mocap.perturb_shape(windows, torch.Generator().manual_seed(0), 0.0, 0.1)
    scaled = normalise(scale_only, *frame)
    factor = (scaled * body).sum((2, 3)) / (body * body).sum((2, 3))    # (B, T) least squares
    torch.testing.assert_close(scaled, factor[..., None, None] * body, atol=1e-5, rtol=0)
    torch.testing.assert_close(factor, factor[:, :1].expand_as(factor), atol=1e-5, rtol=0)
    assert float((factor - 1).abs().max()) <= 0.1 + 1e-5
    assert torch.equal(mocap.perturb_shape(windows, torch.Generator(), 0.0, 0.0), windows)
