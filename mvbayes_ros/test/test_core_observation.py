# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Eq. 6-8 of the observation model against a slow, loop-based reference."""
import itertools
import math

from mvbayes_ros.core.fields import FrameFields, PartFields
from mvbayes_ros.core.observation import FrameObservation, TorchRig
from mvbayes_ros.core.skeleton import LIMBS, NUM_JOINTS, NUM_LIMBS
from mvbayes_ros.data.synthetic import make_ring_rig
import numpy as np
import torch

STRIDE = 8.0


def _frame(rig, seed=0, present=None):
    rng = np.random.default_rng(seed)
    fields = []
    for cam in rig.cameras:
        h, w = math.ceil(cam.height / STRIDE), math.ceil(cam.width / STRIDE)
        conf = rng.random((NUM_JOINTS, h, w)).astype(np.float32)
        paf = rng.uniform(-1, 1, (NUM_LIMBS, 2, h, w)).astype(np.float32)
        fields.append(PartFields(conf, paf, STRIDE))
    frame = FrameFields.stack(fields)
    if present is not None:
        frame.present[:] = present
    return frame


def _bilinear(plane, x, y):
    h, w = plane.shape
    x0, y0 = math.floor(x), math.floor(y)
    total = 0.0
    for dx in (0, 1):
        for dy in (0, 1):
            xi, yi = x0 + dx, y0 + dy
            if 0 <= xi < w and 0 <= yi < h:
                total += plane[yi, xi] * (1 - abs(x - xi)) * (1 - abs(y - yi))
    return total


def _reference_phi(rig, frame, pose, samples=10):
    """Eq. 8 by explicit loops: phi[c, l]."""
    uv, _ = rig.project(pose)
    phi = np.zeros((len(rig), NUM_LIMBS))
    for c, l in itertools.product(range(len(rig)), range(NUM_LIMBS)):
        a, b = LIMBS[l]
        pa, pb = uv[c, a], uv[c, b]
        direction = (pb - pa) / np.linalg.norm(pb - pa)
        integral = 0.0
        for u in np.linspace(0, 1, samples):
            x, y = (pa + u * (pb - pa)) / STRIDE
            vec = np.array([_bilinear(frame.paf[c, l, 0], x, y),
                            _bilinear(frame.paf[c, l, 1], x, y)])
            integral += max(0.0, float(vec @ direction))
        conf_a = _bilinear(frame.conf[c, a], *(pa / STRIDE))
        conf_b = _bilinear(frame.conf[c, b], *(pb / STRIDE))
        phi[c, l] = integral / samples * conf_a * conf_b
    return phi


def _poses(n, seed=1):
    from mvbayes_ros.core.generation import TEMPLATE_POSE
    rng = np.random.default_rng(seed)
    base = TEMPLATE_POSE.numpy()
    return base[None] + rng.normal(0, 0.05, (n, NUM_JOINTS, 3)) + \
        rng.uniform([-1, -1, 0], [1, 1, 0.01], (n, 1, 3))


def test_eq8_matches_reference():
    rig = make_ring_rig(3)
    frame = _frame(rig)
    obs = FrameObservation(frame, TorchRig(rig, 'cpu'), 'cpu', paf_samples=10)
    poses = _poses(4)
    uv, _ = obs.project(torch.as_tensor(poses, dtype=torch.float32))
    phi = obs.limb_scores(uv).numpy()
    for s in range(len(poses)):
        assert np.allclose(phi[:, s], _reference_phi(rig, frame, poses[s]), atol=2e-4)


def test_eq7_and_eq6_match_reference():
    rig = make_ring_rig(4)
    frame = _frame(rig, seed=2)
    obs = FrameObservation(frame, TorchRig(rig, 'cpu'), 'cpu', eps=0.1)
    poses = _poses(6, seed=3)
    uv, _ = obs.project(torch.as_tensor(poses, dtype=torch.float32))
    log_phi = obs.group_log_scores(obs.limb_scores(uv)).numpy()       # (G, N)
    phis = [_reference_phi(rig, frame, p) for p in poses]
    pairs = list(itertools.combinations(range(4), 2))
    assert log_phi.shape == (len(pairs), len(poses))
    for g, (a, b) in enumerate(pairs):
        ref = np.array([np.prod(np.sqrt(phi[a] ** 2 + phi[b] ** 2 + 0.1)) for phi in phis])
        assert np.allclose(np.exp(log_phi[g]), ref, rtol=1e-3)
        weights = torch.softmax(torch.as_tensor(log_phi[g]), 0).numpy()
        assert np.allclose(weights, ref / ref.sum(), rtol=1e-3)   # Eq. 6


def test_missing_cameras_are_left_out_of_the_pairs():
    rig = make_ring_rig(4)
    frame = _frame(rig, present=[True, False, True, True])
    obs = FrameObservation(frame, TorchRig(rig, 'cpu'), 'cpu')
    assert obs.groups.tolist() == [[0, 2], [0, 3], [2, 3]]
    single = FrameObservation(_frame(rig, present=[False, True, False, False]),
                              TorchRig(rig, 'cpu'), 'cpu')
    assert single.groups.tolist() == [[1, 1]]


def test_lookups_outside_the_image_are_zero():
    rig = make_ring_rig(2)
    obs = FrameObservation(_frame(rig), TorchRig(rig, 'cpu'), 'cpu')
    far = torch.tensor([[[[-500.0, -500.0]] * NUM_JOINTS]] * 2)
    assert torch.all(obs.joint_confidence(far) == 0)
    nan = torch.full((2, 1, NUM_JOINTS, 2), float('nan'))
    assert torch.all(obs.joint_confidence(nan) == 0)


def test_best_two_views_skip_absent_cameras():
    rig = make_ring_rig(4)
    values = torch.tensor([[0.9, 0.1], [0.8, 0.7], [0.2, 0.3], [0.5, 0.6]])   # (C, 2)
    obs = FrameObservation(_frame(rig, present=[True, False, True, True]),
                           TorchRig(rig, 'cpu'), 'cpu')
    assert torch.allclose(obs.best_two_views(values), torch.tensor([[0.9, 0.6], [0.5, 0.3]]))
    single = FrameObservation(_frame(rig, present=[False, True, False, False]),
                              TorchRig(rig, 'cpu'), 'cpu')
    assert torch.allclose(single.best_two_views(values), torch.tensor([[0.8, 0.7]]))
    frame = _frame(rig)
    frame.present[:] = False
    none = FrameObservation(frame, TorchRig(rig, 'cpu'), 'cpu')
    assert torch.equal(none.best_two_views(values), torch.zeros((1, 2)))
