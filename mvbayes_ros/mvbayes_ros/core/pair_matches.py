# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Same-joint peak matches of every camera pair, triangulated: once per frame, for every user.

Proposals (on the peaks of the joints tracks want) and initialisation (on the peaks no track
explains) both triangulate subsets of the frame's peaks. A match depends only on its two
peaks (epipolar distance, DLT, reprojection and world-bound checks), so the matches of all
the frame's peaks, computed once, give those of any subset by keeping the matches whose two
peaks are in it. All pairs go through one set of array operations (no Python loop over
camera pairs or joints); the matches stay in the order of the per-pair computation (camera
pair (a, b) with a < b, then row-major over their peaks), so the per-joint point lists and
their caps are the ones a per-pair loop over the subset gives.
"""
from dataclasses import dataclass

import numpy as np

from .caps import strongest_rows
from .skeleton import NUM_JOINTS
from .triangulation import triangulate_dlt


@dataclass
class PairMatches:
    """The triangulated matches of a set of peak rows [camera, joint, u, v, score]."""

    undistorted: np.ndarray   # (P, 2) undistorted pixels of the peaks
    first: np.ndarray         # (M,) peak row in the pair's first camera
    second: np.ndarray        # (M,) peak row in the pair's second camera
    joint: np.ndarray         # (M,) joint type
    xyz: np.ndarray           # (M, 3) triangulated point
    weight: np.ndarray        # (M,) product of the two peaks' scores

    def per_joint(self, keep: np.ndarray = None, max_points: int = 0):
        """Undistorted kept peaks, and per joint (points (K, 4), generators (K, 2)).

        `keep` (P,) bool: the peak rows to use (None: all); generators index the kept rows.
        At most `max_points` points per joint (the heaviest; 0: all).
        """
        used = np.ones(len(self.first), bool) if keep is None else \
            keep[self.first] & keep[self.second]
        undistorted = self.undistorted if keep is None else self.undistorted[keep]
        renumber = None if keep is None else np.cumsum(keep) - 1
        result = []
        for jt in range(NUM_JOINTS):
            rows = np.flatnonzero(used & (self.joint == jt))
            if len(rows) == 0:
                result.append((np.zeros((0, 4)), np.zeros((0, 2), int)))
                continue
            points = np.hstack([self.xyz[rows], self.weight[rows, None]])
            generators = np.stack([self.first[rows], self.second[rows]], 1)
            if renumber is not None:
                generators = renumber[generators]
            kept = strongest_rows(points[:, 3], max_points)
            result.append((points[kept], generators[kept]))
        return undistorted, result


def match_peaks(peaks: np.ndarray, present: np.ndarray, rig, fundamentals: np.ndarray,
                config) -> PairMatches:
    """Triangulate the same-joint peaks of every present camera pair near each other's lines.

    fundamentals (C, C, 3, 3): F of pair (a, b), a < b (x_b^T F x_a = 0); config: the
    epipolar and reprojection thresholds (px) and world_bounds of a TrackerConfig.
    """
    cams = peaks[:, 0].astype(int)
    joints = peaks[:, 1].astype(int)
    undistorted = peaks[:, 2:4].copy()      # the peaks' dtype, as the per-pair code had it
    for c in np.unique(cams):
        rows = cams == c
        undistorted[rows] = rig.undistort_pixels(c, peaks[rows, 2:4])
    seen = np.asarray(present, bool)[cams]
    first, second = np.nonzero((cams[:, None] < cams[None, :]) & seen[:, None] & seen[None, :] &
                               (joints[:, None] == joints[None, :]))
    order = np.lexsort((second, first, cams[second], cams[first]))   # pair, then row-major
    first, second = first[order], second[order]
    ha = np.hstack([undistorted[first], np.ones((len(first), 1))])
    hb = np.hstack([undistorted[second], np.ones((len(second), 1))])
    fundamental = fundamentals[cams[first], cams[second]]              # (M, 3, 3)
    lines_b = np.einsum('mlk,mk->ml', fundamental, ha)    # a's epipolar lines in image b
    lines_a = np.einsum('mkl,mk->ml', fundamental, hb)    # b's epipolar lines in image a
    num = np.abs((lines_b * hb).sum(1))
    dist = 0.5 * (num / np.linalg.norm(lines_b[:, :2], axis=1).clip(1e-12) +
                  num / np.linalg.norm(lines_a[:, :2], axis=1).clip(1e-12))
    close = dist < config.epipolar_threshold_px
    first, second = first[close], second[close]
    if len(first) == 0:
        return PairMatches(undistorted, first, second, joints[first], np.zeros((0, 3)),
                           np.zeros(0))
    projections = rig.projection_matrices
    p_a, p_b = projections[cams[first]], projections[cams[second]]
    xyz, _ = triangulate_dlt(p_a, p_b, undistorted[first], undistorted[second])
    err = np.maximum(_reprojection_error(p_a, xyz, undistorted[first]),
                     _reprojection_error(p_b, xyz, undistorted[second]))
    ok = np.isfinite(xyz).all(1) & (err < config.reprojection_threshold_px)
    if config.world_bounds is not None:
        lo, hi = np.asarray(config.world_bounds[:3]), np.asarray(config.world_bounds[3:])
        ok &= np.all((xyz >= lo) & (xyz <= hi), axis=1)
    first, second = first[ok], second[ok]
    return PairMatches(undistorted, first, second, joints[first], xyz[ok],
                       peaks[first, 4] * peaks[second, 4])


def _reprojection_error(projection: np.ndarray, points: np.ndarray, uv: np.ndarray):
    """Pixel distance of points (M, 3) projected by their own (M, 3, 4) from uv (M, 2)."""
    homog = np.einsum('mij,mj->mi', projection[:, :, :3], points) + projection[:, :, 3]
    with np.errstate(divide='ignore', invalid='ignore'):
        err = np.linalg.norm(homog[:, :2] / homog[:, 2:] - uv, axis=1)
    err[~(homog[:, 2] > 0)] = np.inf
    return err
