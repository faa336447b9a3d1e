# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Readers for the Shelf benchmark as the 4D Association Graph repository lays it out.

Layout of a Shelf folder (the files may also be gzip-compressed, with a `.gz` suffix):

- `calibration.json`: cameras "0".."4" (`K`, `RT`, `imgSize`), read by
  `core.cameras.load_calibration`.
- `detections/<camera>.txt`: OpenPose BODY_25 output per frame, whitespace separated. Header
  `<skeleton type> <number of frames>`; per frame, for each of the 25 joints a count n and a
  3 x n block (rows x, y, score; x, y normalised by (width - 1), (height - 1)), then for each
  of the 26 limbs an n_a x n_b matrix of affinity scores (sizes from the joint counts).
- `gt_frames_300_450.txt`: header `15 <number of frames>`; per frame the number of people,
  then per person its id and a 4 x 15 block (x, y, z in metres, validity flag).

The detection files cover dataset frames 300..600 (`FIRST_FRAME`), the ground truth 300..450.
"""
from dataclasses import dataclass, field
import gzip
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

from .body25 import BODY25_LIMBS, Body25Detections, NUM_BODY25_JOINTS
from ..core.cameras import CameraRig, load_calibration

FIRST_FRAME = 300   # dataset frame number of the first frame in the detection files
FRAME_RATE = 25.0   # Hz
BODY25_SKELETON_TYPE = 4  # first header value of a detection file (4D Association's SkelType)
# Normalised candidate coordinates may stray this far beyond [0, 1] (sub-pixel rounding, peaks
# at the border); anything further is taken for pixel coordinates, a common mistake.
COORDINATE_SLACK = 0.5 + 0.05
NUM_GT_JOINTS = 15
GT_JOINT_NAMES = (
    'right_ankle', 'right_knee', 'right_hip', 'left_hip', 'left_knee', 'left_ankle',
    'right_wrist', 'right_elbow', 'right_shoulder', 'left_shoulder', 'left_elbow',
    'left_wrist', 'bottom_head', 'top_head', 'mid_hip',
)


class _Tokens:
    """Whitespace-separated numbers of a text file, remembering each one's line number."""

    def __init__(self, path: Path):
        self.path = path
        values, lines = [], []
        text = read_text(path).splitlines()
        self.num_lines = len(text)
        for number, line in enumerate(text, start=1):
            words = line.split()
            values.extend(words)
            lines.extend([number] * len(words))
        self.words = values
        self.lines = lines
        self.pos = 0

    def where(self, pos: int = None) -> str:
        """'file:line' of the token at `pos` (default: the next one), or of the end of file."""
        pos = self.pos if pos is None else pos
        if pos < len(self.lines):
            return f'{self.path}:{self.lines[pos]}'
        return f'{self.path}:{self.num_lines} (end of file)'

    def floats(self, count: int, what: str) -> np.ndarray:
        if self.pos + count > len(self.words):
            raise ValueError(f'{self.where()}: file ends while reading {what} '
                             f'({count} values expected)')
        chunk = self.words[self.pos:self.pos + count]
        try:
            values = np.array(chunk, dtype=float)
        except ValueError as err:
            bad = next(i for i, w in enumerate(chunk) if not _is_float(w))
            self.pos += bad
            raise ValueError(f'{self.where()}: {what}: not a number {chunk[bad]!r}') from err
        if not np.isfinite(values).all():
            self.pos += int(np.argmin(np.isfinite(values)))
            raise ValueError(f'{self.where()}: {what}: NaN or inf')
        self.pos += count
        return values

    def count(self, what: str) -> int:
        value = self.floats(1, what)[0]
        if value < 0 or value != int(value):
            raise ValueError(f'{self.where_previous()}: {what} must be a non-negative integer, '
                             f'got {value}')
        return int(value)

    def where_previous(self) -> str:
        self.pos -= 1
        text = self.where()
        self.pos += 1
        return text

    def at_end(self) -> bool:
        return self.pos >= len(self.words)


def _is_float(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def read_text(path: Path) -> str:
    """Return a text file's contents (gzip-compressed when it ends in .gz); errors name it."""
    try:
        if path.suffix == '.gz':
            with gzip.open(path, 'rt') as handle:
                return handle.read()
        return path.read_text()
    except (OSError, UnicodeDecodeError, EOFError) as err:
        raise ValueError(f'cannot read {path}: {err}') from err


def resolve(path) -> Path:
    """Return `path`, or `path` + '.gz' when only the compressed file exists."""
    path = Path(path)
    if path.exists():
        return path
    packed = path.with_name(path.name + '.gz')
    if packed.exists():
        return packed
    raise ValueError(f'file not found: {path} (nor {packed.name})')


def read_detections(path, image_size: Tuple[int, int]) -> List[Body25Detections]:
    """Read one camera's BODY_25 detection file; coordinates are returned in pixels.

    image_size is the camera's (width, height); normalised x, y are multiplied by
    (width - 1) and (height - 1) as the format prescribes.
    """
    path = resolve(path)
    tokens = _Tokens(path)
    skeleton = tokens.count('skeleton type')
    if skeleton != BODY25_SKELETON_TYPE:
        raise ValueError(f'{tokens.where_previous()}: skeleton type {skeleton}: only OpenPose '
                         f'BODY_25 (type {BODY25_SKELETON_TYPE}) is supported')
    num_frames = tokens.count('number of frames')
    scale = np.array([image_size[0] - 1, image_size[1] - 1, 1.0])
    frames = []
    for frame in range(num_frames):
        joints = []
        for j in range(NUM_BODY25_JOINTS):
            what = f'frame {frame} joint {j}'
            n = tokens.count(f'{what} candidate count')
            start = tokens.pos
            block = tokens.floats(3 * n, f'{what} candidates').reshape(3, n)
            outside = np.flatnonzero((np.abs(block[:2] - 0.5) > COORDINATE_SLACK).any(axis=0))
            if len(outside):
                k = int(outside[0])
                row = 0 if abs(block[0, k] - 0.5) > COORDINATE_SLACK else 1
                raise ValueError(
                    f'{tokens.where(start + row * n + k)}: {what} candidate {k}: '
                    f'{"xy"[row]} = {block[row, k]:g} is not a normalised image coordinate '
                    '(the layout stores x / (width - 1) and y / (height - 1), in [0, 1])')
            joints.append(block.T * scale)
        pafs = []
        for k, (a, b) in enumerate(BODY25_LIMBS):
            shape = (len(joints[a]), len(joints[b]))
            values = tokens.floats(shape[0] * shape[1], f'frame {frame} limb {k} ({a}, {b}) '
                                   f'{shape[0]} x {shape[1]} scores')
            pafs.append(values.reshape(shape))
        dets = Body25Detections(joints, pafs)
        dets.validate(f'{path}, frame {frame}')
        frames.append(dets)
    if not tokens.at_end():
        raise ValueError(f'{tokens.where()}: unexpected data after {num_frames} frames')
    return frames


def detections_path(root, camera_name: str) -> Path:
    """Return the detection file of a camera: root/detections/<name>.txt (or .txt.gz)."""
    return Path(root) / 'detections' / f'{camera_name}.txt'


def read_camera_detections(root, rig: CameraRig) -> List[List[Body25Detections]]:
    """Read detections/<camera>.txt of every calibrated camera: [camera][frame].

    Errors name the camera whose file is missing (and the files that are there) and, when
    the cameras disagree, every file's frame count.
    """
    root = Path(root)
    folder = root / 'detections'
    detections = []
    for camera in rig.cameras:
        path = detections_path(root, camera.name)
        try:
            path = resolve(path)
        except ValueError:
            found = sorted(p.name for p in folder.glob('*.txt*')) if folder.is_dir() else []
            raise ValueError(f'camera {camera.name!r} of the calibration has no detection file '
                             f'{path} (found in {folder}: '
                             f'{", ".join(found) if found else "nothing"})') from None
        detections.append(read_detections(path, (camera.width, camera.height)))
    counts = [len(d) for d in detections]
    if len(set(counts)) != 1:
        listing = ', '.join(f'{detections_path(root, c.name).name}: {n}'
                            for c, n in zip(rig.cameras, counts))
        raise ValueError(f'{folder}: the cameras have different numbers of frames ({listing}); '
                         'every camera needs one entry per frame')
    return detections


@dataclass
class GroundTruthFrame:
    """The annotated people of one frame: id -> (15, 3) joints in metres and (15,) validity."""

    joints: Dict[int, np.ndarray] = field(default_factory=dict)
    valid: Dict[int, np.ndarray] = field(default_factory=dict)


def read_ground_truth(path, first_frame: int = FIRST_FRAME) -> Dict[int, GroundTruthFrame]:
    """Read a Shelf ground-truth file into {dataset frame number: GroundTruthFrame}."""
    path = resolve(path)
    tokens = _Tokens(path)
    num_joints = tokens.count('number of joints')
    if num_joints != NUM_GT_JOINTS:
        raise ValueError(f'{tokens.where_previous()}: expected {NUM_GT_JOINTS} joints, '
                         f'got {num_joints}')
    num_frames = tokens.count('number of frames')
    frames = {}
    for index in range(num_frames):
        gt = GroundTruthFrame()
        num_people = tokens.count(f'frame {index} number of people')
        for _ in range(num_people):
            person = tokens.count(f'frame {index} person id')
            if person in gt.joints:
                raise ValueError(f'{tokens.where_previous()}: person {person} appears twice '
                                 f'in frame {index}')
            block = tokens.floats(4 * num_joints, f'frame {index} person {person} joints')
            block = block.reshape(4, num_joints)
            gt.joints[person] = block[:3].T.copy()
            gt.valid[person] = block[3] > 0.5
        frames[first_frame + index] = gt
    if not tokens.at_end():
        raise ValueError(f'{tokens.where()}: unexpected data after {num_frames} frames')
    return frames


@dataclass
class ShelfDataset:
    """Calibration, per-camera detections and (optional) ground truth of a Shelf folder."""

    rig: CameraRig
    detections: List[List[Body25Detections]]  # [camera][frame index]
    frames: List[int]                          # dataset frame numbers
    ground_truth: Dict[int, GroundTruthFrame]
    frame_rate: float = FRAME_RATE

    def frame_detections(self, index: int) -> List[Body25Detections]:
        """All cameras' detections of the frame with position `index` in `frames`."""
        return [per_camera[index] for per_camera in self.detections]


def load_shelf(root, gt_name: str = 'gt_frames_300_450.txt') -> ShelfDataset:
    """Load a Shelf folder (plain or gzip-compressed files, see the module docstring)."""
    root = Path(root)
    rig = load_calibration(resolve(root / 'calibration.json'))
    detections = read_camera_detections(root, rig)
    frames = list(range(FIRST_FRAME, FIRST_FRAME + len(detections[0])))
    try:
        gt_path = resolve(root / gt_name)
    except ValueError:
        ground_truth = {}
    else:
        ground_truth = read_ground_truth(gt_path)
    return ShelfDataset(rig, detections, frames, ground_truth)
