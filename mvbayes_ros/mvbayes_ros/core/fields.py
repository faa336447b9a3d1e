# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Part fields: the observation the tracker consumes, per camera and per frame.

Coordinate convention: a field cell (row r, column c) holds the value at image pixel
(u, v) = (c * stride, r * stride); a pixel (u, v) maps to field coordinates (u / stride,
v / stride). Confidence maps are in [0, 1]; PAF channels hold the (x, y) components of the
unit limb direction in image coordinates (x right, y down), scaled by the affinity.
"""
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .skeleton import NUM_JOINTS, NUM_LIMBS


@dataclass
class PartFields:
    """One camera's part fields."""

    conf: np.ndarray  # (NUM_JOINTS, H, W) float32
    paf: np.ndarray   # (NUM_LIMBS, 2, H, W) float32
    stride: float     # image pixels per field cell

    def validate(self):
        """Raise ValueError with a clear message when the arrays are malformed."""
        if self.conf.ndim != 3 or self.conf.shape[0] != NUM_JOINTS:
            raise ValueError(
                f'confidence maps must be ({NUM_JOINTS}, H, W), got {self.conf.shape}')
        h, w = self.conf.shape[1:]
        if self.paf.shape != (NUM_LIMBS, 2, h, w):
            raise ValueError(f'PAFs must be ({NUM_LIMBS}, 2, {h}, {w}), got {self.paf.shape}')
        if not (np.isfinite(self.stride) and self.stride > 0):
            raise ValueError(f'stride must be positive, got {self.stride}')
        if not (np.isfinite(self.conf).all() and np.isfinite(self.paf).all()):
            raise ValueError('part fields contain NaN or inf')


@dataclass
class FrameFields:
    """All cameras of one synchronised frame, stacked and zero-padded to a common size."""

    conf: np.ndarray     # (C, NUM_JOINTS, H, W) float32
    paf: np.ndarray      # (C, NUM_LIMBS, 2, H, W) float32
    stride: np.ndarray   # (C,) float
    present: np.ndarray  # (C,) bool: False where the camera gave nothing this frame
    stamp: float = 0.0   # seconds

    @property
    def num_cameras(self):
        return self.conf.shape[0]

    @staticmethod
    def stack(fields: Sequence[Optional[PartFields]], stamp: float = 0.0) -> 'FrameFields':
        """Stack per-camera fields (None for a missing camera) into one frame."""
        given = [f for f in fields if f is not None]
        if not given:
            raise ValueError('a frame needs at least one camera with part fields')
        h = max(f.conf.shape[1] for f in given)
        w = max(f.conf.shape[2] for f in given)
        c = len(fields)
        # Uninitialised, then each cell written once (copy or zero): zero-filling the whole
        # frame first cost a third of this copy (a Shelf frame is 17 MB of float32).
        conf = np.empty((c, NUM_JOINTS, h, w), np.float32)
        paf = np.empty((c, NUM_LIMBS, 2, h, w), np.float32)
        stride = np.ones(c)
        present = np.zeros(c, bool)
        for i, f in enumerate(fields):
            if f is None:
                conf[i] = 0.0
                paf[i] = 0.0
                continue
            fh, fw = f.conf.shape[1:]
            conf[i, :, :fh, :fw] = f.conf
            paf[i, :, :, :fh, :fw] = f.paf
            _zero_beyond(conf[i], fh, fw)
            _zero_beyond(paf[i], fh, fw)
            stride[i] = f.stride
            present[i] = True
        return FrameFields(conf, paf, stride, present, stamp)


def _zero_beyond(planes: np.ndarray, height: int, width: int):
    """Zero the padding of (..., H, W) planes outside their top-left height x width."""
    planes[..., height:, :] = 0.0
    planes[..., :height, width:] = 0.0


def encode_uint8(fields: PartFields):
    """Quantise part fields to the uint8 message encoding: (conf (14,H,W), paf (14,2,H,W)).

    Confidences in [0, 1] map to 0..255, PAF components in [-1, 1] to 1..255 (q = 0 would
    decode below -1, so the range is symmetric about 128).
    """
    conf = np.clip(np.rint(fields.conf * 255.0), 0, 255).astype(np.uint8)
    paf = np.clip(np.rint(fields.paf * 127.0 + 128.0), 1, 255).astype(np.uint8)
    return conf, paf


def decode_uint8(q: np.ndarray, signed: bool) -> np.ndarray:
    """Invert `encode_uint8` for one array: PAF components when signed, else confidences."""
    q = q.astype(np.float32)
    return (q - 128.0) / 127.0 if signed else q / 255.0
