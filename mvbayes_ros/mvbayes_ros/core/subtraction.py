# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Analytic confidence subtraction: mask the cells around tracked people's projected samples.

The non-learned fallback of the paper's subtraction network (Sec. 3.3): every field cell within
`radius_px` (a square window) of at least one projected sample joint is zeroed in that joint's
map. Masks of several people are a union, so all tracked people are removed in one call.
"""
import math

import numpy as np
import torch


class AnalyticSubtractor:
    """Masks (camera, joint) maps around the projected joints of all samples.

    The initialisation only needs the peaks of the subtracted maps, so the tracker asks for
    `suppress_peaks` instead: the peaks of the original maps that lie outside the window around
    each person's median projected sample joint. That skips the spurious maxima a mask edge
    cuts into a peak's slope, keeps the peaks of people next to an uncertain track, and costs a
    distance test per peak instead of a pass over every map.
    """

    def __init__(self, radius_px: float = 12.0):
        if radius_px <= 0:
            raise ValueError('subtraction radius must be positive')
        self.radius_px = radius_px

    def subtract(self, conf, joints_uv, stride):
        return self.subtract_many(conf, [joints_uv], stride)

    def subtract_many(self, conf, joints_uv_list, stride):
        """Remove several people at once: the union of their masks."""
        c, j, h, w = conf.shape
        # One window radius in cells for all cameras, from the finest stride: cameras with a
        # coarser stride get a slightly larger mask rather than a smaller one.
        radius = int(math.ceil(self.radius_px / float(stride.min())))
        ph, pw = h + 2 * radius, w + 2 * radius     # cells addressed in a padded grid
        cells = []
        for joints_uv in joints_uv_list:
            grid = torch.round(joints_uv / stride.reshape(c, 1, 1, 1))
            col, row = grid[..., 0], grid[..., 1]
            inside = torch.isfinite(col) & torch.isfinite(row) & (col >= -radius) & \
                (col < w + radius) & (row >= -radius) & (row < h + radius)
            cam = torch.arange(c, device=conf.device)[:, None, None].expand_as(col)
            joint = torch.arange(j, device=conf.device)[None, None, :].expand_as(col)
            plane = cam * j + joint
            flat = (plane[inside] * ph + row[inside].long() + radius) * pw + \
                col[inside].long() + radius
            cells.append(flat)
        flat = torch.unique(torch.cat(cells))                         # distinct occupied cells
        cells = torch.stack([flat // (ph * pw), (flat // pw) % ph - radius, flat % pw - radius], 1)
        # Stamp the window around each distinct occupied cell (sparse: far fewer writes than a
        # dense dilation of every plane).
        window = torch.arange(-radius, radius + 1, device=conf.device)
        rows = (cells[:, 1, None, None] + window[None, :, None]).expand(-1, -1, len(window))
        cols = (cells[:, 2, None, None] + window[None, None, :]).expand(-1, len(window), -1)
        planes = cells[:, 0, None, None].expand_as(rows)
        ok = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
        mask = torch.ones(c * j * h * w, device=conf.device, dtype=conf.dtype)
        mask[(planes[ok] * h + rows[ok]) * w + cols[ok]] = 0.0
        return conf * mask.reshape(c, j, h, w)

    def suppress_peaks(self, peaks, joints_uv_list, stride):
        """Keep the peak rows [camera, joint, u, v, score] outside every person's mask."""
        return peaks[~self.explained_peaks(peaks, joints_uv_list, stride)]

    def explained_peaks(self, peaks, joints_uv_list, stride) -> np.ndarray:
        """Mask of the peak rows that lie inside some person's window."""
        if len(peaks) == 0 or not joints_uv_list:
            return np.zeros(len(peaks), bool)
        cam = torch.as_tensor(peaks[:, 0]).long()
        joint = torch.as_tensor(peaks[:, 1]).long()
        uv = torch.as_tensor(peaks[:, 2:4], dtype=torch.float32)
        # Square window, as in the map version: cell distance per axis within the radius.
        radius_cells = math.ceil(self.radius_px / float(stride.min()))
        keep = torch.ones(len(peaks), dtype=torch.bool)
        peak_cells = torch.round(uv / stride.cpu()[cam][:, None])
        for joints_uv in joints_uv_list:
            # The median of the projected samples: an uncertain (spread-out) track must not
            # hide the peaks of everyone around it, only the ones where it is.
            centre = nan_lower_median(joints_uv, 1)                    # (C, J, 2)
            cells = torch.round(centre[cam, joint] / stride.cpu()[cam][:, None])
            inside = ((cells - peak_cells).abs() <= radius_cells).all(-1)  # NaN -> False
            keep &= ~inside
        return ~keep.numpy()


def nan_lower_median(values: torch.Tensor, dim: int) -> torch.Tensor:
    """`values.nanmedian(dim).values` on the CPU, by numpy's partition (5x faster).

    The lower median of the non-NaN values (NaN where all are NaN), as torch defines it;
    a selection, so the same numbers.
    """
    array = np.moveaxis(values.detach().cpu().numpy(), dim, -1)
    count = array.shape[-1]
    missing = np.isnan(array)
    if not missing.any():
        middle = (count - 1) // 2
        return torch.from_numpy(np.partition(array, middle, axis=-1)[..., middle])
    valid = count - missing.sum(-1)
    ordered = np.sort(array, axis=-1)       # NaN last
    middle = np.maximum((valid - 1) // 2, 0)
    median = np.take_along_axis(ordered, middle[..., None], -1)[..., 0]
    median[valid == 0] = np.nan
    return torch.from_numpy(median)
