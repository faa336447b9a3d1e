# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The refinement priors: limb lengths in range, and people's joints kept apart."""
from mvbayes_ros.core.body_prior import exclusion_log_prior, LimbLengthPrior, OwnLimbLengths
from mvbayes_ros.core.skeleton import (JOINT_INDEX, LIMB_LENGTH_RANGE, LIMB_NAMES, LIMBS,
                                       NUM_JOINTS)
import numpy as np
import pytest
import torch

# A standing person (metres): x to the left, z up.
POSE = np.array([
    [0.10, 0.0, 0.95], [0.10, 0.0, 0.50], [0.10, 0.0, 0.08],     # left hip, knee, ankle
    [-0.10, 0.0, 0.95], [-0.10, 0.0, 0.50], [-0.10, 0.0, 0.08],  # right hip, knee, ankle
    [0.18, 0.0, 1.45], [0.20, 0.0, 1.17], [0.22, 0.0, 0.92],     # left shoulder, elbow, wrist
    [-0.18, 0.0, 1.45], [-0.20, 0.0, 1.17], [-0.22, 0.0, 0.92],  # right arm
    [0.0, 0.0, 1.50], [0.0, 0.05, 1.68],                          # neck, nose
], np.float32)
WRIST = JOINT_INDEX['left_wrist']


def _offsets(moves):
    """Candidate offsets (M, J, 3) moving only the left wrist."""
    offsets = torch.zeros((len(moves), NUM_JOINTS, 3))
    offsets[:, WRIST] = torch.tensor(moves, dtype=torch.float32)
    return offsets


def test_moves_within_the_range_cost_nothing_and_stretching_costs():
    prior = LimbLengthPrior(0.02)
    samples = torch.as_tensor(POSE)[None]
    log_prior = prior.log_prior(samples, _offsets([[0, 0, 0], [0.05, 0, 0], [0, 0, -0.5]]))
    assert log_prior.shape == (1, NUM_JOINTS, 3)
    assert log_prior[0, WRIST, 0] == 0.0 and log_prior[0, WRIST, 1] == 0.0
    # Forearm 0.25 -> 0.75 m: 0.30 m beyond its range (at most 0.45 m) at 2 cm tolerance.
    assert log_prior[0, WRIST, 2] == pytest.approx(-0.5 * (0.30 / 0.02) ** 2, rel=0.02)
    # The other joints did not move: no cost for them.
    assert torch.all(log_prior[0, :WRIST] == 0.0)


def _limb_by_limb_prior(samples, offsets, tolerance):
    """Write the limb prior out limb by limb and end by end, summed as index_add_ would."""
    out = torch.zeros((samples.shape[0], NUM_JOINTS, offsets.shape[0]))
    low, high = torch.tensor(LIMB_LENGTH_RANGE, dtype=torch.float32).T
    for end in (0, 1):
        for limb, (a, b) in enumerate(LIMBS):
            moved, other = (a, b) if end == 0 else (b, a)
            candidate = samples[:, None, moved] + offsets[None, :, moved]      # (S, M, 3)
            length = (candidate - samples[:, None, other]).norm(dim=-1)
            excess = torch.clamp(length, low[limb], high[limb]) - length
            out[:, moved] += -0.5 * (excess / tolerance) ** 2
    return out


def test_every_limb_end_adds_onto_its_own_joint():
    generator = torch.Generator().manual_seed(3)
    samples = torch.as_tensor(POSE)[None] + 0.3 * torch.randn((40, NUM_JOINTS, 3),
                                                              generator=generator)
    offsets = 0.1 * torch.randn((9, NUM_JOINTS, 3), generator=generator)
    log_prior = LimbLengthPrior(0.02).log_prior(samples, offsets)
    expected = _limb_by_limb_prior(samples, offsets, 0.02)
    assert (expected < 0).any(dim=(0, 2)).all()          # every joint has stretched limbs
    torch.testing.assert_close(log_prior, expected, rtol=1e-4, atol=1e-3)


def test_a_stretched_limb_prefers_the_move_back():
    prior = LimbLengthPrior(0.02)
    stretched = POSE.copy()
    stretched[WRIST, 2] -= 0.6                                   # forearm 0.85 m
    log_prior = prior.log_prior(torch.as_tensor(stretched)[None],
                                _offsets([[0, 0, 0], [0, 0, 0.1], [0, 0, -0.1]]))[0, WRIST]
    assert log_prior[1] > log_prior[0] > log_prior[2]


def test_exclusion_keeps_a_joint_off_another_persons_same_joint():
    samples = torch.as_tensor(POSE)[None]
    neighbour = torch.as_tensor(POSE)[None].clone()
    neighbour[0, :, 0] += 0.5                                    # someone 0.5 m to the left
    neighbour[0, WRIST] = samples[0, WRIST] + torch.tensor([0.12, 0.0, 0.0])
    moves = _offsets([[0, 0, 0], [0.1, 0, 0], [-0.1, 0, 0]])
    log_prior = exclusion_log_prior(samples, moves, neighbour, radius=0.25)
    assert log_prior.shape == (1, NUM_JOINTS, 3)
    towards, away = log_prior[0, WRIST, 1], log_prior[0, WRIST, 2]
    assert towards < log_prior[0, WRIST, 0] < away <= 0.0
    # Joints further than the radius from the neighbour's same joint cost nothing.
    assert torch.all(log_prior[0, JOINT_INDEX['left_hip']] == 0.0)
    assert torch.all(exclusion_log_prior(samples, moves, neighbour[:0], 0.25) == 0.0)


def test_tolerance_must_be_positive():
    with pytest.raises(ValueError):
        LimbLengthPrior(0.0)


FOREARM = LIMB_NAMES.index('left_elbow-left_wrist')


def test_own_limb_lengths_are_learnt_from_seen_limbs_only():
    limbs = OwnLimbLengths(min_frames=3)
    seen = np.ones(NUM_JOINTS, bool)
    seen[JOINT_INDEX['right_wrist']] = False
    assert limbs.bounds(0.03) == pytest.approx(np.array(LIMB_LENGTH_RANGE))
    for _ in range(3):
        limbs.update(POSE, seen)
    bounds = limbs.bounds(0.03)
    assert bounds[FOREARM] == pytest.approx([0.22, 0.28], abs=1e-3)      # 0.25 m +- 3 cm
    # A limb with an unseen end keeps the anatomical range.
    right_forearm = LIMB_NAMES.index('right_elbow-right_wrist')
    assert bounds[right_forearm] == pytest.approx(LIMB_LENGTH_RANGE[right_forearm])
    # A wrong joint (10 cm further than the learnt length) does not teach a wrong length.
    wrong = POSE.copy()
    wrong[WRIST, 2] -= 0.15
    limbs.update(wrong, seen)
    assert limbs.bounds(0.03)[FOREARM] == pytest.approx([0.22, 0.28], abs=1e-3)


def test_own_bounds_hold_a_joint_at_its_limb_length():
    prior = LimbLengthPrior(0.02)
    limbs = OwnLimbLengths(min_frames=1)
    limbs.update(POSE, np.ones(NUM_JOINTS, bool))
    bounds = torch.as_tensor(limbs.bounds(0.03))
    # Shortening the forearm 0.25 -> 0.17 m is within the range, but not within its own.
    moves = _offsets([[0, 0, 0], [0, 0, 0.08]])
    ranged = prior.log_prior(torch.as_tensor(POSE)[None], moves)[0, WRIST]
    own = prior.log_prior(torch.as_tensor(POSE)[None], moves, bounds)[0, WRIST]
    assert ranged[1] == 0.0
    assert own[0] == 0.0 and own[1] == pytest.approx(-0.5 * (0.05 / 0.02) ** 2, rel=0.05)
