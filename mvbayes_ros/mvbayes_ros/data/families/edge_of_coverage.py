# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The edge of coverage: one person walks out to the border of the covered floor and along it.

Four cameras at head height stand on the diagonals of the floor (as in the studio, but turned
by 45 degrees). Walking out between two neighbouring cameras, a person leaves the images of
those two, sideways, and stays whole in the two opposite ones, about 90 degrees apart: the
edge walk of issue 21. On the way out and back the body is cut by image borders. A second
person wanders on the other half of the floor. Detections follow the real Shelf statistics.

The walker's motion is a walking clip played along a scripted path (out, along the edge, back
in), turned to the path's heading and paced by the clip's own speed, so that gait and
translation agree.
"""
from typing import Dict, Sequence, Tuple

import numpy as np

from ..synthetic import (continue_motion, load_motion_clips, make_ring_rig, NoiseConfig,
                         SceneConfig, SyntheticScene)
from ...core.skeleton import JOINT_INDEX

NAME = 'edge_of_coverage'
DESCRIPTION = ('4 cameras on the floor diagonals; one person walks out to the border of the '
               'covered floor and 2.6 m along it, seen whole by two views only, a second one '
               'wanders inside')
TUNE_SEEDS = (0, 1, 2, 3)
CHECK_SEEDS = (10, 11, 12, 13)
DEFAULT_FRAMES = 170

WALKER = 0                      # person index of the edge walker
RING_RADIUS = 4.3               # the studio's camera ring
CAMERA_HEIGHT = 1.8
IMAGE_SIZE = (1032, 776)
WALKING_CLIPS = ('walking_1', 'walking_2', 'walkingtogether_1')
NEAR_EDGE_MAX_WHOLE_VIEWS = 2
"""A frame counts as 'at the edge' for the walker when at most this many cameras have all of
its joints inside their images."""
HIP_GOAL_M = 0.10
MATCH_M = 0.5                   # mean joint distance for a prediction to be the walker's track

_HIPS = [JOINT_INDEX['left_hip'], JOINT_INDEX['right_hip']]
_WRISTS = [JOINT_INDEX['left_wrist'], JOINT_INDEX['right_wrist']]


def make_rig():
    """Return the four cameras on the diagonals of the floor, looking at its centre."""
    return make_ring_rig(4, radius=RING_RADIUS, height=CAMERA_HEIGHT, image_size=IMAGE_SIZE,
                         start_angle=np.pi / 4)


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`).

    The seed picks the walker's clip and start, how far out the edge walk lies (2.5-2.9 m
    from the centre, where the two side cameras lose the person), its direction, which of
    the four sides it is on, and the second person's motion.
    """
    rng = np.random.default_rng([seed, 0xED6E])
    rig = make_rig()
    noise = NoiseConfig(jitter_px=2.0, occlusion=True, occlusion_scale=1.2)
    # The second person stays on the far half, clear of the walker's path (x >= 0.6).
    config = SceneConfig(num_people=2, num_frames=num_frames,
                         volume=((-1.6, -0.1), (-1.3, 1.3)), noise=noise,
                         detection_model=detection_model)
    scene = SyntheticScene(rig, config, seed=seed)
    names = list(np.load(_clips_path())['names'])
    clips = load_motion_clips()
    clip = clips[names.index(WALKING_CLIPS[int(rng.integers(len(WALKING_CLIPS)))])]
    edge = float(rng.uniform(2.8, 3.1))
    low, high = -1.4 + rng.uniform(-0.1, 0.1), 1.2 + rng.uniform(-0.1, 0.1)
    corners = np.array([(0.6, low), (edge, low), (edge, high), (0.6, high)])
    if rng.random() < 0.5:
        corners[:, 1] *= -1.0                    # walk along the edge the other way
    walker = walk_along(clip, corners, num_frames, int(rng.integers(0, 200)))
    trajectories = scene.trajectories.copy()
    trajectories[WALKER] = walker
    quarter = int(rng.integers(4)) * np.pi / 2   # the rig looks the same every 90 degrees
    cos, sin = np.cos(quarter), np.sin(quarter)
    xy = trajectories[..., :2].copy()
    trajectories[..., 0] = cos * xy[..., 0] - sin * xy[..., 1]
    trajectories[..., 1] = sin * xy[..., 0] + cos * xy[..., 1]
    scene.trajectories = trajectories
    return scene


def _clips_path():
    from ..synthetic import MOTION_CLIPS_PATH
    return MOTION_CLIPS_PATH


def walk_along(clip: np.ndarray, corners: np.ndarray, num_frames: int, start: int = 0,
               smooth: int = 11) -> np.ndarray:
    """Play a walking clip (T, 14, 3) along the closed polygon `corners` (K, 2), from corner 0.

    Every frame's pose is taken relative to the clip's hip centre and walking direction, then
    placed on the path at the distance the clip has walked so far, facing along the path. The
    path is smoothed over `smooth` frames so that corners are walked as curves.
    """
    motion = clip[start:start + num_frames].astype(float)
    while len(motion) < num_frames:
        motion = continue_motion(motion, clip, num_frames - len(motion))
    root = motion[:, _HIPS].mean(axis=1)
    step = np.gradient(root[:, :2], axis=0)
    kernel = np.ones(smooth) / smooth
    step = np.stack([np.convolve(np.pad(step[:, k], smooth // 2, mode='edge'), kernel,
                                 'valid') for k in range(2)], axis=1)
    walked = np.concatenate([[0.0], np.cumsum(np.linalg.norm(step, axis=1))[:-1]])
    heading = np.arctan2(step[:, 1], step[:, 0])
    local = motion.copy()
    local[..., :2] -= root[:, None, :2]
    local[..., :2] = _turn(local[..., :2], -heading[:, None])
    position = _on_polygon(corners, walked)
    padded = np.pad(position, ((smooth // 2, smooth // 2), (0, 0)), mode='edge')
    position = np.stack([np.convolve(padded[:, k], kernel, 'valid') for k in range(2)], 1)
    direction = np.gradient(position, axis=0)
    path_heading = np.arctan2(direction[:, 1], direction[:, 0])
    placed = local.copy()
    placed[..., :2] = _turn(local[..., :2], path_heading[:, None]) + position[:, None]
    return placed


def _turn(xy: np.ndarray, angle) -> np.ndarray:
    cos, sin = np.cos(angle), np.sin(angle)
    return np.stack([cos * xy[..., 0] - sin * xy[..., 1], sin * xy[..., 0] + cos * xy[..., 1]],
                    axis=-1)


def _on_polygon(corners: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """Points (T, 2) at arc lengths `distance` along the closed polygon, from corner 0."""
    ends = np.roll(corners, -1, axis=0)
    lengths = np.linalg.norm(ends - corners, axis=1)
    bounds = np.concatenate([[0.0], np.cumsum(lengths)])
    along = np.mod(distance, bounds[-1])
    side = np.clip(np.searchsorted(bounds, along, side='right') - 1, 0, len(corners) - 1)
    fraction = (along - bounds[side]) / lengths[side]
    return corners[side] + fraction[:, None] * (ends[side] - corners[side])


def whole_views(scene: SyntheticScene, person: int = WALKER) -> np.ndarray:
    """(T,) how many cameras have every joint of `person` inside their image, per frame."""
    uv, depth = scene.rig.project(scene.trajectories[person])     # (C, T, 14, 2), (C, T, 14)
    inside = scene.rig.in_image(uv) & (depth > 0.1)
    return inside.all(axis=-1).sum(axis=0)


def edge_frames(scene: SyntheticScene) -> np.ndarray:
    """Frame indices in which the walker is whole in at most two views (and present)."""
    enter, leave = scene.presence[WALKER]
    frames = np.arange(enter, leave)
    return frames[whole_views(scene)[frames] <= NEAR_EDGE_MAX_WHOLE_VIEWS]


def extra_metrics(scene: SyntheticScene, truth: Sequence[Tuple[np.ndarray, np.ndarray]],
                  predictions: Sequence[Tuple[np.ndarray, np.ndarray]]) -> Dict[str, float]:
    """Score the walker at the edge: frames with the hip centre within 10 cm, worst errors.

    In every edge frame the walker's track is the prediction nearest the truth (mean joint
    distance at most 0.5 m); a frame without one, or with the track's hips unknown (NaN),
    counts as a miss. Errors are from the frames with a track.
    """
    hips, wrists, misses, tracks = [], [], 0, set()
    frames = edge_frames(scene)
    for t in frames:
        ids, joints = truth[t]
        true = joints[list(ids).index(scene.person_ids[WALKER])]
        pred_ids, poses = predictions[t]
        if len(poses) == 0:
            misses += 1
            continue
        with np.errstate(invalid='ignore'):
            gap = np.nanmean(np.linalg.norm(poses - true, axis=-1), axis=-1)
        gap = np.where(np.isnan(gap), np.inf, gap)
        best = int(np.argmin(gap))
        hip = np.linalg.norm(poses[best][_HIPS].mean(0) - true[_HIPS].mean(0))
        if gap[best] > MATCH_M or np.isnan(hip):
            misses += 1
            continue
        tracks.add(int(pred_ids[best]))
        hips.append(hip)
        wrists.append(np.nanmax(np.linalg.norm(poses[best][_WRISTS] - true[_WRISTS], axis=-1)))
    hips = np.array(hips)
    count = max(len(frames), 1)
    return {'edge_frames': int(len(frames)),
            'edge_hips_within_10cm': float((hips <= HIP_GOAL_M).sum() / count),
            'edge_hips_over_20cm': int((hips > 0.2).sum()),
            'edge_worst_hip_m': float(hips.max()) if len(hips) else float('nan'),
            'edge_worst_wrist_m': float(np.nanmax(wrists)) if len(wrists) else float('nan'),
            'edge_missed_frames': int(misses),
            'edge_track_ids': len(tracks)}
