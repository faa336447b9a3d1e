# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Images that carry part fields, and an ONNX "network" that reads them back.

For testing the image path of the pipeline (decoding, batching, the onnxruntime call, the
output resampling and the COCO -> 14-joint mapping, the node's image mode) on synthetic scenes
with exact ground truth, without a detector that would need photographs of people:

- `coco_raw_from_fields` writes 14-joint part fields into the 57 output channels of a COCO-18
  OpenPose network (19 confidence maps, 38 PAF channels; the eyes, ears, background and the
  face limbs stay empty, the hip-hip bar is dropped since COCO has none).
- `encode_image` stores such (57, h, w) channels at stride 8 as an (8h, 8w, 3) uint8 image:
  every field cell is an 8 x 8 pixel block, channel k in byte k of the block (row-major over
  pixels, then RGB); confidences as round(255 v), PAF components as round(127 v + 128).
- `decoder_model` is the ONNX graph inverting that: SpaceToDepth(8) and a 1 x 1 convolution
  that picks and rescales the 57 bytes per cell. `DECODER_SPEC` describes it (COCO-18 layout,
  stride 8, output cell 0 at pixel 0, RGB input in 0..255, width = the image width).
"""
import numpy as np
import onnx
from onnx import helper, numpy_helper, TensorProto

from .layout import COCO18_NUM_HEATMAPS, COCO18_SPEC, PartNetworkSpec
from ..core.fields import PartFields
from ..core.skeleton import JOINT_INDEX, LIMB_NAMES

BLOCK = 8
NUM_CHANNELS = 57


def decoder_spec(image_width: int) -> PartNetworkSpec:
    """Spec of the decoder model for images image_width pixels wide (no rescaling)."""
    return COCO18_SPEC.replace(name='field_codec_decoder', output_offset_px=0.0,
                               channel_order='rgb', input_width=int(image_width),
                               input_name='image', output_name='fields')


def coco_raw_from_fields(fields: PartFields) -> np.ndarray:
    """14-joint PartFields (stride 8) -> (57, H, W) channels of a COCO-18 network."""
    if float(fields.stride) != BLOCK:
        raise ValueError(f'the codec stores stride-{BLOCK} fields, got stride {fields.stride}')
    rows, cols = fields.conf.shape[1:]
    raw = np.zeros((NUM_CHANNELS, rows, cols), np.float32)
    for part, channel in zip(COCO18_SPEC.part_names, COCO18_SPEC.part_channels):
        if part in JOINT_INDEX:
            raw[channel] = fields.conf[JOINT_INDEX[part]]
    for (a, b), (cx, cy) in zip(COCO18_SPEC.limbs, COCO18_SPEC.paf_channels):
        for name, sign in ((f'{a}-{b}', 1.0), (f'{b}-{a}', -1.0)):
            if name in LIMB_NAMES:
                limb = LIMB_NAMES.index(name)
                raw[cx] = sign * fields.paf[limb, 0]
                raw[cy] = sign * fields.paf[limb, 1]
    return raw


def encode_image(raw: np.ndarray) -> np.ndarray:
    """(57, H, W) channels -> (8H, 8W, 3) uint8 RGB image (see the module docstring)."""
    channels, rows, cols = raw.shape
    if channels != NUM_CHANNELS:
        raise ValueError(f'expected {NUM_CHANNELS} channels, got {channels}')
    scaled = np.empty_like(raw)
    scaled[:COCO18_NUM_HEATMAPS] = np.clip(raw[:COCO18_NUM_HEATMAPS], 0, 1) * 255.0
    scaled[COCO18_NUM_HEATMAPS:] = np.clip(raw[COCO18_NUM_HEATMAPS:], -1, 1) * 127.0 + 128.0
    block = np.zeros((BLOCK * BLOCK * 3, rows, cols), np.uint8)
    block[:channels] = np.rint(scaled).astype(np.uint8)
    # byte index k = (py * 8 + px) * 3 + c  ->  pixel (8 r + py, 8 c + px), colour c
    image = block.reshape(BLOCK, BLOCK, 3, rows, cols).transpose(3, 0, 4, 1, 2)
    return np.ascontiguousarray(image.reshape(rows * BLOCK, cols * BLOCK, 3))


def decoder_model() -> onnx.ModelProto:
    """ONNX model: NHWC RGB image 0..255 -> (N, 57, H/8, W/8) channels."""
    weight = np.zeros((NUM_CHANNELS, BLOCK * BLOCK * 3, 1, 1), np.float32)
    bias = np.zeros(NUM_CHANNELS, np.float32)
    for k in range(NUM_CHANNELS):
        # SpaceToDepth (DCR) puts pixel (py, px), colour c of a block in channel
        # (py * 8 + px) * 3 + c: byte k of the block as encode_image wrote it.
        if k < COCO18_NUM_HEATMAPS:
            weight[k, k] = 1.0 / 255.0
        else:
            weight[k, k] = 1.0 / 127.0
            bias[k] = -128.0 / 127.0
    nodes = [
        helper.make_node('Transpose', ['image'], ['nchw'], perm=[0, 3, 1, 2]),
        helper.make_node('SpaceToDepth', ['nchw'], ['blocks'], blocksize=BLOCK),
        helper.make_node('Conv', ['blocks', 'W', 'B'], ['fields'], kernel_shape=[1, 1]),
    ]
    graph = helper.make_graph(
        nodes, 'field_codec_decoder',
        [helper.make_tensor_value_info('image', TensorProto.FLOAT, ['N', 'H', 'W', 3])],
        [helper.make_tensor_value_info('fields', TensorProto.FLOAT, ['N', NUM_CHANNELS, None,
                                                                     None])],
        initializer=[numpy_helper.from_array(weight, 'W'), numpy_helper.from_array(bias, 'B')])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid('', 17)],
                              producer_name='mvbayes_ros.vision.field_codec')
    model.ir_version = 8
    onnx.checker.check_model(model)
    return model


def write_decoder(path, image_width: int):
    """Write the decoder model to path and its spec next to it (``<path>.json``)."""
    import json
    from pathlib import Path
    path = Path(path)
    path.write_bytes(decoder_model().SerializeToString())
    path.with_name(path.name + '.json').write_text(
        json.dumps(decoder_spec(image_width).to_dict(), indent=1))
    return path
