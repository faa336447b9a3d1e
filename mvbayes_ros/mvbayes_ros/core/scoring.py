# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The estimate of every track (Sec. 3.4), its score and what the views see of it.

`estimate_tracks` turns the tracks' samples into one `TrackFrame` per track: the weighted mean
pose and spread, the track score (log10 of Eq. 7 over all cameras for the mean pose, over the
no-support floor), the kill score without the peaks that stronger tracks claim, and the
visibility the one-view rules read (joints two views see, the best view, the views that see
the body). It computes only; `Track.remember` stores the result.
"""
from dataclasses import dataclass
import math
from typing import List

import numpy as np
import torch

from .observation import chunked, FrameObservation, LOOKUP_CHUNK_TRACKS
from .sample_count import active_rows, held_counts, weigh_active_only
from .skeleton import NUM_JOINTS
from .track import TORSO, Track
from .tracker_config import TrackerConfig


@dataclass
class TrackFrame:
    """One track's estimate in one frame (numpy, on the host)."""

    mean: np.ndarray           # (J, 3) weighted mean of the samples
    spread: np.ndarray         # (J,) weighted spread
    confidence: np.ndarray     # (J,) mean confidence of the best two views
    score: float               # log10 track score over the no-support floor
    kill_score: float          # the same without claimed limbs
    seen_twice: np.ndarray     # (J,) bool: two views have seen_confidence there
    one_view_sees: bool        # the best view sees min_joints joints
    torso_view: int            # the camera that sees the torso best
    seeing_views: np.ndarray   # (C,) bool: views that see min_joints joints
    covariance: np.ndarray = None   # (J, 3, 3) weighted covariance of the samples, m^2


def estimate_tracks(obs: FrameObservation, tracks: List[Track], config: TrackerConfig,
                    focal: torch.Tensor) -> List[TrackFrame]:
    """Weighted mean and spread of every track's samples (Sec. 3.4), scores and visibility.

    Weights per joint (the authors' implementation) or per pose (Eq. 6 with all cameras),
    by `estimate_weights`. On a noisy synthetic scene (3 people, 5 cameras) per-joint
    weights gave 1.3 cm mean joint error where per-pose weights gave 5.5 cm: one sample's
    bad limb no longer discounts its good joints. `focal` (C,): the cameras' focal lengths
    in pixels, for the claim radius. Tracks holding fewer active samples (`sample_count`)
    are estimated from those, their repeats weighing nothing.
    """
    n, t = config.num_samples, len(tracks)
    samples = torch.stack([tr.samples for tr in tracks])          # (T, N, J, 3)
    flat = samples.reshape(t * n, NUM_JOINTS, 3)
    held = held_counts(tracks, n)
    rows = None if held is None else active_rows(held, n, flat.device)
    scored = flat if rows is None else flat[rows]
    if config.estimate_weights == 'pose':
        def pose_scores(chunk):
            return obs.all_camera_log_scores(obs.points_limb_scores(chunk))
        log_w = chunked(pose_scores, scored, LOOKUP_CHUNK_TRACKS * n, 0)[:, None]
    else:
        # Per joint: product over the present cameras of (confidence + eps), so one bad
        # limb of a sample does not discount its good joints.
        joint_conf = chunked(obs.points_joint_confidence, scored,
                             LOOKUP_CHUNK_TRACKS * n, 1)          # (C, rows, J)
        log_w = (torch.log(joint_conf + config.eps) * obs.present_t[:, None, None]).sum(0)
    if rows is not None:
        log_w = weigh_active_only(log_w, rows, t * n, 0)
    log_w = log_w.reshape(t, n, -1)                               # (T, N, J or 1)
    weights = torch.softmax(log_w, dim=1).expand(t, n, NUM_JOINTS)   # (T, N, J)
    mean = (weights[..., None] * samples).sum(1)                 # (T, J, 3)
    offsets = samples - mean[:, None]                            # (T, N, J, 3)
    spread = (offsets.square().sum(-1) * weights).sum(1).sqrt()
    covariance = torch.einsum('tnj,tnja,tnjb->tjab', weights, offsets, offsets)
    phi, conf = obs.points_limb_scores(mean, with_confidence=True)  # (C, T, L), (C, T, J)
    score = track_scores(obs, phi)
    kill_score = score
    if config.claim_radius > 0 and t > 1:
        claimed = claimed_limbs(obs, mean, conf, score, focal, config.claim_radius,
                                config.seen_confidence)
        kill_score = track_scores(obs, phi * ~claimed)
    best = obs.best_two_views(conf)                              # (<= 2, T, J)
    best_conf = best.mean(0)
    # Two views see a joint where the second best has a detection's confidence there.
    seen_twice = (best[-1] >= config.seen_confidence).cpu().numpy()
    seen_once = (best[0] >= config.seen_confidence).cpu().numpy()
    torso_view = (conf[:, :, TORSO].sum(-1) * obs.present_t[:, None]).argmax(0)
    torso_view = torso_view.cpu().numpy()                        # (T,)
    seeing_views = (conf >= config.seen_confidence).sum(-1) >= config.min_joints
    seeing_views = (seeing_views & obs.present_t[:, None]).T.cpu().numpy()   # (T, C)
    return [TrackFrame(mean[i].cpu().numpy(), spread[i].cpu().numpy(),
                       best_conf[i].cpu().numpy(), float(score[i]), float(kill_score[i]),
                       seen_twice[i], bool(seen_once[i].sum() >= config.min_joints),
                       int(torso_view[i]), seeing_views[i], covariance[i].cpu().numpy())
            for i in range(t)]


def track_scores(obs: FrameObservation, phi: torch.Tensor) -> torch.Tensor:
    """Log10 of Eq. 7 over all cameras minus that of a pose with no support: (C, T, L) -> (T,).

    0 means no evidence; a person seen well in 5 views scores 3-5.
    """
    return (obs.all_camera_log_scores(phi) - obs.log_score_floor()) / math.log(10.0)


def claimed_limbs(obs: FrameObservation, mean, conf, score, focal, radius: float,
                  seen_confidence: float) -> torch.Tensor:
    """(C, T, L) bool: limbs with an end another, higher-scoring track claims in a view.

    Track k' claims track k's joint j in camera c when it scores higher, sees its own joint
    j there (seen_confidence) and projects it within `radius` (m, at k's depth). Where rays
    of different people's parts meet, a 'ghost' borrows their peaks in two views; the
    people's own tracks claim them, so that the ghost's kill score falls.
    """
    uv, depth = obs.project(mean)                                # (C, T, J, 2), (C, T, J)
    radius_px = focal[:, None, None] * radius / depth.clamp(min=1e-3)      # (C, T, J)
    gap = (uv[:, :, None] - uv[:, None]).norm(dim=-1)            # (C, T, T', J)
    gap = torch.nan_to_num(gap, nan=float('inf'))
    stronger = score[None, :] > score[:, None]                   # (T, T'): T' beats T
    sees = conf >= seen_confidence                               # (C, T', J)
    claimed = (gap < radius_px[:, :, None]) & stronger[None, :, :, None] & sees[:, None]
    claimed = claimed.any(2)                                     # (C, T, J)
    return claimed[..., obs.limb_from] | claimed[..., obs.limb_to]


def seen_twice(obs: FrameObservation, joints: torch.Tensor, seen_confidence: float):
    """(T, J) bool tensor: joints (T, J, 3) where two views have seen_confidence or more."""
    best = obs.best_two_views(obs.points_joint_confidence(joints))      # (<= 2, T, J)
    return best[-1] >= seen_confidence
