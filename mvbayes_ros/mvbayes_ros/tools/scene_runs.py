# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Run the tracker through a synthetic scene, and read a scene's ground truth and difficulty.

Shared by tracking_benchmark and studio_benchmark. A scene may carry a `tracker_rig`: the
calibration the tracker is handed when it differs from the rig the scene was rendered with
(a miscalibrated family); the tracker then gets that one, as it would on a real rig whose
calibration is off.
"""
import time
from typing import Callable, Optional

import numpy as np

from .speed_benchmark import make_tracker
from ..data.synthetic import SyntheticScene
from ..evaluation.mot import predictions_from_estimates


def tracker_rig(scene: SyntheticScene):
    """Return the calibration the tracker is given: `scene.tracker_rig` if set, else the rig."""
    rig = getattr(scene, 'tracker_rig', None)
    return scene.rig if rig is None else rig


def run_tracker(scene: SyntheticScene, params: dict, confirmed_only: bool = False,
                max_std: Optional[float] = None, include_lost: bool = False,
                observe: Optional[Callable] = None):
    """Step a fresh tracker through the scene; return per-frame predictions and ms/frame.

    Frames are rendered one at a time (a whole scene's part fields would take gigabytes).
    Tracks in state 'lost' count only with `include_lost`; joints whose sample spread is
    above `max_std` (m) not at all (None: every joint). The tracker gets `tracker_rig(scene)`.
    `observe(frame)`, if given, sees every rendered frame (e.g. `SceneDifficulty.add`), so
    that nothing needs to render the scene a second time.
    """
    tracker = make_tracker(tracker_rig(scene), params)
    predictions, times = [], []
    for t in range(len(scene)):
        frame = scene.frame(t)
        if observe is not None:
            observe(frame)
        fields = frame.fields
        start = time.perf_counter()
        estimates = tracker.step(fields)
        times.append(1000.0 * (time.perf_counter() - start))
        kept = [e for e in estimates
                if (include_lost or getattr(e, 'state', 'confirmed') != 'lost')
                and (not confirmed_only or getattr(e, 'state', 'confirmed') == 'confirmed')]
        predictions.append(predictions_from_estimates(kept, max_std))
    return predictions, float(np.median(times))


class SceneDifficulty:
    """How hard a scene is, gathered frame by frame (so in the tracker's own pass over it).

    Person-frames, fraction of in-view joints occluded, fraction of joints that at most one
    camera detects, entries and exits.
    """

    def __init__(self, scene: SyntheticScene):
        """Start counting for `scene` (its entries and exits come from its presence)."""
        self.scene = scene
        self.person_frames = self.occluded = self.in_view = self.few_views = self.joints = 0

    def add(self, frame) -> None:
        """Count one `SyntheticFrame`."""
        views = frame.views_per_joint().ravel()
        self.person_frames += len(frame.person_ids)
        self.occluded += int(frame.occluded.sum())
        self.in_view += int(frame.in_view.sum())
        self.few_views += int((views <= 1).sum())
        self.joints += len(views)

    def as_dict(self) -> dict:
        """Return the figures as a JSON dict."""
        presence = self.scene.presence
        return {'person_frames': int(self.person_frames),
                'occluded_fraction': self.occluded / max(self.in_view, 1),
                'joints_in_at_most_one_view': self.few_views / self.joints if self.joints
                else 0.0,
                'entries': int((presence[:, 0] > 0).sum()),
                'exits': int((presence[:, 1] < len(self.scene)).sum())}


def scene_statistics(scene: SyntheticScene):
    """Return the ground truth per frame and how hard the scene is (`SceneDifficulty`)."""
    difficulty = SceneDifficulty(scene)
    truth = []
    for t in range(len(scene)):
        frame = scene.frame(t)
        truth.append((frame.person_ids, frame.joints))
        difficulty.add(frame)
    return truth, difficulty.as_dict()
