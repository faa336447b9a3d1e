# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A joint one view sees: refinement moves along that view's line of sight cost more.

Refinement (Sec. 3.2) scores a joint's candidate moves by its sample's camera pair. Where one
view sees the joint (the other views' maps are empty there: a spell, an occlusion), every
candidate on that view's line of sight scores the same, and the search random-walks in depth;
the isotropic move prior (`refine_prior_std`) slows the walk as much sideways, where the view
does say where the joint is. On miscalibrated_three (tune seed 0, 100 frames), the joints one
view saw and the tracker had more than 10 cm off were off along that view's line of sight
(median 10-15 cm) and hardly sideways (median 1.5-4 cm; docs/tracker.md, "A tighter prior
along the line of sight").

So for such joints the component of a move along the line of sight gets its own, tighter
Gaussian prior (`refine_depth_prior_std`): depth changes where a limb-length prior or the
motion asks for it, not by chance.
"""
import torch

from .observation import FrameObservation
from .skeleton import NUM_JOINTS


def camera_centres(obs: FrameObservation) -> torch.Tensor:
    """(C, 3) optical centres in world coordinates: -R^T t."""
    rig = obs.rig
    return -torch.einsum('cij,ci->cj', rig.R, rig.t)


def one_view_axes(obs: FrameObservation, samples: torch.Tensor, num_tracks: int,
                  num_samples: int, seen_confidence: float) -> torch.Tensor:
    """(T, J, 3) unit lines of sight of the joints exactly one present view sees, else 0.

    samples (T*N, J, 3), N per track; a view sees a joint of the mean of its samples where
    its confidence there is at least `seen_confidence`.
    """
    centres = samples.reshape(num_tracks, num_samples, NUM_JOINTS, 3).mean(1)   # (T, J, 3)
    conf = obs.points_joint_confidence(centres) * obs.present_t[:, None, None]  # (C, T, J)
    seeing = (conf >= seen_confidence).sum(0)                                  # (T, J)
    view = conf.argmax(0)                                                      # (T, J)
    sight = centres - camera_centres(obs)[view]
    sight = sight / sight.norm(dim=-1, keepdim=True).clamp(min=1e-6)
    return torch.where((seeing == 1)[..., None], sight, torch.zeros_like(sight))


def depth_log_prior(offsets: torch.Tensor, axes: torch.Tensor, depth_std: float,
                    move_std: float) -> torch.Tensor:
    """(J, M) log prior that replaces the move prior's share along `axes` by `depth_std`.

    offsets (M, J, 3): refinement's candidate moves; axes (J, 3): one track's unit lines of
    sight (0 where the joint is not seen by exactly one view: no change). The move prior
    (std `move_std`, 0: none) already charges the along-sight part of a move; this adds the
    difference, so that along the line of sight the prior is `depth_std`.
    """
    along = (offsets * axes[None]).sum(-1).T                      # (J, M)
    tighter = 1.0 / depth_std ** 2 - (1.0 / move_std ** 2 if move_std > 0 else 0.0)
    return -0.5 * along.square() * tighter
