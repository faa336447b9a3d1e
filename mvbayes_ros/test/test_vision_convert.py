# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""TF.js graph -> ONNX conversion: the default network and the converter's op semantics.

Checked against:
- outputs of the original TF.js graph, run by TensorFlow.js 4.22 (pure-JS CPU backend) on a
  random odd-sized input and on a small photo, stored in vision/reference/tfjs_reference.npz
  (made by vision/reference/tfjs_reference.js);
- a plain numpy implementation of TF's convolutions, pooling and 'SAME' padding, for a small
  graph built here with every op the converter supports.
"""
import base64
import json
from pathlib import Path

from mvbayes_ros.vision import model_store
from mvbayes_ros.vision.layout import COCO18_SPEC, describe_mapping
from mvbayes_ros.vision.onnx_export import tfjs_to_onnx, UnsupportedGraph
from mvbayes_ros.vision.part_network import spec_for_model
from mvbayes_ros.vision.tfjs_graph import parse_tfjs_graph
import numpy as np
import onnxruntime as ort
import pytest

REFERENCE = Path(model_store.__file__).parent / 'reference' / 'tfjs_reference.npz'


@pytest.fixture(scope='module')
def default_model():
    """Return the converted default network (made by scripts/setup.sh, else here)."""
    try:
        return model_store.ensure_default_model()
    except model_store.FetchToolMissing as err:   # a machine without npm: image mode is off
        pytest.skip(str(err))
    except model_store.ModelUnavailable as err:
        pytest.fail(f'default part network unavailable: {err}')


def session(model):
    data = model if isinstance(model, bytes) else model.SerializeToString()
    return ort.InferenceSession(data, providers=['CPUExecutionProvider'])


@pytest.mark.parametrize('case', ['random', 'photo'])
def test_default_network_reproduces_the_tfjs_graph(default_model, case):
    ref = np.load(REFERENCE)
    image = ref[f'{case}_input'].astype(np.float32)
    expected = ref[f'{case}_output'].transpose(0, 3, 1, 2)  # TF.js NHWC -> NCHW
    out = session(default_model.read_bytes()).run(['fields'], {'image': image})[0]
    assert out.shape == expected.shape
    assert np.abs(out - expected).max() < 2e-5
    assert np.abs(expected).max() > 0.5  # a meaningful output, not all zeros


def test_default_model_carries_its_spec(default_model):
    assert spec_for_model(default_model) == COCO18_SPEC
    lines = describe_mapping(COCO18_SPEC)
    assert 'joint nose: max of nose, right_eye, left_eye, right_ear, left_ear' in lines
    assert 'limb left_hip-right_hip: composed via neck' in lines


# -- a small graph with every supported op, against numpy --------------------------------------

def same_pads(size, kernel, stride):
    out = -(-size // stride)
    total = max((out - 1) * stride + kernel - size, 0)
    return total // 2, total - total // 2


def np_conv(x, w, stride, depthwise=False):
    """TF Conv2D / DepthwiseConv2dNative, NHWC, 'SAME' padding, plain loops over taps."""
    n, h, wd, c = x.shape
    kh, kw = w.shape[:2]
    (pt, pb), (pl, pr) = same_pads(h, kh, stride), same_pads(wd, kw, stride)
    xp = np.pad(x, ((0, 0), (pt, pb), (pl, pr), (0, 0)))
    oh, ow = -(-h // stride), -(-wd // stride)
    out_c = c * w.shape[3] if depthwise else w.shape[3]
    out = np.zeros((n, oh, ow, out_c))
    for i in range(kh):
        for j in range(kw):
            patch = xp[:, i:i + stride * oh:stride, j:j + stride * ow:stride, :]
            if depthwise:
                out += (patch[..., :, None] * w[i, j][None, None, None]).reshape(n, oh, ow, -1)
            else:
                out += patch @ w[i, j]
    return out


def np_pool(x, k, stride, mode):
    n, h, wd, c = x.shape
    (pt, pb), (pl, pr) = same_pads(h, k, stride), same_pads(wd, k, stride)
    fill = -np.inf if mode == 'max' else np.nan
    xp = np.pad(x, ((0, 0), (pt, pb), (pl, pr), (0, 0)), constant_values=fill)
    oh, ow = -(-h // stride), -(-wd // stride)
    windows = np.stack([xp[:, i:i + stride * oh:stride, j:j + stride * ow:stride]
                        for i in range(k) for j in range(k)])
    return windows.max(axis=0) if mode == 'max' else np.nanmean(windows, axis=0)


def b64(text):
    return {'s': base64.b64encode(text.encode()).decode()}


def ilist(values):
    return {'list': {'i': [str(v) for v in values]}}


def tiny_graph(rng):
    """model.json dict + weight bytes of a graph using every supported op."""
    weights = {
        'w0': rng.normal(size=(3, 3, 3, 4)), 'b0': rng.normal(size=4),
        'dw': rng.normal(size=(3, 3, 4, 2)), 'b1': rng.normal(size=8),
        'pw': rng.normal(size=(1, 1, 8, 4)), 'axis': np.array(3),
    }
    nodes = [{'name': 'image', 'op': 'Placeholder',
              'attr': {'shape': {'shape': {'dim': [{'size': '-1'}] * 3 + [{'size': '3'}]}}}}]
    for name in weights:
        nodes.append({'name': name, 'op': 'Const', 'attr': {}})
    conv = {'padding': b64('SAME'), 'data_format': b64('NHWC')}
    nodes += [
        {'name': 'c0', 'op': 'Conv2D', 'input': ['image', 'w0'],
         'attr': dict(conv, strides=ilist([1, 2, 2, 1]))},
        {'name': 'c0b', 'op': 'BiasAdd', 'input': ['c0', 'b0']},
        {'name': 'r0', 'op': 'Relu', 'input': ['c0b']},
        {'name': 'd1', 'op': 'DepthwiseConv2dNative', 'input': ['r0', 'dw'],
         'attr': dict(conv, strides=ilist([1, 2, 2, 1]))},
        {'name': 'd1b', 'op': 'BiasAdd', 'input': ['d1', 'b1']},
        {'name': 'r1', 'op': 'Relu6', 'input': ['d1b']},
        {'name': 'p1', 'op': 'Conv2D', 'input': ['r1', 'pw'],
         'attr': dict(conv, strides=ilist([1, 1, 1, 1]))},
        {'name': 'mp', 'op': 'MaxPool', 'input': ['r0'],
         'attr': dict(conv, ksize=ilist([1, 2, 2, 1]), strides=ilist([1, 2, 2, 1]))},
        {'name': 'ap', 'op': 'AvgPool', 'input': ['r0'],
         'attr': dict(conv, ksize=ilist([1, 3, 3, 1]), strides=ilist([1, 2, 2, 1]))},
        {'name': 'sum', 'op': 'AddV2', 'input': ['mp', 'ap']},
        {'name': 'out', 'op': 'ConcatV2', 'input': ['p1', 'sum', 'axis']},
    ]
    rng.shuffle(nodes)  # the converter must not rely on file order
    specs, blobs = [], []
    for name, value in weights.items():
        dtype = 'int32' if value.dtype.kind == 'i' else 'float32'
        specs.append({'name': name, 'shape': list(value.shape), 'dtype': dtype})
        blobs.append(value.astype('<i4' if dtype == 'int32' else '<f4').tobytes())
    data = b''.join(blobs)
    model = {'modelTopology': {'node': nodes},
             'weightsManifest': [{'paths': ['shard1', 'shard2'], 'weights': specs}]}
    half = len(data) // 2
    return model, {'shard1': data[:half], 'shard2': data[half:]}, weights


def tiny_reference(x, w):
    r0 = np.maximum(np_conv(x, w['w0'], 2) + w['b0'], 0)
    r1 = np.clip(np_conv(r0, w['dw'], 2, depthwise=True) + w['b1'], 0, 6)
    p1 = np_conv(r1, w['pw'], 1)
    pooled = np_pool(r0, 2, 2, 'max') + np_pool(r0, 3, 2, 'mean')
    return np.concatenate([p1, pooled], axis=3)


@pytest.mark.parametrize('height, width', [(17, 23), (16, 24), (9, 8)])
def test_converter_matches_numpy_on_every_supported_op(height, width):
    rng = np.random.default_rng(height * 100 + width)
    model_json, shards, weights = tiny_graph(rng)
    graph = parse_tfjs_graph(json.dumps(model_json), shards.__getitem__)
    assert graph.outputs() == ['out']
    model = tfjs_to_onnx(graph, output_names=['y'])
    x = rng.uniform(0, 1, size=(2, height, width, 3))
    out = session(model).run(['y'], {'image': x.astype(np.float32)})[0]
    expected = tiny_reference(x, weights).transpose(0, 3, 1, 2)
    assert out.shape == expected.shape
    np.testing.assert_allclose(out, expected, rtol=1e-4, atol=1e-4)
    # Conv + BiasAdd became one Conv with a bias.
    assert sum(node.op_type == 'Conv' for node in model.graph.node) == 3
    assert not any(node.name == 'd1b' and node.op_type == 'Add' for node in model.graph.node)


def test_unsupported_op_is_named():
    rng = np.random.default_rng(0)
    model_json, shards, _ = tiny_graph(rng)
    for node in model_json['modelTopology']['node']:
        if node['name'] == 'r0':
            node['op'] = 'Softplus'
    graph = parse_tfjs_graph(model_json, shards.__getitem__)
    with pytest.raises(UnsupportedGraph, match='r0: op Softplus'):
        tfjs_to_onnx(graph)


def test_truncated_shards_are_reported():
    rng = np.random.default_rng(0)
    model_json, shards, _ = tiny_graph(rng)
    shards['shard2'] = shards['shard2'][:-8]
    with pytest.raises(ValueError, match='runs past the end'):
        parse_tfjs_graph(model_json, shards.__getitem__)


# -- model store ---------------------------------------------------------------------------------

def test_archive_with_wrong_checksum_is_refused(tmp_path):
    fake = tmp_path / 'fake.tgz'
    fake.write_bytes(b'not the archive')
    with pytest.raises(model_store.ModelUnavailable, match='SHA-256'):
        model_store.ensure_default_model(tmp_path / 'models', archive=fake)


def test_missing_model_without_download_says_what_to_do(tmp_path):
    with pytest.raises(model_store.ModelUnavailable, match='scripts/setup.sh'):
        model_store.ensure_default_model(tmp_path, download=False)


def test_conversion_is_idempotent(default_model, tmp_path):
    archive = default_model.parent / model_store.ARCHIVE_NAME
    if not archive.exists():
        pytest.skip('the archive was converted from a local copy (model_store --archive)')
    first = model_store.ensure_default_model(tmp_path, archive=archive)
    stamp = first.stat().st_mtime_ns
    again = model_store.ensure_default_model(tmp_path, archive=archive)
    assert again == first and again.stat().st_mtime_ns == stamp
    assert first.read_bytes() == default_model.read_bytes()


# -- the ops MoveNet's graph adds: fused convolutions, element-wise constants, resize -----------

def fused_graph(rng):
    """Return model.json dict, shards and weights of a graph of MoveNet's extra ops.

    Cast, Sub / Mul by constants, _FusedConv2D (+ Relu6), FusedDepthwiseConv2dNative
    (+ Relu), UpSampling2D's ResizeBilinear and Sigmoid.
    """
    weights = {
        'mean': rng.normal(size=(1, 1, 1, 3)), 'scale': np.array(0.5),
        'w0': rng.normal(size=(3, 3, 3, 4)), 'b0': rng.normal(size=4),
        'dw': rng.normal(size=(3, 3, 4, 1)), 'b1': rng.normal(size=4),
        'begin': np.array([1]), 'end': np.array([3]), 'step': np.array([1]),
        'factor': np.array([2, 2]),
    }
    conv = {'padding': b64('SAME'), 'data_format': b64('NHWC'), 'strides': ilist([1, 1, 1, 1])}
    nodes = [{'name': 'image', 'op': 'Placeholder', 'attr': {'dtype': {'type': 'DT_INT32'}}}]
    nodes += [{'name': name, 'op': 'Const', 'attr': {}} for name in weights]
    nodes += [
        {'name': 'cast', 'op': 'Cast', 'input': ['image'], 'attr': {'DstT': {'type': 'DT_FLOAT'}}},
        {'name': 'sub', 'op': 'Sub', 'input': ['cast', 'mean']},
        {'name': 'mul', 'op': 'Mul', 'input': ['sub', 'scale']},
        {'name': 'c0', 'op': '_FusedConv2D', 'input': ['mul', 'w0', 'b0'],
         'attr': dict(conv, fused_ops={'list': {'s': [b64('BiasAdd')['s'], b64('Relu6')['s']]}})},
        {'name': 'd1', 'op': 'FusedDepthwiseConv2dNative', 'input': ['c0', 'dw', 'b1'],
         'attr': dict(conv, fused_ops={'list': {'s': [b64('BiasAdd')['s'], b64('Relu')['s']]}})},
        {'name': 'shape', 'op': 'Shape', 'input': ['d1']},
        {'name': 'hw', 'op': 'StridedSlice', 'input': ['shape', 'begin', 'end', 'step']},
        {'name': 'size', 'op': 'Mul', 'input': ['hw', 'factor']},
        {'name': 'up', 'op': 'ResizeBilinear', 'input': ['d1', 'size'],
         'attr': {'half_pixel_centers': {'b': True}, 'align_corners': {'b': False}}},
        {'name': 'out', 'op': 'Sigmoid', 'input': ['up']},
    ]
    specs, blobs = [], []
    for name, value in weights.items():
        dtype = 'int32' if value.dtype.kind == 'i' else 'float32'
        specs.append({'name': name, 'shape': list(value.shape), 'dtype': dtype})
        blobs.append(value.astype('<i4' if dtype == 'int32' else '<f4').tobytes())
    model = {'modelTopology': {'node': nodes},
             'weightsManifest': [{'paths': ['shard'], 'weights': specs}]}
    return model, {'shard': b''.join(blobs)}, weights


def test_converter_matches_numpy_on_fused_convolutions_and_resize():
    import cv2
    rng = np.random.default_rng(7)
    model_json, shards, w = fused_graph(rng)
    graph = parse_tfjs_graph(json.dumps(model_json), shards.__getitem__)
    model = tfjs_to_onnx(graph, outputs=['out'], output_names=['y'])
    assert not any(n.op_type in ('Shape', 'Slice') for n in model.graph.node)
    x = rng.integers(0, 256, size=(2, 9, 12, 3)).astype(np.float64)
    out = session(model).run(['y'], {'image': x.astype(np.float32)})[0]
    c0 = np.clip(np_conv((x - w['mean']) * 0.5, w['w0'], 1) + w['b0'], 0, 6)
    d1 = np.maximum(np_conv(c0, w['dw'], 1, depthwise=True) + w['b1'], 0)
    # OpenCV's bilinear resize uses half-pixel centres, as TF's half_pixel_centers=True does.
    up = np.stack([cv2.resize(img.astype(np.float32), (24, 18), interpolation=cv2.INTER_LINEAR)
                   for img in d1])
    expected = (1.0 / (1.0 + np.exp(-up))).transpose(0, 3, 1, 2)
    assert out.shape == (2, 4, 18, 24)
    np.testing.assert_allclose(out, expected, rtol=1e-4, atol=1e-4)
