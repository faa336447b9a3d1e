# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The reported spread grows while two views do not see a joint, and resets when they do."""
from mvbayes_ros.core.reported_spread import frames_unsupported, reported_spread
from mvbayes_ros.core.track import Track
from mvbayes_ros.core.tracker_config import TrackerConfig
import numpy as np
import torch


def test_the_count_grows_while_unseen_and_resets_when_seen():
    seen = np.array([True, False, False])
    counts = frames_unsupported(None, seen)
    assert counts.tolist() == [0, 1, 1]
    counts = frames_unsupported(counts, np.array([False, False, True]))
    assert counts.tolist() == [1, 2, 0]


def test_the_spread_grows_in_quadrature_and_stays_without_growth():
    spread = np.array([0.03, 0.04], np.float32)
    grown = reported_spread(spread, np.array([0, 10]), 0.01)
    assert np.allclose(grown, [0.03, np.hypot(0.04, 0.1)])
    assert np.array_equal(reported_spread(spread, np.array([0, 10]), 0.0), spread)


class _Frame:
    """The fields of scoring.TrackFrame that Track.remember reads."""

    def __init__(self, seen):
        self.mean = np.zeros((14, 3), np.float32)
        self.spread = np.full(14, 0.04, np.float32)
        self.covariance = None
        self.confidence = np.ones(14, np.float32)
        self.seen_twice = seen
        self.torso_view, self.seeing_views, self.one_view_sees = 0, None, True
        self.score = self.kill_score = 3.0


def test_a_track_reports_the_grown_spread_of_a_joint_one_view_sees():
    config = TrackerConfig(unsupported_spread_growth=0.01)
    track = Track.start(0, torch.zeros((4, 14, 3)), None, config)
    seen = np.ones(14, bool)
    seen[3] = False                    # joint 3: one view only, for 12 frames
    for _ in range(12):
        track.remember(_Frame(seen), config)
    std = track.report(config).std
    assert np.isclose(std[0], 0.04)
    assert np.isclose(std[3], np.hypot(0.04, 0.12))
    assert std[3] > 0.1                # a consumer at 10 cm no longer takes it
    off = TrackerConfig(unsupported_spread_growth=0.0)
    assert np.isclose(track.report(off).std[3], 0.04)
