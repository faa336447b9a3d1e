# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""OpenPose BODY_25 detections and their mapping onto the project's 14-joint model.

A `Body25Detections` holds one camera image's OpenPose output before grouping into people:
per BODY_25 joint a list of candidates (pixel x, y, score), and per BODY_25 limb the matrix of
part-affinity scores between the candidates of its two joints (OpenPose's "PAF score").

`to_part_fields` turns that into the dense part fields the tracker consumes (core.fields), by
rendering (data.render):

- Confidence maps: a Gaussian per candidate (sigma 7 px by default) with the candidate's score
  as peak height. Joints map one to one except the head: by default (`head_map='nose_first'`,
  `data.head_map`) the `nose` map has one peak per head, the nose, or where it was missed the
  mean of the head's eyes (of its ears where both eyes were missed too);
  `head_map='max_of_five'` gives it every nose, eye and ear candidate, as the authors' head
  channel is the maximum over these five OpenPose channels.
- PAFs: for every candidate pair of a limb a band (half width = stride by default) along the
  segment between the two candidates, with the unit direction times the pair's affinity.
  Limbs that BODY_25 has directly (arms, legs, neck-shoulders, neck-nose) use its scores. The
  others go through intermediate joints, and their affinity is composed along the chain by
  max-min: a(x, z) = max over candidates m of min(a(x, m), a(m, z)), i.e. the best chain's
  weakest link. neck-hip goes through MidHip, hip-hip through MidHip too; neck to eyes and ears
  (which feed the head map) through the nose (and, for the ears, the eye or the shoulder). With
  one peak per head, the neck-nose band ends at that peak.

Scores of the source's affinities can be raised to a power (the 4D Association reader uses
0.2, a heuristic that lifts weak links); `paf_power=None` (default) keeps them as they are.
"""
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .head_map import DEFAULT_HEAD_MAP, HEAD_MAPS
from .render import DEFAULT_SIGMA_PX, DEFAULT_STRIDE, render_confidence, render_paf
from ..core.fields import PartFields
from ..core.skeleton import JOINT_INDEX, LIMB_JOINT_NAMES

BODY25_JOINT_NAMES = (
    'nose', 'neck', 'right_shoulder', 'right_elbow', 'right_wrist', 'left_shoulder',
    'left_elbow', 'left_wrist', 'mid_hip', 'right_hip', 'right_knee', 'right_ankle', 'left_hip',
    'left_knee', 'left_ankle', 'right_eye', 'left_eye', 'right_ear', 'left_ear',
    'left_big_toe', 'left_small_toe', 'left_heel', 'right_big_toe', 'right_small_toe',
    'right_heel',
)
NUM_BODY25_JOINTS = len(BODY25_JOINT_NAMES)
B25 = {name: i for i, name in enumerate(BODY25_JOINT_NAMES)}

# BODY_25's 26 PAF limbs in OpenPose's order (the order of the Shelf detection files).
BODY25_LIMBS = (
    (1, 8), (9, 10), (10, 11), (8, 9), (8, 12), (12, 13), (13, 14), (1, 2), (2, 3), (3, 4),
    (2, 17), (1, 5), (5, 6), (6, 7), (5, 18), (1, 0), (0, 15), (0, 16), (15, 17), (16, 18),
    (14, 19), (19, 20), (14, 21), (11, 22), (22, 23), (11, 24),
)
NUM_BODY25_LIMBS = len(BODY25_LIMBS)

# Our joint -> the BODY_25 joints whose candidates feed its confidence map.
JOINT_SOURCES: Tuple[Tuple[int, ...], ...] = tuple(
    (B25['nose'], B25['right_eye'], B25['left_eye'], B25['right_ear'], B25['left_ear'])
    if name == 'nose' else (B25[name],)
    for name in sorted(JOINT_INDEX, key=JOINT_INDEX.get)
)


def _chain(*names):
    return tuple(B25[n] for n in names)


# Our limb -> list of BODY_25 joint chains; each chain starts at the limb's first joint's
# source and ends at one source of its second joint. Chains ending at the same BODY_25 joint
# are combined by max.
LIMB_CHAINS: Tuple[Tuple[Tuple[int, ...], ...], ...] = tuple(
    {
        ('neck', 'right_hip'): (_chain('neck', 'mid_hip', 'right_hip'),),
        ('neck', 'left_hip'): (_chain('neck', 'mid_hip', 'left_hip'),),
        ('left_hip', 'right_hip'): (_chain('left_hip', 'mid_hip', 'right_hip'),),
        ('neck', 'nose'): (
            _chain('neck', 'nose'),
            _chain('neck', 'nose', 'right_eye'),
            _chain('neck', 'nose', 'left_eye'),
            _chain('neck', 'nose', 'right_eye', 'right_ear'),
            _chain('neck', 'right_shoulder', 'right_ear'),
            _chain('neck', 'nose', 'left_eye', 'left_ear'),
            _chain('neck', 'left_shoulder', 'left_ear'),
        ),
    }.get((a, b), (_chain(a, b),))
    for a, b in LIMB_JOINT_NAMES
)
_NECK_NOSE_LIMB = LIMB_JOINT_NAMES.index(('neck', 'nose'))
_LIMB_LOOKUP = {pair: (i, False) for i, pair in enumerate(BODY25_LIMBS)}
_LIMB_LOOKUP.update({(b, a): (i, True) for i, (a, b) in enumerate(BODY25_LIMBS)})


@dataclass
class Body25Detections:
    """One image's BODY_25 candidates and limb affinities (not grouped into people)."""

    joints: List[np.ndarray]  # 25 arrays (n_j, 3): x px, y px, score
    pafs: List[np.ndarray]    # 26 arrays (n_a, n_b): affinity of candidate pairs

    def validate(self, where: str = 'detections'):
        """Raise ValueError naming `where` when the shapes are inconsistent."""
        if len(self.joints) != NUM_BODY25_JOINTS or len(self.pafs) != NUM_BODY25_LIMBS:
            raise ValueError(f'{where}: expected {NUM_BODY25_JOINTS} joints and '
                             f'{NUM_BODY25_LIMBS} limbs, got {len(self.joints)} and '
                             f'{len(self.pafs)}')
        for j, cands in enumerate(self.joints):
            if cands.ndim != 2 or cands.shape[1] != 3 or not np.isfinite(cands).all():
                raise ValueError(f'{where}: joint {BODY25_JOINT_NAMES[j]} candidates must be '
                                 f'finite (n, 3), got {cands.shape}')
        for k, (a, b) in enumerate(BODY25_LIMBS):
            expected = (len(self.joints[a]), len(self.joints[b]))
            if self.pafs[k].shape != expected or not np.isfinite(self.pafs[k]).all():
                raise ValueError(f'{where}: limb {k} ({a}, {b}) scores must be finite '
                                 f'{expected}, got {self.pafs[k].shape}')


def compose_affinity(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Max-min composition: out[i, k] = max over m of min(first[i, m], second[m, k])."""
    if first.shape[1] == 0:
        return np.zeros((first.shape[0], second.shape[1]))
    return np.minimum(first[:, :, None], second[None, :, :]).max(axis=1)


def chain_affinity(dets: Body25Detections, chain: Sequence[int],
                   paf_power: Optional[float] = None) -> np.ndarray:
    """Affinity (n_first, n_last) between the candidates of a chain's first and last joints."""
    result = None
    for a, b in zip(chain[:-1], chain[1:]):
        index, reverse = _LIMB_LOOKUP[(a, b)]
        scores = np.clip(dets.pafs[index], 0.0, None)
        if paf_power is not None:
            scores = scores ** paf_power
        scores = scores.T if reverse else scores
        result = scores if result is None else compose_affinity(result, scores)
    return result


def limb_segments(dets: Body25Detections, paf_power: Optional[float] = None,
                  head_map: str = DEFAULT_HEAD_MAP) -> List[np.ndarray]:
    """Per limb of the 14-joint model, the (m, 5) segments [xa, ya, xb, yb, affinity].

    With a per-head `head_map` the neck-nose segments end at the rendered head candidates, with
    the best affinity of the group's members.
    """
    segments = []
    for limb, chains in enumerate(LIMB_CHAINS):
        if head_map != 'max_of_five' and limb == _NECK_NOSE_LIMB:
            from .head_map import head_segments
            segments.append(head_segments(dets, chains, paf_power, head_map))
            continue
        # Chains to the same end joint are merged by max before the segments are made, so a
        # candidate pair is painted once.
        best: Dict[Tuple[int, int], np.ndarray] = {}
        for chain in chains:
            key = (chain[0], chain[-1])
            aff = chain_affinity(dets, chain, paf_power)
            best[key] = aff if key not in best else np.maximum(best[key], aff)
        parts = []
        for (start, end), aff in best.items():
            ia, ib = np.nonzero(aff > 0)
            a, b = dets.joints[start][ia, :2], dets.joints[end][ib, :2]
            parts.append(np.c_[a, b, aff[ia, ib]])
        segments.append(np.concatenate(parts) if parts else np.zeros((0, 5)))
    return segments


def joint_candidates(dets: Body25Detections,
                     head_map: str = DEFAULT_HEAD_MAP) -> List[np.ndarray]:
    """Per joint of the 14-joint model, the (n, 3) candidates [x, y, score] of its sources.

    head_map picks the nose map's candidates (`data.head_map`): 'max_of_five' (the authors'
    channel: every nose, eye and ear candidate), 'nose_first' or 'head_mean' (one per head).
    """
    if head_map == 'max_of_five':
        return [np.concatenate([dets.joints[s] for s in sources]) for sources in JOINT_SOURCES]
    from .head_map import head_candidates
    nose = JOINT_INDEX['nose']
    return [head_candidates(dets, head_map)[0] if j == nose else dets.joints[sources[0]]
            for j, sources in enumerate(JOINT_SOURCES)]


def to_part_fields(dets: Body25Detections, image_size: Tuple[int, int],
                   stride: float = DEFAULT_STRIDE, sigma_px: float = DEFAULT_SIGMA_PX,
                   half_width_px: Optional[float] = None,
                   paf_power: Optional[float] = None,
                   head_map: str = DEFAULT_HEAD_MAP) -> PartFields:
    """Render one image's BODY_25 detections as 14-joint part fields.

    image_size is (width, height) in pixels; stride 8 gives the field size of a stride-8
    network (97 x 129 cells for Shelf's 1032 x 776 images). half_width_px defaults to the
    stride. paf_power: optional exponent for the affinity scores (None: unchanged). head_map:
    how nose, eyes and ears make the nose map (`data.head_map`).
    """
    dets.validate()
    if head_map not in HEAD_MAPS:
        raise ValueError(f'head_map must be one of {HEAD_MAPS}, got {head_map!r}')
    half_width = float(stride) if half_width_px is None else half_width_px
    conf = render_confidence(joint_candidates(dets, head_map), image_size, stride, sigma_px)
    paf = render_paf(limb_segments(dets, paf_power, head_map), image_size, stride, half_width)
    fields = PartFields(conf, paf, float(stride))
    fields.validate()
    return fields
