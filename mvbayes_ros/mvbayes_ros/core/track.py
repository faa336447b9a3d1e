# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""One person's filter: its samples, what it remembers between frames, and its life cycle.

A `Track` holds the N pose samples (and the motion model's hidden state per sample) and the
memory the mechanisms beyond the paper read in later frames: the last output pose, the body
velocity, which joints two views saw, its own limb lengths, its floor height and the views
that see it. `remember` writes one frame's estimate into that memory; `count_frame`,
`has_ended` and `report` are the life cycle (Sec. 3.3: kill after `frames_kept` unobserved
frames, with the one-view rules of docs/tracker.md).
"""
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
import torch

from .body_prior import OwnLimbLengths
from .skeleton import JOINT_INDEX
from .tracker_config import TrackerConfig

TORSO = [JOINT_INDEX[name] for name in ('left_hip', 'right_hip', 'left_shoulder',
                                        'right_shoulder', 'neck')]
ANKLES = [JOINT_INDEX['left_ankle'], JOINT_INDEX['right_ankle']]


@dataclass
class TrackEstimate:
    """What the tracker reports for one person and frame."""

    track_id: int
    joints: np.ndarray        # (J, 3) weighted mean of the samples, metres
    std: np.ndarray           # (J,) weighted spread of the samples, metres
    confidence: np.ndarray    # (J,) part confidence of the mean joint in its best views
    age: int                  # frames since the track started
    frames_unobserved: int    # consecutive frames below the kill threshold
    state: str                # 'tentative' | 'confirmed' | 'lost'
    score: float              # log10 track score over the no-support floor
    covariance: np.ndarray = None   # (J, 3, 3) weighted covariance of the samples, m^2
    velocity: np.ndarray = None     # (3,) body velocity, m per frame; None: not measured yet


@dataclass
class Track:
    """A person's samples and memory (see the module docstring)."""

    track_id: int
    samples: torch.Tensor                # (N, J, 3)
    state: Optional[torch.Tensor]        # (N, H) motion-model state or None
    limbs: OwnLimbLengths
    age: int = 0
    observed_frames: int = 0
    frames_unobserved: int = 0
    score: float = 0.0
    reseeds: int = 0
    velocity: np.ndarray = field(default=None)   # (3,) body velocity, m per frame
    mean: np.ndarray = field(default=None)
    spread: np.ndarray = field(default=None)
    covariance: np.ndarray = field(default=None)
    confidence: np.ndarray = field(default=None)
    seen_twice: np.ndarray = field(default=None)  # (J,) bool: two views saw the joint
    one_view_sees: bool = False   # the best view sees min_joints joints
    frames_unseen: int = 0        # consecutive frames no view saw the body
    best_view: int = 0            # the camera that sees the torso best
    kill_score: float = 0.0       # score without the peaks stronger tracks claim
    floor_sum: float = 0.0        # sum of the lower ankle's heights, frames two views saw both
    floor_frames: int = 0         # frames counted in floor_sum
    seeing_views: np.ndarray = field(default=None)  # (C,) bool: views seeing min_joints joints
    active_samples: int = 0       # the first rows of samples that count (sample_count); 0: all

    @classmethod
    def start(cls, track_id: int, samples, state, config: TrackerConfig) -> 'Track':
        """Return a new track from its first samples."""
        return cls(track_id, samples, state,
                   OwnLimbLengths(config.own_limb_frames, config.own_limb_outlier))

    def restart(self, samples, state):
        """Re-seed the filter from new samples (a candidate), keeping identity and memory."""
        self.samples, self.state = samples, state
        self.active_samples = 0
        self.frames_unobserved = self.frames_unseen = 0

    def coasting(self) -> bool:
        """No two views see the torso: the body's depth is free (a one-view spell)."""
        return self.seen_twice is not None and not self.seen_twice[TORSO].any()

    def floor_height(self) -> float:
        """Mean height of the lower ankle over the frames two views saw both ankles."""
        return self.floor_sum / self.floor_frames

    def remember(self, estimate, config: TrackerConfig):
        """Write one frame's estimate (`scoring.TrackFrame`) into the track's memory."""
        self.velocity = body_velocity(self, estimate.mean, estimate.seen_twice,
                                      config.max_body_step)
        self.mean = estimate.mean
        self.spread = estimate.spread
        self.covariance = estimate.covariance
        self.confidence = estimate.confidence
        self.seen_twice = estimate.seen_twice
        self.limbs.update(estimate.mean, estimate.seen_twice)
        if estimate.seen_twice[ANKLES].all():
            self.floor_sum += float(estimate.mean[ANKLES, 2].min())
            self.floor_frames += 1
        self.best_view = estimate.torso_view
        self.seeing_views = estimate.seeing_views
        self.one_view_sees = estimate.one_view_sees
        self.score = estimate.score
        self.kill_score = estimate.kill_score

    def count_frame(self, config: TrackerConfig):
        """Age the track by a frame: observed when its kill score reaches the threshold."""
        self.age += 1
        if self.kill_score >= config.kill_threshold:
            self.frames_unobserved = 0
            self.observed_frames += 1
        else:
            self.frames_unobserved += 1
        self.frames_unseen = 0 if self.one_view_sees else self.frames_unseen + 1

    def has_ended(self, config: TrackerConfig) -> bool:
        """End after frames_kept frames no view sees the body, or the longer one-view limit."""
        return self.frames_unseen > config.frames_kept or self.frames_unobserved > \
            max(config.frames_kept, config.frames_kept_one_view)

    def report(self, config: TrackerConfig) -> TrackEstimate:
        """Return the estimate of this frame with the track's state."""
        # A confirmed person whom one view still sees is followed, not lost: no second view
        # means no score (Eq. 7 needs pairs), but the pose is there with its spread.
        followed = self.one_view_sees and self.observed_frames >= config.confirm_frames \
            and self.frames_unobserved <= config.one_view_confirmed_frames
        if self.frames_unobserved > 0 and not followed:
            state = 'lost'
        elif self.observed_frames >= config.confirm_frames:
            state = 'confirmed'
        else:
            state = 'tentative'
        return TrackEstimate(self.track_id, self.mean.copy(), self.spread.copy(),
                             self.confidence.copy(), self.age, self.frames_unobserved,
                             state, self.score,
                             *(None if v is None else v.copy()
                               for v in (self.covariance, self.velocity)))


def body_velocity(track: Track, new_mean: np.ndarray, seen_twice: np.ndarray,
                  max_step: float) -> Optional[np.ndarray]:
    """Return the body's velocity (3,) between the last two outputs.

    It is the mean step of the torso joints that two views saw in both frames, and the
    forecast gives it to every joint: limbs swing about the torso, which is the motion
    model's job. Steps longer than `max_step` (a re-found joint, a re-seeded track) do not
    count. With no torso joint left (one view or none sees the body: its depth is free and
    its estimate lags), the last velocity holds, so that the track coasts along with a
    walker until two views see them again.
    """
    if track.mean is None or track.seen_twice is None:
        return None
    step = (new_mean - track.mean)[TORSO]
    usable = seen_twice[TORSO] & track.seen_twice[TORSO] & \
        (np.linalg.norm(step, axis=-1) <= max_step)
    if not usable.any():
        return track.velocity
    return step[usable].mean(0).astype(np.float32)


def merge_duplicates(tracks: List[Track], distance: float) -> Tuple[List[Track], List[Track]]:
    """Split tracks into (kept, duplicates): two filters locked onto one person.

    Tracks whose mean poses are closer than `distance` are duplicates; the older track (lower
    id) keeps the person. Returns the kept tracks in id order.
    """
    kept, duplicates = [], []
    for track in sorted(tracks, key=lambda tr: tr.track_id):
        if any(mean_joint_distance(track.mean, other.mean) < distance for other in kept):
            duplicates.append(track)
        else:
            kept.append(track)
    return kept, duplicates


def mean_joint_distance(a: np.ndarray, b: np.ndarray, visible: np.ndarray = None) -> float:
    """Mean distance (m) of two poses' joints (`visible` ones only, when given)."""
    d = np.linalg.norm(a - b, axis=-1)
    return float(d[visible].mean() if visible is not None else d.mean())
