# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Which camera pairs can say anything about a track: the edge of coverage.

Eq. 6 gives every camera pair an equal share of a track's samples. A camera whose image the
person has left (walking along the border of the covered floor) has nothing to say about it:
its maps are empty there whatever the pose. The pairs with such a camera then weight and refine
their samples by one view or none, so their depth along the other view's line of sight
follows the forecast, and with two cameras out of four, five sixths of the samples are held by
at most one view. The per-joint output weights (confidence + eps, eps = 0.1) are too soft to
outvote them: where a walker turned along the border, the forecast's overshoot carried the
estimate outward (docs/tracker.md, "The edge of coverage").

Here a camera covers a track when enough of the track's forecast joints project inside its
image, away from the border; a track that two present cameras cover shares its samples among
the pairs of covering cameras only. Out of the image is no information, not evidence of
absence.
"""
import torch

from .observation import FrameObservation


def covering_groups(obs: FrameObservation, samples: torch.Tensor, num_tracks: int,
                    num_samples: int, margin_px: float, min_fraction: float) -> torch.Tensor:
    """(T, G) bool: the camera groups (obs.groups) whose cameras both cover each track.

    A present camera covers a track when at least `min_fraction` of the joints of the mean
    of its samples (T*N, J, 3) project in front of it and inside its image, `margin_px` from
    the border. A track with no covered group (fewer than two covering cameras) keeps every
    group, as in Eq. 6.
    """
    centres = samples.reshape(num_tracks, num_samples, *samples.shape[1:]).mean(1)
    uv, depth = obs.project(centres)                             # (C, T, J, 2), (C, T, J)
    size = obs.rig.image_sizes[:, None, None, :]
    with torch.no_grad():
        inside = (uv >= margin_px) & (uv <= size - 1.0 - margin_px)   # NaN: False
        inside = inside.all(-1) & (depth > 0.1)
    covers = (inside.float().mean(-1) >= min_fraction) & obs.present_t[:, None]    # (C, T)
    usable = covers[obs.groups[:, 0]] & covers[obs.groups[:, 1]]          # (G, T)
    usable[:, ~usable.any(0)] = True
    return usable.T


def shares(usable: torch.Tensor, num_samples: int) -> torch.Tensor:
    """(T, G) sample counts: each track's N split evenly over its usable groups, 0 elsewhere."""
    usable = usable.long()
    per_track = usable.sum(1, keepdim=True)
    base, extra = num_samples // per_track, num_samples % per_track
    rank = usable.cumsum(1) - 1
    return usable * (base + (rank < extra).long())
