# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Motion-capture positions for training the learned models.

The positions format
--------------------
One ``.npz`` file. Every key except the reserved ones is a sequence:
``"<group>/<name>"`` -> float array (frames, joints, 3), metres, right-handed, z up. Reserved
keys: ``joint_names`` (the names of the joint axis) and ``fps`` (a scalar, frames per second).
``<group>`` is what a split selects on (the subject for Human3.6M, e.g. ``S11``; for AMASS or
CMU use the sub-dataset or subject). Accepted joint sets:

- the 14 joints of ``core.skeleton.JOINT_NAMES``, in any order (a user's own capture,
  AMASS or CMU exported to these names);
- the 17 Human3.6M joints of ``h36m_positions_25fps.npz`` (docs/data_formats.md; found by
  `data.paths.mocap_file`), mapped to the 14 joints as below.

Sequences at another frame rate are resampled linearly to 25 fps, the rate of Shelf and of the
paper's Human3.6M training (Sec. 3.1).

Human3.6M 17 -> 14 mapping
--------------------------
Hips, knees, ankles, shoulders, elbows and wrists map one to one. The head joints differ from
OpenPose's, and the tracker observes OpenPose (BODY_25/COCO) part fields:

- ``neck`` := midpoint of the two shoulders. OpenPose's neck label for COCO (its training
  data) is defined as exactly that midpoint; H36M ``thorax`` lies about 6 cm higher, at the base
  of the neck, and is not used.
- ``nose`` := H36M ``neck_nose``. Measured on S1 in the hip-normalised frame (Eq. 2-4) it lies
  15.7 cm above the shoulder centre and 5 cm in front of the thorax/head-top axis, i.e. at
  nose height and in front of the head. The shared Shelf head convention (top of head =
  m + (nose - m) * (0.75, 0.75, 1.5), m the shoulder centre) applied to it lands within 1.5 cm
  of H36M ``head_top`` in height, so this choice is consistent with the evaluation protocol.
  Extrapolating from ``neck_nose`` towards ``head_top`` would move the point up and *back*,
  away from a real nose, so it was not done.

Subject split (by subject, never by frame): train S1 S6 S7 S8 S9, validation S5, test S11.
"""
from typing import Dict, Iterable, List, Optional, Sequence

import numpy as np
import torch

from .normalisation import denormalise, frame_of, normalise
from ..core.skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS

FPS = 25.0
TRAIN_SUBJECTS = ('S1', 'S6', 'S7', 'S8', 'S9')
VALIDATION_SUBJECTS = ('S5',)
TEST_SUBJECTS = ('S11',)

H36M_JOINT_NAMES = (
    'pelvis', 'right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle',
    'spine', 'thorax', 'neck_nose', 'head_top', 'left_shoulder', 'left_elbow', 'left_wrist',
    'right_shoulder', 'right_elbow', 'right_wrist',
)
_H36M = {name: i for i, name in enumerate(H36M_JOINT_NAMES)}
# Joints shared by name with the 14-joint model; neck and nose are derived (module docstring).
_DIRECT = tuple(name for name in JOINT_NAMES if name in _H36M)
_RESERVED_KEYS = ('joint_names', 'fps')


def h36m_to_model_joints(positions: np.ndarray) -> np.ndarray:
    """Map Human3.6M 17-joint positions (..., 17, 3) to the 14-joint model (..., 14, 3)."""
    positions = np.asarray(positions, dtype=np.float32)
    if positions.shape[-2:] != (len(H36M_JOINT_NAMES), 3):
        raise ValueError(
            f'Human3.6M positions must be (..., {len(H36M_JOINT_NAMES)}, 3), '
            f'got {positions.shape}')
    out = np.empty(positions.shape[:-2] + (NUM_JOINTS, 3), np.float32)
    for name in _DIRECT:
        out[..., JOINT_INDEX[name], :] = positions[..., _H36M[name], :]
    out[..., JOINT_INDEX['neck'], :] = 0.5 * (
        positions[..., _H36M['left_shoulder'], :] + positions[..., _H36M['right_shoulder'], :])
    out[..., JOINT_INDEX['nose'], :] = positions[..., _H36M['neck_nose'], :]
    return out


def resample(sequence: np.ndarray, fps_in: float, fps_out: float = FPS) -> np.ndarray:
    """Linearly resample a (frames, J, 3) sequence from fps_in to fps_out."""
    if fps_in <= 0 or fps_out <= 0:
        raise ValueError(f'frame rates must be positive, got {fps_in} -> {fps_out}')
    if np.isclose(fps_in, fps_out):
        return sequence
    frames = sequence.shape[0]
    duration = (frames - 1) / fps_in
    times = np.arange(0.0, duration + 1e-9, 1.0 / fps_out) * fps_in  # in input frames
    lower = np.clip(np.floor(times).astype(int), 0, frames - 1)
    upper = np.clip(lower + 1, 0, frames - 1)
    weight = (times - lower)[:, None, None].astype(sequence.dtype)
    return (1 - weight) * sequence[lower] + weight * sequence[upper]


def load_positions(path: str, groups: Optional[Iterable[str]] = None) -> Dict[str, np.ndarray]:
    """Read a positions file into {"group/name": (frames, 14, 3) float32} at 25 fps.

    groups: read only the sequences of these groups (subjects); default all.
    """
    groups = None if groups is None else set(groups)
    try:
        archive = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise FileNotFoundError(f'motion-capture positions file not found: {path}') from None
    with archive:
        if 'joint_names' not in archive.files:
            raise ValueError(f'{path}: positions file has no "joint_names" entry')
        names = tuple(str(n) for n in archive['joint_names'])
        fps = float(archive['fps']) if 'fps' in archive.files else FPS
        if names == H36M_JOINT_NAMES:
            convert = h36m_to_model_joints
        elif sorted(names) == sorted(JOINT_NAMES):
            order = [names.index(n) for n in JOINT_NAMES]

            def convert(array):
                return np.asarray(array, np.float32)[..., order, :]
        else:
            raise ValueError(
                f'{path}: joint_names must be the 14 model joints {JOINT_NAMES} or the 17 '
                f'Human3.6M joints {H36M_JOINT_NAMES}; got {names}')
        sequences = {}
        for key in archive.files:
            if key in _RESERVED_KEYS or (groups is not None and sequence_group(key) not in groups):
                continue
            array = archive[key]
            if array.ndim != 3 or array.shape[1:] != (len(names), 3):
                raise ValueError(
                    f'{path}: sequence {key!r} must be (frames, {len(names)}, 3), '
                    f'got {array.shape}')
            if not np.isfinite(array).all():
                raise ValueError(f'{path}: sequence {key!r} contains NaN or inf')
            sequences[key] = resample(convert(array), fps)
    if not sequences:
        raise ValueError(f'{path}: positions file holds no sequences'
                         + ('' if groups is None else f' of groups {sorted(groups)}'))
    return sequences


def save_positions(path: str, sequences: Dict[str, np.ndarray], fps: float = FPS):
    """Write {"group/name": (frames, 14, 3)} in the 14-joint positions format."""
    for key, array in sequences.items():
        if key in _RESERVED_KEYS or np.shape(array)[1:] != (NUM_JOINTS, 3):
            raise ValueError(f'sequence {key!r} must be (frames, {NUM_JOINTS}, 3) '
                             f'and not be named {_RESERVED_KEYS}')
    np.savez_compressed(path, joint_names=np.array(JOINT_NAMES), fps=np.float32(fps),
                        **{k: np.asarray(v, np.float32) for k, v in sequences.items()})


def sequence_group(key: str) -> str:
    """Return the group (subject) of a sequence key "group/name"."""
    return key.split('/', 1)[0]


def select(sequences: Dict[str, np.ndarray], groups: Iterable[str],
           min_frames: int = 1) -> List[np.ndarray]:
    """Return the sequences of the given groups (subjects) with at least min_frames frames."""
    groups = set(groups)
    chosen = [sequences[k] for k in sorted(sequences)
              if sequence_group(k) in groups and sequences[k].shape[0] >= min_frames]
    if not chosen:
        available = sorted({sequence_group(k) for k in sequences})
        raise ValueError(f'no sequence of at least {min_frames} frames in groups '
                         f'{sorted(groups)}; the file has groups {available}')
    return chosen


class WindowSampler:
    """Draws random fixed-length windows from a list of sequences, reproducibly."""

    def __init__(self, sequences: Sequence[np.ndarray], length: int):
        """Keep the sequences that are at least `length` frames long."""
        self.sequences = [s for s in sequences if s.shape[0] >= length]
        if not self.sequences:
            raise ValueError(f'no sequence has the {length} frames a training window needs')
        self.length = length
        starts = np.array([s.shape[0] - length + 1 for s in self.sequences], float)
        self.weights = starts / starts.sum()  # uniform over all windows

    def sample(self, batch: int, rng: np.random.Generator) -> np.ndarray:
        """Return (batch, length, 14, 3) float32 windows."""
        which = rng.choice(len(self.sequences), size=batch, p=self.weights)
        out = np.empty((batch, self.length, NUM_JOINTS, 3), np.float32)
        for i, s in enumerate(which):
            seq = self.sequences[s]
            start = rng.integers(0, seq.shape[0] - self.length + 1)
            out[i] = seq[start:start + self.length]
        return out


def perturb_shape(windows: torch.Tensor, generator: torch.Generator, offset_std: float = 0.03,
                  scale_range: float = 0.1) -> torch.Tensor:
    """Give each (B, T, 14, 3) window another body: a random size and constant joint offsets.

    Per window one scale in [1 - scale_range, 1 + scale_range] about the hip root and one
    Gaussian offset (std offset_std, metres) per joint, both fixed in the body frame of Eq. 2-4,
    so they move with the body. Human3.6M has 7 actors; without this the motion model learns
    their proportions and pulls other skeletons (Shelf's, OpenPose's) towards them.
    """
    if offset_std <= 0 and scale_range <= 0:
        return windows
    batch = windows.shape[0]
    scale = 1 + scale_range * (2 * torch.rand(batch, 1, 1, 1, generator=generator) - 1)
    offsets = offset_std * torch.randn(batch, 1, NUM_JOINTS, 3, generator=generator)
    root, rotation = frame_of(windows)
    body = normalise(windows, root, rotation) * scale + offsets
    return denormalise(body, root, rotation)


def augment(poses: torch.Tensor, generator: torch.Generator,
            max_translation: float = 3.0) -> torch.Tensor:
    """Rotate (B, ..., J, 3) poses by a random yaw about z and shift them horizontally.

    One yaw in [0, 2 pi) and one xy translation in [-max_translation, max_translation]^2 per
    batch element, applied to all its frames.
    """
    batch = poses.shape[0]
    yaw = torch.rand(batch, generator=generator, device=poses.device) * (2 * np.pi)
    shift = (torch.rand(batch, 2, generator=generator, device=poses.device) * 2 - 1) \
        * max_translation
    cos, sin = torch.cos(yaw), torch.sin(yaw)
    view = (batch,) + (1,) * (poses.dim() - 2)
    x, y, z = poses.unbind(-1)
    cos, sin = cos.view(view), sin.view(view)
    return torch.stack((cos * x - sin * y + shift[:, 0].view(view),
                        sin * x + cos * y + shift[:, 1].view(view), z), dim=-1)
