# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The spread a track reports: the samples' spread, plus what they cannot know in a spell.

Where fewer than two views see a joint, its depth along the one line of sight comes from the
priors (forecast, own limb lengths, floor), and the samples do not show that: refinement pulls
every sample onto the one view's peak, and their spread stays at the 3-6 cm of a well-seen
joint while the estimate slides 10-20 cm in depth over a one-view spell. A consumer reading
the spread as the uncertainty then takes a wrong joint for a good one.

So the reported spread grows with the frames since two views last saw the joint, as the
error of a coasting estimate does: sqrt(spread^2 + (growth * frames)^2). The filter itself
(weights, refinement, scores) keeps the samples' own spread.
"""
import numpy as np


def frames_unsupported(previous: np.ndarray, seen_twice: np.ndarray) -> np.ndarray:
    """(J,) consecutive frames up to now in which two views did not see each joint."""
    counts = np.zeros(len(seen_twice), int) if previous is None else previous
    return np.where(seen_twice, 0, counts + 1)


def reported_spread(spread: np.ndarray, unsupported: np.ndarray, growth: float) -> np.ndarray:
    """(J,) the spread to report: the samples' (J,) plus growth (m/frame) per unsupported frame."""
    if growth <= 0 or unsupported is None:
        return spread
    return np.sqrt(np.square(spread) + np.square(growth * unsupported)).astype(spread.dtype)
