# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Per-person summaries of a tracked pose for downstream nodes: root, heading, confidence.

Vectorised over tracks; ROS-free (the node's conversions put them into TrackedSkeleton v2).
"""
import numpy as np

from .skeleton import JOINT_INDEX, LEFT_HIP, RIGHT_HIP

LEFT_SHOULDER = JOINT_INDEX['left_shoulder']
RIGHT_SHOULDER = JOINT_INDEX['right_shoulder']


def root_positions(joints: np.ndarray) -> np.ndarray:
    """Hip centres (T, 3) of poses (T, J, 3): the root of the motion model's frame."""
    joints = np.asarray(joints, float)
    return 0.5 * (joints[:, LEFT_HIP] + joints[:, RIGHT_HIP])


def headings(joints: np.ndarray) -> np.ndarray:
    """Facing yaw (T,) about the world z axis, radians in (-pi, pi], of poses (T, J, 3).

    The motion model normalises a pose by the angle theta of its left-to-right hip vector
    (models/normalisation.py), after which the body faces +y: the facing direction is theta +
    pi/2. Here the left-to-right vector is the sum of the hip and the shoulder vectors (each
    projected onto the floor), which is steadier than the hips alone when one pair is poorly
    seen; a pair with a non-finite joint is left out. NaN where neither pair is usable.
    """
    joints = np.asarray(joints, float)
    across = np.zeros((len(joints), 2))
    usable = np.zeros(len(joints), bool)
    for left, right in ((LEFT_HIP, RIGHT_HIP), (LEFT_SHOULDER, RIGHT_SHOULDER)):
        vector = joints[:, right, :2] - joints[:, left, :2]
        ok = np.isfinite(vector).all(-1)
        across[ok] += vector[ok]
        usable |= ok
    # Facing = the left-to-right vector turned by +90 degrees: (x, y) -> (-y, x).
    heading = np.arctan2(across[:, 0], -across[:, 1])
    heading[~usable | ~(np.abs(across).sum(-1) > 0)] = np.nan
    return heading


def track_confidences(scores, kill_threshold: float, trigger_threshold: float) -> np.ndarray:
    """Normalised track confidence in [0, 1] from log10 track scores.

    0 at the kill threshold (a track scoring below it is unobserved and ends after
    frames_kept frames) and 1 at the trigger threshold (the score a new track needs to
    start), linear in between and clipped outside: how far the evidence of the part fields
    of all views puts the track between "no longer seen" and "certainly a person". A
    non-finite score gives 0.
    """
    scores = np.nan_to_num(np.asarray(scores, float), nan=-np.inf)
    span = float(trigger_threshold) - float(kill_threshold)
    if not span > 0:
        return (scores >= float(trigger_threshold)).astype(float)
    return np.clip((scores - float(kill_threshold)) / span, 0.0, 1.0)
