# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Young tracks re-take their limbs from the frame's own assembled pose.

A track is born from one frame's initialisation. Where that frame saw part of the person
badly (an arm over a neighbour, a side hidden, a limb assembled along another person's PAF),
the track starts with a wrong limb and the filter carries it: refinement searches a few
centimetres, and detection proposals (`proposals.propose_joints`) give a triangulated point
to the track whose *same joint* is nearest. When the young track's wrist is 0.3-0.7 m off,
the neighbour's wrist is often nearer to the true one, so the neighbour owns the point and
the young track never gets it.

The initialisation's assembly has the association the proposals lack: it links joints along
the PAFs, limb by limb from the torso. So for every track younger than `young_track_frames`,
the frame's pose candidates are assembled from the full maps (nobody subtracted), the one
whose torso lies on the track's (`young_match_distance`, and nearer to it than to any other
track) is the track's own pose in this frame, and every limb joint (elbow, wrist, knee,
ankle, nose) where the track is more than `young_limb_distance` off that pose takes it, in
`young_limb_fraction` of the samples (plus refinement noise). A joint further down the same
chain goes with it (a wrong elbow carries a wrong wrist). As with every proposal, the output's
per-joint weights and the next frame's resampling keep those samples only where the views
support them better than the filter's own.
"""
from typing import List

import numpy as np
import torch

from .proposals import insert_proposals, PARENT
from .skeleton import NUM_JOINTS
from .track import TORSO, Track
from .tracker_config import TrackerConfig

LIMB_JOINTS = np.array([j for j in range(NUM_JOINTS) if j not in TORSO])
"""Joints a young track may re-take: everything but the torso, which the match is made on."""


def young_tracks(tracks: List[Track], config: TrackerConfig) -> np.ndarray:
    """(T,) bool: tracks younger than `young_track_frames` frames."""
    return np.array([track.age < config.young_track_frames for track in tracks], bool)


def match_candidates(centres: np.ndarray, young: np.ndarray, candidates,
                     distance: float) -> List[int]:
    """Per track the index of its own pose candidate, or -1.

    centres (T, J, 3) the tracks' joints. A candidate is a track's when the mean distance of
    the torso joints it has is below `distance` and it is nearer to this track than to any
    other; only `young` tracks get one, and each candidate goes to one track at most.
    """
    t = len(centres)
    owner = [-1] * t
    if not candidates or not young.any():
        return owner
    cost = np.full((t, len(candidates)), np.inf)
    for c, candidate in enumerate(candidates):
        torso = [j for j in TORSO if candidate.visible[j]]
        if len(torso) < 3:
            continue
        gap = np.linalg.norm(centres[:, torso] - candidate.joints[None, torso], axis=-1)
        cost[:, c] = gap.mean(1)
    nearest_track = cost.argmin(0)                                     # (K,)
    for k in np.flatnonzero(young):
        mine = np.flatnonzero((nearest_track == k) & (cost[k] < distance))
        if len(mine):
            owner[k] = int(mine[cost[k, mine].argmin()])
    return owner


def limb_targets(centres: np.ndarray, owner: List[int], candidates, distance: float,
                 exclusion: float = 0.0):
    """(T, J, 3) targets and (T, J) mask: limb joints a young track re-takes from its pose.

    A joint is re-taken where the candidate has it and the track is more than `distance`
    off; its children in the chain go with it where the candidate has them. A target within
    `exclusion` of another track's same joint is not taken: the assembly followed a
    neighbour's limb there (cross-person PAF), and that joint is the neighbour's.
    """
    t = len(centres)
    targets = np.zeros((t, NUM_JOINTS, 3), np.float32)
    found = np.zeros((t, NUM_JOINTS), bool)
    for k, c in enumerate(owner):
        if c < 0:
            continue
        pose, seen = candidates[c].joints, candidates[c].visible
        off = np.linalg.norm(centres[k] - pose, axis=-1) > distance
        take = np.zeros(NUM_JOINTS, bool)
        take[LIMB_JOINTS] = off[LIMB_JOINTS]
        # Down the chain: a joint goes with its parent (the skeleton is a tree from the neck).
        for j in _TOP_DOWN:
            if PARENT[j] >= 0 and take[PARENT[j]] and j in LIMB_JOINTS:
                take[j] = True
        take &= seen
        if exclusion > 0 and t > 1:
            others = np.delete(centres, k, axis=0)                      # (T-1, J, 3)
            taken = (np.linalg.norm(others - pose[None], axis=-1) < exclusion).any(0)
            take &= ~taken
        targets[k, take] = pose[take]
        found[k] = take
    return targets, found


def _depth(j: int) -> int:
    depth = 0
    while PARENT[j] >= 0:
        j, depth = PARENT[j], depth + 1
    return depth


_TOP_DOWN = sorted(range(NUM_JOINTS), key=_depth)


def retake_young_limbs(obs, samples: torch.Tensor, tracks: List[Track], config: TrackerConfig,
                       initialiser, generator: torch.Generator) -> torch.Tensor:
    """Give young tracks' samples the limbs of their own pose assembled in this frame.

    samples (T*N, J, 3), consecutive chunks of N per track. Returns the new samples; the
    same tensor when no track is young, or no limb of a young track is off its pose.
    """
    cfg = config
    n, t = cfg.num_samples, len(tracks)
    count = int(round(cfg.young_limb_fraction * n))
    young = young_tracks(tracks, cfg)
    if count == 0 or t == 0 or not young.any():
        return samples
    candidates = initialiser.candidates(obs, obs.conf)
    if not candidates:
        return samples
    by_track = samples.reshape(t, n, NUM_JOINTS, 3)
    centres = by_track.mean(1).cpu().numpy()
    owner = match_candidates(centres, young, candidates, cfg.young_match_distance)
    targets, found = limb_targets(centres, owner, candidates, cfg.young_limb_distance,
                                  cfg.exclusion_radius)
    if not found.any():
        return samples
    device = samples.device
    chosen = torch.randperm(n, generator=generator, device=device)[:count]
    noise = cfg.joint_std * torch.randn((count, NUM_JOINTS, 3), generator=generator,
                                        device=device)
    out = insert_proposals(by_track, torch.as_tensor(targets, device=device),
                           torch.as_tensor(found, device=device), chosen, noise)
    return out.reshape(t * n, NUM_JOINTS, 3)
