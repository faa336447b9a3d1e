# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""uint8 part-field payloads -> float32 maps in model order, in two passes per array.

The generic decode (`conversions._decode`, then reorder, sign, range check, clip and a
finiteness check) makes about eight passes over a camera's 0.5 M values. For the uint8
encoding most of them cannot find anything: every byte decodes to a finite value in [0, 1]
(confidences) or [-128/127, 1] (PAFs), inside the accepted ranges, so the clip changes
nothing. Here the bytes are reordered (a byte copy, only when the message's order is not
the model's), converted once and scaled in place: the arithmetic of
`core.fields.decode_uint8`, so the same numbers. (A 256-entry lookup table was measured
5x slower: numpy widens the byte indices first.) Measured on a Shelf frame: docs/speed.md.
"""
import numpy as np


def _bytes(payload) -> np.ndarray:
    """Return a read-only uint8 view of a message's byte sequence (no copy)."""
    return np.frombuffer(memoryview(payload).cast('B'), dtype=np.uint8)


def decode_uint8_fields(confidence, pafs, joint_order, paf_sources, height: int, width: int):
    """Return conf (J, H, W) and paf (L, 2, H, W) float32 from uint8 payloads.

    confidence, pafs: the message's byte sequences, sizes already checked; joint_order:
    the message's index of every model joint; paf_sources: per model limb (message index,
    sign), a negative sign for a limb the message names in reverse.
    """
    conf_q, paf_q = _bytes(confidence), _bytes(pafs)
    conf = _select(conf_q.reshape(-1, height, width), joint_order).astype(np.float32)
    conf /= 255.0
    paf = _select(paf_q.reshape(-1, 2, height, width),
                  [i for i, _ in paf_sources]).astype(np.float32)
    paf -= 128.0
    paf /= 127.0
    reversed_limbs = [k for k, (_, sign) in enumerate(paf_sources) if sign < 0]
    if reversed_limbs:
        paf[reversed_limbs] *= -1.0     # exact: as the generic path's multiply by the sign
    return conf, paf


def _select(planes: np.ndarray, order) -> np.ndarray:
    """planes[order], without the copy when `order` is every plane in order."""
    order = list(order)
    if order == list(range(len(planes))):
        return planes
    return planes[order]
