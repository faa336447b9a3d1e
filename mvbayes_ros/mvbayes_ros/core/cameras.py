# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Calibrated pinhole cameras with lens distortion, batched over cameras and points.

Convention: x_cam = R X + t (world -> camera), pixel = K * distort(x_cam / z). World frame:
metres, z up. Distortion coefficients follow OpenCV's order (k1, k2, p1, p2, k3).
"""
from dataclasses import dataclass, field
import json
from pathlib import Path
from typing import Sequence

import numpy as np


@dataclass
class Camera:
    """One calibrated camera."""

    name: str
    K: np.ndarray                 # (3, 3) intrinsics
    R: np.ndarray                 # (3, 3) world -> camera rotation
    t: np.ndarray                 # (3,) world -> camera translation, metres
    width: int
    height: int
    dist: np.ndarray = field(default_factory=lambda: np.zeros(5))  # k1 k2 p1 p2 k3

    def __post_init__(self):
        self.K = np.asarray(self.K, float).reshape(3, 3)
        self.R = np.asarray(self.R, float).reshape(3, 3)
        self.t = np.asarray(self.t, float).reshape(3)
        self.dist = np.zeros(5) if self.dist is None else np.asarray(self.dist, float).ravel()
        self.dist = np.concatenate([self.dist, np.zeros(5 - self.dist.size)])[:5]
        if not np.isfinite(self.K).all() or abs(np.linalg.det(self.K)) < 1e-9:
            raise ValueError(f'camera {self.name}: intrinsics K are singular or not finite')
        if abs(np.linalg.det(self.R) - 1.0) > 1e-3:
            raise ValueError(f'camera {self.name}: R is not a rotation '
                             f'(det {np.linalg.det(self.R):.4f})')
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f'camera {self.name}: image size must be positive')

    @property
    def center(self) -> np.ndarray:
        """Optical centre in world coordinates."""
        return -self.R.T @ self.t

    @property
    def projection_matrix(self) -> np.ndarray:
        """P = K [R | t] (ignores distortion)."""
        return self.K @ np.hstack([self.R, self.t[:, None]])

    @property
    def has_distortion(self) -> bool:
        return bool(np.any(self.dist != 0))


class CameraRig:
    """A set of cameras, projecting batches of points to all of them at once."""

    def __init__(self, cameras: Sequence[Camera]):
        if not cameras:
            raise ValueError('a camera rig needs at least one camera')
        self.cameras = list(cameras)
        self.names = [c.name for c in self.cameras]
        self.K = np.stack([c.K for c in self.cameras])
        self.R = np.stack([c.R for c in self.cameras])
        self.t = np.stack([c.t for c in self.cameras])
        self.dist = np.stack([c.dist for c in self.cameras])
        self.image_sizes = np.array([[c.width, c.height] for c in self.cameras])
        self.projection_matrices = np.stack([c.projection_matrix for c in self.cameras])
        self.centers = np.stack([c.center for c in self.cameras])

    def __len__(self):
        return len(self.cameras)

    def project(self, points: np.ndarray):
        """Project world points (..., 3) to every camera.

        Returns uv (C, ..., 2) in pixels and depth (C, ...) along the optical axis; points at
        or behind the camera get NaN pixels.
        """
        points = np.asarray(points, float)
        shape = points.shape[:-1]
        flat = points.reshape(-1, 3)
        cam = np.einsum('cij,nj->cni', self.R, flat) + self.t[:, None, :]
        depth = cam[..., 2]
        with np.errstate(divide='ignore', invalid='ignore'):
            xy = cam[..., :2] / depth[..., None]
        xy[depth <= 1e-6] = np.nan
        xy = distort(xy, self.dist)
        uv = np.einsum('cij,cnj->cni', self.K[:, :2, :2], xy) + self.K[:, None, :2, 2]
        return uv.reshape((len(self),) + shape + (2,)), depth.reshape((len(self),) + shape)

    def in_image(self, uv: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Mask (C, ...) of projected points inside each camera's image."""
        size = self.image_sizes.reshape((len(self),) + (1,) * (uv.ndim - 2) + (2,))
        with np.errstate(invalid='ignore'):
            return np.all((uv >= -margin) & (uv <= size - 1 + margin), axis=-1)

    def fundamental(self, i: int, j: int) -> np.ndarray:
        """Fundamental matrix F with x_j^T F x_i = 0 for undistorted pixels."""
        ci, cj = self.cameras[i], self.cameras[j]
        r_rel = cj.R @ ci.R.T
        t_rel = cj.t - r_rel @ ci.t
        tx = np.array([[0, -t_rel[2], t_rel[1]], [t_rel[2], 0, -t_rel[0]],
                       [-t_rel[1], t_rel[0], 0]])
        return np.linalg.inv(cj.K).T @ tx @ r_rel @ np.linalg.inv(ci.K)

    def undistort_pixels(self, camera: int, uv: np.ndarray) -> np.ndarray:
        """Remove lens distortion from pixels (..., 2) of one camera (iterative inverse)."""
        cam = self.cameras[camera]
        if not cam.has_distortion:
            return np.asarray(uv, float)
        k_inv = np.linalg.inv(cam.K)
        uv = np.asarray(uv, float)
        xy_d = uv @ k_inv[:2, :2].T + k_inv[:2, 2]
        xy = xy_d.copy()
        for _ in range(20):  # fixed-point iteration; converges for moderate distortion
            xy = xy - (distort(xy[None], cam.dist[None])[0] - xy_d)
        return xy @ cam.K[:2, :2].T + cam.K[:2, 2]

    def subset(self, indices: Sequence[int]) -> 'CameraRig':
        return CameraRig([self.cameras[i] for i in indices])


def distort(xy, dist, stack=np.stack):
    """Apply OpenCV radial/tangential distortion to normalised coordinates (C, N, 2).

    Plain arithmetic, so it serves numpy arrays and (with stack=torch.stack) torch tensors.
    """
    if stack is np.stack and not np.any(dist):
        return xy
    k1, k2, p1, p2, k3 = [dist[:, i][:, None] for i in range(5)]
    x, y = xy[..., 0], xy[..., 1]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return stack([xd, yd], -1)


def load_calibration(path, image_size=None) -> CameraRig:
    """Read a calibration json in the Shelf/4D-Association or the VoxelPose layout.

    Shelf layout: {"<name>": {"K": 9 values, "RT": 12 values (world->camera, metres),
    "imgSize": [w, h]}}. VoxelPose layout: {"<name>": {"R": 3x3, "T": camera centre in mm,
    "fx", "fy", "cx", "cy", "k": 3, "p": 2}}; that layout has no image size, so it comes from
    an "imgSize" key when present, else from `image_size` (width, height), else it is an error.
    Cameras are ordered by name (numerically where the names are numbers).
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f'cannot read calibration {path}: {err}') from err
    if not isinstance(data, dict) or not data:
        raise ValueError(f'calibration {path}: expected a non-empty object of cameras')
    names = sorted(data, key=lambda n: (0, int(n)) if str(n).isdigit() else (1, n))
    cameras = []
    for name in names:
        entry = data[name]
        try:
            cameras.append(_camera_from_entry(str(name), entry, image_size))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f'calibration {path}, camera {name}: {err}') from err
    return CameraRig(cameras)


def _numbers(entry: dict, key: str, sizes: Sequence[int]) -> np.ndarray:
    """entry[key] as a flat float array with one of `sizes` values (nested lists allowed)."""
    if key not in entry:
        raise ValueError(f'missing key {key!r} (has {sorted(entry)})')
    try:
        values = np.asarray(entry[key], float).ravel()
    except (TypeError, ValueError) as err:
        raise ValueError(f'key {key!r}: not a list of numbers ({err})') from err
    if values.size not in sizes:
        expected = ' or '.join(str(s) for s in sizes)
        raise ValueError(f'key {key!r}: expected {expected} numbers, got {values.size}')
    if not np.isfinite(values).all():
        raise ValueError(f'key {key!r}: NaN or inf')
    return values


def _camera_from_entry(name: str, entry: dict, image_size) -> Camera:
    if not isinstance(entry, dict):
        raise ValueError(f'expected an object of calibration keys, got {type(entry).__name__}')
    if 'RT' in entry or 'K' in entry:  # Shelf / 4D Association layout
        rt = _numbers(entry, 'RT', (12,)).reshape(3, 4)
        intrinsics = _numbers(entry, 'K', (9,)).reshape(3, 3)
        width, height = _numbers(entry, 'imgSize', (2,))
        if width != int(width) or height != int(height) or width < 1 or height < 1:
            raise ValueError("key 'imgSize': expected [width, height] in whole pixels, got "
                             f'{entry["imgSize"]}')
        dist = _numbers(entry, 'dist', (4, 5)) if 'dist' in entry else np.zeros(5)
        return Camera(name, intrinsics, rt[:, :3], rt[:, 3], int(width), int(height), dist)
    if 'R' in entry and 'T' in entry:
        rot = np.asarray(entry['R'], float).reshape(3, 3)
        centre = np.asarray(entry['T'], float).reshape(3) / 1000.0  # mm -> m
        k = np.array([[entry['fx'], 0, entry['cx']], [0, entry['fy'], entry['cy']], [0, 0, 1]],
                     float)
        radial = np.asarray(entry.get('k', [0, 0, 0]), float).ravel()
        tangential = np.asarray(entry.get('p', [0, 0]), float).ravel()
        dist = np.array([radial[0], radial[1], tangential[0], tangential[1], radial[2]])
        if 'imgSize' in entry:
            width, height = entry['imgSize']
        elif image_size is not None:
            width, height = image_size
        else:
            raise ValueError('VoxelPose layout has no image size: pass image_size=(w, h)')
        return Camera(name, k, rot, -rot @ centre, int(round(width)), int(round(height)), dist)
    raise KeyError('expected keys K/RT/imgSize or R/T/fx/fy/cx/cy')
