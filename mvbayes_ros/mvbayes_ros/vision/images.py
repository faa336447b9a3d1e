# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""sensor_msgs/Image -> (H, W, 3) uint8 array in the network's channel order.

Encodings (names of sensor_msgs/image_encodings): rgb8, bgr8, rgba8, bgra8, mono8, mono16
(scaled to 8 bits), yuv422 (UYVY, as ROS defines it) and yuv422_yuy2 (YUYV). Rows may be
padded (step > width * bytes per pixel). Anything else, a zero size, a step or a data length
that does not fit, raises `ImageError` with a short `reason` key for counting and a message
saying what was wrong.
"""
from typing import Callable, List, Optional, Sequence, Tuple

import cv2
import numpy as np

# encoding -> (bytes per pixel, dtype)
_ENCODINGS = {
    'rgb8': (3, np.uint8), 'bgr8': (3, np.uint8), 'rgba8': (4, np.uint8),
    'bgra8': (4, np.uint8), 'mono8': (1, np.uint8), 'mono16': (2, np.uint16),
    'yuv422': (2, np.uint8), 'yuv422_yuy2': (2, np.uint8),
}
SUPPORTED_ENCODINGS = tuple(sorted(_ENCODINGS))
# Largest image accepted (pixels); guards against absurd width/height fields.
MAX_PIXELS = 8192 * 8192


class ImageError(ValueError):
    """An image that cannot be used; ``reason`` is a short key for counting."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


def decode_raw(encoding: str, width: int, height: int, step: int, data,
               is_bigendian: bool = False, channel_order: str = 'bgr') -> np.ndarray:
    """Decode raw image fields into a (height, width, 3) uint8 array (channel_order bgr/rgb)."""
    encoding = str(encoding).strip().lower()
    if encoding not in _ENCODINGS:
        raise ImageError('bad_encoding', f'unsupported image encoding {encoding!r} '
                         f'(supported: {", ".join(SUPPORTED_ENCODINGS)})')
    width, height, step = int(width), int(height), int(step)
    if width <= 0 or height <= 0:
        raise ImageError('empty_image', f'empty image ({width} x {height})')
    if width * height > MAX_PIXELS:
        raise ImageError('wrong_size', f'image {width} x {height} is too large')
    pixel_bytes, dtype = _ENCODINGS[encoding]
    if encoding.startswith('yuv422') and width % 2:
        raise ImageError('wrong_size', f'{encoding} needs an even width, got {width}')
    row_bytes = width * pixel_bytes
    if step < row_bytes:
        raise ImageError('wrong_size', f'step {step} < width {width} x {pixel_bytes} bytes '
                         f'per pixel ({encoding})')
    raw = np.frombuffer(memoryview(data).cast('B'), np.uint8)
    if raw.size == 0:
        raise ImageError('empty_image', 'image has no data')
    if raw.size != step * height:
        raise ImageError('wrong_size', f'{encoding} image {width} x {height} with step {step} '
                         f'needs {step * height} bytes, got {raw.size}')
    rows = raw.reshape(height, step)[:, :row_bytes]
    if dtype == np.uint16:
        order = '>u2' if is_bigendian else '<u2'
        mono = np.ascontiguousarray(rows).view(order).reshape(height, width)
        return cv2.cvtColor((mono >> 8).astype(np.uint8), cv2.COLOR_GRAY2BGR)
    pixels = np.ascontiguousarray(rows).reshape(height, width, pixel_bytes)
    rgb_wanted = channel_order == 'rgb'
    if encoding == 'mono8':
        return cv2.cvtColor(pixels[:, :, 0], cv2.COLOR_GRAY2BGR)
    if encoding in ('rgb8', 'bgr8'):
        if (encoding == 'rgb8') == rgb_wanted:
            return pixels
        return np.ascontiguousarray(pixels[:, :, ::-1])
    if encoding in ('rgba8', 'bgra8'):
        same = (encoding == 'rgba8') == rgb_wanted
        return np.ascontiguousarray(pixels[:, :, :3] if same else pixels[:, :, 2::-1])
    code = {('yuv422', False): cv2.COLOR_YUV2BGR_UYVY, ('yuv422', True): cv2.COLOR_YUV2RGB_UYVY,
            ('yuv422_yuy2', False): cv2.COLOR_YUV2BGR_YUY2,
            ('yuv422_yuy2', True): cv2.COLOR_YUV2RGB_YUY2}[(encoding, rgb_wanted)]
    return cv2.cvtColor(pixels, code)


def decode_image(msg, channel_order: str = 'bgr',
                 expected_size: Optional[Tuple[int, int]] = None) -> np.ndarray:
    """Decode a sensor_msgs/Image; expected_size (width, height) is checked when given."""
    width, height = int(msg.width), int(msg.height)
    if expected_size is not None and width * height > 0 \
            and (width, height) != tuple(int(v) for v in expected_size):
        raise ImageError('image_size_mismatch',
                         f'image is {width}x{height}, but the calibration is '
                         f'{int(expected_size[0])}x{int(expected_size[1])}')
    return decode_raw(msg.encoding, width, height, msg.step, msg.data,
                      bool(msg.is_bigendian), channel_order)


def encode_raw(image: np.ndarray, encoding: str, channel_order: str = 'bgr'
               ) -> Tuple[int, int, int, bytes]:
    """Inverse of decode_raw for tests and tools: (width, height, step, data) of an image.

    image is (H, W, 3) uint8 in channel_order; mono8 takes the luma, yuv422 is BT.601 video
    range (4:2:2 subsampling loses some colour detail).
    """
    bgr = image if channel_order == 'bgr' else image[:, :, ::-1]
    bgr = np.ascontiguousarray(bgr, np.uint8)
    height, width = bgr.shape[:2]
    if encoding == 'bgr8':
        out = bgr
    elif encoding == 'rgb8':
        out = bgr[:, :, ::-1]
    elif encoding == 'bgra8':
        out = cv2.cvtColor(bgr, cv2.COLOR_BGR2BGRA)
    elif encoding == 'rgba8':
        out = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGBA)
    elif encoding == 'mono8':
        out = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
    elif encoding in ('yuv422', 'yuv422_yuy2'):
        if width % 2:
            raise ValueError(f'{encoding} needs an even width, got {width}')
        # BT.601 video range, as OpenCV's (and most cameras') 4:2:2 decoding assumes; the
        # chroma of each pixel pair is averaged.
        b, g, r = (bgr[:, :, k].astype(np.float64) for k in range(3))
        y = np.clip(np.rint(16 + 0.257 * r + 0.504 * g + 0.098 * b), 0, 255).astype(np.uint8)
        u_full = 128 - 0.148 * r - 0.291 * g + 0.439 * b
        v_full = 128 + 0.439 * r - 0.368 * g - 0.071 * b

        def pairs(channel):
            mean = 0.5 * (channel[:, 0::2] + channel[:, 1::2])
            return np.clip(np.rint(mean), 0, 255).astype(np.uint8)

        u, v = pairs(u_full), pairs(v_full)
        out = np.empty((height, width, 2), np.uint8)
        first, second = (0, 1) if encoding == 'yuv422' else (1, 0)
        out[:, :, second] = y
        out[:, 0::2, first] = u
        out[:, 1::2, first] = v
    else:
        raise ValueError(f'encode_raw: unsupported encoding {encoding!r}')
    out = np.ascontiguousarray(out)
    return width, height, out.nbytes // height, out.tobytes()


def checked_sizes(images: Sequence[np.ndarray]) -> List[Tuple[int, int]]:
    """Return each image's (width, height); ImageError unless every image is (H, W, 3) uint8.

    Shared by the 2D front ends, which batch the images of a frame into one network call.
    """
    if not len(images):
        raise ValueError('no images given')
    sizes = []
    for k, image in enumerate(images):
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8 or not image.size:
            raise ImageError('bad_image', f'image {k}: expected (H, W, 3) uint8, got '
                             f'{image.shape} {image.dtype}')
        sizes.append((image.shape[1], image.shape[0]))
    return sizes


def letterbox(image: np.ndarray, canvas: Tuple[int, int]) -> np.ndarray:
    """Scale an image to fit a (width, height) network input, keeping its aspect ratio.

    The result goes into the canvas's top-left corner; area interpolation when shrinking.
    """
    h, w = image.shape[:2]
    f = min(canvas[0] / w, canvas[1] / h)
    rw = min(canvas[0], max(1, int(round(w * f))))
    rh = min(canvas[1], max(1, int(round(h * f))))
    if (rw, rh) == (w, h):
        return image
    return cv2.resize(image, (rw, rh),
                      interpolation=cv2.INTER_AREA if rw < w else cv2.INTER_LINEAR)


def for_present_images(fields: Callable[[Sequence[np.ndarray]], list],
                       images: Sequence[Optional[np.ndarray]]) -> list:
    """Run `fields` once on the images that are there; None in the places of missing ones.

    A camera whose image did not come (None) must not stop the others' frame: both 2D front
    ends batch the images they have and leave the missing cameras out.
    """
    given = [k for k, image in enumerate(images) if image is not None]
    result: list = [None] * len(images)
    if given:
        for k, f in zip(given, fields([images[k] for k in given])):
            result[k] = f
    return result
