# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Render dense part fields (confidence maps and PAFs) from sparse 2D evidence.

Used for the Shelf detections (OpenPose candidates and their limb affinities) and for synthetic
scenes. Field geometry follows `core.fields`: for an image of width w and height h pixels at
stride s the field is H = ceil(h / s) rows by W = ceil(w / s) columns, and cell (r, c) holds
the value at image pixel (u, v) = (c * s, r * s).

Defaults: a Gaussian of sigma 7 px per candidate (OpenPose's training target), and PAF bands of
half width equal to the stride (8 px at stride 8), so that every limb covers at least two field
cells across whatever its orientation.
"""
import math
from typing import Sequence, Tuple

import numpy as np

from ..core.skeleton import NUM_JOINTS, NUM_LIMBS

DEFAULT_SIGMA_PX = 7.0
DEFAULT_STRIDE = 8
# Gaussians are cut off beyond this many sigmas (exp(-4.5) ~ 1 %), which bounds the work per
# candidate to a small window instead of the whole field.
_GAUSS_CUTOFF_SIGMAS = 3.0


def field_shape(image_size: Tuple[int, int], stride: float) -> Tuple[int, int]:
    """Return the (H, W) field size for an image of (width, height) pixels at `stride`."""
    width, height = _check_size(image_size, stride)
    return int(math.ceil(height / stride)), int(math.ceil(width / stride))


def render_confidence(candidates: Sequence[np.ndarray], image_size: Tuple[int, int],
                      stride: float = DEFAULT_STRIDE,
                      sigma_px: float = DEFAULT_SIGMA_PX) -> np.ndarray:
    """Render per-joint confidence maps (NUM_JOINTS, H, W) float32 in [0, 1].

    candidates: one array (n_j, 3) of [u_px, v_px, score] per joint (n_j may be 0). Each
    candidate adds a Gaussian peak of height `score` (clipped to [0, 1]) and standard deviation
    `sigma_px` pixels; overlapping peaks combine by maximum, as in OpenPose's targets.
    """
    rows, cols = field_shape(image_size, stride)
    if not (np.isfinite(sigma_px) and sigma_px > 0):
        raise ValueError(f'sigma_px must be positive, got {sigma_px}')
    arrays = _check_list(candidates, NUM_JOINTS, 3, 'candidates')
    out = np.zeros((NUM_JOINTS, rows, cols), np.float32)
    counts = [len(a) for a in arrays]
    if sum(counts) == 0:
        return out
    flat = np.concatenate(arrays)
    joint_of = np.repeat(np.arange(NUM_JOINTS), counts)
    scores = np.clip(flat[:, 2], 0.0, 1.0)
    keep = scores > 0
    flat, joint_of, scores = flat[keep], joint_of[keep], scores[keep]
    if not len(flat):
        return out
    # Separable Gaussian: evaluate along rows and columns once per candidate, inside a window
    # of +-cutoff sigma around it, and take the outer product only on that window.
    radius = int(math.ceil(_GAUSS_CUTOFF_SIGMAS * sigma_px / stride))
    size = 2 * radius + 1
    col0 = np.round(flat[:, 0] / stride).astype(int) - radius
    row0 = np.round(flat[:, 1] / stride).astype(int) - radius
    offsets = np.arange(size)
    col_idx = col0[:, None] + offsets        # (N, size)
    row_idx = row0[:, None] + offsets
    inv = -0.5 / sigma_px ** 2
    gx = np.exp(inv * (col_idx * stride - flat[:, :1]) ** 2)
    gy = np.exp(inv * (row_idx * stride - flat[:, 1:2]) ** 2)
    values = (scores[:, None, None] * gy[:, :, None] * gx[:, None, :]).astype(np.float32)
    valid = ((row_idx >= 0) & (row_idx < rows))[:, :, None] & \
        ((col_idx >= 0) & (col_idx < cols))[:, None, :]
    n_idx = np.broadcast_to(joint_of[:, None, None], values.shape)[valid]
    r_idx = np.broadcast_to(row_idx[:, :, None], values.shape)[valid]
    c_idx = np.broadcast_to(col_idx[:, None, :], values.shape)[valid]
    np.maximum.at(out, (n_idx, r_idx, c_idx), values[valid])  # max of overlapping peaks
    return out


def render_paf(segments: Sequence[np.ndarray], image_size: Tuple[int, int],
               stride: float = DEFAULT_STRIDE,
               half_width_px: float = float(DEFAULT_STRIDE)) -> np.ndarray:
    """Render per-limb part affinity fields (NUM_LIMBS, 2, H, W) float32.

    segments: one array (m_l, 5) of [ua, va, ub, vb, weight] per limb (m_l may be 0), pixels.
    Every field cell whose pixel lies within `half_width_px` of a segment (distance to the
    segment, so the band has round caps at the joints) gets the unit direction a -> b times
    `weight` (clipped to [0, 1]). Where segments of a limb overlap the vectors are summed and the
    result is scaled back to norm <= 1. Segments shorter than a pixel have no direction and
    are skipped.
    """
    rows, cols = field_shape(image_size, stride)
    if not (np.isfinite(half_width_px) and half_width_px > 0):
        raise ValueError(f'half_width_px must be positive, got {half_width_px}')
    arrays = _check_list(segments, NUM_LIMBS, 5, 'segments')
    out = np.zeros((NUM_LIMBS, 2, rows, cols), np.float32)
    counts = [len(a) for a in arrays]
    if sum(counts) == 0:
        return out
    flat = np.concatenate(arrays)
    limb_of = np.repeat(np.arange(NUM_LIMBS), counts)
    a, b = flat[:, 0:2], flat[:, 2:4]
    weight = np.clip(flat[:, 4], 0.0, 1.0)
    delta = b - a
    length = np.linalg.norm(delta, axis=1)
    keep = (length >= 1.0) & (weight > 0)
    a, delta, length, weight, limb_of = a[keep], delta[keep], length[keep], weight[keep], \
        limb_of[keep]
    if not len(a):
        return out
    direction = delta / length[:, None]
    # Work only on each segment's bounding box (grown by the half width), padded to the largest
    # box so all segments are processed in one array operation.
    low = np.minimum(a, a + delta) - half_width_px
    high = np.maximum(a, a + delta) + half_width_px
    c_lo = np.clip(np.ceil(low[:, 0] / stride), 0, cols).astype(int)
    r_lo = np.clip(np.ceil(low[:, 1] / stride), 0, rows).astype(int)
    c_hi = np.clip(np.floor(high[:, 0] / stride) + 1, 0, cols).astype(int)
    r_hi = np.clip(np.floor(high[:, 1] / stride) + 1, 0, rows).astype(int)
    box_w = max(int((c_hi - c_lo).max()), 1)
    box_h = max(int((r_hi - r_lo).max()), 1)
    col_idx = c_lo[:, None] + np.arange(box_w)   # (M, box_w)
    row_idx = r_lo[:, None] + np.arange(box_h)   # (M, box_h)
    px = (col_idx * stride - a[:, :1])[:, None, :]  # (M, 1, box_w), pixel minus a
    py = (row_idx * stride - a[:, 1:2])[:, :, None]  # (M, box_h, 1)
    dx, dy = direction[:, 0, None, None], direction[:, 1, None, None]
    along = np.clip(px * dx + py * dy, 0.0, length[:, None, None])
    dist2 = (px - along * dx) ** 2 + (py - along * dy) ** 2
    inside = (dist2 <= half_width_px ** 2) \
        & (col_idx < c_hi[:, None])[:, None, :] & (row_idx < r_hi[:, None])[:, :, None]
    m_idx, r_off, c_off = np.nonzero(inside)
    r_idx = row_idx[m_idx, r_off]
    c_idx = col_idx[m_idx, c_off]
    vec = direction[m_idx] * weight[m_idx, None]
    # Sum overlapping segments per touched cell (bincount over the unique cells, so the work
    # scales with the painted area, not with the field size), then clip the norm to 1.
    cell = (limb_of[m_idx] * 2 * rows + r_idx) * cols + c_idx
    touched, slot = np.unique(cell, return_inverse=True)
    sum_x = np.bincount(slot, weights=vec[:, 0], minlength=len(touched))
    sum_y = np.bincount(slot, weights=vec[:, 1], minlength=len(touched))
    scale = 1.0 / np.maximum(np.hypot(sum_x, sum_y), 1.0)
    flat_out = out.reshape(-1)
    flat_out[touched] = sum_x * scale
    flat_out[touched + rows * cols] = sum_y * scale
    return out


def _check_size(image_size, stride):
    try:
        width, height = (int(v) for v in image_size)
    except (TypeError, ValueError) as err:
        raise ValueError(f'image_size must be (width, height), got {image_size!r}') from err
    if width <= 0 or height <= 0:
        raise ValueError(f'image_size must be positive, got {image_size!r}')
    if not (np.isfinite(stride) and stride > 0):
        raise ValueError(f'stride must be positive, got {stride}')
    return width, height


def _check_list(items, expected_len, columns, what):
    if len(items) != expected_len:
        raise ValueError(f'{what}: expected {expected_len} arrays, got {len(items)}')
    arrays = []
    for i, item in enumerate(items):
        arr = np.asarray(item, float)
        if arr.size == 0:
            arr = arr.reshape(0, columns)
        if arr.ndim != 2 or arr.shape[1] != columns:
            raise ValueError(f'{what}[{i}]: expected shape (n, {columns}), got {arr.shape}')
        if not np.isfinite(arr).all():
            raise ValueError(f'{what}[{i}]: contains NaN or inf')
        arrays.append(arr)
    return arrays
