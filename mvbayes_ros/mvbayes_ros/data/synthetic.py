# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Synthetic multi-camera studio: people from motion capture, cameras, part fields, ground truth.

A scene places N people (motion clips with a random start, global yaw and position in a volume,
optionally entering and leaving at any time) in front of cameras placed around the volume. For
every frame it projects the skeletons, decides per camera which joints a 2D detector would see
(inside the image, not hidden behind a closer person's body, not randomly missed), adds pixel
jitter and false peaks, and renders confidence maps and PAFs with `data.render`. Ground truth
(3D joints per person id, per-camera visibility) comes with every frame. Everything is
deterministic from the scene seed, and any frame can be generated on its own.

The bundled motion clips (`motion_clips.npz` beside this file) are taken from Human3.6M (Ionescu
et al., TPAMI 2014), test subject S11, and are released for research use only.
"""
from dataclasses import dataclass, field, replace
import json
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import render
from .body25 import to_part_fields
from .detection_model import check_detection_model, MeasuredDetectionModel
from .head_map import DEFAULT_HEAD_MAP
from ..core.cameras import Camera, CameraRig
from ..core.fields import FrameFields, PartFields
from ..core.skeleton import JOINT_INDEX, JOINT_NAMES, LIMBS, NUM_JOINTS, NUM_LIMBS

MOTION_CLIPS_PATH = Path(__file__).with_name('motion_clips.npz')
MOTION_CLIPS_NOTICE = ('Motion clips from Human3.6M (Ionescu, Papava, Olaru and Sminchisescu, '
                       'TPAMI 2014), subject S11, 25 fps, mapped to the 14-joint model of '
                       'mvbayes_ros. Human3.6M is released for research use only.')

# Everyday actions of S11 (no sitting: there are no chairs in the studio), cut to a fixed length.
DEFAULT_CLIP_ACTIONS = ('walking_1', 'walking_2', 'walkingtogether_1', 'walkingdog_1',
                        'directions_1', 'discussion_1', 'greeting_1', 'phoning_1', 'posing_1',
                        'purchases_1', 'smoking_1', 'waiting_1', 'takingphoto_1', 'eating_1')

_MID_HIP = NUM_JOINTS  # index of the hip midpoint appended to the joints for the body shape
# Body volume as capsules (joint a, joint b, radius m) between joints of the 14-joint model
# (index NUM_JOINTS is the hip midpoint): a closer person's capsule covering a joint in the
# image hides that joint from the detector.
_J = JOINT_INDEX
BODY_CAPSULES = (
    (_J['neck'], _MID_HIP, 0.14),
    (_J['left_shoulder'], _J['left_hip'], 0.08), (_J['right_shoulder'], _J['right_hip'], 0.08),
    (_J['left_shoulder'], _J['right_shoulder'], 0.06), (_J['left_hip'], _J['right_hip'], 0.08),
    (_J['left_shoulder'], _J['left_elbow'], 0.05), (_J['left_elbow'], _J['left_wrist'], 0.045),
    (_J['right_shoulder'], _J['right_elbow'], 0.05),
    (_J['right_elbow'], _J['right_wrist'], 0.045),
    (_J['left_hip'], _J['left_knee'], 0.08), (_J['left_knee'], _J['left_ankle'], 0.06),
    (_J['right_hip'], _J['right_knee'], 0.08), (_J['right_knee'], _J['right_ankle'], 0.06),
    (_J['nose'], _J['nose'], 0.11),  # the head, a sphere around the nose
)


# --------------------------------------------------------------------------------------------
# Motion clips
# --------------------------------------------------------------------------------------------

def h36m_to_joints14(h36m: np.ndarray) -> np.ndarray:
    """Map Human3.6M 17-joint positions (..., 17, 3) to the 14-joint model (..., 14, 3).

    The mapping is the one the learned models are trained with (`models.mocap`): limbs map
    directly, neck := shoulder midpoint, nose := H36M neck_nose.
    """
    from ..models.mocap import h36m_to_model_joints  # imported here: it pulls in torch
    return h36m_to_model_joints(h36m)


def build_motion_clips(h36m_path, out_path=MOTION_CLIPS_PATH, subject: str = 'S11',
                       actions: Sequence[str] = DEFAULT_CLIP_ACTIONS, start: int = 50,
                       length: int = 450):
    """Cut clips from the Human3.6M positions file and store them compactly.

    Per frame the hip midpoint (root) is stored as float32 and the joints relative to it as
    float16 (sub-millimetre within 1 m), so the file stays a few hundred kB.
    """
    data = np.load(h36m_path)
    names, roots, offsets = [], [], []
    for action in actions:
        key = f'{subject}/{action}'
        if key not in data.files:
            continue
        joints = h36m_to_joints14(data[key][start:start + length])
        root = _hip_centre(joints)
        names.append(action)
        roots.append(root.astype(np.float32))
        offsets.append((joints - root[:, None]).astype(np.float16))
    if not names:
        raise ValueError(f'no clips of {subject} found in {h36m_path}')
    lengths = np.array([len(r) for r in roots])
    np.savez_compressed(out_path, names=np.array(names), lengths=lengths,
                        root=np.concatenate(roots), offsets=np.concatenate(offsets),
                        joint_names=np.array(JOINT_NAMES), fps=np.float32(25.0),
                        notice=np.array(MOTION_CLIPS_NOTICE))


def load_motion_clips(path=MOTION_CLIPS_PATH) -> List[np.ndarray]:
    """Load the bundled clips as a list of float32 arrays (frames, 14, 3), metres, z up."""
    with np.load(path) as data:
        if tuple(data['joint_names']) != JOINT_NAMES:
            raise ValueError(f'{path}: joint order differs from core.skeleton')
        joints = data['root'][:, None].astype(np.float32) + data['offsets'].astype(np.float32)
        bounds = np.cumsum(data['lengths'])[:-1]
    return np.split(joints, bounds)


def _hip_centre(poses: np.ndarray) -> np.ndarray:
    """Hip midpoint (the root) of poses (..., 14, 3) -> (..., 3)."""
    return 0.5 * (poses[..., _J['left_hip'], :] + poses[..., _J['right_hip'], :])


# BODY_25 joints placed by `ears_and_big_toes`: right ear, left ear, left and right big toe.
BODY25_EARS_AND_TOES = (17, 18, 19, 22)
EAR_BEHIND_NOSE_M, EAR_ABOVE_NOSE_M, EAR_HALF_WIDTH_M = 0.09, 0.03, 0.075
TOE_AHEAD_OF_ANKLE_M, TOE_BELOW_ANKLE_M, TOE_MIN_HEIGHT_M = 0.14, 0.06, 0.02


def ears_and_big_toes(poses: np.ndarray) -> np.ndarray:
    """Plausible 3D ears and big toes of poses (P, 14, 3) -> (P, 4, 3), BODY25_EARS_AND_TOES.

    The body's forward direction is horizontal, across the shoulders: ears sit behind and a
    little above the nose, half a head apart; big toes ahead of and below the ankles.
    """
    poses = np.asarray(poses, float).reshape(-1, NUM_JOINTS, 3)
    across = poses[:, _J['left_shoulder']] - poses[:, _J['right_shoulder']]
    forward = np.cross(across, [0.0, 0.0, 1.0])
    forward[:, 2] = 0.0
    forward /= np.maximum(np.linalg.norm(forward, axis=-1, keepdims=True), 1e-6)
    side = across / np.maximum(np.linalg.norm(across, axis=-1, keepdims=True), 1e-6)
    head = poses[:, _J['nose']] - EAR_BEHIND_NOSE_M * forward + [0.0, 0.0, EAR_ABOVE_NOSE_M]
    toes = poses[:, [_J['left_ankle'], _J['right_ankle']]] \
        + TOE_AHEAD_OF_ANKLE_M * forward[:, None]
    toes[..., 2] = np.maximum(toes[..., 2] - TOE_BELOW_ANKLE_M, TOE_MIN_HEIGHT_M)
    return np.stack([head - EAR_HALF_WIDTH_M * side, head + EAR_HALF_WIDTH_M * side,
                     toes[:, 0], toes[:, 1]], axis=1)


def _turned(points: np.ndarray, angle) -> np.ndarray:
    """Points (..., 3) turned by `angle` (radians, broadcast over ...) about the z axis."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = points[..., 0], points[..., 1]
    return np.stack([c * x - s * y, s * x + c * y, points[..., 2]], -1)


def _heading(poses: np.ndarray) -> np.ndarray:
    """Yaw (radians) of the left-to-right hip direction of poses (..., 14, 3)."""
    across = poses[..., _J['left_hip'], :2] - poses[..., _J['right_hip'], :2]
    return np.arctan2(across[..., 1], across[..., 0])


def continue_motion(motion: np.ndarray, clip: np.ndarray, frames: int,
                    min_left: int = 50, blend: int = 10) -> np.ndarray:
    """Extend motion (T, 14, 3) by up to `frames` frames of `clip`, played forward.

    The continuation starts after the clip frame whose body pose (hip-centred, turned to the
    same heading) is nearest the last frame's (over the last 5 frames), among those leaving
    `min_left` frames to play. It is moved and turned so that the root and heading go on
    from the last frame, and the remaining difference of the poses fades out over `blend`
    frames: a motion-graph join.
    """
    last = motion[-1]
    window = min(5, len(motion))

    def body(poses):
        centred = poses - _hip_centre(poses)[..., None, :]
        return _turned(centred, -_heading(poses)[..., None])

    # Match the last `window` frames, so that the gait phase and its direction agree too.
    ends = np.arange(window, max(len(clip) - min_left, window + 1))      # join candidates
    windows = np.lib.stride_tricks.sliding_window_view(body(clip), window, axis=0)
    gap = np.linalg.norm(windows[ends - window] - np.moveaxis(body(motion[-window:]), 0, -1),
                         axis=-2).mean(axis=(-2, -1))
    join = int(ends[gap.argmin()])
    piece = clip[join - 1:join + frames].copy()     # from the matched frame
    turn = _heading(last) - _heading(clip[join - 1])
    root_from, root_to = _hip_centre(clip[join - 1]), _hip_centre(last)
    shifted = piece - np.array([root_from[0], root_from[1], 0.0])
    piece[..., :2] = _turned(shifted, turn)[..., :2] + root_to[:2]
    # The rest of the pose mismatch fades out over `blend` frames instead of jumping.
    mismatch = last - piece[0]
    fade = np.clip(1.0 - np.arange(1, len(piece)) / (blend + 1), 0.0, None)
    return np.concatenate([motion, piece[1:] + fade[:, None, None] * mismatch])


# --------------------------------------------------------------------------------------------
# Cameras
# --------------------------------------------------------------------------------------------

def look_at_camera(name: str, position, target, image_size: Tuple[int, int],
                   focal: float) -> Camera:
    """Build a distortion-free camera at `position` (world, m) looking at `target`."""
    position = np.asarray(position, float)
    forward = np.asarray(target, float) - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-6:  # looking straight down or up: any horizontal x axis
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    rotation = np.stack([right, down, forward])  # rows: camera x (right), y (down), z (ahead)
    width, height = image_size
    intrinsics = np.array([[focal, 0.0, (width - 1) / 2.0],
                           [0.0, focal, (height - 1) / 2.0],
                           [0.0, 0.0, 1.0]])
    return Camera(name=name, K=intrinsics, R=rotation, t=-rotation @ position,
                  width=int(width), height=int(height))


def make_ring_rig(num_cameras: int, radius: float = 4.5, height: float = 2.5,
                  image_size: Tuple[int, int] = (1032, 776), focal: Optional[float] = None,
                  target=(0.0, 0.0, 1.0), start_angle: float = 0.0) -> CameraRig:
    """Place `num_cameras` cameras evenly on a circle of `radius` m, `height` m up.

    All cameras look at `target`. `focal` in pixels defaults to a 65 degree horizontal field
    of view, enough to see a 4 x 4 m floor from a 4.5 m ring.
    """
    if num_cameras < 1:
        raise ValueError('a ring needs at least one camera')
    if focal is None:
        focal = 0.5 * image_size[0] / np.tan(np.radians(65.0) / 2.0)
    angles = start_angle + 2.0 * np.pi * np.arange(num_cameras) / num_cameras
    cameras = [look_at_camera(str(i), (radius * np.cos(a), radius * np.sin(a), height), target,
                              image_size, focal) for i, a in enumerate(angles)]
    return CameraRig(cameras)


def shared_floor_box(rig: CameraRig, coverage: float = 0.9, step: float = 0.1,
                     extent: float = 20.0, heights=(0.05, 1.0, 1.8), margin_px: float = 10.0):
    """Return a floor box ((x0, x1), (y0, y1)) that every camera of a real rig sees.

    Floor points count as seen when a body at them (ankle, hip and head heights) projects
    inside every image, `margin_px` away from the border. The box is centred on the seen
    region and grown while at least `coverage` of its points are seen, so a scene volume
    for rigs not built around the origin (e.g. Campus) keeps people in view.
    """
    axis = np.arange(-extent, extent + step / 2, step)
    grid_x, grid_y = np.meshgrid(axis, axis, indexing='ij')
    seen = np.ones(grid_x.shape, bool)
    for z in heights:
        points = np.stack([grid_x, grid_y, np.full(grid_x.shape, z)], axis=-1)
        uv, depth = rig.project(points)
        seen &= np.all(rig.in_image(uv, margin=-margin_px) & (depth > 0.1), axis=0)
    if not seen.any():
        raise ValueError('no floor point within the search extent is seen by every camera')
    centre = np.array([grid_x[seen].mean(), grid_y[seen].mean()])
    # Prefix sums make the coverage of every candidate box O(1).
    table = np.pad(seen.cumsum(0).cumsum(1), ((1, 0), (1, 0)))
    best = (centre[0], centre[0]), (centre[1], centre[1])
    for half in np.arange(step, extent, step):
        lo = np.searchsorted(axis, centre - half)
        hi = np.searchsorted(axis, centre + half, side='right')
        if np.any(lo <= 0) or np.any(hi >= len(axis)):
            break
        inside = table[hi[0], hi[1]] - table[lo[0], hi[1]] - table[hi[0], lo[1]] \
            + table[lo[0], lo[1]]
        if inside < coverage * (hi[0] - lo[0]) * (hi[1] - lo[1]):
            break
        best = (centre[0] - half, centre[0] + half), (centre[1] - half, centre[1] + half)
    return tuple((float(a), float(b)) for a, b in best)


CAMPUS_IMAGE_SIZE = (360, 288)


def campus_rig(calibration=None) -> CameraRig:
    """Return the three real Campus cameras (bundled VoxelPose calibration, 360 x 288)."""
    from ..core.cameras import load_calibration
    from .paths import data_root
    path = calibration or data_root() / 'campus' / 'calibration_campus.json'
    return load_calibration(path, image_size=CAMPUS_IMAGE_SIZE)


def make_campus_scene(num_people: int = 3, num_frames: int = 200, seed: int = 0,
                      calibration=None, detection_model: str = 'synthetic',
                      **render_options) -> 'SyntheticScene':
    """Synthetic people (held-out S11 clips) in front of the real Campus cameras.

    People walk on the floor region all three cameras see (`shared_floor_box`, about 5.6 x
    5.6 m), present throughout, with detector-like noise and occlusion between people
    (`NoiseConfig.realistic`). `render_options`: SceneConfig's stride, sigma_px,
    paf_half_width_px. `detection_model` 'shelf_measured': detections with the real Shelf
    statistics (`data.detection_model`). Clearly synthetic: for tests and demos, not a Campus
    result.
    """
    rig = campus_rig(calibration)
    config = SceneConfig(num_people=num_people, num_frames=num_frames,
                         volume=shared_floor_box(rig), noise=NoiseConfig.realistic(),
                         detection_model=detection_model,
                         **{k: v for k, v in render_options.items() if v is not None})
    return SyntheticScene(rig, config, seed=seed)


# --------------------------------------------------------------------------------------------
# Scene
# --------------------------------------------------------------------------------------------

@dataclass
class NoiseConfig:
    """What makes the synthetic detections imperfect; the defaults give clean fields."""

    jitter_px: float = 0.0          # std of the Gaussian pixel jitter of detected joints
    miss_rate: float = 0.0          # probability that a visible joint is not detected
    false_peaks: float = 0.0        # mean number of false peaks per camera and joint (Poisson)
    false_peak_score: Tuple[float, float] = (0.3, 0.8)
    score_range: Tuple[float, float] = (1.0, 1.0)  # peak heights of true detections
    paf_range: Tuple[float, float] = (1.0, 1.0)    # PAF weights of true limbs
    occlusion: bool = False         # hide joints behind a closer person's body
    occlusion_scale: float = 1.0    # scales the body capsule radii
    camera_drop_rate: float = 0.0   # probability that a camera delivers nothing in a frame

    @staticmethod
    def realistic() -> 'NoiseConfig':
        """Noise of the order of an OpenPose detector on studio footage."""
        return NoiseConfig(jitter_px=2.0, miss_rate=0.05, false_peaks=0.3,
                           score_range=(0.6, 1.0), paf_range=(0.6, 1.0), occlusion=True)


@dataclass
class SceneConfig:
    """Scene layout and rendering settings."""

    num_people: int = 3
    num_frames: int = 100
    volume: Tuple[Tuple[float, float], Tuple[float, float]] = ((-1.8, 1.8), (-1.8, 1.8))
    min_separation: float = 0.7     # closest allowed hip-midpoint distance between people, m
    enter_exit: bool = False        # random entry and exit frames (else present throughout)
    min_presence: int = 30          # shortest stay in frames when enter_exit is set
    presence: Optional[Sequence[Tuple[int, int]]] = None  # explicit [enter, exit) per person
    stride: float = 8.0             # image pixels per field cell
    sigma_px: float = render.DEFAULT_SIGMA_PX
    paf_half_width_px: Optional[float] = None  # defaults to the stride
    fps: float = 25.0
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    # 'synthetic': the plain detections above; 'shelf_measured': BODY_25 detections with the
    # statistics of the real Shelf ones (`data.detection_model`), cross-person limb scores too.
    detection_model: str = 'synthetic'
    # Also detect ears and big toes ('shelf_measured' only), placed from the head and the
    # ankles (`ears_and_big_toes`): real OpenPose reports them, and the 4D Association peer's
    # skeleton fitting needs them. They feed our head map too, as on real detections, and
    # they change the measured model's draws for every joint (its miss rates see them).
    ears_and_toes: bool = False
    # How nose, eyes and ears make the nose map of 'shelf_measured' detections (`data.head_map`).
    head_map: str = DEFAULT_HEAD_MAP


@dataclass
class SyntheticFrame:
    """One frame: the tracker's input and the ground truth behind it."""

    index: int
    fields: FrameFields
    person_ids: np.ndarray      # (P,) ids of the people present
    joints: np.ndarray          # (P, 14, 3) their 3D joints, world metres
    visible: np.ndarray         # (C, P, 14) bool: detected in each camera
    in_view: np.ndarray         # (C, P, 14) bool: inside each image, in front of the camera
    occluded: np.ndarray        # (C, P, 14) bool: in view but hidden behind a closer person
    candidates: List[List[np.ndarray]]  # per camera, per joint (n, 3) [u, v, score]
    owners: List[List[np.ndarray]]      # per camera, per joint (n,) person id, -1: false peak
    segments: List[List[np.ndarray]]    # per camera, per limb (m, 5) [ua, va, ub, vb, weight]
    segment_owners: List[List[np.ndarray]]  # per camera, per limb (m,) person id
    body25: Optional[list] = None   # per camera Body25Detections of a detection model, if any

    def views_per_joint(self) -> np.ndarray:
        """Return (P, 14) how many cameras detected each joint."""
        return self.visible.sum(axis=0)


class SyntheticScene:
    """A deterministic multi-person scene seen by a camera rig."""

    def __init__(self, rig: CameraRig, config: Optional[SceneConfig] = None, seed: int = 0,
                 clips: Optional[Sequence[np.ndarray]] = None):
        """Lay out the scene: who is present when, and every person's 3D motion."""
        self.rig = rig
        # The calibration the tracker is given: the true rig, unless a family perturbs it
        # (`data.miscalibration`); benchmarks build their tracker on this one.
        self.tracker_rig = rig
        self.config = config or SceneConfig()
        self.seed = int(seed)
        self.clips = list(clips) if clips is not None else load_motion_clips()
        check_detection_model(self.config.detection_model)
        rng = np.random.default_rng([self.seed, 0x5CE7E])
        self.presence = self._draw_presence(rng)
        self.trajectories = self._draw_trajectories(rng)  # (N, T, 14, 3)
        self.person_ids = np.arange(self.config.num_people)
        self._hidden = np.zeros((len(rig), self.config.num_people, self.config.num_frames,
                                 NUM_JOINTS), bool)

    @classmethod
    def scripted(cls, rig: CameraRig, trajectories: np.ndarray,
                 config: Optional[SceneConfig] = None, seed: int = 0) -> 'SyntheticScene':
        """Build a scene from given motion (N, T, 14, 3) instead of random clips.

        `config.num_people` and `config.num_frames` are taken from the array; its presence
        settings (explicit intervals or random entry and exit) still apply.
        """
        trajectories = np.asarray(trajectories, float)
        if trajectories.ndim != 4 or trajectories.shape[2:] != (NUM_JOINTS, 3):
            raise ValueError(f'trajectories must be (N, T, {NUM_JOINTS}, 3), '
                             f'got {trajectories.shape}')
        config = replace(config or SceneConfig(), num_people=trajectories.shape[0],
                         num_frames=trajectories.shape[1])
        scene = cls(rig, config, seed, clips=[trajectories[0] if len(trajectories)
                                              else np.zeros((1, NUM_JOINTS, 3))])
        scene.trajectories = trajectories
        return scene

    # ---- layout -------------------------------------------------------------------------

    def _draw_presence(self, rng) -> np.ndarray:
        cfg = self.config
        frames = cfg.num_frames
        if cfg.presence is not None:
            if len(cfg.presence) != cfg.num_people:
                raise ValueError('presence needs one (enter, exit) pair per person')
            return np.clip(np.asarray(cfg.presence, int), 0, frames)
        presence = np.tile([0, frames], (cfg.num_people, 1))
        if cfg.enter_exit:
            stay = min(cfg.min_presence, frames)
            for person in range(cfg.num_people):
                length = int(rng.integers(stay, frames + 1))
                enter = int(rng.integers(0, frames - length + 1))
                presence[person] = enter, enter + length
        return presence

    def _clip_motion(self, rng, num_frames) -> np.ndarray:
        """Play a random clip forward from a random start.

        Never backward: mocap played in reverse is a person walking backwards, whose gait
        no motion model learns from real people (an earlier ping-pong playback made more than
        half of the studio's walking frames backward). Where the clip is shorter than the
        scene, it goes on from its best-matching pose (`continue_motion`).
        """
        clip = self.clips[int(rng.integers(len(self.clips)))].astype(float)
        start = int(rng.integers(max(len(clip) - num_frames, 0) + 1))
        motion = clip[start:start + num_frames]
        while len(motion) < num_frames:
            motion = continue_motion(motion, clip, num_frames - len(motion))
        root = _hip_centre(motion)
        centre = 0.5 * (root.min(axis=0) + root.max(axis=0))
        motion[..., :2] -= centre[:2]
        yaw = rng.uniform(0.0, 2.0 * np.pi)
        rotation = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        motion[..., :2] = motion[..., :2] @ rotation.T
        return motion

    def _draw_trajectories(self, rng) -> np.ndarray:
        cfg = self.config
        (x0, x1), (y0, y1) = cfg.volume
        placed = []
        for person in range(cfg.num_people):
            best, best_gap = None, -np.inf
            for _ in range(60):  # rejection sampling: inside the volume and apart from others
                motion = self._clip_motion(rng, cfg.num_frames)
                root = _hip_centre(motion)[:, :2]
                span_low, span_high = root.min(axis=0), root.max(axis=0)
                low = np.array([x0, y0]) - span_low
                high = np.array([x1, y1]) - span_high
                offset = rng.uniform(np.minimum(low, high), np.maximum(low, high))
                motion[..., :2] += offset
                gap = self._separation(motion, person, placed)
                if gap > best_gap:
                    best, best_gap = motion, gap
                if gap >= cfg.min_separation:
                    break
            placed.append(best)
        if not placed:
            return np.zeros((0, cfg.num_frames, NUM_JOINTS, 3))
        return np.stack(placed)

    def _separation(self, motion, person, placed) -> float:
        """Closest hip-midpoint distance to the people placed so far while both are present."""
        if not placed:
            return np.inf
        root = _hip_centre(motion)[:, :2]
        gap = np.inf
        for other, other_motion in enumerate(placed):
            both = self._present_mask(person) & self._present_mask(other)
            if not both.any():
                continue
            other_root = _hip_centre(other_motion)[:, :2]
            gap = min(gap, np.linalg.norm(root[both] - other_root[both], axis=1).min())
        return gap

    def _present_mask(self, person) -> np.ndarray:
        enter, leave = self.presence[person]
        frames = np.arange(self.config.num_frames)
        return (frames >= enter) & (frames < leave)

    # ---- per-frame rendering ------------------------------------------------------------

    def __len__(self):
        """Return the number of frames."""
        return self.config.num_frames

    def __iter__(self):
        """Iterate over all frames in order."""
        return (self.frame(t) for t in range(len(self)))

    def present(self, t: int) -> np.ndarray:
        """Return the indices of the people present in frame t."""
        return np.nonzero((self.presence[:, 0] <= t) & (t < self.presence[:, 1]))[0]

    def hide(self, person: int, cameras: Sequence[int], frames: Sequence[int],
             joints: Optional[Sequence[int]] = None):
        """Force a person undetected in some cameras over some frames (scripted occlusion).

        `joints` (indices of the 14-joint model): only those are hidden, as a body part
        behind furniture is; None hides the whole person.
        """
        joints = range(NUM_JOINTS) if joints is None else joints
        self._hidden[np.ix_(list(cameras), [person], list(frames), list(joints))] = True

    def hidden_mask(self, t: int) -> np.ndarray:
        """(C, P, 14) bool: the present people's joints a scripted spell hides in frame t."""
        return self._hidden[:, self.present(t), t]

    def ground_truth(self):
        """Return per frame (person ids, joints (P, 14, 3)) for the evaluators."""
        return [(self.person_ids[self.present(t)], self.trajectories[self.present(t), t])
                for t in range(len(self))]

    def frame(self, t: int) -> SyntheticFrame:
        """Generate frame t (0-based); the same (seed, t) always gives the same frame."""
        if not 0 <= t < len(self):
            raise IndexError(f'frame {t} outside 0..{len(self) - 1}')
        cfg, noise = self.config, self.config.noise
        rng = np.random.default_rng([self.seed, 1, t])
        people = self.present(t)
        joints = self.trajectories[people, t] if len(people) else np.zeros((0, NUM_JOINTS, 3))
        num_cams = len(self.rig)
        uv, depth = self.rig.project(joints)        # (C, P, 14, 2), (C, P, 14)
        in_view = self.rig.in_image(uv) & (depth > 0.1)
        occluded = self._occlusion(joints, uv, depth) & in_view if noise.occlusion \
            else np.zeros_like(in_view)
        hidden = self._hidden[:, people, t]  # scripted, per (camera, person, joint)
        missed = rng.random(in_view.shape) < noise.miss_rate
        visible = in_view & ~occluded & ~missed & ~hidden
        uv_noisy = uv + rng.normal(0.0, noise.jitter_px, uv.shape) if noise.jitter_px > 0 else uv
        # A jittered joint must stay inside the image it was detected in.
        visible &= self.rig.in_image(uv_noisy)
        scores = rng.uniform(*noise.score_range, visible.shape)
        limb_weights = rng.uniform(*noise.paf_range, (num_cams, len(people), NUM_LIMBS))
        dropped = rng.random(num_cams) < noise.camera_drop_rate

        per_camera, candidates, owners, segments, segment_owners = [], [], [], [], []
        limb_a = np.array([a for a, _ in LIMBS])
        limb_b = np.array([b for _, b in LIMBS])
        for cam in range(num_cams):
            width, height = self.rig.image_sizes[cam]
            cam_cands, cam_owners = [], []
            num_false = rng.poisson(noise.false_peaks, NUM_JOINTS) if noise.false_peaks > 0 \
                else np.zeros(NUM_JOINTS, int)
            for joint in range(NUM_JOINTS):
                seen = visible[cam, :, joint]
                true = np.column_stack([uv_noisy[cam, seen, joint], scores[cam, seen, joint]])
                false = np.column_stack([rng.uniform(0, width - 1, num_false[joint]),
                                         rng.uniform(0, height - 1, num_false[joint]),
                                         rng.uniform(*noise.false_peak_score, num_false[joint])])
                cam_cands.append(np.concatenate([true, false]).reshape(-1, 3))
                cam_owners.append(np.concatenate([self.person_ids[people][seen],
                                                  -np.ones(num_false[joint], int)]))
            both = visible[cam][:, limb_a] & visible[cam][:, limb_b]  # (P, L)
            cam_segs = []
            for limb in range(NUM_LIMBS):
                seen = both[:, limb]
                cam_segs.append(np.column_stack([
                    uv_noisy[cam, seen, limb_a[limb]], uv_noisy[cam, seen, limb_b[limb]],
                    limb_weights[cam, seen, limb]]).reshape(-1, 5))
            candidates.append(cam_cands)
            owners.append(cam_owners)
            segments.append(cam_segs)
            segment_owners.append([self.person_ids[people][both[:, limb]]
                                   for limb in range(NUM_LIMBS)])
            if dropped[cam] or cfg.detection_model != 'synthetic':
                per_camera.append(None)
                continue
            size = (int(width), int(height))
            conf = render.render_confidence(cam_cands, size, cfg.stride, cfg.sigma_px)
            paf = render.render_paf(cam_segs, size, cfg.stride,
                                    cfg.paf_half_width_px or cfg.stride)
            per_camera.append(PartFields(conf, paf, cfg.stride))
        frame = SyntheticFrame(t, None, self.person_ids[people], joints, visible, in_view,
                               occluded, candidates, owners, segments, segment_owners)
        if cfg.detection_model != 'synthetic':
            frame.body25 = self._measured_detections(frame, uv, depth)
            half_width = cfg.paf_half_width_px or cfg.stride
            per_camera = [None if dropped[cam] else to_part_fields(
                frame.body25[cam], tuple(self.rig.image_sizes[cam]), cfg.stride, cfg.sigma_px,
                half_width, head_map=cfg.head_map) for cam in range(num_cams)]
        if all(f is None for f in per_camera):  # FrameFields needs one camera: keep the first
            per_camera[0] = PartFields(*self._empty_fields(0), cfg.stride)
        frame.fields = FrameFields.stack(per_camera, stamp=t / cfg.fps)
        return frame

    def _measured_detections(self, frame: SyntheticFrame, uv, depth) -> list:
        """Per camera the BODY_25 detections of the measured model (`data.detection_model`).

        The model sees every in-view joint not hidden by a scripted spell, occluded or not,
        and decides itself what it misses; the scene's own misses and false peaks are unused.
        """
        model = MeasuredDetectionModel.from_record()
        rng = np.random.default_rng([self.seed, 2, frame.index])  # apart from the scene's draws
        jitter = self.config.noise.jitter_px
        mid_uv, mid_depth = self.rig.project(_hip_centre(frame.joints))
        focal = self.rig.K[:, 0, 0]
        hidden = self._hidden[:, self.present(frame.index), frame.index]     # (C, P, 14)
        num_people = len(frame.person_ids)
        hips = [_J['left_hip'], _J['right_hip']]
        extra_uv = extra_depth = None
        if self.config.ears_and_toes:
            extra_uv, extra_depth = self.rig.project(ears_and_big_toes(frame.joints))
            extra_in_view = self.rig.in_image(extra_uv) & (extra_depth > 0.1)
        out = []
        for cam in range(len(self.rig)):
            size = tuple(int(v) for v in self.rig.image_sizes[cam])
            uv25 = np.zeros((num_people, BODY25_NUM_JOINTS, 2))
            depth25 = np.ones((num_people, BODY25_NUM_JOINTS))
            in_view25 = np.zeros((num_people, BODY25_NUM_JOINTS), bool)
            covered25 = np.zeros((num_people, BODY25_NUM_JOINTS), bool)
            hidden25 = np.zeros((num_people, BODY25_NUM_JOINTS), bool)
            for body25, ours in BODY25_FROM_JOINTS14.items():
                uv25[:, body25], depth25[:, body25] = uv[cam, :, ours], depth[cam, :, ours]
                in_view25[:, body25] = frame.in_view[cam, :, ours]
                covered25[:, body25] = frame.occluded[cam, :, ours]
                hidden25[:, body25] = hidden[cam, :, ours]
            uv25[:, BODY25_MID_HIP], depth25[:, BODY25_MID_HIP] = mid_uv[cam], mid_depth[cam]
            in_view25[:, BODY25_MID_HIP] = frame.in_view[cam][:, hips].any(axis=1)
            covered25[:, BODY25_MID_HIP] = frame.occluded[cam][:, hips].all(axis=1)
            hidden25[:, BODY25_MID_HIP] = hidden[cam][:, hips].all(axis=1)
            if extra_uv is not None:   # ears covered with the nose, big toes with the ankles
                near = [_J['nose'], _J['nose'], _J['left_ankle'], _J['right_ankle']]
                extra = list(BODY25_EARS_AND_TOES)
                uv25[:, extra], depth25[:, extra] = extra_uv[cam], extra_depth[cam]
                in_view25[:, extra] = extra_in_view[cam]
                covered25[:, extra] = frame.occluded[cam][:, near]
            noisy = uv25 + rng.normal(0.0, jitter, uv25.shape) if jitter > 0 else uv25
            reported = in_view25 & ~hidden25 \
                & np.all((noisy >= 0) & (noisy <= np.asarray(size) - 1.0), axis=-1)
            people_of = [np.flatnonzero(reported[:, j]) for j in range(BODY25_NUM_JOINTS)]
            out.append(model.detections(
                rng, [noisy[p, j] for j, p in enumerate(people_of)], people_of,
                [covered25[p, j] for j, p in enumerate(people_of)], uv25,
                focal[cam] / np.maximum(depth25, 0.1), in_view25 & ~hidden25, size))
        return out

    def _empty_fields(self, cam):
        rows, cols = render.field_shape(tuple(self.rig.image_sizes[cam]), self.config.stride)
        return (np.zeros((NUM_JOINTS, rows, cols), np.float32),
                np.zeros((NUM_LIMBS, 2, rows, cols), np.float32))

    def _occlusion(self, joints, uv, depth) -> np.ndarray:
        """Mask (C, P, 14): joint hidden behind another, closer person's body capsule."""
        num_cams, num_people = depth.shape[:2]
        if num_people < 2:
            return np.zeros(depth.shape, bool)
        # Hip midpoint appended so that the torso capsule has its lower end.
        mid_uv, mid_depth = self.rig.project(_hip_centre(joints))
        uv_ext = np.concatenate([uv, mid_uv[:, :, None]], axis=2)         # (C, P, 15, 2)
        depth_ext = np.concatenate([depth, mid_depth[:, :, None]], axis=2)
        cap_a = np.array([a for a, _, _ in BODY_CAPSULES])
        cap_b = np.array([b for _, b, _ in BODY_CAPSULES])
        radius = np.array([r for _, _, r in BODY_CAPSULES]) * self.config.noise.occlusion_scale
        a, b = uv_ext[:, :, cap_a], uv_ext[:, :, cap_b]                   # (C, Q, K, 2)
        da, db = depth_ext[:, :, cap_a], depth_ext[:, :, cap_b]           # (C, Q, K)
        point = uv[:, :, :, None, None, :]                                # (C, P, J, 1, 1, 2)
        seg = (b - a)[:, None, None]                                      # (C, 1, 1, Q, K, 2)
        rel = point - a[:, None, None]
        length2 = np.maximum((seg ** 2).sum(-1), 1e-9)
        along = np.clip((rel * seg).sum(-1) / length2, 0.0, 1.0)          # (C, P, J, Q, K)
        closest = a[:, None, None] + along[..., None] * seg
        dist = np.linalg.norm(point - closest, axis=-1)
        cap_depth = da[:, None, None] + along * (db - da)[:, None, None]
        focal = self.rig.K[:, 0, 0].reshape(num_cams, 1, 1, 1, 1)
        with np.errstate(divide='ignore', invalid='ignore'):
            radius_px = focal * radius / cap_depth
            covers = (dist < radius_px) & (cap_depth > 0.1) \
                & (cap_depth + radius < depth[..., None, None])
        others = ~np.eye(num_people, dtype=bool)[None, :, None, :, None]  # not oneself
        return np.any(covers & others, axis=(3, 4))


# --------------------------------------------------------------------------------------------
# Writer to the Shelf detection layout (OpenPose BODY_25 candidates + PAF score matrices)
# --------------------------------------------------------------------------------------------

# BODY_25 joint -> 14-joint index; 8 (MidHip) is the hip midpoint; the rest stay empty.
BODY25_FROM_JOINTS14 = {0: _J['nose'], 1: _J['neck'], 2: _J['right_shoulder'],
                        3: _J['right_elbow'], 4: _J['right_wrist'], 5: _J['left_shoulder'],
                        6: _J['left_elbow'], 7: _J['left_wrist'], 9: _J['right_hip'],
                        10: _J['right_knee'], 11: _J['right_ankle'], 12: _J['left_hip'],
                        13: _J['left_knee'], 14: _J['left_ankle']}
BODY25_MID_HIP = 8
BODY25_NUM_JOINTS = 25
BODY25_LIMBS = ((1, 8), (9, 10), (10, 11), (8, 9), (8, 12), (12, 13), (13, 14), (1, 2), (2, 3),
                (3, 4), (2, 17), (1, 5), (5, 6), (6, 7), (5, 18), (1, 0), (0, 15), (0, 16),
                (15, 17), (16, 18), (14, 19), (19, 20), (14, 21), (11, 22), (22, 23), (11, 24))
# Our neck-hip limbs run through MidHip in BODY_25: the MidHip-hip link carries their weight
# and neck-MidHip is certain, so a reader composing the chain by max-min gets it back.
_VIA_MID_HIP = {(BODY25_MID_HIP, 9): (_J['neck'], _J['right_hip']),
                (BODY25_MID_HIP, 12): (_J['neck'], _J['left_hip'])}


def _body25_candidates(frame: SyntheticFrame, cam: int, mid_hip_uv: np.ndarray, image_size):
    """One camera's BODY_25 candidates (25 arrays (n, 3), pixels) and their owners' ids.

    MidHip is emitted for every person with at least one detected hip: the mean of the two
    hip detections, or the projected true hip midpoint when only one hip was detected.
    """
    cands = [np.zeros((0, 3))] * BODY25_NUM_JOINTS
    owners = [np.zeros(0, int)] * BODY25_NUM_JOINTS
    for body25, ours in BODY25_FROM_JOINTS14.items():
        cands[body25], owners[body25] = frame.candidates[cam][ours], frame.owners[cam][ours]
    hips = frame.visible[cam][:, [_J['left_hip'], _J['right_hip']]]
    with_hip = hips.any(axis=1)
    mid = np.column_stack([mid_hip_uv[with_hip], np.ones(with_hip.sum())])
    for row, person in enumerate(np.nonzero(with_hip)[0]):
        pid = frame.person_ids[person]
        found = [frame.candidates[cam][j][frame.owners[cam][j] == pid]
                 for j in (_J['left_hip'], _J['right_hip'])]
        found = [f[0] for f in found if len(f)]
        if len(found) == 2:
            mid[row, :2] = 0.5 * (found[0][:2] + found[1][:2])
        mid[row, 2] = min(f[2] for f in found)
    mid[:, :2] = np.clip(mid[:, :2], 0.0, np.asarray(image_size, float) - 1.0)
    cands[BODY25_MID_HIP] = mid
    owners[BODY25_MID_HIP] = frame.person_ids[with_hip]
    return cands, owners


def _body25_detections(frame: SyntheticFrame, cam: int, mid_hip_uv: np.ndarray, image_size):
    """One camera's BODY_25 candidates (`_body25_candidates`) and PAF score matrices."""
    cands, owners = _body25_candidates(frame, cam, mid_hip_uv, image_size)

    # Affinity of a candidate pair: the rendered limb weight where both belong to one person.
    weight_of = {}
    for limb, (a, b) in enumerate(LIMBS):
        for pid, seg in zip(frame.segment_owners[cam][limb], frame.segments[cam][limb]):
            weight_of[(a, b, int(pid))] = float(seg[4])
    ours = dict(BODY25_FROM_JOINTS14)
    pafs = []
    for a, b in BODY25_LIMBS:
        same = (owners[a][:, None] == owners[b][None, :]) & (owners[a][:, None] >= 0)
        scores = np.zeros(same.shape)
        for i, k in zip(*np.nonzero(same)):
            pid = int(owners[a][i])
            if (a, b) in _VIA_MID_HIP:
                key = _VIA_MID_HIP[(a, b)] + (pid,)
            elif a in ours and b in ours:
                key = (ours[a], ours[b], pid)
            else:  # neck-MidHip: certain whenever both exist
                scores[i, k] = 1.0
                continue
            scores[i, k] = weight_of.get(key, 0.0)
        pafs.append(scores)
    return cands, pafs


def write_detection_layout(scene: SyntheticScene, out_dir, frames: Optional[Sequence[int]] = None,
                           write_ground_truth: bool = True, calibration_rig=None):
    """Write a scene in the Shelf detection layout (docs/data_formats.md).

    `calibration.json` (per camera K, RT, imgSize), `detections/<camera>.txt` with OpenPose
    BODY_25 candidates (normalised to [0, 1] by (width - 1, height - 1)) and per BODY_25 limb a
    PAF score matrix between candidates: the limb's rendered affinity where both candidates
    belong to the same person and the limb was detected, else 0. Eyes, ears and feet stay
    empty. With `write_ground_truth`, `ground_truth.json` holds per frame the ids and 14-joint
    3D positions (metres) of the people present. `calibration_rig` (default the scene's rig)
    is the calibration written: a miscalibrated family's `tracker_rig`, whose cameras are
    those of the scene, off by its calibration error.
    """
    out_dir = Path(out_dir)
    (out_dir / 'detections').mkdir(parents=True, exist_ok=True)
    frames = list(range(len(scene)) if frames is None else frames)
    calibration = {}
    for cam in (calibration_rig or scene.rig).cameras:
        rt = np.hstack([cam.R, cam.t[:, None]])
        calibration[cam.name] = {'K': cam.K.ravel().tolist(), 'RT': rt.ravel().tolist(),
                                 'imgSize': [int(cam.width), int(cam.height)]}
        if np.any(cam.dist):
            calibration[cam.name]['dist'] = np.asarray(cam.dist, float).tolist()
    (out_dir / 'calibration.json').write_text(json.dumps(calibration, indent=1))
    lines = [[f'4\t{len(frames)}'] for _ in scene.rig.cameras]  # skeleton type 4: BODY_25
    ground_truth = []
    for t in frames:
        frame = scene.frame(t)
        ground_truth.append({'frame': int(t), 'ids': frame.person_ids.tolist(),
                             'joints': np.round(frame.joints, 5).tolist()})
        mid_hip_uv, _ = scene.rig.project(_hip_centre(frame.joints))
        for cam_index, cam in enumerate(scene.rig.cameras):
            if frame.body25 is not None:   # a detection model's own BODY_25 output
                cands, pafs = frame.body25[cam_index].joints, frame.body25[cam_index].pafs
            else:
                cands, pafs = _body25_detections(frame, cam_index, mid_hip_uv[cam_index],
                                                 (cam.width, cam.height))
            out = lines[cam_index]
            scale = np.array([cam.width - 1, cam.height - 1, 1.0])
            for joint in cands:
                out.append(str(len(joint)))
                out.extend(' '.join(f'{v:.7f}' for v in row) for row in (joint / scale).T)
            for scores in pafs:
                out.extend(' '.join(f'{v:.6f}' for v in row) for row in scores)
    for cam_index, cam in enumerate(scene.rig.cameras):
        text = '\n'.join(lines[cam_index]) + '\n'
        (out_dir / 'detections' / f'{cam.name}.txt').write_text(text)
    if write_ground_truth:
        (out_dir / 'ground_truth.json').write_text(json.dumps(ground_truth))
