# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Grouped COCO-17 keypoints (one row per detected person) -> the tracker's part fields.

Rendered by data.render, the renderer of the Shelf detections (data.body25), with the same
conventions:

- Confidence maps: a Gaussian per keypoint with its score as peak height. Joints map by name
  (COCO-17 and the 14-joint model share the limb and hip names); the neck, which COCO lacks,
  is the shoulders' midpoint with the lower of their scores; the head map (joint ``nose``)
  follows `head_map` (`data.head_map`), with the person as the head's group: 'nose_first'
  (default) one peak per person, the nose where it is kept, else the score-weighted mean of
  the eyes (of the ears where both eyes are dropped); 'head_mean' the score-weighted mean of
  nose and eyes (ears where all three are dropped); 'max_of_five' (the authors' head channel)
  a peak for each of nose, eyes and ears.
- PAFs: every limb of every person is one band from its first to its second joint; the
  neck-head limb goes to the person's head peak (to each of the five keypoints with
  'max_of_five', as data.body25 paints its neck-head chains). The network grouped the people
  itself, so a limb between two kept
  keypoints of one person is certain as far as grouping goes and gets weight 1 (the role of
  OpenPose's affinity score); the keypoints' own uncertainty is in the confidence maps.
  MoveNet's scores run lower than OpenPose's maps (0.3-0.6 on a clearly seen person of
  80 px), so weighting limbs by them would put most below the tracker's paf_threshold (0.5).

Keypoints scoring below `min_score` are left out (with their limbs).
"""
from typing import List, Tuple

import numpy as np

from .movenet import COCO17_NAMES
from ..core.fields import PartFields
from ..core.skeleton import JOINT_NAMES, LIMB_JOINT_NAMES
from ..data.head_map import DEFAULT_HEAD_MAP, HEAD_MAPS
from ..data.render import DEFAULT_SIGMA_PX, DEFAULT_STRIDE, render_confidence, render_paf

HEAD_KEYPOINTS = ('nose', 'left_eye', 'right_eye', 'left_ear', 'right_ear')
_NECK = len(COCO17_NAMES)  # the derived neck's index in the extended keypoint array
_HEAD = _NECK + 1  # the derived head peak's index (per-head maps)
_INDEX = dict({n: i for i, n in enumerate(COCO17_NAMES)}, neck=_NECK)
_HEAD_COLUMNS = [_INDEX[k] for k in HEAD_KEYPOINTS]


def _sources(head_of):
    """Per model joint and per model limb the extended keypoints painted, given the head's."""
    joints = tuple(head_of if name == 'nose' else (_INDEX[name],) for name in JOINT_NAMES)
    limbs = tuple(tuple((_INDEX[a], k) for k in head_of) if b == 'nose'
                  else ((_INDEX[a], _INDEX[b]),) for a, b in LIMB_JOINT_NAMES)
    return joints, limbs


# Per model joint, the extended keypoints feeding its map, and per model limb the (first,
# second) extended keypoint pairs painted: with 'max_of_five' all five head keypoints, with a
# per-head map the derived head peak.
JOINT_SOURCES, LIMB_SOURCES = _sources(tuple(_HEAD_COLUMNS))
_PER_HEAD_SOURCES = _sources((_HEAD,))


def with_neck(keypoints: np.ndarray) -> np.ndarray:
    """(P, 17, 3) [x, y, score] -> (P, 18, 3) with the neck (shoulder midpoint) appended."""
    keypoints = np.asarray(keypoints, float).reshape(-1, len(COCO17_NAMES), 3)
    left, right = keypoints[:, _INDEX['left_shoulder']], keypoints[:, _INDEX['right_shoulder']]
    neck = np.concatenate([0.5 * (left[:, :2] + right[:, :2]),
                           np.minimum(left[:, 2:], right[:, 2:])], axis=1)
    return np.concatenate([keypoints, neck[:, None]], axis=1)


def head_peak(keypoints: np.ndarray, min_score: float, head_map: str) -> np.ndarray:
    """(P, 17 or more, 3) keypoints -> (P, 3) each person's one head peak [x, y, score].

    The score-weighted mean of the head keypoints `head_map` picks among those scoring at
    least min_score (score: the best of them; 0 where none is kept).
    """
    head = np.asarray(keypoints, float)[:, _HEAD_COLUMNS]
    kept = head[:, :, 2] >= min_score
    nose, eyes, ears = kept[:, :1], kept[:, 1:3], kept[:, 3:]
    if head_map == 'nose_first':      # the nose alone where kept, else the eyes
        front = np.concatenate([nose, eyes & ~nose], axis=1)
    elif head_map == 'head_mean':
        front = np.concatenate([nose, eyes], axis=1)
    else:
        raise ValueError(f'head_peak: head_map must be nose_first or head_mean, got {head_map!r}')
    # The ears only where no nose or eye is kept (e.g. a head seen from behind).
    use = np.concatenate([front, ears & ~front.any(axis=1, keepdims=True)], axis=1)
    weights = np.where(use, np.clip(head[:, :, 2], 1e-6, None), 0.0)
    total = weights.sum(axis=1)
    xy = (head[:, :, :2] * weights[:, :, None]).sum(axis=1) / np.maximum(total, 1e-12)[:, None]
    score = np.where(use, head[:, :, 2], 0.0).max(axis=1, initial=0.0)
    return np.c_[xy, score]


def _extended(keypoints: np.ndarray, min_score: float, head_map: str):
    """Keypoints with neck (and head peak) appended, and the joint and limb sources to paint."""
    if head_map not in HEAD_MAPS:
        raise ValueError(f'head_map must be one of {HEAD_MAPS}, got {head_map!r}')
    extended = with_neck(keypoints)
    if head_map == 'max_of_five':
        return extended, JOINT_SOURCES, LIMB_SOURCES
    head = head_peak(extended, min_score, head_map)
    return np.concatenate([extended, head[:, None]], axis=1), *_PER_HEAD_SOURCES


def _pair_table(limb_sources):
    """Every limb's keypoint pairs in one table: (first, second) columns, per limb its slice."""
    first = [a for pairs in limb_sources for a, _ in pairs]
    second = [b for pairs in limb_sources for _, b in pairs]
    ends = np.cumsum([len(pairs) for pairs in limb_sources]).tolist()
    return first, second, list(zip([0] + ends[:-1], ends))


def _candidates(extended: np.ndarray, joint_sources, min_score: float) -> List[np.ndarray]:
    out = []
    for sources in joint_sources:
        cands = extended[:, list(sources)].reshape(-1, 3)
        out.append(cands[cands[:, 2] >= min_score])
    return out


def _segments(extended: np.ndarray, limb_sources, min_score: float) -> List[np.ndarray]:
    # All pairs of all limbs in one gather (a per-limb np.c_ cost 4 of the 10 ms a 5-camera
    # frame spent here); per limb the rows stay person-major as before, so the renderer sums
    # overlapping bands in the same order.
    first_cols, second_cols, slices = _pair_table(limb_sources)
    first, second = extended[:, first_cols], extended[:, second_cols]     # (P, pairs, 3)
    table = np.concatenate([first[..., :2], second[..., :2], np.ones_like(first[..., :1])],
                           axis=2)
    keep = np.minimum(first[..., 2], second[..., 2]) >= min_score
    return [table[:, a:b].reshape(-1, 5)[keep[:, a:b].reshape(-1)] for a, b in slices]


def joint_candidates(keypoints: np.ndarray, min_score: float,
                     head_map: str = DEFAULT_HEAD_MAP) -> List[np.ndarray]:
    """Per model joint, the (n, 3) candidates [x, y, score] of all people."""
    extended, joint_sources, _ = _extended(keypoints, min_score, head_map)
    return _candidates(extended, joint_sources, min_score)


def limb_segments(keypoints: np.ndarray, min_score: float,
                  head_map: str = DEFAULT_HEAD_MAP) -> List[np.ndarray]:
    """Per model limb, the (m, 5) segments [xa, ya, xb, yb, weight] of all people."""
    extended, _, limb_sources = _extended(keypoints, min_score, head_map)
    return _segments(extended, limb_sources, min_score)


def to_part_fields(keypoints: np.ndarray, image_size: Tuple[int, int],
                   stride: float = DEFAULT_STRIDE, sigma_px: float = DEFAULT_SIGMA_PX,
                   half_width_px: float = None, min_score: float = 0.2,
                   head_map: str = DEFAULT_HEAD_MAP) -> PartFields:
    """Render one image's people (P, 17, 3) [x px, y px, score] as 14-joint part fields.

    image_size is (width, height); stride, sigma and half width default to those of the
    Shelf detections (8, 7 and the stride); head_map as data.head_map's HEAD_MAPS.
    """
    half_width = float(stride) if half_width_px is None else float(half_width_px)
    extended, joint_sources, limb_sources = _extended(keypoints, min_score, head_map)
    conf = render_confidence(_candidates(extended, joint_sources, min_score), image_size,
                             stride, sigma_px)
    paf = render_paf(_segments(extended, limb_sources, min_score), image_size, stride,
                     half_width)
    fields = PartFields(conf, paf, float(stride))
    fields.validate()
    return fields
