# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Imperfect calibration: a rig as a real calibration would report it, a little off the truth.

A real rig's calibration is never the geometry that made the images: a checkerboard or bundle
adjustment leaves rotations off by a tenth of a degree or two and optical centres by about a
centimetre, a few pixels of reprojection error at a few metres. A scene renders its detections
with the true rig and hands the tracker `perturbed_rig(...)` (`SyntheticScene.tracker_rig`).
"""
from typing import Tuple

import numpy as np

from ..core.cameras import Camera, CameraRig


def small_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of `angle` radians about the unit `axis` (Rodrigues)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                      [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * cross + (1.0 - np.cos(angle)) * cross @ cross


def perturbed_rig(rig: CameraRig, seed: int,
                  rotation_deg: Tuple[float, float] = (0.1, 0.2),
                  centre_m: Tuple[float, float] = (0.005, 0.015)) -> CameraRig:
    """Return `rig` with every camera turned and moved a little, as a calibration would err.

    Per camera, the rotation is composed with one about a random axis by an angle drawn
    uniformly from `rotation_deg` (degrees), and the optical centre moves in a random
    direction by a distance drawn from `centre_m` (metres). Intrinsics and distortion stay.
    """
    rng = np.random.default_rng([int(seed), 0xCA1B])
    cameras = []
    for cam in rig.cameras:
        angle = np.radians(rng.uniform(*rotation_deg))
        rotation = small_rotation(rng.normal(size=3), angle) @ cam.R
        direction = rng.normal(size=3)
        centre = cam.center + rng.uniform(*centre_m) * direction / np.linalg.norm(direction)
        cameras.append(Camera(name=cam.name, K=cam.K, R=rotation, t=-rotation @ centre,
                              width=cam.width, height=cam.height, dist=cam.dist))
    return CameraRig(cameras)


def reprojection_error(true_rig: CameraRig, believed_rig: CameraRig,
                       points: np.ndarray) -> np.ndarray:
    """Pixel distance (C, N) between where `points` (N, 3) are and where the belief puts them."""
    uv_true, _ = true_rig.project(points)
    uv_believed, _ = believed_rig.project(points)
    return np.linalg.norm(uv_true - uv_believed, axis=-1)
