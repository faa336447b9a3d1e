# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""How BODY_25's nose, eyes and ears make the 14-joint model's single head (`nose`) map.

- 'nose_first' (default): one peak per head: the nose where it was detected, else the
  score-weighted mean of the head's eyes, or of its ears where both eyes were missed too (a
  head seen from behind: the mean of its two ears). Measured better than 'max_of_five'
  wherever ears are detected, neutral on Shelf (docs/tracker.md).
- 'max_of_five': every nose, eye and ear candidate is a peak (the authors' head channel is the
  maximum over these five OpenPose channels). A head seen with its ears then has up to five
  peaks 3-10 cm apart, and triangulation and refinement can settle on an ear.
- 'head_mean': one peak per head at the score-weighted mean of its nose and eyes (ears only
  where both are missed).

A head is grouped from the candidates by their limb scores: an eye joins the nose it is best
linked to (nose-eye limb), an ear the eye it is best linked to (eye-ear limb); what is left
joins by its best neck (the neck-to-head chains of `body25.LIMB_CHAINS`), with the nose group
of that neck if it has one. A candidate linked to nothing is a head of its own. Links weaker
than HEAD_LINK_MIN do not count.
"""
from typing import List, Optional, Tuple

import numpy as np

HEAD_MAPS = ('max_of_five', 'nose_first', 'head_mean')
DEFAULT_HEAD_MAP = 'nose_first'
HEAD_LINK_MIN = 0.05

_HEAD_JOINTS = ('nose', 'right_eye', 'left_eye', 'right_ear', 'left_ear')
_EYE_OF_EAR = {'right_ear': 'right_eye', 'left_ear': 'left_eye'}


def _best_link(scores: np.ndarray) -> np.ndarray:
    """Per column the row with the best score, -1 where that score is under HEAD_LINK_MIN."""
    if scores.shape[0] == 0:
        return np.full(scores.shape[1], -1)
    best = scores.argmax(axis=0)
    return np.where(scores[best, np.arange(scores.shape[1])] >= HEAD_LINK_MIN, best, -1)


def _neck_affinity(dets, chains, paf_power) -> dict:
    """Return per head joint name the (n_neck, n_joint) best affinity of its chains."""
    from . import body25  # imports this module: not at load time
    best = {}
    for chain in chains:
        name = body25.BODY25_JOINT_NAMES[chain[-1]]
        aff = body25.chain_affinity(dets, chain, paf_power)
        best[name] = aff if name not in best else np.maximum(best[name], aff)
    return best


def _groups(dets, neck_aff: dict) -> List[List[Tuple[str, int]]]:
    """Group the head candidates: lists of (joint name, candidate index)."""
    from . import body25  # imports this module: not at load time
    b25 = body25.B25
    count = {n: len(dets.joints[b25[n]]) for n in _HEAD_JOINTS}
    group_of = {}  # (name, index) -> group key
    for i in range(count['nose']):
        group_of[('nose', i)] = ('nose', i)
    for eye in ('right_eye', 'left_eye'):
        index, reverse = body25._LIMB_LOOKUP[(b25['nose'], b25[eye])]
        scores = dets.pafs[index].T if reverse else dets.pafs[index]
        for i, nose in enumerate(_best_link(scores)):
            if nose >= 0:
                group_of[(eye, i)] = ('nose', int(nose))
    for ear, eye in _EYE_OF_EAR.items():
        index, reverse = body25._LIMB_LOOKUP[(b25[eye], b25[ear])]
        scores = dets.pafs[index].T if reverse else dets.pafs[index]
        for i, e in enumerate(_best_link(scores)):
            if e >= 0:
                group_of[(ear, i)] = group_of.get((eye, int(e)), (eye, int(e)))
    # Left-overs (and eye groups without a nose) join by their best neck.
    neck_of = {}
    for name in _HEAD_JOINTS:
        if name in neck_aff and count[name]:
            for i, neck in enumerate(_best_link(neck_aff[name])):
                if neck >= 0:
                    neck_of[(name, i)] = int(neck)
    neck_group, moved = {}, {}
    for i in range(count['nose']):
        if ('nose', i) in neck_of:
            neck_group.setdefault(neck_of[('nose', i)], ('nose', i))
    for name in _HEAD_JOINTS[1:]:  # eyes before ears: an ear follows its eye's group
        for i in range(count[name]):
            key = group_of.get((name, i), (name, i))
            if key in moved:
                group_of[(name, i)] = moved[key]
                continue
            if key[0] == 'nose':
                continue
            neck = neck_of.get(key, neck_of.get((name, i)))
            if neck is not None:
                moved[key] = neck_group.setdefault(neck, key)
                key = moved[key]
            group_of[(name, i)] = key
    groups = {}
    for member, key in group_of.items():
        groups.setdefault(key, []).append(member)
    return list(groups.values())


def _place(dets, members, head_map: str) -> np.ndarray:
    """Place one group's candidate [x, y, score]."""
    from . import body25  # imports this module: not at load time
    b25 = body25.B25
    cands = {m: dets.joints[b25[m[0]]][m[1]] for m in members}
    noses = [c for m, c in cands.items() if m[0] == 'nose']
    eyes = [c for m, c in cands.items() if m[0].endswith('eye')]
    if head_map == 'nose_first' and noses:
        return max(noses, key=lambda c: c[2]).copy()
    pool = noses + eyes if (noses or eyes) else list(cands.values())
    pool = np.array(pool)
    weights = np.clip(pool[:, 2], 1e-6, None)
    xy = (pool[:, :2] * weights[:, None]).sum(axis=0) / weights.sum()
    return np.array([xy[0], xy[1], pool[:, 2].max()])


def head_candidates(dets, head_map: str):
    """Return the nose map's (n, 3) candidates, one per head, and their head groups."""
    from . import body25  # imports this module: not at load time
    neck_aff = _neck_affinity(dets, body25.LIMB_CHAINS[body25._NECK_NOSE_LIMB], None)
    groups = _groups(dets, neck_aff)
    if not groups:
        return np.zeros((0, 3)), groups
    return np.array([_place(dets, g, head_map) for g in groups]), groups


def head_segments(dets, chains, paf_power: Optional[float], head_map: str) -> np.ndarray:
    """Return the neck-nose (m, 5) segments from each neck to each head linked to it."""
    from . import body25  # imports this module: not at load time
    heads, groups = head_candidates(dets, head_map)  # grouped as the map's candidates are
    neck_aff = _neck_affinity(dets, chains, paf_power)
    necks = dets.joints[body25.B25['neck']]
    if not len(heads) or not len(necks):
        return np.zeros((0, 5))
    aff = np.zeros((len(necks), len(heads)))
    for g, members in enumerate(groups):
        for name, i in members:
            if name in neck_aff:
                aff[:, g] = np.maximum(aff[:, g], neck_aff[name][:, i])
    ia, ib = np.nonzero(aff > 0)
    return np.c_[necks[ia, :2], heads[ib, :2], aff[ia, ib]]
