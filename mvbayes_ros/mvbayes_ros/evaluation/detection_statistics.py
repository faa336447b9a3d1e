# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Statistics of OpenPose BODY_25 detections against 3D ground truth, per camera.

Measures what a 2D detector delivers on a recording in the detection layout (real Shelf
detections or a synthetic scene written by `data.synthetic.write_detection_layout`), so that the
synthetic detection model (`data.detection_model`) can be made to reproduce the real figures and
a test can compare the two. Ground truth is used only to *classify* candidates:

- a candidate is *true* when it lies within `true_radius_m` (metres at the joint's depth, i.e.
  f * r / depth pixels) of the projection of the same joint of an annotated person; each
  person's joint takes at most one candidate (the nearest), so duplicates count as false;
- a *missed* joint is an annotated joint that projects inside the image without a true candidate;
- a *hallucination* is a false candidate farther than `far_radius_m` from every annotated joint;
- candidates of people the ground truth does not annotate (Shelf's ground truth holds A1 and A3
  only; A2 walks about as well) would count as false: candidates joined by mutual best limb
  scores into a group of at least `min_group` candidates without a true one are taken for such
  a person and left out of the false-candidate figures (`unannotated_people` counts them).

Limb figures without ground truth, over the limbs between joints of the 14-joint model and
MidHip (what synthetic scenes emit; `all_limbs`: the same over all 26 BODY_25 limbs): a *row*
is a candidate of a limb's first joint with the scores to the candidates of its second; its
best partner is the highest score; `off_best` are the scores to every other candidate of rows
that have a partner (how many are exactly 0 and how the rest are distributed: cross-person
confusions); rows whose scores
are all 0 (or whose second joint has no candidate) have no partner. With ground truth, on the
limbs whose two joints are annotated: scores of true pairs (the same person's true candidates;
a 0 is a *missing limb*), of cross-person pairs (also per bin of their image distance over the
image's mean length of that limb, `by_distance`) of true candidates, and of pairs with a false
candidate: with a true candidate of the person nearest the false one (`false_own_pairs`), two
false candidates beside the same person (`false_both_own_pairs`), or any other.
`false_distance_m` is how far false candidates that are not hallucinations lie from the
nearest annotated joint, `false_at_missed_joint` the share of them beside a person whose same
joint has no true candidate (a displaced detection rather than an extra one). Rates per person
(`false_per_person`, `annotated_candidates_per_person`: true and false candidates, i.e. not
those of unannotated people) are per annotated person in view.
"""
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from ..core.cameras import CameraRig
from ..core.skeleton import JOINT_INDEX
from ..data.body25 import BODY25_JOINT_NAMES, BODY25_LIMBS, Body25Detections, NUM_BODY25_JOINTS

TRUE_RADIUS_M = 0.15
FAR_RADIUS_M = 0.5
MIN_GROUP = 6
QUANTILES = np.linspace(0.0, 1.0, 21)   # stored distributions: every 5 %
# Bins of a pair's image distance over the limb's length in the image (people's mean there):
# confusions happen between candidates about a limb's length apart, where people overlap.
DISTANCE_EDGES = (0.0, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0, np.inf)
MID_HIP = BODY25_JOINT_NAMES.index('mid_hip')
# BODY_25 joint -> our 14-joint index (the joints ground truth can give; MidHip: the hips' mean).
BODY25_TO_JOINTS14 = {i: JOINT_INDEX[name] for i, name in enumerate(BODY25_JOINT_NAMES)
                      if name in JOINT_INDEX}
# Limbs between joints of the 14-joint model (and MidHip): what the synthetic scenes emit.
MODEL_LIMBS = np.array([a in BODY25_TO_JOINTS14 or a == MID_HIP
                        for a, _ in BODY25_LIMBS]) & np.array(
    [b in BODY25_TO_JOINTS14 or b == MID_HIP for _, b in BODY25_LIMBS])

TruthFrame = Tuple[np.ndarray, np.ndarray]   # ids (P,), joints (P, 14, 3), NaN: not annotated


def body25_truth(joints14: np.ndarray) -> np.ndarray:
    """Map 14-joint poses (P, 14, 3) to BODY_25 (P, 25, 3): NaN where not given."""
    out = np.full((len(joints14), NUM_BODY25_JOINTS, 3), np.nan)
    for body25, ours in BODY25_TO_JOINTS14.items():
        out[:, body25] = joints14[:, ours]
    out[:, MID_HIP] = 0.5 * (joints14[:, JOINT_INDEX['left_hip']]
                             + joints14[:, JOINT_INDEX['right_hip']])
    return out


def _groups(dets: Body25Detections) -> List[np.ndarray]:
    """Per joint, the group label of each candidate: union of mutual best nonzero limb links."""
    offsets = np.cumsum([0] + [len(c) for c in dets.joints])
    parent = np.arange(offsets[-1])

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for (a, b), scores in zip(BODY25_LIMBS, dets.pafs):
        if scores.size == 0:
            continue
        rows, cols = scores.argmax(axis=1), scores.argmax(axis=0)
        for i, k in enumerate(rows):
            if scores[i, k] > 0 and cols[k] == i:
                parent[root(offsets[a] + i)] = root(offsets[b] + k)
    labels = np.array([root(i) for i in range(offsets[-1])], int)
    return [labels[offsets[j]:offsets[j + 1]] for j in range(NUM_BODY25_JOINTS)]


class _Accumulator:
    """Raw per-candidate and per-joint records of one camera (or of all)."""

    def __init__(self):
        self.frames = 0
        self.people = 0                      # annotated people in view + unannotated groups
        self.unannotated_people = 0
        self.annotated_people = 0            # annotated people with a joint in the image
        self.false_at_miss = 0               # false candidates beside a missed joint
        self.candidates = np.zeros(NUM_BODY25_JOINTS)
        self.annotated = np.zeros(NUM_BODY25_JOINTS)   # annotated joints inside the image
        self.missed = np.zeros(NUM_BODY25_JOINTS)
        self.false = np.zeros(NUM_BODY25_JOINTS)
        self.true = np.zeros(NUM_BODY25_JOINTS)
        self.hallucinated = np.zeros(NUM_BODY25_JOINTS)
        self.true_scores, self.false_scores, self.false_distance = [], [], []
        self.rows = np.zeros(2, int)                   # [model limbs, all limbs]
        self.rows_without_partner = np.zeros(2, int)
        self.off_best, self.off_best_all = [], []
        self.true_pairs, self.cross_pairs = [], []
        self.false_own_pairs, self.false_other_pairs = [], []
        self.cross_ratio, self.false_other_ratio = [], []   # distance / limb length per pair
        self.false_both_own_pairs = []

    def merge(self, other: '_Accumulator'):
        for name, value in vars(other).items():
            mine = getattr(self, name)
            setattr(self, name, mine + value)


def _classify(dets: Body25Detections, uv, depth, focal, size, acc: _Accumulator,
              true_radius_m: float, far_radius_m: float, min_group: int):
    """Add one camera image's figures to `acc`. uv (P, 25, 2), depth (P, 25) of the truth."""
    known = np.isfinite(uv).all(-1) & (depth > 0.1)
    inside = known & (uv >= 0).all(-1) & (uv <= np.asarray(size) - 1).all(-1)
    metres_per_px = np.where(known, depth, np.nan) / focal          # (P, 25)
    owners = []                                                     # per joint (n,) person, -1
    groups = _groups(dets)
    for j, cands in enumerate(dets.joints):
        n = len(cands)
        owner = -np.ones(n, int)
        if n and inside[:, j].any():
            dist = np.linalg.norm(cands[None, :, :2] - uv[:, None, j], axis=-1) \
                * metres_per_px[:, j, None]                         # (P, n) metres
            dist[~inside[:, j]] = np.inf
            # Greedy nearest-first one-to-one matching within the radius.
            for flat in np.argsort(dist, axis=None):
                p, c = np.unravel_index(flat, dist.shape)
                if dist[p, c] > true_radius_m:
                    break
                if owner[c] < 0 and not (owner == p).any():
                    owner[c] = p
        owners.append(owner)
        acc.annotated[j] += inside[:, j].sum()
        acc.missed[j] += sum(1 for p in np.flatnonzero(inside[:, j]) if not (owner == p).any())
    # Groups without a true candidate and big enough: a person the truth does not annotate.
    true_groups = set(np.concatenate([g[o >= 0] for g, o in zip(groups, owners)]).tolist())
    labels, counts = np.unique(np.concatenate(groups), return_counts=True)
    other_people = {int(g) for g, c in zip(labels, counts) if c >= min_group
                    and g not in true_groups}
    acc.unannotated_people += len(other_people)
    acc.annotated_people += int(inside.any(axis=1).sum())
    acc.people += int(inside.any(axis=1).sum()) + len(other_people)
    all_known = uv[known]
    all_scale = metres_per_px[known]
    all_person = np.broadcast_to(np.arange(len(uv))[:, None], known.shape)[known]
    attached = []          # per joint: the owner, or a false candidate's nearest person, or -1
    for j, cands in enumerate(dets.joints):
        acc.candidates[j] += len(cands)
        true = owners[j] >= 0
        acc.true_scores.extend(cands[true, 2].tolist())
        acc.true[j] += true.sum()
        near = owners[j].copy()
        # False candidates only of joints the truth annotates here (Shelf: no nose, eyes, feet).
        false = ~true & ~np.isin(groups[j], list(other_people)) & known[:, j].any()
        if false.any() and len(all_known):
            dist = np.linalg.norm(cands[false, None, :2] - all_known[None], axis=-1) \
                * all_scale[None]
            nearest = dist.min(axis=1)
            far = nearest > far_radius_m
            near[false] = np.where(far, -1, all_person[dist.argmin(axis=1)])
            # Beside a person whose same joint has no true candidate: a displaced detection.
            matched = np.isin(near[false], owners[j][true])
            acc.false_at_miss += int(((near[false] >= 0) & ~matched
                                      & inside[np.maximum(near[false], 0), j]).sum())
            acc.false[j] += false.sum()
            acc.hallucinated[j] += far.sum()
            acc.false_scores.extend(cands[false, 2].tolist())
            acc.false_distance.extend(nearest[~far].tolist())
        attached.append(np.where(false | true, near, -2))   # -2: not classified
    for (a, b), scores, model_limb in zip(BODY25_LIMBS, dets.pafs, MODEL_LIMBS):
        which = [0, 1] if model_limb else [1]
        acc.rows[which] += scores.shape[0]
        if scores.shape[0] == 0:
            continue
        if scores.shape[1] == 0:
            acc.rows_without_partner[which] += scores.shape[0]
            continue
        has_partner = scores.max(axis=1) > 0
        acc.rows_without_partner[which] += int((~has_partner).sum())
        best = scores.argmax(axis=1)
        others = np.ones(scores.shape, bool)
        others[np.arange(len(best)), best] = False
        off_best = scores[has_partner][others[has_partner]].tolist()
        acc.off_best_all.extend(off_best)
        if model_limb:
            acc.off_best.extend(off_best)
        oa, ob = owners[a][:, None], owners[b][None, :]
        na, nb = attached[a][:, None], attached[b][None, :]
        annotated_limb = inside[:, a] & inside[:, b]              # (P,)
        same = (oa == ob) & (oa >= 0)
        same &= annotated_limb[np.maximum(oa, 0)]
        acc.true_pairs.extend(scores[same].tolist())
        cross = (oa >= 0) & (ob >= 0) & (oa != ob)
        ratio = _distance_ratio(dets.joints[a], dets.joints[b], uv[:, a], uv[:, b])
        acc.cross_pairs.extend(scores[cross].tolist())
        acc.cross_ratio.extend(ratio[cross].tolist())
        with_false = ((oa < 0) | (ob < 0)) & (na > -2) & (nb > -2)
        own = with_false & (na == nb) & (na >= 0)
        both_false = (oa < 0) & (ob < 0)
        acc.false_own_pairs.extend(scores[own & ~both_false].tolist())
        acc.false_both_own_pairs.extend(scores[own & both_false].tolist())
        acc.false_other_pairs.extend(scores[with_false & ~own].tolist())
        acc.false_other_ratio.extend(ratio[with_false & ~own].tolist())


def _distance_ratio(cands_a, cands_b, uv_a, uv_b) -> np.ndarray:
    """(n_a, n_b) image distance of candidate pairs over the people's mean limb length."""
    lengths = np.linalg.norm(uv_a - uv_b, axis=-1)
    lengths = lengths[np.isfinite(lengths) & (lengths > 1.0)]
    distance = np.linalg.norm(cands_a[:, None, :2] - cands_b[None, :, :2], axis=-1)
    return distance / lengths.mean() if len(lengths) else np.full(distance.shape, np.nan)


def _by_distance(scores: Sequence[float], ratios: Sequence[float]) -> dict:
    """Pairs and nonzero scores per distance bin (pairs without a limb length left out)."""
    scores, ratios = np.asarray(scores, float), np.asarray(ratios, float)
    known = np.isfinite(ratios)
    edges = np.asarray(DISTANCE_EDGES)
    pairs = np.histogram(ratios[known], edges)[0]
    nonzero = np.histogram(ratios[known & (scores > 0)], edges)[0]
    return {'edges': [float(e) if np.isfinite(e) else None for e in edges],
            'pairs': pairs.tolist(), 'nonzero': nonzero.tolist()}


def _distribution(values: Sequence[float]) -> dict:
    values = np.asarray(values, float)
    if len(values) == 0:
        return {'count': 0}
    return {'count': int(len(values)), 'mean': float(values.mean()),
            'quantiles': np.quantile(values, QUANTILES).round(4).tolist()}


def _pair_figures(values: Sequence[float]) -> dict:
    values = np.asarray(values, float)
    nonzero = values[values > 0]
    return {'count': int(len(values)),
            'zero_fraction': float(np.mean(values == 0)) if len(values) else None,
            'nonzero': _distribution(nonzero)}


def _summary(acc: _Accumulator) -> dict:
    people = max(acc.people, 1)
    annotated_people = max(acc.annotated_people, 1)   # false candidates are counted beside them
    per_joint = {}
    for j, name in enumerate(BODY25_JOINT_NAMES):
        per_joint[name] = {
            'candidates_per_frame': float(acc.candidates[j] / max(acc.frames, 1)),
            'candidates_per_person': float(acc.candidates[j] / people),
            'miss_rate': float(acc.missed[j] / acc.annotated[j]) if acc.annotated[j] else None,
            'false_per_person': float(acc.false[j] / annotated_people),
            'annotated_candidates_per_person': float((acc.true[j] + acc.false[j])
                                                     / annotated_people),
            'hallucinations_per_person': float(acc.hallucinated[j] / annotated_people),
        }
    annotated = acc.annotated.sum()
    candidates = len(acc.true_scores) + len(acc.false_scores)   # of annotated joints
    off_best = _pair_figures(acc.off_best)
    return {
        'camera_frames': acc.frames,
        'people_per_frame': acc.people / max(acc.frames, 1),
        'unannotated_people_per_frame': acc.unannotated_people / max(acc.frames, 1),
        'miss_rate': float(acc.missed.sum() / annotated) if annotated else None,
        'false_rate': len(acc.false_scores) / candidates if candidates else None,
        'hallucination_rate': float(acc.hallucinated.sum() / candidates) if candidates else None,
        'false_at_missed_joint': float(acc.false_at_miss / max(len(acc.false_distance), 1)),
        'per_joint': per_joint,
        'true_scores': _distribution(acc.true_scores),
        'false_scores': _distribution(acc.false_scores),
        'false_distance_m': _distribution(acc.false_distance),
        'limb_rows': int(acc.rows[0]),
        'rows_without_partner': float(acc.rows_without_partner[0] / max(acc.rows[0], 1)),
        'off_best': off_best,
        'confusion_rate': (1.0 - off_best['zero_fraction']) if off_best['count'] else None,
        'all_limbs': {'limb_rows': int(acc.rows[1]),
                      'rows_without_partner': float(acc.rows_without_partner[1]
                                                    / max(acc.rows[1], 1)),
                      'off_best': _pair_figures(acc.off_best_all)},
        'true_pairs': _pair_figures(acc.true_pairs),
        'missing_limb_rate': _pair_figures(acc.true_pairs)['zero_fraction'],
        'cross_person_pairs': dict(_pair_figures(acc.cross_pairs),
                                   by_distance=_by_distance(acc.cross_pairs, acc.cross_ratio)),
        'false_own_pairs': _pair_figures(acc.false_own_pairs),
        'false_both_own_pairs': _pair_figures(acc.false_both_own_pairs),
        'false_other_pairs': dict(_pair_figures(acc.false_other_pairs),
                                  by_distance=_by_distance(acc.false_other_pairs,
                                                           acc.false_other_ratio)),
    }


def measure_detections(rig: CameraRig, detections: Sequence[Sequence[Body25Detections]],
                       truth: Dict[int, TruthFrame], frames: Optional[Iterable[int]] = None,
                       true_radius_m: float = TRUE_RADIUS_M, far_radius_m: float = FAR_RADIUS_M,
                       min_group: int = MIN_GROUP) -> dict:
    """Measure detections[camera][frame index] on the frames with truth {index: (ids, poses)}.

    Returns {'pooled': figures, 'per_camera': {name: figures}, 'thresholds': ...}; the figures
    are described in the module docstring.
    """
    frames = sorted(truth) if frames is None else list(frames)
    per_camera = [_Accumulator() for _ in rig.cameras]
    focal = rig.K[:, 0, 0]
    for index in frames:
        _, joints14 = truth[index]
        gt = body25_truth(np.asarray(joints14, float).reshape(-1, 14, 3))
        uv, depth = rig.project(np.nan_to_num(gt, nan=0.0))
        uv[:, ~np.isfinite(gt).all(-1)] = np.nan
        for cam, acc in enumerate(per_camera):
            acc.frames += 1
            _classify(detections[cam][index], uv[cam], depth[cam], focal[cam],
                      rig.image_sizes[cam], acc, true_radius_m, far_radius_m, min_group)
    pooled = _Accumulator()
    for acc in per_camera:
        pooled.merge(acc)
    return {'thresholds': {'true_radius_m': true_radius_m, 'far_radius_m': far_radius_m,
                           'min_group': min_group},
            'pooled': _summary(pooled),
            'per_camera': {cam.name: _summary(acc) for cam, acc in zip(rig.cameras, per_camera)}}


# Tolerances of `compare_statistics`: how close a synthetic detection model must come to a
# record (absolute unless said otherwise). The off-best share is scene-dependent (crowded
# studios put more people's candidates close together than Shelf does), hence its wide band;
# the confusion rate at a given distance is what the model reproduces.
TOLERANCES = {
    'candidates_per_person': 0.25,       # relative, per annotated joint
    'miss_rate': 0.03,
    'false_rate': 0.03,
    'rows_without_partner': 0.06,
    'confusion_rate_at_distance': 0.5,   # relative
    'off_best_nonzero': (0.01, 0.12),    # band of the share of nonzero off-best scores
    'off_best_median': 0.12,
}


def confusion_rate_at_distance(figures: dict, reference: dict) -> Optional[float]:
    """Cross-person nonzero rate per distance bin, weighted by the reference's pairs per bin."""
    mine = figures['cross_person_pairs'].get('by_distance')
    ref = reference['cross_person_pairs'].get('by_distance')
    if not mine or not ref:
        return None
    pairs, nonzero = np.asarray(mine['pairs'], float), np.asarray(mine['nonzero'], float)
    weight = np.asarray(ref['pairs'], float) * (pairs > 0)
    if weight.sum() == 0:
        return None
    return float((weight * nonzero / np.maximum(pairs, 1)).sum() / weight.sum())


def compare_statistics(figures: dict, reference: dict) -> Dict[str, Tuple[float, float, bool]]:
    """Key figures of `figures` beside `reference` (pooled figures): name -> (mine, ref, ok)."""
    out = {}
    tol = TOLERANCES
    for name, entry in reference['per_joint'].items():
        if entry['miss_rate'] is None or figures['per_joint'][name]['miss_rate'] is None:
            continue
        mine = figures['per_joint'][name]['annotated_candidates_per_person']
        ref = entry['annotated_candidates_per_person']
        out[f'candidates_per_person[{name}]'] = (
            mine, ref, abs(mine - ref) <= tol['candidates_per_person'] * ref)
    for name in ('miss_rate', 'false_rate', 'rows_without_partner'):
        mine, ref = figures[name], reference[name]
        out[name] = (mine, ref, mine is not None and abs(mine - ref) <= tol[name])
    ref = confusion_rate_at_distance(reference, reference)
    mine = confusion_rate_at_distance(figures, reference)
    out['confusion_rate_at_distance'] = (
        mine, ref, mine is not None and abs(mine - ref) <= tol['confusion_rate_at_distance'] * ref)
    low, high = tol['off_best_nonzero']
    mine, ref = figures['confusion_rate'], reference['confusion_rate']
    out['off_best_nonzero'] = (mine, ref, mine is not None and low <= mine <= high)
    mine = figures['off_best']['nonzero'].get('quantiles', [np.nan] * 21)[10]
    ref = reference['off_best']['nonzero']['quantiles'][10]
    out['off_best_median'] = (mine, ref, bool(abs(mine - ref) <= tol['off_best_median']))
    return out
