# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The MoveNet front end: camera images -> people (COCO-17) -> part fields, all cameras at once.

`MoveNetNetwork` has the interface of vision.part_network.PartNetwork (``fields``,
``fields_or_none``, ``spec.channel_order``, ``providers``, ``model_path``,
``last_timing_ms``), so the tracker's image mode and the part_fields node take either.

Per frame:

1. Network input: the long side is `input_size` (default 256, a multiple of 32), the other
   side the smallest multiple of 32 holding every image of the frame at that scale, or the
   multiple below when that shrinks the images by at most SHORT_SIDE_SLACK. Each image
   is scaled by f = min(W / w, H / h) (area interpolation when shrinking) into the top-left
   corner of a zero canvas, RGB 0..255 (the graph normalises itself); the canvases make one
   batch and one onnxruntime call.
2. vision.movenet.decode: the graph's own post-processing, up to 6 people per image.
3. People scoring at least `min_person_score` are mapped back to image pixels (/ f) and
   rendered into 14-joint part fields by vision.coco17_fields (the Shelf renderer, data.render).
"""
import math
from pathlib import Path
import time
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .coco17_fields import to_part_fields
from .images import checked_sizes, for_present_images, letterbox
from .movenet import decode, HEAD_NAMES, MoveNetSpec, People, people_in_image, SPEC_METADATA_KEY
from .onnx_session import open_session
from ..core.fields import PartFields
from ..data.head_map import DEFAULT_HEAD_MAP, HEAD_MAPS
from ..data.render import DEFAULT_SIGMA_PX, DEFAULT_STRIDE

# The short side of the input may be cut to the multiple of 32 below what the images need when
# that shrinks them by at most this fraction: 4:3 cameras at 256 then run 256 x 192 (images
# 0.3% smaller) instead of 256 x 224, 14% fewer pixels and inference time.
SHORT_SIDE_SLACK = 0.02


class MoveNetNetwork:
    """MoveNet MultiPose (ONNX, from vision.movenet_store) as a part-field front end."""

    def __init__(self, model_path: Union[str, Path], input_size: Optional[int] = None,
                 device: str = 'cpu', num_threads: int = 0, min_person_score: float = 0.2,
                 min_keypoint_score: float = 0.2, field_stride: float = DEFAULT_STRIDE,
                 sigma_px: float = DEFAULT_SIGMA_PX, head_map: str = DEFAULT_HEAD_MAP):
        """Load the model; input_size is the long side of the network input (pixels).

        head_map: how nose, eyes and ears make the head map (vision.coco17_fields).
        """
        if head_map not in HEAD_MAPS:
            raise ValueError(f'head_map must be one of {HEAD_MAPS}, got {head_map!r}')
        self.model_path = Path(model_path)
        self.session = open_session(self.model_path, device, num_threads, 'MoveNet model')
        meta = self.session.get_modelmeta().custom_metadata_map
        if SPEC_METADATA_KEY not in meta:
            raise ValueError(f'{self.model_path} is not a converted MoveNet model (no '
                             f'{SPEC_METADATA_KEY} metadata; see vision.movenet_store)')
        self.spec = MoveNetSpec.from_json(meta[SPEC_METADATA_KEY])
        outputs = [o.name for o in self.session.get_outputs()]
        if list(HEAD_NAMES) != [o for o in outputs if o in HEAD_NAMES]:
            raise ValueError(f'{self.model_path}: outputs {outputs}, expected {HEAD_NAMES}')
        self.input_name = self.session.get_inputs()[0].name
        multiple = self.spec.size_multiple
        size = int(input_size or self.spec.input_long_side)
        self.input_long_side = max(multiple, int(math.ceil(size / multiple)) * multiple)
        self.min_person_score = float(min_person_score)
        self.min_keypoint_score = float(min_keypoint_score)
        self.field_stride = float(field_stride)
        self.sigma_px = float(sigma_px)
        self.head_map = head_map
        self.providers = self.session.get_providers()
        self.last_timing_ms: Dict[str, float] = {}

    # -- geometry -------------------------------------------------------------------------

    def input_size(self, image_sizes: Sequence[Tuple[int, int]]) -> Tuple[int, int]:
        """Network input (width, height) for a frame's (width, height) image sizes."""
        multiple, side = self.spec.size_multiple, self.input_long_side

        def fit(ratio):
            needed = side * ratio
            tight = int(math.floor(needed / multiple)) * multiple
            if tight >= multiple and tight >= needed * (1.0 - SHORT_SIDE_SLACK):
                return min(side, tight)
            return min(side, max(multiple, int(math.ceil(needed / multiple - 1e-9))
                                 * multiple))

        if all(w >= h for w, h in image_sizes):
            return side, fit(max(h / w for w, h in image_sizes))
        return fit(max(w / h for w, h in image_sizes)), side

    # -- running ---------------------------------------------------------------------------

    def prepare(self, images: Sequence[np.ndarray]
                ) -> Tuple[np.ndarray, List[Tuple[float, float]], Tuple[int, int]]:
        """Batch (N, H, W, 3) float32, per image the scale (sx, sy), and the input (W, H)."""
        sizes = checked_sizes(images)
        canvas = self.input_size(sizes)
        batch = np.zeros((len(images), canvas[1], canvas[0], 3), np.float32)
        scales = []
        for k, image in enumerate(images):
            image = letterbox(image, canvas)
            rh, rw = image.shape[:2]
            batch[k, :rh, :rw] = image
            scales.append((rw / sizes[k][0], rh / sizes[k][1]))
        return batch, scales, canvas

    def people(self, images: Sequence[np.ndarray]) -> List[People]:
        """Detect the people of each image (one batched network call), in image pixels."""
        start = time.perf_counter()
        batch, scales, canvas = self.prepare(images)
        prepared = time.perf_counter()
        heads = self.session.run(list(HEAD_NAMES), {self.input_name: batch})
        inferred = time.perf_counter()
        output = decode(heads, self.spec)
        result = [people_in_image(output[k], canvas, scales[k], self.min_person_score)
                  for k in range(len(images))]
        self.last_timing_ms = {'prepare': 1e3 * (prepared - start),
                               'inference': 1e3 * (inferred - prepared),
                               'decode': 1e3 * (time.perf_counter() - inferred)}
        return result

    def fields(self, images: Sequence[np.ndarray]) -> List[PartFields]:
        """Part fields of each image (one batched network call)."""
        start = time.perf_counter()
        found = self.people(images)
        rendered = time.perf_counter()
        result = [to_part_fields(p.keypoints, (image.shape[1], image.shape[0]),
                                 self.field_stride, self.sigma_px,
                                 min_score=self.min_keypoint_score, head_map=self.head_map)
                  for p, image in zip(found, images)]
        done = time.perf_counter()
        self.last_timing_ms.update(map=1e3 * (done - rendered), total=1e3 * (done - start))
        return result

    def fields_or_none(self, images: Sequence[Optional[np.ndarray]]
                       ) -> List[Optional[PartFields]]:
        """Part fields per image, None where the image is None (one call for the others)."""
        return for_present_images(self.fields, images)
