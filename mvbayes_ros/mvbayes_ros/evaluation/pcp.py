# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""PCP (percentage of correct parts) with the standard Shelf/Campus protocol.

The protocol of Belagiannis et al. as the seed paper, mvpose and VoxelPose evaluate it:

- Ground truth has 15 joints (`data.shelf.GT_JOINT_NAMES`): the 14 of Belagiannis et al. plus
  the mid-hip. Predictions (14-joint model of `core.skeleton`) are brought into that layout by
  `to_gt_layout`; they have no head top, so both head joints come from the nose and the
  shoulder centre m: bottom of head = m + 0.5 (nose - m), top of head = m + (nose - m) * (0.75,
  0.75, 1.5) per axis; the mid-hip is the mean of the hips.
- For every frame and every scored actor present in it, the prediction with the smallest mean
  distance over the 14 Belagiannis joints is matched (no prediction: every part is wrong).
- Ten parts: the nine bones below and the torso from the mid-hip (joints 2, 3 averaged) to the
  bottom of the head (12). A part is correct when the mean of its two endpoint errors is at
  most half its ground-truth length.
- PCP per actor (over all its frames), aAvg = mean over actors, gAvg = over all scored parts.
"""
from dataclasses import dataclass
from typing import Dict, Iterable, Mapping, Optional, Sequence
import warnings

import numpy as np

from ..core.skeleton import JOINT_INDEX, NUM_JOINTS

PART_NAMES = (
    'right_lower_leg', 'right_upper_leg', 'left_upper_leg', 'left_lower_leg',
    'right_lower_arm', 'right_upper_arm', 'left_upper_arm', 'left_lower_arm', 'head', 'torso',
)
BONES = ((0, 1), (1, 2), (3, 4), (4, 5), (6, 7), (7, 8), (9, 10), (10, 11), (12, 13))
NUM_PARTS = len(BONES) + 1
MATCH_JOINTS = 14       # the Belagiannis joints (without the mid-hip) used for matching
SCORED_ACTORS = (0, 1, 2)
HEAD_TOP_SCALE = np.array([0.75, 0.75, 1.5])

# GT joint k <- our joint of that name (the head joints and the mid-hip are derived).
GT_LAYOUT_JOINTS = {
    0: 'right_ankle', 1: 'right_knee', 2: 'right_hip', 3: 'left_hip', 4: 'left_knee',
    5: 'left_ankle', 6: 'right_wrist', 7: 'right_elbow', 8: 'right_shoulder',
    9: 'left_shoulder', 10: 'left_elbow', 11: 'left_wrist'}


def to_gt_layout(joints: np.ndarray) -> np.ndarray:
    """Map predictions (..., 14, 3) in our joint order to the 15-joint GT layout (..., 15, 3)."""
    joints = np.asarray(joints, float)
    if joints.shape[-2:] != (NUM_JOINTS, 3):
        raise ValueError(f'predictions must be (..., {NUM_JOINTS}, 3), got {joints.shape}')
    out = np.empty(joints.shape[:-2] + (15, 3))
    for k, name in GT_LAYOUT_JOINTS.items():
        out[..., k, :] = joints[..., JOINT_INDEX[name], :]
    shoulders = 0.5 * (joints[..., JOINT_INDEX['left_shoulder'], :]
                       + joints[..., JOINT_INDEX['right_shoulder'], :])
    face = joints[..., JOINT_INDEX['nose'], :] - shoulders
    out[..., 12, :] = shoulders + 0.5 * face
    out[..., 13, :] = shoulders + face * HEAD_TOP_SCALE
    out[..., 14, :] = 0.5 * (joints[..., JOINT_INDEX['left_hip'], :]
                             + joints[..., JOINT_INDEX['right_hip'], :])
    return out


def part_correct(pred: np.ndarray, gt: np.ndarray, gt_valid: Optional[np.ndarray] = None):
    """Evaluate the ten parts of one prediction (15, 3) against one GT pose (15, 3).

    Returns (correct (10,) bool, scored (10,) bool); parts with an invalid GT endpoint are not
    scored; NaN predicted joints make their parts wrong.
    """
    valid = np.ones(15, bool) if gt_valid is None else np.asarray(gt_valid, bool)
    ends_a = [a for a, _ in BONES]
    ends_b = [b for _, b in BONES]
    gt_a = np.vstack([gt[ends_a], 0.5 * (gt[2] + gt[3])])
    gt_b = np.vstack([gt[ends_b], gt[12]])
    pr_a = np.vstack([pred[ends_a], 0.5 * (pred[2] + pred[3])])
    pr_b = np.vstack([pred[ends_b], pred[12]])
    scored = np.append(valid[ends_a] & valid[ends_b], valid[2] & valid[3] & valid[12])
    error = 0.5 * (np.linalg.norm(pr_a - gt_a, axis=1) + np.linalg.norm(pr_b - gt_b, axis=1))
    length = np.linalg.norm(gt_b - gt_a, axis=1)
    with np.errstate(invalid='ignore'):
        correct = error <= 0.5 * length   # NaN errors compare False: wrong
    return correct & scored, scored


def match_prediction(preds: np.ndarray, gt: np.ndarray,
                     gt_valid: Optional[np.ndarray] = None) -> Optional[int]:
    """Index of the prediction (P, 15, 3) nearest to gt (15, 3) by mean joint distance."""
    if len(preds) == 0:
        return None
    valid = np.ones(15, bool) if gt_valid is None else np.asarray(gt_valid, bool)
    use = np.flatnonzero(valid[:MATCH_JOINTS])
    dist = np.linalg.norm(preds[:, use] - gt[use], axis=-1)
    with warnings.catch_warnings():  # an all-NaN prediction has no mean: skip it silently
        warnings.simplefilter('ignore', RuntimeWarning)
        mean = np.nanmean(dist, axis=1)
    if np.isnan(mean).all():
        return None
    return int(np.nanargmin(mean))


@dataclass
class PCPResult:
    """PCP scores in percent."""

    per_actor: Dict[int, float]
    per_actor_part: Dict[int, np.ndarray]   # actor -> (10,) percent per part
    frames_per_actor: Dict[int, int]
    missed_frames: Dict[int, int]           # frames where an actor had no prediction at all
    aavg: float
    gavg: float

    def table(self, label=None) -> str:
        """Format a per-actor, per-part table with aAvg and gAvg.

        `label(actor id) -> str` names the columns (default: A1, A2, ... for ids 0, 1, ...).
        """
        label = label or _actor_label
        actors = sorted(self.per_actor)
        head = ['part'.ljust(16)] + [label(a).rjust(7) for a in actors]
        lines = [' '.join(head)]
        for p, name in enumerate(PART_NAMES):
            cells = [f'{self.per_actor_part[a][p]:7.2f}' for a in actors]
            lines.append(' '.join([name.ljust(16)] + cells))
        pcp = [f'{self.per_actor[a]:7.2f}' for a in actors]
        lines.append(' '.join(['PCP'.ljust(16)] + pcp))
        counts = [f'{self.frames_per_actor[a]:7d}' for a in actors]
        lines.append(' '.join(['frames'.ljust(16)] + counts))
        lines.append(f'aAvg {self.aavg:.2f}   gAvg {self.gavg:.2f}')
        return '\n'.join(lines)

    def as_dict(self, label=None) -> dict:
        """JSON-friendly summary (keys named by `label`, as in `table`)."""
        label = label or _actor_label
        return {
            'per_actor': {label(a): v for a, v in self.per_actor.items()},
            'per_actor_part': {label(a): dict(zip(PART_NAMES, map(float, v)))
                               for a, v in self.per_actor_part.items()},
            'frames_per_actor': {label(a): v for a, v in self.frames_per_actor.items()},
            'missed_frames': {label(a): v for a, v in self.missed_frames.items()},
            'aAvg': self.aavg, 'gAvg': self.gavg,
        }


def _actor_label(actor: int) -> str:
    """Shelf/Campus convention: ground-truth id 0 is actor A1."""
    return f'A{actor + 1:d}'


def evaluate_pcp(predictions: Mapping[int, np.ndarray], ground_truth: Mapping,
                 actors: Sequence[int] = SCORED_ACTORS,
                 frames: Optional[Iterable[int]] = None) -> PCPResult:
    """Score predictions {frame: (P, 14, 3) our joint order} against ground truth.

    ground_truth: {frame: object with `.joints` {actor: (15, 3)} and `.valid` {actor: (15,)}}
    (`data.shelf.GroundTruthFrame`). Every frame of `frames` (default: all GT frames) is
    scored; a frame without predictions counts every part of every present actor as wrong.
    """
    frames = sorted(ground_truth) if frames is None else list(frames)
    correct = {a: np.zeros(NUM_PARTS) for a in actors}
    scored = {a: np.zeros(NUM_PARTS) for a in actors}
    seen = {a: 0 for a in actors}
    missed = {a: 0 for a in actors}
    for frame in frames:
        if frame not in ground_truth:
            raise ValueError(f'frame {frame} has no ground truth')
        gt_frame = ground_truth[frame]
        preds = np.asarray(predictions.get(frame, np.zeros((0, NUM_JOINTS, 3))), float)
        if preds.size == 0:
            preds = np.zeros((0, NUM_JOINTS, 3))
        preds = to_gt_layout(preds)
        for actor in actors:
            if actor not in gt_frame.joints:
                continue
            gt = np.asarray(gt_frame.joints[actor], float)
            valid = getattr(gt_frame, 'valid', {}).get(actor)
            seen[actor] += 1
            index = match_prediction(preds, gt, valid)
            if index is None:
                missed[actor] += 1
                _, parts_scored = part_correct(np.full((15, 3), np.nan), gt, valid)
                scored[actor] += parts_scored
                continue
            parts_correct, parts_scored = part_correct(preds[index], gt, valid)
            correct[actor] += parts_correct
            scored[actor] += parts_scored
    present = [a for a in actors if seen[a] > 0]
    if not present:
        raise ValueError('none of the scored actors appears in the evaluated frames')
    per_part = {a: 100.0 * correct[a] / np.maximum(scored[a], 1) for a in present}
    per_actor = {a: 100.0 * correct[a].sum() / max(scored[a].sum(), 1) for a in present}
    total_correct = sum(correct[a].sum() for a in present)
    total_scored = sum(scored[a].sum() for a in present)
    return PCPResult(per_actor, per_part, {a: seen[a] for a in present},
                     {a: missed[a] for a in present},
                     float(np.mean([per_actor[a] for a in present])),
                     float(100.0 * total_correct / max(total_scored, 1)))


def ground_truth_from_joints(frames: Mapping[int, tuple]) -> Dict[int, object]:
    """Build PCP ground truth from 14-joint poses, e.g. a synthetic scene's.

    frames: {frame: (ids (P,), joints (P, 14, 3) in our joint order)}. The 15-joint GT layout
    is derived with `to_gt_layout`, i.e. with the same head convention as the predictions.
    """
    from ..data.shelf import GroundTruthFrame
    out = {}
    for frame, (ids, joints) in frames.items():
        gt = GroundTruthFrame()
        for person, pose in zip(ids, np.asarray(joints, float).reshape(-1, NUM_JOINTS, 3)):
            gt.joints[int(person)] = to_gt_layout(pose)
            gt.valid[int(person)] = np.isfinite(gt.joints[int(person)]).all(axis=1)
        out[frame] = gt
    return out
