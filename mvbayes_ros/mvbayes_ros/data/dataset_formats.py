# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Readers for the public Shelf/Campus layouts that users bring (VoxelPose, mmpose releases).

- `actorsGT.mat` (Belagiannis et al.): `actor3D` is 1 x actors, each a cell per frame holding
  a 14 x 3 array in the Belagiannis joint order (metres), empty where the actor is absent.
  `read_actors_gt` returns {frame: data.shelf.GroundTruthFrame} in the 15-joint GT layout (the
  mid-hip appended as the mean of the hips), so `evaluation.pcp` scores it directly.
  `actor2D` (per actor, frame and camera a 14 x 2 array) is read by `read_actors_gt_2d`.
- VoxelPose calibration json (`R`, `T` in mm, `fx fy cx cy k p`): `core.cameras.load_calibration`.
- VoxelPose 2D prediction pickles (`pred_<dataset>_maskrcnn_hrnet_coco.pkl`): a dict with keys
  `"<camera>_<frame>"` (VoxelPose builds them as '{}_{}'.format(camera, frame)) -> list of
  {'pred': 17 x 3 COCO keypoints (x px, y px, score)}. `read_voxelpose_predictions` returns
  {(camera, frame): (P, 17, 3)}; `coco_to_part_fields` renders one image's poses as part fields.
- Image folders: one sub-folder per camera (`Camera0`, `Camera1`, ...), images numbered by
  frame (`img_000300.png`, `campus4-c0-00300.png`). `list_camera_images` pairs them by frame.
"""
from pathlib import Path
import pickle
import re
from typing import Dict, List, Sequence, Tuple

import numpy as np

from .render import DEFAULT_SIGMA_PX, DEFAULT_STRIDE, render_confidence, render_paf
from .shelf import GroundTruthFrame
from ..core.fields import PartFields
from ..core.skeleton import JOINT_INDEX, JOINT_NAMES, LIMB_JOINT_NAMES

COCO_JOINT_NAMES = (
    'nose', 'left_eye', 'right_eye', 'left_ear', 'right_ear', 'left_shoulder', 'right_shoulder',
    'left_elbow', 'right_elbow', 'left_wrist', 'right_wrist', 'left_hip', 'right_hip',
    'left_knee', 'right_knee', 'left_ankle', 'right_ankle',
)
_COCO = {name: i for i, name in enumerate(COCO_JOINT_NAMES)}
_HEAD_SOURCES = ('nose', 'left_eye', 'right_eye', 'left_ear', 'right_ear')
IMAGE_SUFFIXES = ('.png', '.jpg', '.jpeg', '.bmp')


def _load_mat(path: Path) -> dict:
    import scipy.io
    try:
        return scipy.io.loadmat(str(path))
    except (OSError, ValueError, NotImplementedError, scipy.io.matlab.MatReadError) as err:
        raise ValueError(f'cannot read MATLAB file {path}: {err}') from err


def _actor_cells(mat: dict, key: str, path: Path):
    if key not in mat:
        found = sorted(k for k in mat if not k.startswith('__'))
        raise ValueError(f'{path}: no variable {key!r} (found {found})')
    actors = np.asarray(mat[key])
    if actors.dtype != object or actors.ndim != 2 or actors.shape[0] != 1:
        raise ValueError(f'{path}: {key} must be a 1 x actors cell array, got {actors.shape}')
    return [np.asarray(actors[0, a]).reshape(-1) for a in range(actors.shape[1])]


def _unwrap(cell):
    """MATLAB cells nest one level of object arrays; return the numeric array inside."""
    value = cell
    while isinstance(value, np.ndarray) and value.dtype == object:
        if value.size != 1:
            raise ValueError(f'unexpected nested cell of shape {value.shape}')
        value = value.reshape(-1)[0]
    return np.asarray(value, float)


def read_actors_gt(path, first_frame: int = 0) -> Dict[int, GroundTruthFrame]:
    """Read the 3D ground truth of an `actorsGT.mat` into {frame: GroundTruthFrame}.

    Actor a gets id a (0 = A1). Frame numbers start at `first_frame` for the first cell.
    """
    path = Path(path)
    actors = _actor_cells(_load_mat(path), 'actor3D', path)
    num_frames = {len(frames) for frames in actors}
    if len(num_frames) != 1:
        raise ValueError(f'{path}: actors have different numbers of frames {num_frames}')
    frames = {first_frame + f: GroundTruthFrame() for f in range(num_frames.pop())}
    for actor, cells in enumerate(actors):
        for index, cell in enumerate(cells):
            try:
                joints = _unwrap(cell)
            except ValueError as err:
                raise ValueError(f'{path}: actor3D actor {actor} frame {index}: {err}') from err
            if joints.size == 0:
                continue
            if joints.shape != (14, 3) or not np.isfinite(joints).all():
                raise ValueError(f'{path}: actor3D actor {actor} frame {index}: expected a '
                                 f'finite 14 x 3 array, got {joints.shape}')
            gt = frames[first_frame + index]
            gt.joints[actor] = np.vstack([joints, 0.5 * (joints[2] + joints[3])])
            gt.valid[actor] = np.ones(15, bool)
    return frames


def read_actors_gt_2d(path, first_frame: int = 0) -> Dict[int, Dict[int, Dict[int, np.ndarray]]]:
    """Read `actor2D` into {frame: {actor: {camera: (14, 2) pixels}}} (absent entries left out)."""
    path = Path(path)
    actors = _actor_cells(_load_mat(path), 'actor2D', path)
    out: Dict[int, Dict[int, Dict[int, np.ndarray]]] = {}
    for actor, cells in enumerate(actors):
        for index, cell in enumerate(cells):
            cameras = np.asarray(cell)
            while cameras.dtype == object and cameras.size == 1 and \
                    np.asarray(cameras.reshape(-1)[0]).dtype == object:
                cameras = np.asarray(cameras.reshape(-1)[0])
            for camera, entry in enumerate(cameras.reshape(-1)):
                joints = np.asarray(entry, float)
                if joints.size == 0:
                    continue
                if joints.shape != (14, 2):
                    raise ValueError(f'{path}: actor2D actor {actor} frame {index} camera '
                                     f'{camera}: expected 14 x 2, got {joints.shape}')
                out.setdefault(first_frame + index, {}).setdefault(actor, {})[camera] = joints
    return out


def read_voxelpose_predictions(path) -> Dict[Tuple[int, int], np.ndarray]:
    """Read a VoxelPose 2D prediction pickle into {(camera, frame): (P, 17, 3)}."""
    path = Path(path)
    try:
        with path.open('rb') as handle:
            data = pickle.load(handle)  # noqa: S301 - the user's own dataset file
    except (OSError, pickle.UnpicklingError, EOFError) as err:
        raise ValueError(f'cannot read prediction pickle {path}: {err}') from err
    if not isinstance(data, dict):
        raise ValueError(f'{path}: expected a dict, got {type(data).__name__}')
    out = {}
    for key, people in data.items():
        match = re.fullmatch(r'(\d+)_(\d+)', str(key))
        if not match:
            raise ValueError(f'{path}: key {key!r} is not "<camera>_<frame>"')
        poses = []
        for n, person in enumerate(people):
            pred = person.get('pred') if isinstance(person, dict) else person
            pred = np.asarray(pred, float)
            if pred.shape != (17, 3) or not np.isfinite(pred).all():
                raise ValueError(f'{path}: key {key!r} person {n}: expected finite 17 x 3 COCO '
                                 f'keypoints, got {pred.shape}')
            poses.append(pred)
        out[(int(match[1]), int(match[2]))] = np.array(poses).reshape(-1, 17, 3)
    return out


def coco_to_joints(poses: np.ndarray) -> np.ndarray:
    """Map COCO keypoints (P, 17, 3) to the 14-joint model (P, 14, 3) [x, y, score].

    The neck is the shoulder midpoint (score: the lower shoulder score); the nose keeps the
    nose keypoint (the other head points feed the nose map in `coco_to_part_fields`).
    """
    poses = np.asarray(poses, float).reshape(-1, 17, 3)
    out = np.zeros((len(poses), len(JOINT_NAMES), 3))
    for name in JOINT_NAMES:
        if name == 'neck':
            left, right = poses[:, _COCO['left_shoulder']], poses[:, _COCO['right_shoulder']]
            out[:, JOINT_INDEX[name], :2] = 0.5 * (left[:, :2] + right[:, :2])
            out[:, JOINT_INDEX[name], 2] = np.minimum(left[:, 2], right[:, 2])
        else:
            out[:, JOINT_INDEX[name]] = poses[:, _COCO[name]]
    return out


def coco_to_part_fields(poses: np.ndarray, image_size: Tuple[int, int],
                        stride: float = DEFAULT_STRIDE, sigma_px: float = DEFAULT_SIGMA_PX,
                        half_width_px: float = None, min_score: float = 0.1) -> PartFields:
    """Render one image's COCO poses (P, 17, 3) as 14-joint part fields.

    Each keypoint with score >= min_score is a confidence candidate (the head map takes the
    nose, eyes and ears, as for BODY_25); each limb of a person gets a PAF segment weighted by
    the lower score of its two joints.
    """
    poses = np.asarray(poses, float).reshape(-1, 17, 3)
    joints = coco_to_joints(poses)
    candidates = []
    for name in JOINT_NAMES:
        if name == 'nose':
            points = poses[:, [_COCO[h] for h in _HEAD_SOURCES]].reshape(-1, 3)
        else:
            points = joints[:, JOINT_INDEX[name]]
        candidates.append(points[points[:, 2] >= min_score])
    segments = []
    for a, b in LIMB_JOINT_NAMES:
        ja, jb = joints[:, JOINT_INDEX[a]], joints[:, JOINT_INDEX[b]]
        weight = np.minimum(ja[:, 2], jb[:, 2])
        keep = weight >= min_score
        segments.append(np.c_[ja[keep, :2], jb[keep, :2], weight[keep]])
    half_width = float(stride) if half_width_px is None else half_width_px
    fields = PartFields(render_confidence(candidates, image_size, stride, sigma_px),
                        render_paf(segments, image_size, stride, half_width), float(stride))
    fields.validate()
    return fields


def _frame_number(path: Path) -> int:
    numbers = re.findall(r'\d+', path.stem)
    if not numbers:
        raise ValueError(f'image {path} has no frame number in its name')
    return int(numbers[-1])


def list_camera_images(root, cameras: Sequence[str] = None
                       ) -> Tuple[List[str], Dict[int, List[Path]]]:
    """List a per-camera image folder: returns (camera folder names, {frame: [path per camera]}).

    Camera folders are the sub-folders of root (sorted by their number, e.g. Camera0..CameraN)
    unless `cameras` names them. Frames are the last number in each file name; only frames
    present in every camera are returned, in increasing order.
    """
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f'image folder {root} does not exist')
    if cameras is None:
        folders = [p for p in root.iterdir() if p.is_dir()]
        folders.sort(key=lambda p: (int(re.findall(r'\d+', p.name)[-1])
                                    if re.findall(r'\d+', p.name) else -1, p.name))
    else:
        folders = [root / name for name in cameras]
    if not folders:
        raise ValueError(f'image folder {root} has no camera sub-folders')
    per_camera = []
    for folder in folders:
        if not folder.is_dir():
            raise ValueError(f'camera folder {folder} does not exist')
        images = {}
        for image in folder.iterdir():
            if image.suffix.lower() not in IMAGE_SUFFIXES:
                continue
            frame = _frame_number(image)
            if frame in images:
                raise ValueError(f'{folder}: two images for frame {frame}: '
                                 f'{images[frame].name} and {image.name}')
            images[frame] = image
        if not images:
            raise ValueError(f'camera folder {folder} has no images ({", ".join(IMAGE_SUFFIXES)})')
        per_camera.append(images)
    common = sorted(set.intersection(*(set(images) for images in per_camera)))
    return [f.name for f in folders], {frame: [images[frame] for images in per_camera]
                                       for frame in common}
