# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""CLEAR MOT tracking scores (Bernardin and Stiefelhagen, EURASIP JIVP 2008), per joint and person.

As in the seed paper's Table 2, a joint type (nose, wrists, ankles) is tracked like a point
object: a prediction is correct when within 10 cm of the ground truth. Per frame, the
correspondences of the previous frame are kept while they stay within the threshold; the
remaining objects and hypotheses are matched by the Hungarian algorithm on distance. A ground
truth object matched to another hypothesis than the last one it was matched to is an ID switch
(mismatch). MOTA = 1 - (misses + false positives + ID switches) / ground-truth objects.

The person level treats whole skeletons as objects (mean joint distance, 0.2 m by default) and
also counts fragmentations: how often a ground-truth trajectory, once tracked, is lost while the
person is still there and picked up again later.

Inputs are per-frame pairs (ids (P,), joints (P, 14, 3)) for ground truth and predictions alike;
NaN coordinates mark a joint that is not given (absent from the ground truth, or not predicted).
"""
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..core.skeleton import JOINT_INDEX, NUM_JOINTS

# The paper's Table 2 joints: nose, wrists and feet (ankles in the 14-joint model).
DEFAULT_JOINTS = ('nose', 'left_wrist', 'right_wrist', 'left_ankle', 'right_ankle')
JOINT_THRESHOLD_M = 0.10
PERSON_THRESHOLD_M = 0.20

Frame = Tuple[np.ndarray, np.ndarray]  # (ids (P,), joints (P, 14, 3) or points (P, 3))


@dataclass
class ClearMot:
    """CLEAR MOT counts of one object type over a sequence, with the derived scores."""

    objects: int = 0          # ground-truth objects summed over frames
    matches: int = 0          # true positives
    misses: int = 0           # false negatives
    false_positives: int = 0
    id_switches: int = 0
    fragmentations: int = 0
    distance_sum: float = 0.0  # over matches, metres

    @property
    def mota(self) -> float:
        """Multiple object tracking accuracy (NaN without ground truth)."""
        if self.objects == 0:
            return float('nan')
        return 1.0 - (self.misses + self.false_positives + self.id_switches) / self.objects

    @property
    def motp(self) -> float:
        """Mean distance of the matched pairs, metres."""
        return self.distance_sum / self.matches if self.matches else float('nan')

    @property
    def precision(self) -> float:
        """Return the fraction of hypotheses that match a ground-truth object."""
        hypotheses = self.matches + self.false_positives
        return self.matches / hypotheses if hypotheses else float('nan')

    @property
    def recall(self) -> float:
        """Return the fraction of ground-truth objects that are matched."""
        return self.matches / self.objects if self.objects else float('nan')

    def as_dict(self) -> dict:
        """Return the counts and scores as a plain dict (for JSON)."""
        out = asdict(self)
        out.update(mota=self.mota, motp=self.motp, precision=self.precision,
                   recall=self.recall)
        return out


@dataclass
class TrackingReport:
    """Per-joint CLEAR MOT, their average, and the person-level figures."""

    joints: Dict[str, ClearMot]
    person: ClearMot
    frames: int
    person_ids_per_track: Dict[int, List[int]] = field(default_factory=dict)

    @property
    def average(self) -> Dict[str, float]:
        """Mean MOTA, precision and recall over the joint types (the paper's 'Average')."""
        return {key: float(np.nanmean([getattr(m, key) for m in self.joints.values()]))
                for key in ('mota', 'precision', 'recall', 'motp')}

    @property
    def id_switches_per_1000(self) -> float:
        """Person-level ID switches per 1000 ground-truth person-frames."""
        objects = self.person.objects
        return 1000.0 * self.person.id_switches / objects if objects else float('nan')

    def as_dict(self) -> dict:
        """Return all figures as a plain dict (for JSON)."""
        return {'frames': self.frames,
                'joints': {name: m.as_dict() for name, m in self.joints.items()},
                'average': self.average, 'person': self.person.as_dict(),
                'person_id_switches_per_1000': self.id_switches_per_1000}

    def table(self) -> str:
        """Return a text table: one row per joint type, the average, and the person level."""
        head = f'{"joint":<14}{"MOTA":>7}{"prec %":>8}{"rec %":>7}{"MOTP cm":>9}' \
               f'{"IDsw":>6}{"FP":>7}{"FN":>7}{"GT":>7}'
        rows = [head, '-' * len(head)]

        def row(name, m, mota, precision, recall, motp):
            counts = '' if m is None else \
                f'{m.id_switches:>6}{m.false_positives:>7}{m.misses:>7}{m.objects:>7}'
            return f'{name:<14}{mota:>7.3f}{100 * precision:>8.1f}{100 * recall:>7.1f}' \
                   f'{100 * motp:>9.2f}{counts}'

        for name, m in self.joints.items():
            rows.append(row(name, m, m.mota, m.precision, m.recall, m.motp))
        avg = self.average
        rows.append(row('average', None, avg['mota'], avg['precision'], avg['recall'],
                        avg['motp']))
        p = self.person
        rows.append(row('person', p, p.mota, p.precision, p.recall, p.motp))
        rows.append(f'person level: {p.id_switches} ID switches '
                    f'({self.id_switches_per_1000:.2f} per 1000 person-frames), '
                    f'{p.fragmentations} fragmentations, {p.objects} person-frames, '
                    f'{self.frames} frames')
        return '\n'.join(rows)


def clear_mot(ground_truth: Sequence[Frame], predictions: Sequence[Frame],
              threshold: float, distance=None) -> ClearMot:
    """Score one object type: per frame (ids (P,), positions (P, ...)) for both sequences.

    `distance(gt (P, ...), pred (Q, ...)) -> (P, Q)` defaults to the Euclidean distance of
    (P, 3) points; NaN distances mean "cannot match", and objects whose positions are entirely
    NaN are not there in that frame.
    """
    if len(ground_truth) != len(predictions):
        raise ValueError(f'{len(ground_truth)} ground-truth frames but '
                         f'{len(predictions)} prediction frames')
    distance = distance or _point_distance
    counts = ClearMot()
    previous: Dict[int, int] = {}      # gt id -> hyp id matched in the previous frame
    last_match: Dict[int, int] = {}    # gt id -> hyp id it was last matched to (ever)
    tracked_before: Dict[int, bool] = {}  # gt id -> was it tracked in its last present frame
    for (gt_ids, gt_pos), (hyp_ids, hyp_pos) in zip(ground_truth, predictions):
        gt_ids, gt_pos = _present(gt_ids, gt_pos)
        hyp_ids, hyp_pos = _present(hyp_ids, hyp_pos)
        dist = distance(gt_pos, hyp_pos) if len(gt_ids) and len(hyp_ids) \
            else np.zeros((len(gt_ids), len(hyp_ids)))
        feasible = np.isfinite(dist) & (dist <= threshold)
        pairs = _match(gt_ids, hyp_ids, dist, feasible, previous)
        current = {}
        for g, h in pairs:
            gid, hid = int(gt_ids[g]), int(hyp_ids[h])
            if gid in last_match and last_match[gid] != hid:
                counts.id_switches += 1
            if tracked_before.get(gid) is False and gid in last_match:
                counts.fragmentations += 1  # picked up again after being lost
            last_match[gid] = hid
            current[gid] = hid
            counts.distance_sum += float(dist[g, h])
        for gid in gt_ids:
            tracked_before[int(gid)] = int(gid) in current
        counts.objects += len(gt_ids)
        counts.matches += len(pairs)
        counts.misses += len(gt_ids) - len(pairs)
        counts.false_positives += len(hyp_ids) - len(pairs)
        previous = current
    return counts


def evaluate_tracking(ground_truth: Sequence[Frame], predictions: Sequence[Frame],
                      joints: Sequence[str] = DEFAULT_JOINTS,
                      threshold: float = JOINT_THRESHOLD_M,
                      person_threshold: float = PERSON_THRESHOLD_M) -> TrackingReport:
    """Score tracked skeletons: CLEAR MOT per joint type and at the person level.

    ground_truth and predictions: per frame (ids (P,), joints (P, 14, 3)); NaN marks joints
    that are not annotated or not predicted.
    """
    gt = [_as_frame(ids, poses) for ids, poses in ground_truth]
    pred = [_as_frame(ids, poses) for ids, poses in predictions]
    per_joint = {}
    for name in joints:
        j = JOINT_INDEX[name]
        per_joint[name] = clear_mot([(ids, poses[:, j]) for ids, poses in gt],
                                    [(ids, poses[:, j]) for ids, poses in pred], threshold)
    person = clear_mot(gt, pred, person_threshold, distance=_pose_distance)
    return TrackingReport(per_joint, person, len(gt), _ids_per_track(gt, pred, person_threshold))


def predictions_from_estimates(estimates, max_std: Optional[float] = None) -> Frame:
    """Turn one step's tracker estimates (objects with track_id and joints) into a frame.

    With `max_std`, joints whose sample spread (`std`, metres) exceeds it are not predicted
    (NaN): how a consumer reads the tracker's uncertainty.
    """
    ids = np.array([e.track_id for e in estimates], int)
    poses = np.array([np.asarray(e.joints, float) for e in estimates]).reshape(-1, NUM_JOINTS, 3)
    if max_std is not None and len(estimates):
        spread = np.array([np.asarray(e.std, float) for e in estimates]).reshape(-1, NUM_JOINTS)
        poses[spread > max_std] = np.nan
    return ids, poses


def _as_frame(ids, poses) -> Frame:
    ids = np.asarray(ids, int).reshape(-1)
    poses = np.asarray(poses, float).reshape(len(ids), NUM_JOINTS, 3)
    return ids, poses


def _present(ids, positions):
    """Drop objects whose coordinates are all NaN (absent in this frame)."""
    ids = np.asarray(ids, int).reshape(-1)
    positions = np.asarray(positions, float).reshape((len(ids),) + np.shape(positions)[1:])
    there = ~np.isnan(positions).all(axis=tuple(range(1, positions.ndim)))
    return ids[there], positions[there]


def _point_distance(gt, pred) -> np.ndarray:
    gt, pred = gt.reshape(len(gt), -1), pred.reshape(len(pred), -1)
    return np.linalg.norm(gt[:, None] - pred[None], axis=-1)


def _pose_distance(gt, pred) -> np.ndarray:
    """Mean distance over the joints given in both poses; NaN where none is shared."""
    gt, pred = gt.reshape(len(gt), -1, 3), pred.reshape(len(pred), -1, 3)
    per_joint = np.linalg.norm(gt[:, None] - pred[None], axis=-1)  # (P, Q, J), NaN: missing
    given = ~np.isnan(per_joint)
    count = given.sum(-1)
    total = np.where(given, per_joint, 0.0).sum(-1)
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.where(count > 0, total / count, np.nan)


def _match(gt_ids, hyp_ids, dist, feasible, previous) -> List[Tuple[int, int]]:
    """Keep last frame's valid correspondences, then Hungarian matching on the rest."""
    pairs = []
    gt_free = np.ones(len(gt_ids), bool)
    hyp_free = np.ones(len(hyp_ids), bool)
    hyp_index = {int(h): i for i, h in enumerate(hyp_ids)}
    for g, gid in enumerate(gt_ids):
        h = hyp_index.get(previous.get(int(gid), -1))
        if h is not None and hyp_free[h] and feasible[g, h]:
            pairs.append((g, h))
            gt_free[g] = hyp_free[h] = False
    rows, cols = np.nonzero(gt_free)[0], np.nonzero(hyp_free)[0]
    if len(rows) and len(cols):
        sub_feasible = feasible[np.ix_(rows, cols)]
        # Infeasible pairs get a cost above any feasible one, then are dropped.
        cost = np.where(sub_feasible, np.nan_to_num(dist[np.ix_(rows, cols)]), 1e6)
        for r, c in zip(*linear_sum_assignment(cost)):
            if sub_feasible[r, c]:
                pairs.append((int(rows[r]), int(cols[c])))
    return pairs


def _ids_per_track(gt, pred, threshold) -> Dict[int, List[int]]:
    """For each predicted track id, the ground-truth ids it was closest to (diagnostics)."""
    seen: Dict[int, List[int]] = {}
    for (gt_ids, gt_poses), (hyp_ids, hyp_poses) in zip(gt, pred):
        if not len(gt_ids) or not len(hyp_ids):
            continue
        dist = _pose_distance(gt_poses, hyp_poses)
        for h, hid in enumerate(hyp_ids):
            column = np.where(np.isnan(dist[:, h]), np.inf, dist[:, h])
            g = int(np.argmin(column))
            if column[g] <= threshold:
                owners = seen.setdefault(int(hid), [])
                if int(gt_ids[g]) not in owners:
                    owners.append(int(gt_ids[g]))
    return seen


def summarise(report: Optional[TrackingReport]) -> str:
    """One line: mean MOTA, precision, recall and person ID switches."""
    if report is None:
        return 'no report'
    avg = report.average
    return (f'MOTA {avg["mota"]:.3f}  precision {100 * avg["precision"]:.1f} %  '
            f'recall {100 * avg["recall"]:.1f} %  person ID switches {report.person.id_switches}'
            f' ({report.id_switches_per_1000:.2f} / 1000 person-frames)')
