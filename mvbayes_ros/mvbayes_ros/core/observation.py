# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The observation model p(o_t | z_t): Eq. 6-8 of the paper, batched in torch.

One `FrameObservation` holds a frame's part fields on the tracker's device and answers every
lookup the filter needs: confidences of projected joints (bilinear, zero outside the image),
PAF line integrals of projected limbs (Eq. 8), and the per-camera-group log scores of Eq. 7.
All lookups go through `grid_sample` over (camera x joint) planes, so the cost is one kernel
call per query whatever the number of samples, people or cameras.
"""
import itertools
import math

import numpy as np
import torch
import torch.nn.functional as F

from .cameras import CameraRig, distort
from .fields import FrameFields
from .skeleton import LIMBS

_LIMB_FROM = torch.tensor([a for a, _ in LIMBS])
_LIMB_TO = torch.tensor([b for _, b in LIMBS])
_OUTSIDE = -1e4  # grid coordinate far outside [-1, 1]: samples as zero with padding 'zeros'


class TorchRig:
    """Camera projection in torch (with OpenCV distortion), for a subset of cameras."""

    def __init__(self, rig: CameraRig, device, dtype=torch.float32):
        def as_tensor(x):
            return torch.as_tensor(np.asarray(x), dtype=dtype, device=device)
        self.R = as_tensor(rig.R)
        self.t = as_tensor(rig.t)
        self.K = as_tensor(rig.K)
        self.dist = as_tensor(rig.dist)
        self.has_distortion = bool(np.any(rig.dist != 0))
        self.image_sizes = as_tensor(rig.image_sizes)

    def project(self, points: torch.Tensor, cameras=None):
        """Project (..., 3) world points to cameras -> uv (C, ..., 2) pixels, depth (C, ...).

        `cameras` selects a subset (index tensor); points behind a camera get NaN pixels.
        """
        R, t, K, dist = self.R, self.t, self.K, self.dist
        if cameras is not None:
            R, t, K, dist = R[cameras], t[cameras], K[cameras], dist[cameras]
        shape = points.shape[:-1]
        flat = points.reshape(-1, 3)
        cam = torch.matmul(flat[None], R.transpose(1, 2)) + t[:, None, :]  # (C, n, 3)
        depth = cam[..., 2]
        xy = cam[..., :2] / depth.clamp(min=1e-6)[..., None]
        if self.has_distortion:
            xy = distort(xy, dist, torch.stack)
        uv = torch.matmul(xy, K[:, :2, :2].transpose(1, 2)) + K[:, None, :2, 2]
        uv = torch.where((depth > 1e-6)[..., None], uv, torch.full_like(uv, float('nan')))
        c = uv.shape[0]
        return uv.reshape((c,) + shape + (2,)), depth.reshape((c,) + shape)


def camera_groups(present: np.ndarray):
    """Camera pairs among the present cameras (Eq. 6-7); singletons when fewer than two."""
    cams = np.flatnonzero(present)
    if len(cams) >= 2:
        return np.array(list(itertools.combinations(cams, 2)), dtype=np.int64)
    return np.stack([cams, cams], axis=1).astype(np.int64)


class FrameObservation:
    """A frame's part fields on the device, with the lookups of Eq. 6-8."""

    def __init__(self, frame: FrameFields, rig: TorchRig, device, paf_samples: int = 10,
                 eps: float = 0.1):
        if frame.num_cameras != rig.R.shape[0]:
            raise ValueError(f'frame has {frame.num_cameras} cameras, rig has {rig.R.shape[0]}')
        self.device = device
        self.rig = rig
        self.eps = eps
        self.present = np.asarray(frame.present, bool)
        self.present_t = torch.as_tensor(self.present, device=device)
        self.conf = torch.as_tensor(frame.conf, dtype=torch.float32, device=device)
        self.paf = torch.as_tensor(frame.paf, dtype=torch.float32, device=device)
        self.num_cameras, self.num_joints, self.height, self.width = self.conf.shape
        self.num_limbs = self.paf.shape[1]
        self.stride = torch.as_tensor(frame.stride, dtype=torch.float32, device=device)
        self.groups = torch.as_tensor(camera_groups(self.present), device=device)
        # Pixel -> grid_sample coordinate (align_corners=True): g = 2 * (u / stride) / (W-1) - 1.
        self._pixel_scale = torch.stack([
            2.0 / (self.stride * max(self.width - 1, 1)),
            2.0 / (self.stride * max(self.height - 1, 1))], dim=-1)  # (C, 2)
        self._u = torch.linspace(0.0, 1.0, paf_samples, device=device)
        self.limb_from = _LIMB_FROM.to(device)
        self.limb_to = _LIMB_TO.to(device)
        self._grid_projection = None
        self._log_conf = None
        self.derived = {}   # per-frame results computed from the maps once (frame_peaks)

    def to_grid(self, uv: torch.Tensor) -> torch.Tensor:
        """Pixels (C, ..., 2) -> grid_sample coordinates; NaN -> far outside."""
        scale = self._pixel_scale.reshape((self.num_cameras,) + (1,) * (uv.dim() - 2) + (2,))
        grid = uv * scale - 1.0
        return torch.nan_to_num(grid, nan=_OUTSIDE, posinf=_OUTSIDE, neginf=_OUTSIDE)

    def sample_planes(self, planes: torch.Tensor, uv: torch.Tensor) -> torch.Tensor:
        """Bilinear lookup of per-(camera, channel) planes at per-(camera, channel) points.

        planes: (C, K, D, H, W) with D values per channel (1 for confidences, 2 for PAFs);
        uv: (C, K, M, 2) pixels. Returns (C, K, M, D).
        """
        c, k, d, h, w = planes.shape
        m = uv.shape[2]
        grid = self.to_grid(uv).reshape(c * k, 1, m, 2)
        out = F.grid_sample(planes.reshape(c * k, d, h, w), grid, mode='bilinear',
                            padding_mode='zeros', align_corners=True)
        return out.reshape(c, k, d, m).transpose(2, 3)

    def joint_confidence(self, uv: torch.Tensor, conf: torch.Tensor = None) -> torch.Tensor:
        """Confidence of joints: uv (C, N, J, 2) pixels -> (C, N, J)."""
        conf = self.conf if conf is None else conf
        c, n, j, _ = uv.shape
        values = self.sample_planes(conf[:, :, None], uv.transpose(1, 2))  # (C, J, N, 1)
        return values[..., 0].transpose(1, 2)

    def limb_scores(self, uv: torch.Tensor, joint_conf: torch.Tensor = None) -> torch.Tensor:
        """Eq. 8 for every camera, sample and limb: uv (C, N, J, 2) -> phi (C, N, L)."""
        if joint_conf is None:
            joint_conf = self.joint_confidence(uv)
        integral = self.paf_integral(uv[:, :, self.limb_from], uv[:, :, self.limb_to])
        return integral * joint_conf[:, :, self.limb_from] * joint_conf[:, :, self.limb_to]

    def paf_integral(self, uv_a: torch.Tensor, uv_b: torch.Tensor, limbs=None) -> torch.Tensor:
        """Mean of max(0, PAF . limb direction) along segments: (C, N, L, 2) x2 -> (C, N, L).

        The L axis indexes the PAF channels `limbs` (all limbs when None). The points along
        each segment are built straight in the (camera, limb)-major layout grid_sample wants.
        """
        c, n, l, _ = uv_a.shape
        paf = self.paf if limbs is None else self.paf[:, limbs]
        delta = (uv_b - uv_a).permute(0, 2, 1, 3)                  # (C, L, N, 2) pixels
        length = delta.norm(dim=-1)
        direction = delta / length.clamp(min=1e-6)[..., None]
        grid_a = self.to_grid(uv_a).permute(0, 2, 1, 3)
        grid_delta = self.to_grid(uv_b).permute(0, 2, 1, 3) - grid_a
        # Points along each segment, (C, L, N, U, 2); one fused add per u is faster on the CPU
        # than a broadcast over the small trailing axes.
        points = torch.empty(grid_a.shape[:3] + (len(self._u), 2), device=self.device)
        for k, u in enumerate(self._u.tolist()):
            torch.add(grid_a, grid_delta, alpha=u, out=points[:, :, :, k])
        field = F.grid_sample(paf.reshape(c * l, 2, self.height, self.width),
                              points.reshape(c * l, 1, n * len(self._u), 2), mode='bilinear',
                              padding_mode='zeros', align_corners=True)
        field = field.reshape(c, l, 2, n, len(self._u))
        dots = field[:, :, 0] * direction[..., 0:1] + field[:, :, 1] * direction[..., 1:2]
        # A limb projected to under a pixel has no defined direction: no PAF support.
        integral = dots.clamp(min=0).mean(-1) * (length > 1.0)
        return integral.permute(0, 2, 1)

    # ---- the fast path for points: planar grid coordinates, no lens distortion -------------
    def project_grid(self, points: torch.Tensor):
        """World points (N, J, 3) -> planar grid coordinates gx, gy of shape (C, J, N).

        Points at or behind a camera land far outside the grid (zero confidence).
        """
        n, j, _ = points.shape
        to_grid = self.grid_projection()
        homog = torch.matmul(points.reshape(1, n * j, 3), to_grid[:, :, :3].transpose(1, 2))
        homog = (homog + to_grid[:, None, :, 3]).reshape(self.num_cameras, n, j, 3)
        homog = homog.permute(3, 0, 2, 1).contiguous()              # (3, C, J, N)
        inv_z = torch.reciprocal(homog[2])
        behind = homog[2] <= 1e-6
        outside = torch.full((), _OUTSIDE, device=self.device)
        gx = torch.where(behind, outside, homog[0] * inv_z)
        gy = torch.where(behind, outside, homog[1] * inv_z)
        return gx, gy

    def points_joint_confidence(self, points: torch.Tensor) -> torch.Tensor:
        """Confidence of the joints of poses (N, J, 3) in every camera -> (C, N, J)."""
        if self.rig.has_distortion:
            return self.joint_confidence(self.project(points)[0])
        gx, gy = self.project_grid(points)
        return self._planar_confidence(gx, gy).transpose(1, 2)

    def points_limb_scores(self, points: torch.Tensor, with_confidence: bool = False):
        """Eq. 8 for poses (N, J, 3) in every camera -> phi (C, N, L) (and confidences)."""
        if self.rig.has_distortion:
            uv = self.project(points)[0]
            conf = self.joint_confidence(uv)
            phi = self.limb_scores(uv, conf)
            return (phi, conf) if with_confidence else phi
        gx, gy = self.project_grid(points)
        conf = self._planar_confidence(gx, gy)                      # (C, J, N)
        c, _, n = gx.shape
        l, u = self.num_limbs, len(self._u)
        ax, ay = gx[:, self.limb_from], gy[:, self.limb_from]       # (C, L, N)
        dx, dy = gx[:, self.limb_to] - ax, gy[:, self.limb_to] - ay
        # Points along each limb, (C, L, N, U), written straight into grid_sample's
        # interleaved (x, y) layout (no stack).
        grid = torch.empty((c, l, n, u, 2), device=self.device)
        torch.add(ax[..., None], dx[..., None] * self._u, out=grid[..., 0])
        torch.add(ay[..., None], dy[..., None] * self._u, out=grid[..., 1])
        grid = grid.reshape(c * l, 1, n * u, 2)
        field = F.grid_sample(self.paf.reshape(c * l, 2, self.height, self.width), grid,
                              mode='bilinear', padding_mode='zeros', align_corners=True)
        field = field.reshape(c, l, 2, n, u)
        # Limb direction in pixels (the grid scales x and y differently).
        px = dx / self._pixel_scale[:, 0, None, None]
        py = dy / self._pixel_scale[:, 1, None, None]
        length = torch.sqrt(px * px + py * py)
        inv_length = torch.reciprocal(length.clamp(min=1e-6))
        dots = (field[:, :, 0] * (px * inv_length)[..., None]).add_(
            field[:, :, 1] * (py * inv_length)[..., None])
        # A limb projected to under a pixel has no defined direction: no PAF support.
        integral = dots.clamp_(min=0).mean(-1) * (length > 1.0)
        phi = (integral * conf[:, self.limb_from] * conf[:, self.limb_to]).transpose(1, 2)
        return (phi, conf.transpose(1, 2)) if with_confidence else phi

    def _planar_confidence(self, gx, gy):
        c, j, n = gx.shape
        grid = torch.stack([gx, gy], -1).reshape(c * j, 1, n, 2)
        out = F.grid_sample(self.conf.reshape(c * j, 1, self.height, self.width), grid,
                            mode='bilinear', padding_mode='zeros', align_corners=True)
        return out.reshape(c, j, n)

    def group_log_scores(self, phi: torch.Tensor) -> torch.Tensor:
        """Eq. 7 in log space for every camera group: phi (C, N, L) -> log Phi (G, N)."""
        squared = phi.square()
        summed = squared[self.groups[:, 0]] + squared[self.groups[:, 1]]
        same = (self.groups[:, 0] == self.groups[:, 1]).float()[:, None, None]
        summed = summed - same * squared[self.groups[:, 0]]  # singleton groups count once
        return 0.5 * torch.log(summed + self.eps).sum(-1)

    def best_two_views(self, values: torch.Tensor) -> torch.Tensor:
        """Return the two highest per-camera values (C, ...) of the present cameras, best first.

        Shape (2, ...); (1, ...) with one camera present, and zeros when none is.
        """
        k = min(2, int(self.present.sum()))
        if k == 0:
            return torch.zeros_like(values[:1])
        masked = values * self.present_t.reshape((-1,) + (1,) * (values.dim() - 1))
        return masked.topk(k, dim=0).values

    def all_camera_log_scores(self, phi: torch.Tensor) -> torch.Tensor:
        """Eq. 7 with v = all present cameras: phi (C, N, L) -> (N,)."""
        squared = phi.square() * self.present_t[:, None, None]
        return 0.5 * torch.log(squared.sum(0) + self.eps).sum(-1)

    def log_score_floor(self) -> float:
        """Return log Phi of a pose with no support at all (every phi = 0)."""
        return 0.5 * self.num_limbs * math.log(self.eps)

    def grid_projection(self) -> torch.Tensor:
        """Return (C, 3, 4) matrices mapping world points straight to grid coordinates.

        G K [R | t] with G the pixel -> grid transform; valid only without lens distortion.
        """
        if self._grid_projection is None:
            if self.rig.has_distortion:
                raise ValueError('grid_projection needs undistorted cameras')
            g = torch.zeros((self.num_cameras, 3, 3), device=self.device)
            g[:, 0, 0] = self._pixel_scale[:, 0]
            g[:, 1, 1] = self._pixel_scale[:, 1]
            g[:, :2, 2] = -1.0
            g[:, 2, 2] = 1.0
            extrinsic = torch.cat([self.rig.R, self.rig.t[:, :, None]], dim=2)
            self._grid_projection = g @ self.rig.K @ extrinsic
        return self._grid_projection

    def log_conf(self) -> torch.Tensor:
        """Return log(confidence + eps) maps, cached per frame (refinement compares these)."""
        if self._log_conf is None:
            self._log_conf = torch.log(self.conf + self.eps)
        return self._log_conf

    def project(self, points: torch.Tensor):
        """Project (..., 3) to every camera of the frame -> uv (C, ..., 2), depth (C, ...)."""
        return self.rig.project(points)


LOOKUP_CHUNK_TRACKS = 2   # tracks' samples per chunked() call (see there)


def chunked(function, samples: torch.Tensor, size: int, dim: int) -> torch.Tensor:
    """Apply function to consecutive chunks of `size` samples and concatenate along dim.

    A few people's samples at a time keep the intermediate tensors of the lookups in the CPU
    caches; the whole batch at once was measured 2-3x slower per sample at 4 people. Callers
    pass `LOOKUP_CHUNK_TRACKS` tracks' samples: two at a time was 8 % cheaper per sample
    than one (Shelf frame, 600 samples, one thread), and 8 of them 20 % dearer.
    """
    return torch.cat([function(samples[k:k + size]) for k in range(0, len(samples), size)], dim)
