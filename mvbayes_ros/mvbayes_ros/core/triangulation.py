# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Two-view triangulation of batches of point pairs, with epipolar and reprojection checks."""
import numpy as np


def triangulate_dlt(p_a: np.ndarray, p_b: np.ndarray, uv_a: np.ndarray, uv_b: np.ndarray):
    """Linear (DLT) triangulation of N point pairs seen by cameras with projections P_a, P_b.

    p_a, p_b: (3, 4) or (N, 3, 4); uv_a, uv_b: (N, 2) undistorted pixels. Returns (N, 3) points
    and the (N,) ratio of the two smallest singular values (large = well conditioned).
    """
    uv_a = np.asarray(uv_a, float).reshape(-1, 2)
    uv_b = np.asarray(uv_b, float).reshape(-1, 2)
    n = len(uv_a)
    p_a = np.broadcast_to(p_a, (n, 3, 4))
    p_b = np.broadcast_to(p_b, (n, 3, 4))
    rows = np.stack([
        uv_a[:, :1] * p_a[:, 2] - p_a[:, 0],
        uv_a[:, 1:] * p_a[:, 2] - p_a[:, 1],
        uv_b[:, :1] * p_b[:, 2] - p_b[:, 0],
        uv_b[:, 1:] * p_b[:, 2] - p_b[:, 1],
    ], axis=1)
    # Normalise rows so the conditioning measure does not depend on pixel scale.
    rows = rows / np.linalg.norm(rows, axis=-1, keepdims=True).clip(1e-12)
    _, sv, vt = np.linalg.svd(rows)
    homog = vt[:, -1]
    with np.errstate(divide='ignore', invalid='ignore'):
        points = homog[:, :3] / homog[:, 3:]
        conditioning = sv[:, -2] / sv[:, -1].clip(1e-12)
    return points, conditioning


def epipolar_distance(fundamental: np.ndarray, uv_a: np.ndarray, uv_b: np.ndarray) -> np.ndarray:
    """Symmetric point-to-epipolar-line distance in pixels for all pairs: (Na, Nb)."""
    ha = np.concatenate([uv_a, np.ones((len(uv_a), 1))], axis=1)
    hb = np.concatenate([uv_b, np.ones((len(uv_b), 1))], axis=1)
    lines_b = ha @ fundamental.T          # epipolar lines of a's points in image b
    lines_a = hb @ fundamental            # epipolar lines of b's points in image a
    num = np.abs(lines_b @ hb.T)          # (Na, Nb) = |x_b^T F x_a|
    norm_b = np.linalg.norm(lines_b[:, :2], axis=1)[:, None].clip(1e-12)
    norm_a = np.linalg.norm(lines_a[:, :2], axis=1)[None, :].clip(1e-12)
    return 0.5 * (num / norm_b + num / norm_a)


def reprojection_error(projection: np.ndarray, points: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Pixel distance between points (N, 3) projected by (3, 4) and observed uv (N, 2)."""
    homog = np.concatenate([points, np.ones((len(points), 1))], axis=1) @ projection.T
    with np.errstate(divide='ignore', invalid='ignore'):
        proj = homog[:, :2] / homog[:, 2:]
    err = np.linalg.norm(proj - uv, axis=1)
    err[~(homog[:, 2] > 0)] = np.inf
    return err
