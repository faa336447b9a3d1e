# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""FrameFields.stack: copies every camera and zero-pads the rest, whatever memory it gets."""
from mvbayes_ros.core.fields import FrameFields, PartFields
from mvbayes_ros.core.skeleton import NUM_JOINTS, NUM_LIMBS
import numpy as np


def _fields(rng, height, width, stride):
    conf = rng.random((NUM_JOINTS, height, width)).astype(np.float32)
    paf = rng.uniform(-1, 1, (NUM_LIMBS, 2, height, width)).astype(np.float32)
    return PartFields(conf, paf, stride)


def _reference(fields):
    """Stack with zero-filling first: what the frame must equal, bit for bit."""
    given = [f for f in fields if f is not None]
    h = max(f.conf.shape[1] for f in given)
    w = max(f.conf.shape[2] for f in given)
    conf = np.zeros((len(fields), NUM_JOINTS, h, w), np.float32)
    paf = np.zeros((len(fields), NUM_LIMBS, 2, h, w), np.float32)
    for i, f in enumerate(fields):
        if f is not None:
            conf[i, :, :f.conf.shape[1], :f.conf.shape[2]] = f.conf
            paf[i, :, :, :f.conf.shape[1], :f.conf.shape[2]] = f.paf
    return conf, paf


def test_stack_pads_with_zeros_even_from_dirty_memory(monkeypatch):
    rng = np.random.default_rng(3)
    # Mixed sizes (padding below, to the right and both) and a missing camera.
    fields = [_fields(rng, 12, 15, 8.0), None, _fields(rng, 9, 15, 8.0),
              _fields(rng, 12, 11, 4.0), _fields(rng, 7, 6, 16.0)]
    empty = np.empty

    def dirty_empty(shape, dtype=float, *args, **kwargs):
        # Uninitialised memory may hold anything: make it NaN so unwritten cells show.
        out = empty(shape, dtype, *args, **kwargs)
        out.fill(np.nan)
        return out
    monkeypatch.setattr(np, 'empty', dirty_empty)
    frame = FrameFields.stack(fields, stamp=2.5)
    conf, paf = _reference(fields)
    assert frame.conf.dtype == np.float32 and frame.paf.dtype == np.float32
    assert frame.conf.tobytes() == conf.tobytes()
    assert frame.paf.tobytes() == paf.tobytes()
    assert frame.present.tolist() == [True, False, True, True, True]
    assert frame.stride.tolist() == [8.0, 1.0, 8.0, 4.0, 16.0]
    assert frame.stamp == 2.5
