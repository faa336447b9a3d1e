# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Time to converge: how many frames after a person appears each joint of its track is right.

A person that enters is born from the initialisation; a weak birth gives a wrong start (an arm
on a neighbour, a hidden leg guessed wrong) that tracking may carry for tens of frames. For
every ground-truth person, from its first frame on, the nearest prediction (mean joint
distance, at most `match_m`) is taken as its track in that frame, and per joint the
convergence frame is the first frame from which the joint stays within `threshold_m` for
`hold` frames in a row. Time to converge is that frame minus the person's first frame; a joint
that never does so while the person is there has not converged (NaN). A joint not predicted
(NaN) or a person with no prediction near counts as not right in that frame.

Inputs are per-frame pairs (ids (P,), joints (P, 14, 3)) as in `evaluation.mot`.
"""
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..core.skeleton import JOINT_NAMES, NUM_JOINTS

Frame = Tuple[np.ndarray, np.ndarray]

THRESHOLD_M = 0.10
HOLD_FRAMES = 5
MATCH_M = 0.5
"""Lenient on purpose: a track whose arm is 0.6 m off still has a mean joint error well under
half a metre, and it is exactly such a track whose convergence is measured."""


@dataclass
class Convergence:
    """Per person (rows) and joint (columns): frames from first appearance to convergence."""

    person_ids: np.ndarray       # (P,)
    first_frames: np.ndarray     # (P,) first frame each person is in the ground truth
    frames: np.ndarray           # (P, J) frames to converge; NaN: never within the stay

    def summary(self) -> Dict[str, Dict[str, Optional[float]]]:
        """Per joint name: share converged, median and 90th percentile of the frames taken."""
        out = {}
        for j, name in enumerate(JOINT_NAMES):
            column = self.frames[:, j]
            done = column[~np.isnan(column)]
            out[name] = {
                'converged': float(len(done) / len(column)) if len(column) else None,
                'median_frames': float(np.median(done)) if len(done) else None,
                'p90_frames': float(np.percentile(done, 90)) if len(done) else None}
        return out

    def table(self) -> str:
        """Return the per-joint summary as a text table."""
        lines = [f'{"joint":16s} {"converged":>9s} {"median":>7s} {"p90":>7s}  '
                 f'(frames after first appearance, {len(self.person_ids)} people)']
        for name, row in self.summary().items():
            def show(value):
                return f'{value:7.1f}' if value is not None else '      -'
            converged = row['converged']
            lines.append(f'{name:16s} {100 * converged if converged is not None else 0:8.1f}% '
                         f'{show(row["median_frames"])} {show(row["p90_frames"])}')
        return '\n'.join(lines)


def joint_errors(ground_truth: Sequence[Frame], predictions: Sequence[Frame],
                 match_m: float = MATCH_M) -> Dict[int, List[Tuple[int, np.ndarray]]]:
    """Per ground-truth person: (frame, per-joint error (J,), NaN where not right/known)."""
    errors: Dict[int, List[Tuple[int, np.ndarray]]] = {}
    for t, ((gt_ids, gt), (_, pred)) in enumerate(zip(ground_truth, predictions)):
        gt_ids = np.asarray(gt_ids, int).reshape(-1)
        gt = np.asarray(gt, float).reshape(len(gt_ids), NUM_JOINTS, 3)
        pred = np.asarray(pred, float).reshape(-1, NUM_JOINTS, 3)
        present = ~np.isnan(gt).all(axis=(1, 2))
        per_joint = np.full((len(gt_ids), NUM_JOINTS), np.nan)
        if len(pred) and present.any():
            dist = np.linalg.norm(gt[:, None] - pred[None], axis=-1)  # (P, Q, J)
            with np.errstate(invalid='ignore'):
                mean = np.nanmean(np.where(np.isnan(dist), np.nan, dist), axis=-1)
            cost = np.where(np.isnan(mean) | (mean > match_m), 1e6, mean)
            rows, cols = linear_sum_assignment(cost)
            for r, c in zip(rows, cols):
                if cost[r, c] < 1e6:
                    per_joint[r] = dist[r, c]
        for p in np.flatnonzero(present):
            errors.setdefault(int(gt_ids[p]), []).append((t, per_joint[p]))
    return errors


def time_to_converge(ground_truth: Sequence[Frame], predictions: Sequence[Frame],
                     threshold_m: float = THRESHOLD_M, hold: int = HOLD_FRAMES,
                     match_m: float = MATCH_M, entering_only: bool = False) -> Convergence:
    """Measure, per person and joint, the frames until the joint is right and stays right.

    With `entering_only`, people already there in the first frame are left out (they are
    born from the first frame's initialisation, not as someone who walks in).
    """
    ids, firsts, rows = [], [], []
    for person, series in sorted(joint_errors(ground_truth, predictions, match_m).items()):
        frames = np.array([t for t, _ in series])
        if entering_only and frames[0] == 0:
            continue
        right = np.array([e for _, e in series]) < threshold_m   # NaN compares False
        row = np.full(NUM_JOINTS, np.nan)
        for j in range(NUM_JOINTS):
            # A run of `hold` right frames starting at k: all of right[k:k+hold].
            if len(right) >= hold:
                window = np.lib.stride_tricks.sliding_window_view(right[:, j], hold).all(-1)
                start = np.flatnonzero(window)
                if len(start):
                    row[j] = frames[start[0]] - frames[0]
        ids.append(person)
        firsts.append(int(frames[0]))
        rows.append(row)
    return Convergence(np.array(ids, int), np.array(firsts, int),
                       np.array(rows, float).reshape(-1, NUM_JOINTS))
