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
"""
import numpy as np
import torch

from .skeleton import LIMB_LENGTH_RANGE, LIMBS, NUM_JOINTS

# The skeleton as a tree rooted at the neck: every joint's parent and the limb to it.
PARENT = [-1] * NUM_JOINTS
PARENT_LIMB = [-1] * NUM_JOINTS
for _limb, (_parent, _child) in enumerate(LIMBS):
    if PARENT[_child] < 0 and _child != _parent:
        PARENT[_child], PARENT_LIMB[_child] = _parent, _limb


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
        owner = cost.argmin(0)                                        # (K,) nearest track
        cost[owner[None, :] != np.arange(t)[:, None]] = np.inf        # others' points
        best = cost.argmin(1)                                         # (T,)
        ok = np.isfinite(cost[np.arange(t), best])
        targets[ok, joint] = points[best[ok], :3]
        found[ok, joint] = True
    return targets, found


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
