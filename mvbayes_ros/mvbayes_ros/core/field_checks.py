# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Checks of part fields before tracking: geometry against the calibration, and plausibility.

Geometry (`field_geometry_problem`): a camera's field of a w x h image at stride s has
H = ceil(h / s) rows and W = ceil(w / s) columns (docs/architecture.md). Anything else (a
transposed field, a stride that does not fit the image, an absurd cell count, a non-finite
number) is refused before any array is allocated for it.

Plausibility (`implausible_cameras`): confidence maps of people are mostly empty, with a few
small blobs per joint. A stuck encoder (every byte 255), a flat map (constant 0.5) or noise
(random bytes) has structure no person makes: no spatial variation, or far too many cells
above the peak threshold, or far too many local maxima. Such a camera's frame is treated as
absent, with a reason the node counts in its diagnostics. Measured with tools/field_statistics
on the 301 bundled Shelf frames x 5 cameras: the largest share of cells above 0.3 is 0.0017
and the largest mean peak count per joint map 4.7 (synthetic studio and Campus: 0.0098 and
5.7 at most); uniform noise gives 0.7 and ~1400, saturated maps 1.0 (docs/bounded_input.md).
"""
import math
from typing import Dict, Optional, Tuple

import numpy as np
import torch

from .local_maxima import cells_above, local_maxima, local_maxima_key

MIN_STRIDE = 1.0
"""Image pixels per field cell at least: a field finer than the image holds nothing more."""
MAX_STRIDE = 64.0
"""Image pixels per field cell at most: a coarser cell cannot place a joint on a body."""
MAX_IMAGE_SIDE = 16384
"""Largest image width or height (pixels) a field may claim to come from."""
FLAT_RANGE = 2.0 / 255.0
"""A camera whose confidences all lie within this of each other (and not all zero) is flat;
two steps of the uint8 encoding, so quantisation noise on a constant map stays flat."""


def expected_field_size(image_size: Tuple[int, int], stride: float) -> Tuple[int, int]:
    """Field (H, W) of an image (width, height) at a stride: (ceil(h / s), ceil(w / s))."""
    width, height = image_size
    return math.ceil(height / stride), math.ceil(width / stride)


def field_geometry_problem(height, width, stride, image_size: Tuple[int, int],
                           stated_image_size: Optional[Tuple[int, int]] = None
                           ) -> Optional[Tuple[str, str]]:
    """Return (reason, message) when a field's geometry does not fit its camera, else None.

    height, width: the field's cells; stride: image pixels per cell; image_size: the
    calibrated (width, height); stated_image_size: the (width, height) the message claims, or
    None / zeros when it states none. Field H and W must be ceil(h / s) and ceil(w / s), one
    cell of rounding either way allowed (a network may pad or crop its output grid).
    """
    values = {'height': height, 'width': width, 'stride': stride}
    for name, value in values.items():
        try:
            number = float(value)
        except (TypeError, ValueError, OverflowError):
            return 'bad_geometry', f'field {name} {value!r} is not a number'
        if not math.isfinite(number):
            return 'bad_stride' if name == 'stride' else 'bad_geometry', \
                f'field {name} {value!r} is not finite'
    stride = float(stride)
    if not MIN_STRIDE <= stride <= MAX_STRIDE:
        return 'bad_stride', (f'stride {stride:g} px per cell is outside '
                              f'[{MIN_STRIDE:g}, {MAX_STRIDE:g}]')
    height, width = int(height), int(width)
    image_w, image_h = (int(v) for v in image_size)
    if stated_image_size is not None and all(int(v) > 0 for v in stated_image_size):
        stated = tuple(int(v) for v in stated_image_size)
        if max(stated) > MAX_IMAGE_SIDE:
            return 'bad_geometry', f'image size {stated[0]}x{stated[1]} is absurd'
        if stated != (image_w, image_h):
            return 'image_size_mismatch', (
                f'part fields of a {stated[0]}x{stated[1]} image, but the calibration is '
                f'{image_w}x{image_h}')
    rows, cols = expected_field_size((image_w, image_h), stride)
    if height <= 0 or width <= 0:
        return 'wrong_size', f'field size {height} x {width} is empty'
    if abs(height - rows) <= 1 and abs(width - cols) <= 1:
        return None
    if abs(height - cols) <= 1 and abs(width - rows) <= 1:
        return 'wrong_size', (f'field {height} x {width} (H x W) looks transposed: the '
                              f'{image_w}x{image_h} image at stride {stride:g} gives '
                              f'{rows} x {cols}')
    return 'wrong_size', (f'field {height} x {width} (H x W) does not fit the calibrated '
                          f'{image_w}x{image_h} image at stride {stride:g} (expected '
                          f'{rows} x {cols} = ceil(h / s) x ceil(w / s))')


def map_statistics(conf: torch.Tensor, threshold: float, keep: Optional[dict] = None):
    """Return per camera of (C, J, H, W) maps four (C,) statistics.

    The share of cells above threshold, the mean number of local maxima above threshold per
    joint map, the value range (max - min) and the maximum. `keep`: a dict that receives the
    local maxima (`local_maxima_key(threshold)`), for peak finding on the same maps.
    """
    c, j = conf.shape[:2]
    above = cells_above(conf, threshold)
    maxima = local_maxima(conf, threshold, above)
    if keep is not None:
        keep[local_maxima_key(threshold)] = maxima
    cam, joint = maxima[:2]
    peaks = torch.bincount(cam * j + joint, minlength=c * j).reshape(c, j).float()
    flat = conf.reshape(c, -1)
    high = flat.amax(1)
    cells = flat.shape[1]
    share = torch.bincount(above // cells, minlength=c).float() / cells
    return share, peaks.mean(1), high - flat.amin(1), high


def implausible_cameras(conf, present, threshold: float, max_active_fraction: float,
                        max_peaks_per_map: float,
                        keep: Optional[dict] = None) -> Dict[int, Tuple[str, str]]:
    """Return {camera: (reason, message)} for the present cameras whose maps no person makes.

    conf (C, J, H, W) tensor or array in [0, 1], present (C,) bool. Reasons: 'flat_fields'
    (every confidence the same, not all zero), 'noise_like_fields' (more local maxima above
    `threshold` per joint map, on average, than max_peaks_per_map; <= 0: no check),
    'saturated_fields' (a larger share of the cells above `threshold` than
    max_active_fraction; >= 1: no check). `keep`: see `map_statistics`.
    """
    conf = torch.as_tensor(conf)
    if conf.shape[0] == 0 or conf.numel() == 0:
        return {}
    active, peaks, spread, high = (v.cpu().numpy()
                                   for v in map_statistics(conf, threshold, keep))
    found = {}
    for camera in np.flatnonzero(np.asarray(present, bool)):
        numbers = (f'{active[camera]:.3f} of the cells above {threshold:g}, '
                   f'{peaks[camera]:.1f} peaks per joint map, values '
                   f'{high[camera] - spread[camera]:.3f} .. {high[camera]:.3f}')
        if spread[camera] < FLAT_RANGE and high[camera] >= FLAT_RANGE:
            found[int(camera)] = ('flat_fields', f'flat confidence maps ({numbers})')
        elif max_peaks_per_map > 0 and peaks[camera] > max_peaks_per_map:
            found[int(camera)] = ('noise_like_fields', f'noise-like confidence maps '
                                  f'({numbers}; at most {max_peaks_per_map:g} peaks)')
        elif max_active_fraction < 1.0 and active[camera] > max_active_fraction:
            found[int(camera)] = ('saturated_fields', f'saturated confidence maps ({numbers}; '
                                  f'at most {max_active_fraction:g} above)')
    return found


def without_cameras(frame, cameras):
    """Return a copy of a FrameFields in which `cameras` are absent and their maps empty.

    Absent is not enough: peak finding runs over every camera's maps, and a rejected
    camera's peaks would still cost their time.
    """
    from dataclasses import replace
    cameras = list(cameras)
    if not cameras:
        return frame
    conf = frame.conf.copy()
    paf = frame.paf.copy()
    present = np.array(frame.present, bool)
    conf[cameras] = 0.0
    paf[cameras] = 0.0
    present[cameras] = False
    return replace(frame, conf=conf, paf=paf, present=present)


def reject_implausible(frame, config, keep: Optional[dict] = None):
    """Return (frame without its implausible cameras, {camera: (reason, message)}).

    `config`: a TrackerConfig (field_checks, peak_threshold, field_max_active_fraction,
    field_max_peaks_per_map). The frame is returned as it is when every camera passes.
    `keep`: a dict that receives the local maxima of the returned frame's maps above
    peak_threshold (`local_maxima_key`), only when that frame is the one checked and its
    maps are float32 (as the tracker's observation has them: the same comparisons).
    """
    if not config.field_checks:
        return frame, {}
    checked = {}
    found = implausible_cameras(frame.conf, frame.present, config.peak_threshold,
                                config.field_max_active_fraction,
                                config.field_max_peaks_per_map, checked)
    if keep is not None and not found and np.asarray(frame.conf).dtype == np.float32:
        keep.update(checked)
    return without_cameras(frame, sorted(found)), found
