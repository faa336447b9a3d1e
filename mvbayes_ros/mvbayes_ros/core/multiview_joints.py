# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""One 3D point per person and joint: pairwise points merged by the peaks they share.

Pairwise triangulation gives a person's joint once per camera pair that sees it (up to ten
with five cameras), 5-20 cm apart where a pair is badly conditioned. Ward clustering at
eps_j = 5 cm leaves two to six of them per joint on Shelf, and greedy limb assembly then
splits the person into fragments, each completed by g with a wrong limb or none.

Here every pairwise point is projected into all views and takes, per view, the nearest
same-joint peak within the reprojection threshold: its peak signature. Points whose
signatures share a peak in two views or more are the same physical joint (two people's
joints cannot share detections in two views; a chance match between two people's peaks
along an epipolar line shares one). Each group is triangulated again from all its views
(the peak most of its points vote for per view, a multi-view DLT), views that do not
reproject within the threshold are dropped once, and the group is one point whose weight is
the sum of its pairwise weights.
"""
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components


def project_linear(projections: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Undistorted pixels (C, M, 2) of points (M, 3) in cameras (C, 3, 4); NaN behind."""
    homog = np.einsum('cij,mj->cmi', projections,
                      np.concatenate([points, np.ones((len(points), 1))], axis=1))
    with np.errstate(divide='ignore', invalid='ignore'):
        uv = homog[..., :2] / homog[..., 2:]
    uv[~(homog[..., 2] > 0)] = np.nan
    return uv


def peak_signatures(points: np.ndarray, generators: np.ndarray, peak_uv: np.ndarray,
                    peak_cam: np.ndarray, projections: np.ndarray, present: np.ndarray,
                    threshold_px: float) -> np.ndarray:
    """(M, C) index into the peaks of the nearest peak of each view within threshold, or -1.

    points (M, 3); generators (M, 2): the peaks that triangulated each point (they are its
    signature in their views whatever the distance); peak_uv (P, 2) undistorted pixels and
    peak_cam (P,) of the joint's peaks.
    """
    num_cams = len(projections)
    uv = project_linear(projections, points)                          # (C, M, 2)
    gap = np.linalg.norm(uv[:, :, None] - peak_uv[None, None], axis=-1)  # (C, M, P)
    gap = np.nan_to_num(gap, nan=np.inf)
    other_view = peak_cam[None, None, :] != np.arange(num_cams)[:, None, None]
    gap = np.where(other_view, np.inf, gap)
    nearest = gap.argmin(-1)                                          # (C, M)
    close = np.take_along_axis(gap, nearest[..., None], -1)[..., 0] < threshold_px
    signature = np.where(close & present[:, None], nearest, -1).T     # (M, C)
    rows = np.arange(len(points))
    for column in range(2):
        signature[rows, peak_cam[generators[:, column]]] = generators[:, column]
    return signature


def group_by_shared_peaks(signature: np.ndarray, min_shared: int = 2) -> np.ndarray:
    """Labels (M,) of the connected groups of points sharing >= min_shared views' peaks."""
    same = (signature[:, None] == signature[None]) & (signature[:, None] >= 0)
    linked = same.sum(-1) >= min_shared
    _, labels = connected_components(csr_matrix(linked), directed=False)
    return labels


def triangulate_views(projections: np.ndarray, uv: np.ndarray, used: np.ndarray) -> np.ndarray:
    """Multi-view DLT of G points: uv (G, C, 2) undistorted pixels, used (G, C) -> (G, 3).

    Views not used contribute zero rows, which leave the null space alone, so all groups are
    one batched SVD.
    """
    rows = np.stack([uv[..., :1] * projections[None, :, 2] - projections[None, :, 0],
                     uv[..., 1:] * projections[None, :, 2] - projections[None, :, 1]],
                    axis=2)                                           # (G, C, 2, 4)
    rows = rows / np.linalg.norm(rows, axis=-1, keepdims=True).clip(1e-12)
    rows = np.where(used[..., None, None], np.nan_to_num(rows), 0.0)
    _, _, vt = np.linalg.svd(rows.reshape(len(uv), -1, 4))
    homog = vt[:, -1]
    with np.errstate(divide='ignore', invalid='ignore'):
        return homog[:, :3] / homog[:, 3:]


def consolidate_joint(points: np.ndarray, generators: np.ndarray, peak_uv: np.ndarray,
                      peak_cam: np.ndarray, projections: np.ndarray, present: np.ndarray,
                      threshold_px: float, drop_dominated: bool = False) -> np.ndarray:
    """Merge one joint's pairwise points (M, 4: xyz, weight) -> (K, 4), K <= M.

    generators (M, 2): the indices (into peak_uv / peak_cam) of the two peaks of each point.
    `drop_dominated`: drop the two-view points that use a peak of a point seen by more
    views (`dominated_groups`).
    """
    if len(points) <= 1:
        return points
    num_cams = len(projections)
    signature = peak_signatures(points[:, :3], generators, peak_uv, peak_cam, projections,
                                present, threshold_px)
    labels = group_by_shared_peaks(signature)
    groups = labels.max() + 1
    weight = np.bincount(labels, points[:, 3], minlength=groups)
    # Per group and view, the peak the group's points vote for most (weighted).
    num_peaks = len(peak_uv)
    votes = np.zeros((groups, num_cams, num_peaks + 1))
    cams = np.broadcast_to(np.arange(num_cams), signature.shape)
    np.add.at(votes, (np.broadcast_to(labels[:, None], signature.shape), cams,
                      np.where(signature >= 0, signature, num_peaks)),
              np.broadcast_to(points[:, 3:], signature.shape))
    votes[..., num_peaks] = 0.0
    chosen = votes.argmax(-1)                                         # (G, C)
    used = votes.max(-1) > 0
    uv = peak_uv[np.minimum(chosen, num_peaks - 1)]                   # (G, C, 2)
    xyz = triangulate_views(projections, uv, used)
    # One pass of outlier views: a vote can pick a peak that a bad pair dragged in.
    reprojected = project_linear(projections, xyz).transpose(1, 0, 2)   # (G, C, 2)
    fits = np.linalg.norm(reprojected - uv, axis=-1) < threshold_px
    kept = used & fits
    again = (kept.sum(1) >= 2) & (kept != used).any(1)
    if again.any():
        xyz[again] = triangulate_views(projections, uv[again], kept[again])
    # A group whose points did not agree on two views keeps its heaviest pairwise point.
    single = (used.sum(1) < 2) | ~np.isfinite(xyz).all(1)
    if single.any():
        for group in np.flatnonzero(single):
            members = np.flatnonzero(labels == group)
            xyz[group] = points[members[np.argmax(points[members, 3])], :3]
    result = np.hstack([xyz, weight[:, None]])
    if drop_dominated:
        result = result[~dominated_groups(chosen, kept | (used & single[:, None]))]
    return result


def dominated_groups(chosen: np.ndarray, kept: np.ndarray) -> np.ndarray:
    """(G,) bool: groups of two views that share a view's peak with a group of more views.

    chosen (G, C): each group's peak per view; kept (G, C): the views it is triangulated
    from. A detection is one person's joint: a two-view point that borrows a peak of a joint
    three or more views agree on is a chance match along an epipolar line (or the same
    joint, placed wrong by a stray peak in its other view); either way it is no second
    joint. Points of more views are never dropped: two people's joints that meet in one view
    (one peak for both) are each seen by their other views.
    """
    views = kept.sum(1)
    cams = np.broadcast_to(np.arange(kept.shape[1]), kept.shape)
    key = np.where(kept, cams * (chosen.max() + 1) + chosen, -1)
    most = np.zeros(key.max() + 2, int)
    np.maximum.at(most, key[kept] + 1, np.broadcast_to(views[:, None], kept.shape)[kept])
    best_sharing = np.where(kept, most[key + 1], 0).max(1)
    return (views == 2) & (best_sharing >= 3)
