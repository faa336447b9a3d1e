# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A recording in the Shelf detection layout: any cameras, frames and image size.

A user's own recording (or a synthetic scene from `data.synthetic.write_detection_layout`) is a
folder DIR with

- `calibration.json`: per camera `K` (9 values), `RT` (12 values, world -> camera, metres) and
  `imgSize` [width, height] (`core.cameras.load_calibration`; `dist`, 5 OpenCV coefficients,
  is optional);
- `detections/<camera>.txt` (or `.txt.gz`) for every camera of the calibration: OpenPose
  BODY_25 candidates and PAF scores per frame, the Shelf format (`data.shelf.read_detections`);
  every camera has the same number of frames;
- optionally ground truth, the first of these that exists (or the file given explicitly):
  `ground_truth.json`, `ground_truth.txt` (Shelf's ground-truth text layout), `actorsGT.mat`
  (Belagiannis et al., read by `data.dataset_formats.read_actors_gt`).

Frames are numbered from 0 at the first frame of the detection files. Ground-truth entry i
belongs to detection frame i (every format stores one entry per frame, in order); it may cover
only the first frames (the rest are tracked, not scored), never more frames than the detections.

`ground_truth.json` is a list with one object per frame: `frame` (the source's frame number;
consecutive integers), `ids` (P person ids) and `joints` (P x 14 x 3, metres, in the joint
order of `core.skeleton`; null for a joint that is not annotated).

Every reading error is a ValueError that names the file and the place (line, camera, key or
entry).
"""
from dataclasses import dataclass, field
import json
from pathlib import Path
from typing import Dict, Optional, Tuple

import numpy as np

from .shelf import (GroundTruthFrame, read_camera_detections, read_ground_truth, read_text,
                    resolve, ShelfDataset)
from ..core.cameras import load_calibration
from ..core.skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS
from ..evaluation.pcp import ground_truth_from_joints, GT_LAYOUT_JOINTS

GROUND_TRUTH_NAMES = ('ground_truth.json', 'ground_truth.txt', 'actorsGT.mat')
DEFAULT_FRAME_RATE = 25.0

TrackingFrame = Tuple[np.ndarray, np.ndarray]  # ids (P,), joints (P, 14, 3), NaN: not given


@dataclass
class DetectionRecording(ShelfDataset):
    """A ShelfDataset numbered from frame 0, with its ground truth in both layouts.

    `ground_truth` (inherited): {frame: GroundTruthFrame} in the 15-joint layout, for PCP.
    `tracking_truth`: {frame: (ids, 14-joint poses)} for CLEAR MOT.
    """

    root: Path = None
    calibration_path: Path = None
    ground_truth_path: Optional[Path] = None
    tracking_truth: Dict[int, TrackingFrame] = field(default_factory=dict)


def find_ground_truth(root) -> Optional[Path]:
    """Return the first ground-truth file of GROUND_TRUTH_NAMES in root (plain or .gz)."""
    for name in GROUND_TRUTH_NAMES:
        try:
            return resolve(Path(root) / name)
        except ValueError:
            continue
    return None


def load_detection_recording(root, ground_truth=None, frame_rate: float = DEFAULT_FRAME_RATE,
                             use_ground_truth: bool = True) -> DetectionRecording:
    """Load DIR (see the module docstring); `ground_truth` overrides the file looked for."""
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f'dataset folder {root} does not exist')
    calibration = root / 'calibration.json'
    if not calibration.is_file():
        raise ValueError(f'{root}: no calibration.json (the detection layout needs '
                         'calibration.json and detections/<camera>.txt)')
    rig = load_calibration(calibration)
    detections = read_camera_detections(root, rig)
    num_frames = len(detections[0])
    if num_frames == 0:
        raise ValueError(f'{root / "detections"}: the detection files hold no frames')
    frames = list(range(num_frames))
    path = None
    if use_ground_truth:
        path = Path(ground_truth) if ground_truth else find_ground_truth(root)
    pcp_truth, tracking = ({}, {}) if path is None else read_any_ground_truth(path, num_frames)
    return DetectionRecording(rig, detections, frames, pcp_truth, float(frame_rate), root=root,
                              calibration_path=calibration, ground_truth_path=path,
                              tracking_truth=tracking)


def read_any_ground_truth(path, num_frames: int):
    """Read ground truth by file type; return (PCP truth, tracking truth), frames from 0."""
    path = resolve(path)
    name = path.name[:-3] if path.name.endswith('.gz') else path.name
    if name.endswith('.json'):
        tracking = read_ground_truth_json(path)
        pcp_truth = ground_truth_from_joints(tracking)  # the predictions' head convention
    elif name.endswith('.mat'):
        from .dataset_formats import read_actors_gt
        pcp_truth = read_actors_gt(path, first_frame=0)
        tracking = tracking_truth_from_gt_layout(pcp_truth)
    elif name.endswith('.txt'):
        pcp_truth = read_ground_truth(path, first_frame=0)
        tracking = tracking_truth_from_gt_layout(pcp_truth)
    else:
        raise ValueError(f'{path}: unknown ground-truth format (expected .json, .txt or .mat)')
    if len(pcp_truth) > num_frames:
        raise ValueError(f'{path}: ground truth for {len(pcp_truth)} frames, but the detection '
                         f'files hold {num_frames} frames')
    return pcp_truth, tracking


def read_ground_truth_json(path) -> Dict[int, TrackingFrame]:
    """Read ground_truth.json (module docstring) into {frame from 0: (ids, joints (P, 14, 3))}."""
    path = Path(path)
    try:
        entries = json.loads(read_text(path))
    except json.JSONDecodeError as err:
        raise ValueError(f'{path}:{err.lineno}:{err.colno}: not valid JSON: {err.msg}') from err
    if not isinstance(entries, list):
        raise ValueError(f'{path}: expected a list with one object per frame, got '
                         f'{type(entries).__name__}')
    out, previous = {}, None
    for index, entry in enumerate(entries):
        where = f'{path}: entry {index}'
        if not isinstance(entry, dict):
            raise ValueError(f'{where}: expected an object with frame, ids, joints')
        missing = [k for k in ('frame', 'ids', 'joints') if k not in entry]
        if missing:
            raise ValueError(f'{where}: missing key {missing[0]!r}')
        frame = entry['frame']
        if not isinstance(frame, int) or isinstance(frame, bool):
            raise ValueError(f'{where}: frame must be an integer, got {frame!r}')
        if previous is not None and frame != previous + 1:
            raise ValueError(f'{where}: frame {frame} after frame {previous}: entries must be '
                             'consecutive frames, one per frame of the detection files')
        previous = frame
        where = f'{where} (frame {frame})'
        try:
            ids = np.asarray(entry['ids'], dtype=float).reshape(-1)
        except (TypeError, ValueError) as err:
            raise ValueError(f'{where}: ids must be a list of integers ({err})') from err
        if not np.all(ids == np.round(ids)) or len(set(ids.tolist())) != len(ids):
            raise ValueError(f'{where}: ids must be distinct integers, got {entry["ids"]}')
        try:
            joints = np.array(entry['joints'], dtype=float)
        except (TypeError, ValueError) as err:
            raise ValueError(f'{where}: joints must be numbers (null: not annotated) '
                             f'({err})') from err
        if joints.size == 0 and len(ids) == 0:
            joints = np.zeros((0, NUM_JOINTS, 3))
        if joints.shape != (len(ids), NUM_JOINTS, 3):
            raise ValueError(f'{where}: joints must be {len(ids)} x {NUM_JOINTS} x 3 for '
                             f'{len(ids)} ids, got shape {joints.shape}')
        if np.isinf(joints).any():
            raise ValueError(f'{where}: joints contain inf')
        out[index] = (ids.astype(int), joints)
    return out


def tracking_truth_from_gt_layout(truth: Dict[int, GroundTruthFrame]
                                  ) -> Dict[int, TrackingFrame]:
    """14-joint poses from 15-joint ground truth: nose and neck unknown (NaN), invalid: NaN."""
    out = {}
    for frame, gt in truth.items():
        ids = np.array(sorted(gt.joints), int)
        joints = np.full((len(ids), NUM_JOINTS, 3), np.nan)
        for p, person in enumerate(ids):
            valid = gt.valid.get(person, np.ones(15, bool))
            for k, name in GT_LAYOUT_JOINTS.items():
                if valid[k]:
                    joints[p, JOINT_INDEX[name]] = gt.joints[person][k]
        out[frame] = (ids, joints)
    return out


def annotated_joints(tracking: Dict[int, TrackingFrame], wanted) -> Tuple[str, ...]:
    """Return the joints of `wanted` that the ground truth gives somewhere (for CLEAR MOT)."""
    given = np.zeros(NUM_JOINTS, bool)
    for _, joints in tracking.values():
        if len(joints):
            given |= np.isfinite(joints).all(axis=2).any(axis=0)
    return tuple(name for name in wanted if given[JOINT_NAMES.index(name)])
