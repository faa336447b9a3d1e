# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Detection-driven joint proposals: put some samples' joints where the detections are.

The filter's refinement is a local random search (a few centimetres). A joint it loses (a
swing foot left behind, a wrist that hopped onto a neighbour, a limb that drifted during
occlusion) stays lost, although two cameras may see it again a frame later: nothing in the
prediction or the search reaches that far. A mixture proposal fixes this, as data-driven
proposals do in particle filters: the same-joint peaks of the full maps are triangulated per
camera pair and clustered exactly as for initialisation, every 3D point goes to the track
whose joint is nearest (within a gate), and a fraction of that track's samples take the
point (plus refinement noise) for that joint. The weights decide: the output's per-joint
weights and the next frame's resampling keep those samples only where all views support
them better than the filter's own.

Where fewer than three views see a joint nothing triangulates, and in a one-view spell the
whole body drifts off the one view's peaks, beyond the search's reach. Rays do the same job
there: a peak's line of sight goes to the track whose joint is nearest to it, and the
proposal is the point on the ray closest to that joint (the depth stays the filter's; the
track's own limb lengths in refinement settle it).
"""
import numpy as np
import torch

from .initialisation import frame_peaks
from .scoring import seen_twice
from .skeleton import LIMB_LENGTH_RANGE, LIMBS, NUM_JOINTS

# The skeleton as a tree rooted at the neck: every joint's parent and the limb to it.
PARENT = [-1] * NUM_JOINTS
PARENT_LIMB = [-1] * NUM_JOINTS
for _limb, (_parent, _child) in enumerate(LIMBS):
    if PARENT[_child] < 0 and _child != _parent:
        PARENT[_child], PARENT_LIMB[_child] = _parent, _limb


def propose_joints(obs, samples: torch.Tensor, tracks, config, initialiser, rig,
                   generator: torch.Generator, limb_bounds: np.ndarray = None) -> torch.Tensor:
    """Give a fraction of every track's samples the detected joints near it.

    samples (T*N, J, 3), consecutive chunks of N per track. Only joints that two views do
    not see at the filter's position get proposals: a joint the views support needs none,
    and a rival point can only pull it off. The detections are the full maps' peaks,
    triangulated per camera pair and clustered as for initialisation (`initialiser`); a
    point counts the pairs that triangulated it and needs `proposal_min_pairs`. A joint no
    point proposes may take a point on a peak's line of sight (`ray_proposal_radius`).
    `limb_bounds` (T, L, 2): the tracks' limb lengths for the parent reach (None: ranges).
    """
    cfg = config
    n, t = cfg.num_samples, len(tracks)
    chosen_count = int(round(cfg.proposal_fraction * n))
    if chosen_count == 0:
        return samples
    by_track = samples.reshape(t, n, NUM_JOINTS, 3)
    centres = by_track.mean(1)
    wanted = ~seen_twice(obs, centres, cfg.seen_confidence).cpu().numpy()   # (T, J)
    if not wanted.any():
        return samples
    present = int(obs.present.sum())
    min_pairs = min(cfg.proposal_min_pairs, present * (present - 1) // 2)
    peaks = frame_peaks(obs, obs.conf, cfg.peak_threshold, cfg.max_peaks_per_map)
    # Only the joint types some track wants: most frames need a few, or none.
    keep = np.isin(peaks[:, 1].astype(int), np.flatnonzero(wanted.any(0)))
    peaks = peaks[keep]
    points = []
    for triangulated, _ in initialiser.frame_pair_points(obs, keep)[1]:
        counted = np.hstack([triangulated[:, :3], np.ones((len(triangulated), 1))])
        clusters = initialiser.cluster(counted)      # weight column: pair count
        points.append(clusters[clusters[:, 3] >= min_pairs])
    centres = centres.cpu().numpy()
    targets, found = assign_points(centres, points, cfg.proposal_radius)
    found &= wanted
    if cfg.ray_proposal_radius > 0 and (wanted & ~found).any():
        peaks = peaks[obs.present[peaks[:, 0].astype(int)]]
        origins, directions = peak_rays(rig, peaks)
        # A view's rays serve only the tracks that view sees: where no view sees a joint,
        # one view's foreign or false peak would outweigh the filter's samples.
        views = np.stack([tr.seeing_views if tr.seeing_views is not None
                          else np.zeros(len(rig), bool) for tr in tracks])
        on_ray, by_ray = assign_rays(centres, peaks[:, 1].astype(int), origins, directions,
                                     cfg.ray_proposal_radius,
                                     views[:, peaks[:, 0].astype(int)], limb_bounds)
        by_ray &= wanted & ~found
        targets[by_ray] = on_ray[by_ray]
        found |= by_ray
    if not found.any():
        return samples
    device = samples.device
    chosen = torch.randperm(n, generator=generator, device=device)[:chosen_count]
    noise = cfg.joint_std * torch.randn((chosen_count, NUM_JOINTS, 3), generator=generator,
                                        device=device)
    proposed = insert_proposals(by_track, torch.as_tensor(targets, device=device),
                                torch.as_tensor(found, device=device), chosen, noise)
    return proposed.reshape(t * n, NUM_JOINTS, 3)


def assign_points(centres: np.ndarray, points_per_joint, radius: float):
    """Pick at most one detected 3D point per track and joint.

    centres (T, J, 3): every track's current joint positions; points_per_joint: J arrays
    (K_j, >= 3) of triangulated points. A point may go to a track whose same joint is closer
    than `radius`, or whose parent joint it is a limb's length from: a leg that swung off in
    an occlusion moves on as a rigid chain (every limb a plausible length) far from the
    detections, beyond any local search. Each point goes to the track whose same joint is
    nearest among those, and a track keeps its nearest point. Returns (T, J, 3) targets and
    a (T, J) mask of the joints that got one.
    """
    t, j, _ = centres.shape
    targets = np.zeros((t, j, 3), np.float32)
    found = np.zeros((t, j), bool)
    if t == 0:
        return targets, found
    for joint, points in enumerate(points_per_joint):
        if len(points) == 0:
            continue
        cost = np.linalg.norm(centres[:, None, joint] - points[None, :, :3], axis=-1)  # (T, K)
        admissible = cost < radius
        parent = PARENT[joint]
        if parent >= 0:
            low, high = LIMB_LENGTH_RANGE[PARENT_LIMB[joint]]
            reach = np.linalg.norm(centres[:, None, parent] - points[None, :, :3], axis=-1)
            admissible |= (reach >= low) & (reach <= high)
        cost[~admissible] = np.inf
        best, ok = nearest_owned(cost)
        targets[ok, joint] = points[best[ok], :3]
        found[ok, joint] = True
    return targets, found


def nearest_owned(cost: np.ndarray, allowed: np.ndarray = None):
    """Pick each track's nearest candidate among those it owns: cost (T, K), inf = barred.

    A candidate belongs to the track it is nearest to (ownership counts every admissible
    track, also those `allowed` (T, K) bars from taking it). Returns the best candidate
    index per track (T,) and whether it has one (T,) bool.
    """
    t = cost.shape[0]
    owner = cost.argmin(0)                                            # (K,) nearest track
    cost = np.where(owner[None, :] != np.arange(t)[:, None], np.inf, cost)  # others' points
    if allowed is not None:
        cost = np.where(allowed, cost, np.inf)
    best = cost.argmin(1)                                             # (T,)
    return best, np.isfinite(cost[np.arange(t), best])


def insert_proposals(samples: torch.Tensor, targets: torch.Tensor, found: torch.Tensor,
                     chosen: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
    """Return samples (T, N, J, 3) whose `chosen` sample rows take the targets plus noise.

    targets (T, J, 3), found (T, J) bool, chosen (Q,) sample indices shared by every track,
    noise (Q, J, 3) in metres. Joints without a target keep the filter's positions.
    """
    out = samples.clone()
    proposal = targets[:, None] + noise[None]                           # (T, Q, J, 3)
    keep = out[:, chosen]
    out[:, chosen] = torch.where(found[:, None, :, None], proposal, keep)
    return out


def peak_rays(rig, peaks: np.ndarray):
    """Lines of sight of peaks (K, >= 4) [camera, joint, u, v, ...] -> origins, directions.

    Both (K, 3), in world coordinates; directions have unit length. Lens distortion is
    removed first.
    """
    origins = np.zeros((len(peaks), 3))
    directions = np.zeros((len(peaks), 3))
    cameras = peaks[:, 0].astype(int)
    for c in np.unique(cameras):
        rows = cameras == c
        cam = rig.cameras[c]
        uv = rig.undistort_pixels(int(c), peaks[rows, 2:4])
        rays = np.hstack([uv, np.ones((len(uv), 1))]) @ np.linalg.inv(cam.K).T @ cam.R
        directions[rows] = rays / np.linalg.norm(rays, axis=1, keepdims=True)
        origins[rows] = cam.center
    return origins, directions


def assign_rays(centres: np.ndarray, joints: np.ndarray, origins: np.ndarray,
                directions: np.ndarray, radius: float, allowed: np.ndarray = None,
                limb_bounds: np.ndarray = None):
    """Pick at most one line-of-sight point per track and joint.

    centres (T, J, 3): the tracks' joints; joints (K,) the joint type of each ray, origins
    and directions (K, 3) the rays. A ray may go to a track whose same joint is nearer to it
    than `radius` (target: the ray's point nearest the joint), or whose parent joint it
    passes within a limb's length of (target: the ray's point at that length from the
    parent, the one nearer the joint; a leg that swung off moves as a rigid chain). Each ray
    goes to the admissible track whose joint is nearest, and a track takes its nearest ray.
    `allowed` (T, K) bool: rays a track may take (all by default; ownership is decided among
    all tracks); `limb_bounds` (T, L, 2): each track's limb lengths (default: the ranges).
    Returns (T, J, 3) targets and a (T, J) found mask.
    """
    t, j, _ = centres.shape
    targets = np.zeros((t, j, 3), np.float32)
    found = np.zeros((t, j), bool)
    if t == 0 or len(joints) == 0:
        return targets, found
    if limb_bounds is None:
        limb_bounds = np.broadcast_to(np.array(LIMB_LENGTH_RANGE), (t, len(LIMBS), 2))
    for joint in np.unique(joints):
        rows = np.flatnonzero(joints == joint)
        o, d = origins[None, rows], directions[None, rows]                  # (1, K, 3)
        closest = _closest_on_ray(centres[:, None, joint], o, d)             # (T, K, 3)
        cost = np.linalg.norm(centres[:, None, joint] - closest, axis=-1)    # (T, K)
        target = closest
        admissible = cost < radius
        parent = PARENT[joint]
        if parent >= 0:
            low, high = limb_bounds[:, PARENT_LIMB[joint]].T                  # (T,) each
            length = 0.5 * (low + high)[:, None]                             # (T, 1)
            anchor = centres[:, None, parent]                                # (T, 1, 3)
            foot = _closest_on_ray(anchor, o, d)                             # (T, K, 3)
            gap = np.linalg.norm(anchor - foot, axis=-1)                     # (T, K)
            reach = (gap <= high[:, None]) & ~admissible
            # The points at `length` from the parent along the ray, the nearer to the joint.
            half = np.sqrt(np.maximum(length ** 2 - gap ** 2, 0.0))[..., None]
            ahead, behind = foot + half * d, foot - half * d
            pick = np.linalg.norm(ahead - centres[:, None, joint], axis=-1) <= \
                np.linalg.norm(behind - centres[:, None, joint], axis=-1)
            on_sphere = np.where(pick[..., None], ahead, behind)
            target = np.where(reach[..., None], on_sphere, closest)
            cost = np.where(reach, np.linalg.norm(on_sphere - centres[:, None, joint], axis=-1),
                            cost)
            admissible |= reach
        cost[~admissible] = np.inf
        best, ok = nearest_owned(cost, None if allowed is None else allowed[:, rows])
        targets[ok, joint] = target[np.flatnonzero(ok), best[ok]]
        found[ok, joint] = True
    return targets, found


def _closest_on_ray(points, origins, directions):
    """Points (T, 1, 3) -> their nearest points (T, K, 3) on rays (1, K, 3), in front only."""
    along = np.maximum(((points - origins) * directions).sum(-1), 0.0)
    return origins + along[..., None] * directions
