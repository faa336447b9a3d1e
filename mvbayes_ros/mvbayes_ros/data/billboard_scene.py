# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Camera images of real people for end-to-end tests of the image path: photo billboards.

A 2D detector needs photographs of people, and a tracker needs them seen from several
calibrated cameras with known 3D joints. This scene puts a photo (matplotlib's
``grace_hopper.jpg``, public domain, upper body) on upright planar billboards in 3D, one per
person, 0.75 m tall, moving sideways; cameras on an arc in front of them (all within
+-arc/2 of the billboards' normal, so each sees the photo at most that much foreshortened)
render it by the exact plane homography. A pixel of the photo is then a fixed 3D point, so the
photo's hand-checked joints (those of test_vision_photo.py) are 3D ground truth that every
camera agrees on: head (nose), neck and both shoulders. Nothing below the chest is in the
photo, so a tracker sees four joints per person (set its min_joints to 4).
"""
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Tuple

import cv2
import numpy as np

from .synthetic import look_at_camera
from ..core.cameras import CameraRig

BILLBOARD_HEIGHT_M = 0.75
TOP_M = 1.75                       # height of the photo's top edge
# Hand-checked pixels of the photo (512 x 600): see test/test_vision_photo.py.
PHOTO_JOINTS = {'nose': (265, 236), 'neck': (266, 420), 'right_shoulder': (80, 410),
                'left_shoulder': (455, 420)}


def photo_path() -> Path:
    """Return the path of matplotlib's sample photo of Grace Hopper."""
    import matplotlib
    return Path(matplotlib.get_data_path()) / 'sample_data' / 'grace_hopper.jpg'


@dataclass
class BillboardScene:
    """Cameras, the billboards' left edges per frame, and the photo."""

    rig: CameraRig
    left_edges: np.ndarray   # (frames, people) world x of each billboard's left edge, m
    depth_y: float           # world y of the billboards' plane
    photo: np.ndarray        # (600, 512, 3) uint8 RGB
    fps: float

    @property
    def num_frames(self) -> int:
        return self.left_edges.shape[0]

    def _photo_to_world(self, left: float, points_px: np.ndarray) -> np.ndarray:
        scale = BILLBOARD_HEIGHT_M / self.photo.shape[0]
        points_px = np.asarray(points_px, float)
        return np.stack([left + points_px[:, 0] * scale,
                         np.full(len(points_px), self.depth_y),
                         TOP_M - points_px[:, 1] * scale], axis=1)

    def joints(self, frame: int) -> Dict[str, np.ndarray]:
        """3D ground truth per joint name: (people, 3) world metres."""
        pixels = np.array(list(PHOTO_JOINTS.values()), float)
        per_person = [self._photo_to_world(left, pixels) for left in self.left_edges[frame]]
        return {name: np.array([p[i] for p in per_person])
                for i, name in enumerate(PHOTO_JOINTS)}

    def images(self, frame: int, seed: int = 0) -> List[np.ndarray]:
        """(H, W, 3) uint8 RGB image of every camera at frame."""
        h, w = self.photo.shape[:2]
        corners = np.array([[0, 0], [w, 0], [w, h], [0, h]], float)
        rng = np.random.default_rng(seed + frame)
        out = []
        for camera in self.rig.cameras:
            size = (camera.width, camera.height)
            image = np.clip(rng.normal(110, 6, (size[1], size[0], 3)), 0, 255).astype(np.uint8)
            # The billboards share one plane and do not overlap in it: no occlusion order.
            for left in self.left_edges[frame]:
                world = self._photo_to_world(left, corners)
                uv = world @ (camera.K @ camera.R).T + camera.K @ camera.t
                uv = uv[:, :2] / uv[:, 2:]
                homography = cv2.getPerspectiveTransform(corners.astype(np.float32),
                                                         uv.astype(np.float32))
                warped = cv2.warpPerspective(self.photo, homography, size,
                                             flags=cv2.INTER_AREA)
                mask = cv2.warpPerspective(np.full((h, w), 255, np.uint8), homography, size,
                                           flags=cv2.INTER_NEAREST)
                image[mask > 0] = warped[mask > 0]
            out.append(image)
        return out


def make_billboard_scene(num_cameras: int = 3, num_people: int = 2, num_frames: int = 16,
                         image_size: Tuple[int, int] = (640, 480), arc_deg: float = 70.0,
                         distance: float = 2.5, spacing: float = 1.1, speed: float = 0.25,
                         fps: float = 25.0) -> BillboardScene:
    """Billboards side by side in the plane y = 0, moving along +x; cameras at y < 0."""
    photo = cv2.imread(str(photo_path()))
    if photo is None:
        raise FileNotFoundError(f'cannot read {photo_path()}')
    photo = np.ascontiguousarray(photo[:, :, ::-1])
    width_m = BILLBOARD_HEIGHT_M * photo.shape[1] / photo.shape[0]
    target = np.array([0.0, 0.0, TOP_M - BILLBOARD_HEIGHT_M / 2])
    angles = np.radians(np.linspace(-arc_deg / 2, arc_deg / 2, num_cameras)) \
        if num_cameras > 1 else np.zeros(1)
    focal = 0.5 * image_size[0] / np.tan(np.radians(65.0) / 2.0)
    # Cameras at different heights, as in a real rig: with all at one height the epipolar
    # lines run along the row of people and every pair of views sees ghosts.
    heights = np.resize([0.9, 0.0, 0.5, 1.3, 0.2], num_cameras)
    cameras = [look_at_camera(str(i), target + (distance * np.sin(a), -distance * np.cos(a),
                                                heights[i]), target, image_size, focal)
               for i, a in enumerate(angles)]
    start = -0.5 * ((num_people - 1) * spacing + width_m) - 0.2
    lefts = start + spacing * np.arange(num_people)[None, :] \
        + speed / fps * np.arange(num_frames)[:, None]
    return BillboardScene(CameraRig(cameras), lefts, 0.0, photo, fps)
