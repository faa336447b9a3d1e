# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Grouped COCO-17 keypoints (one row per detected person) -> the tracker's part fields.

Rendered by data.render, the renderer of the Shelf detections (data.body25), with the same
conventions:

- Confidence maps: a Gaussian per keypoint with its score as peak height. Joints map by name
  (COCO-17 and the 14-joint model share the limb and hip names); the neck, which COCO lacks,
  is the shoulders' midpoint with the lower of their scores; the head map (joint ``nose``)
  gets the nose, both eyes and both ears, as the authors' head channel is the maximum over
  these.
- PAFs: every limb of every person is one band from its first to its second joint; the
  neck-head limb is painted to each of the five head keypoints (as data.body25 paints its
  neck-head chains). The network grouped the people itself, so a limb between two kept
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
from ..data.render import DEFAULT_SIGMA_PX, DEFAULT_STRIDE, render_confidence, render_paf

HEAD_KEYPOINTS = ('nose', 'left_eye', 'right_eye', 'left_ear', 'right_ear')
_NECK = len(COCO17_NAMES)  # the derived neck's index in the extended keypoint array
_INDEX = dict({n: i for i, n in enumerate(COCO17_NAMES)}, neck=_NECK)
# Per model joint, the extended keypoints feeding its map.
JOINT_SOURCES: Tuple[Tuple[int, ...], ...] = tuple(
    tuple(_INDEX[k] for k in HEAD_KEYPOINTS) if name == 'nose' else (_INDEX[name],)
    for name in JOINT_NAMES)
# Per model limb, the (first, second) extended keypoint pairs painted.
LIMB_SOURCES: Tuple[Tuple[Tuple[int, int], ...], ...] = tuple(
    tuple((_INDEX[a], _INDEX[k]) for k in HEAD_KEYPOINTS) if b == 'nose'
    else ((_INDEX[a], _INDEX[b]),)
    for a, b in LIMB_JOINT_NAMES)


def with_neck(keypoints: np.ndarray) -> np.ndarray:
    """(P, 17, 3) [x, y, score] -> (P, 18, 3) with the neck (shoulder midpoint) appended."""
    keypoints = np.asarray(keypoints, float).reshape(-1, len(COCO17_NAMES), 3)
    left, right = keypoints[:, _INDEX['left_shoulder']], keypoints[:, _INDEX['right_shoulder']]
    neck = np.concatenate([0.5 * (left[:, :2] + right[:, :2]),
                           np.minimum(left[:, 2:], right[:, 2:])], axis=1)
    return np.concatenate([keypoints, neck[:, None]], axis=1)


def joint_candidates(keypoints: np.ndarray, min_score: float) -> List[np.ndarray]:
    """Per model joint, the (n, 3) candidates [x, y, score] of all people."""
    extended = with_neck(keypoints)
    out = []
    for sources in JOINT_SOURCES:
        cands = extended[:, list(sources)].reshape(-1, 3)
        out.append(cands[cands[:, 2] >= min_score])
    return out


def limb_segments(keypoints: np.ndarray, min_score: float) -> List[np.ndarray]:
    """Per model limb, the (m, 5) segments [xa, ya, xb, yb, weight] of all people."""
    extended = with_neck(keypoints)
    out = []
    for pairs in LIMB_SOURCES:
        first = extended[:, [a for a, _ in pairs]].reshape(-1, 3)
        second = extended[:, [b for _, b in pairs]].reshape(-1, 3)
        keep = np.minimum(first[:, 2], second[:, 2]) >= min_score
        out.append(np.c_[first[keep, :2], second[keep, :2], np.ones(int(keep.sum()))])
    return out


def to_part_fields(keypoints: np.ndarray, image_size: Tuple[int, int],
                   stride: float = DEFAULT_STRIDE, sigma_px: float = DEFAULT_SIGMA_PX,
                   half_width_px: float = None, min_score: float = 0.2) -> PartFields:
    """Render one image's people (P, 17, 3) [x px, y px, score] as 14-joint part fields.

    image_size is (width, height); stride, sigma and half width default to those of the
    Shelf detections (8, 7 and the stride).
    """
    half_width = float(stride) if half_width_px is None else float(half_width_px)
    conf = render_confidence(joint_candidates(keypoints, min_score), image_size, stride,
                             sigma_px)
    paf = render_paf(limb_segments(keypoints, min_score), image_size, stride, half_width)
    fields = PartFields(conf, paf, float(stride))
    fields.validate()
    return fields
