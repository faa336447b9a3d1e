# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Run a part-field network with onnxruntime on all cameras of a frame at once.

`PartNetwork(model_path).fields(images)` takes the decoded images of one frame (any sizes,
(H, W, 3) uint8 in the spec's channel order, see vision.images) and returns one
core.fields.PartFields per image, in the project's conventions (core/fields.py): 14 joints,
14 limbs, cell (r, c) = image pixel (c * s, r * s), field size ceil(h / s) x ceil(w / s).

Per frame:

1. Network input size: width `input_width` (a multiple of the spec's size_multiple), height
   the smallest multiple holding the tallest image of the frame at that width. Each image is
   scaled by f = min(W / w, H / h) (area interpolation when shrinking), put in the top-left
   corner of a zero canvas and normalised ((x - mean) * scale); the canvases make one batch.
2. One onnxruntime call for the whole batch (CUDA provider when device is cuda and
   onnxruntime has it, else CPU).
3. Per image, the output is resampled (separable linear interpolation) onto the image's own
   field grid at stride s = stride / f, honouring the network's output_offset_px, so the
   fields line up with the image to sub-cell precision whatever the scale.
4. Channels map onto the 14-joint model (vision.layout.FieldMapping): head = max over nose,
   eyes and ears; confidences clipped to [0, 1], PAF vectors to norm <= 1; limbs the network
   lacks (COCO: hip-hip) are composed from peaks through a shared part.

The spec comes from, in order: the `spec` argument, a JSON file next to the model
(``<model>.json``, e.g. ``body25.onnx.json``), or the model's ONNX metadata
(``mvbayes_part_network_spec``, written by vision.model_store for the default network).
"""
import json
import math
from pathlib import Path
import time
from typing import Dict, List, Optional, Sequence, Tuple, Union

import cv2
import numpy as np

from .images import checked_sizes, decode_image, for_present_images, ImageError, letterbox
from .layout import FieldMapping, load_spec, PartNetworkSpec
from .onnx_session import open_session
from ..core.fields import PartFields
from ..core.skeleton import LIMBS, NUM_JOINTS, NUM_LIMBS
from ..data.render import field_shape, render_paf

SPEC_METADATA_KEY = 'mvbayes_part_network_spec'
PAF_SAMPLES = 10


def spec_for_model(model_path: Union[str, Path], session=None) -> PartNetworkSpec:
    """Return the spec of a model: sidecar ``<model>.json``, else the ONNX metadata."""
    model_path = Path(model_path)
    sidecar = model_path.with_name(model_path.name + '.json')
    if sidecar.exists():
        return load_spec(sidecar)
    if session is None:
        import onnxruntime as ort
        session = ort.InferenceSession(str(model_path), providers=['CPUExecutionProvider'])
    meta = session.get_modelmeta().custom_metadata_map
    if SPEC_METADATA_KEY not in meta:
        raise ValueError(f'{model_path} has no {SPEC_METADATA_KEY} metadata and there is no '
                         f'{sidecar.name} next to it: describe the network in that JSON file '
                         '(fields of vision.layout.PartNetworkSpec)')
    return PartNetworkSpec.from_dict(json.loads(meta[SPEC_METADATA_KEY]))


def _interpolation_matrix(positions: np.ndarray, size: int) -> np.ndarray:
    """(len(positions), size) linear interpolation weights along one axis, clamped at the ends."""
    positions = np.clip(positions, 0.0, size - 1.0)
    low = np.floor(positions).astype(np.int64)
    high = np.minimum(low + 1, size - 1)
    weight = positions - low
    matrix = np.zeros((len(positions), size), np.float32)
    rows = np.arange(len(positions))
    np.add.at(matrix, (rows, low), 1.0 - weight)
    np.add.at(matrix, (rows, high), weight)
    return matrix


def _peaks(plane: np.ndarray, threshold: float, stride: float) -> np.ndarray:
    """Local maxima (3x3) above threshold, sub-cell refined: (n, 2) image pixels (u, v)."""
    dilated = cv2.dilate(plane, np.ones((3, 3), np.uint8))
    rows, cols = np.nonzero((plane >= dilated) & (plane > threshold))
    if not len(rows):
        return np.zeros((0, 2))
    padded = np.pad(plane, 1, mode='edge')
    r, c = rows + 1, cols + 1
    centre = padded[r, c]

    def offset(before, after):
        curvature = before - 2.0 * centre + after
        safe = np.where(curvature < -1e-6, curvature, -1.0)
        return np.where(curvature < -1e-6, 0.5 * (before - after) / safe, 0.0).clip(-0.5, 0.5)

    dx = offset(padded[r, c - 1], padded[r, c + 1])
    dy = offset(padded[r - 1, c], padded[r + 1, c])
    return np.stack([(cols + dx) * stride, (rows + dy) * stride], axis=1)


def _line_scores(paf: np.ndarray, sign: float, starts: np.ndarray, ends: np.ndarray,
                 stride: float) -> np.ndarray:
    """Mean of max(0, PAF . direction) along every segment start -> end: (S, E)."""
    if not len(starts) or not len(ends):
        return np.zeros((len(starts), len(ends)))
    rows, cols = paf.shape[1:]
    delta = ends[None, :, :] - starts[:, None, :]                     # (S, E, 2)
    length = np.linalg.norm(delta, axis=2)
    direction = delta / np.maximum(length, 1e-6)[..., None]
    t = np.linspace(0.0, 1.0, PAF_SAMPLES)
    points = starts[:, None, None, :] + t[None, None, :, None] * delta[:, :, None, :]
    col = np.clip(np.rint(points[..., 0] / stride), 0, cols - 1).astype(np.int64)
    row = np.clip(np.rint(points[..., 1] / stride), 0, rows - 1).astype(np.int64)
    vx, vy = paf[0][row, col], paf[1][row, col]                       # (S, E, T)
    dot = sign * (vx * direction[..., 0, None] + vy * direction[..., 1, None])
    scores = np.clip(dot, 0.0, None).mean(axis=2)
    return np.where(length >= 1.0, scores, 0.0)


class PartNetwork:
    """An ONNX part-field network and its spec; see the module docstring."""

    def __init__(self, model_path: Union[str, Path], spec: Optional[PartNetworkSpec] = None,
                 input_width: Optional[int] = None, device: str = 'cpu',
                 num_threads: int = 0):
        """Load the model (onnxruntime session) and derive the joint/limb mapping."""
        self.model_path = Path(model_path)
        self.session = open_session(self.model_path, device, num_threads, 'part network')
        self.spec = spec if spec is not None else spec_for_model(self.model_path, self.session)
        if input_width:
            self.spec = self.spec.replace(input_width=int(input_width))
        self.mapping = FieldMapping.from_spec(self.spec)
        inputs = self.session.get_inputs()
        outputs = [o.name for o in self.session.get_outputs()]
        self.input_name = self.spec.input_name or inputs[0].name
        self.output_name = self.spec.output_name or outputs[0]
        if self.input_name not in [i.name for i in inputs]:
            raise ValueError(f'model has no input {self.input_name!r} '
                             f'({[i.name for i in inputs]})')
        if self.output_name not in outputs:
            raise ValueError(f'model has no output {self.output_name!r} ({outputs})')
        self.providers = self.session.get_providers()
        self.last_timing_ms: Dict[str, float] = {}
        self._channels = sorted({c for js in self.mapping.joint_channels for c in js}
                                | {c for pair in self.spec.paf_channels for c in pair}
                                | {c.via_channel for c in self.mapping.composed})
        self._slot = {c: i for i, c in enumerate(self._channels)}

    # -- geometry -------------------------------------------------------------------------

    def input_size(self, image_sizes: Sequence[Tuple[int, int]]) -> Tuple[int, int]:
        """Network input (width, height) for a frame's (width, height) image sizes."""
        multiple = self.spec.size_multiple
        width = int(math.ceil(self.spec.input_width / multiple) * multiple)
        aspect = max(h / w for w, h in image_sizes)
        height = int(math.ceil(width * aspect / multiple - 1e-9) * multiple)
        return width, max(height, multiple)

    # -- running ---------------------------------------------------------------------------

    def prepare(self, images: Sequence[np.ndarray]) -> Tuple[np.ndarray, List[Tuple[int, int]]]:
        """Return the batch (N, H, W, 3) or (N, 3, H, W) float32 and each image's scaled size."""
        sizes = checked_sizes(images)
        canvas = self.input_size(sizes)
        batch = np.zeros((len(images), canvas[1], canvas[0], 3), np.float32)
        scaled = []
        for image in images:
            image = letterbox(image, canvas)
            rh, rw = image.shape[:2]
            batch[len(scaled), :rh, :rw] = image
            scaled.append((rw, rh))
        if any(self.spec.mean) or self.spec.scale != 1.0:
            batch -= np.asarray(self.spec.mean, np.float32)
            batch *= np.float32(self.spec.scale)
        if self.spec.input_layout == 'NCHW':
            batch = np.ascontiguousarray(batch.transpose(0, 3, 1, 2))
        return batch, scaled

    def run(self, batch: np.ndarray) -> np.ndarray:
        """Raw network output for a prepared batch, as (N, C, h, w)."""
        out = self.session.run([self.output_name], {self.input_name: batch})[0]
        if out.ndim != 4:
            raise ValueError(f'network output has shape {out.shape}, expected 4 dimensions')
        if self.spec.output_layout == 'NHWC':
            out = out.transpose(0, 3, 1, 2)
        if out.shape[1] < self.spec.num_channels:
            raise ValueError(f'network output has {out.shape[1]} channels, the spec needs '
                             f'{self.spec.num_channels}')
        return out

    def fields(self, images: Sequence[np.ndarray]) -> List[PartFields]:
        """Part fields of each image (one batched network call)."""
        start = time.perf_counter()
        batch, scaled = self.prepare(images)
        prepared = time.perf_counter()
        raw = self.run(batch)
        inferred = time.perf_counter()
        sizes = [(image.shape[1], image.shape[0]) for image in images]
        result = [self.map_output(raw[k], sizes[k], scaled[k]) for k in range(len(images))]
        done = time.perf_counter()
        self.last_timing_ms = {'prepare': 1e3 * (prepared - start),
                               'inference': 1e3 * (inferred - prepared),
                               'map': 1e3 * (done - inferred), 'total': 1e3 * (done - start)}
        return result

    def fields_or_none(self, images: Sequence[Optional[np.ndarray]]
                       ) -> List[Optional[PartFields]]:
        """Part fields per image, None where the image is None (one call for the others)."""
        return for_present_images(self.fields, images)

    def fields_from_messages(self, msgs: Sequence, expected_sizes=None
                             ) -> Tuple[List[Optional[PartFields]], List[Optional[ImageError]]]:
        """sensor_msgs/Image list -> part fields (None where the image was unusable).

        expected_sizes: optional (width, height) per message (e.g. the calibration's); an image
        of another size, an empty one or an unsupported encoding gives None and its ImageError
        in the second list. The usable images go through the network in one call.
        """
        images: List[Optional[np.ndarray]] = []
        errors: List[Optional[ImageError]] = []
        for k, msg in enumerate(msgs):
            expected = None if expected_sizes is None else expected_sizes[k]
            try:
                images.append(decode_image(msg, self.spec.channel_order, expected))
                errors.append(None)
            except ImageError as err:
                images.append(None)
                errors.append(err)
        return self.fields_or_none(images), errors

    # -- output mapping ----------------------------------------------------------------------

    def resample(self, raw: np.ndarray, image_size: Tuple[int, int],
                 scaled_size: Tuple[int, int]) -> Tuple[np.ndarray, float]:
        """Network output (C, h, w) of one image -> used channels on the image's field grid."""
        w, h = image_size
        sx, sy = scaled_size[0] / w, scaled_size[1] / h
        stride = self.spec.stride / sx
        rows, cols = field_shape((w, h), stride)
        net_stride, offset = self.spec.stride, self.spec.output_offset_px
        ys = (np.arange(rows) * stride * sy - offset) / net_stride
        xs = (np.arange(cols) * stride * sx - offset) / net_stride
        along_y = _interpolation_matrix(ys, raw.shape[1])   # (rows, h)
        along_x = _interpolation_matrix(xs, raw.shape[2])   # (cols, w)
        planes = raw[self._channels].astype(np.float32, copy=False)
        out = np.matmul(np.matmul(along_y, planes), along_x.T)
        return out, stride

    def map_output(self, raw: np.ndarray, image_size: Tuple[int, int],
                   scaled_size: Tuple[int, int]) -> PartFields:
        """One image's raw output -> 14-joint PartFields."""
        planes, stride = self.resample(raw, image_size, scaled_size)
        slot = self._slot
        rows, cols = planes.shape[1:]
        conf = np.empty((NUM_JOINTS, rows, cols), np.float32)
        for j, sources in enumerate(self.mapping.joint_channels):
            conf[j] = planes[slot[sources[0]]]
            for source in sources[1:]:
                np.maximum(conf[j], planes[slot[source]], out=conf[j])
        np.clip(conf, 0.0, 1.0, out=conf)
        paf = np.zeros((NUM_LIMBS, 2, rows, cols), np.float32)
        for limb, channels in enumerate(self.mapping.limb_channels):
            if channels is not None:
                cx, cy, sign = channels
                paf[limb, 0] = sign * planes[slot[cx]]
                paf[limb, 1] = sign * planes[slot[cy]]
        norm = np.sqrt(paf[:, 0] ** 2 + paf[:, 1] ** 2)
        paf /= np.maximum(norm, 1.0)[:, None]
        for composed in self.mapping.composed:
            paf[composed.limb] = self._composed_paf(composed, conf, planes, stride, image_size)
        fields = PartFields(conf, paf, float(stride))
        fields.validate()
        return fields

    def _composed_paf(self, composed, conf, planes, stride, image_size) -> np.ndarray:
        first, second = LIMBS[composed.limb]
        threshold = self.spec.peak_threshold
        via = _peaks(np.clip(planes[self._slot[composed.via_channel]], 0, 1), threshold, stride)
        ends_a = _peaks(conf[first], threshold, stride)
        ends_b = _peaks(conf[second], threshold, stride)
        rows, cols = conf.shape[1:]
        if not (len(via) and len(ends_a) and len(ends_b)):
            return np.zeros((2, rows, cols), np.float32)

        def field_of(channels):
            cx, cy, sign = channels
            return np.stack([planes[self._slot[cx]], planes[self._slot[cy]]]), sign

        paf_a, sign_a = field_of(composed.first)
        paf_b, sign_b = field_of(composed.second)
        to_a = _line_scores(paf_a, sign_a, via, ends_a, stride)   # (V, A)
        to_b = _line_scores(paf_b, sign_b, via, ends_b, stride)   # (V, B)
        affinity = np.minimum(to_a[:, :, None], to_b[:, None, :]).max(axis=0)  # (A, B)
        ia, ib = np.nonzero(affinity > 0.05)
        segments = [np.zeros((0, 5))] * NUM_LIMBS
        segments[composed.limb] = np.c_[ends_a[ia], ends_b[ib], affinity[ia, ib]]
        rendered = render_paf(segments, image_size, stride, half_width_px=stride)
        return rendered[composed.limb]
