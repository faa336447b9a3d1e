# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""TF.js graph model -> ONNX graph, for convolutional networks such as OpenPose or MoveNet.

Supported ops: Placeholder (one NHWC input, float32 in ONNX whatever its TF type), Const
(weights), Conv2D, DepthwiseConv2dNative, their grappler-fused forms _FusedConv2D and
FusedDepthwiseConv2dNative (BiasAdd, optionally followed by Relu or Relu6), BiasAdd, Relu,
Relu6, Sigmoid, Identity, Cast to float, MaxPool, AvgPool, ConcatV2, ResizeBilinear (to a
constant size or to a constant multiple of its input's size), and the element-wise Add/AddV2,
Sub, Mul, RealDiv of two tensors or of a tensor and a constant. Anything else raises
`UnsupportedGraph` naming the node.

Only what the requested outputs need is translated: a graph whose post-processing uses other
ops (MoveNet's TopK, GatherNd, ...) converts up to the tensors before it, and the caller
decodes those (vision.movenet).

The ONNX graph keeps the TF graph's NHWC input (one Transpose at the start) and computes in
NCHW, which is what ONNX convolutions take; the outputs are NCHW. TF's 'SAME' padding puts
the odd pixel of padding at the end, which is ONNX's ``auto_pad = SAME_UPPER``, so the graph
accepts any input size (dynamic N, H, W). A Conv2D / depthwise convolution whose only reader
is a BiasAdd becomes one Conv with a bias.
"""
from typing import Dict, List, Optional, Sequence

import numpy as np
import onnx
from onnx import helper, numpy_helper, TensorProto

from .tfjs_graph import source_node, TfjsGraph, TfjsNode

OPSET = 17
_NHWC_TO_NCHW_AXIS = {0: 0, 1: 2, 2: 3, 3: 1, -1: 1, -2: 3, -3: 2, -4: 0}
_BINARY = {'Add': 'Add', 'AddV2': 'Add', 'Sub': 'Sub', 'Mul': 'Mul', 'RealDiv': 'Div'}


class UnsupportedGraph(ValueError):
    """The graph uses something the converter does not translate."""


def _padding(node: TfjsNode) -> str:
    padding = node.attrs.get('padding', 'VALID')
    if padding == 'SAME':
        return 'SAME_UPPER'
    if padding == 'VALID':
        return 'VALID'
    raise UnsupportedGraph(f'{node.name}: padding {padding!r} is not supported')


def _spatial(node: TfjsNode, key: str, default=(1, 1, 1, 1)) -> List[int]:
    values = node.attrs.get(key, list(default))
    if node.attrs.get('data_format', 'NHWC') != 'NHWC':
        raise UnsupportedGraph(f"{node.name}: data_format {node.attrs['data_format']!r}")
    if len(values) != 4 or values[0] != 1 or values[3] != 1:
        raise UnsupportedGraph(f'{node.name}: {key} {values} is not of the form [1, h, w, 1]')
    return [int(values[1]), int(values[2])]


def _nchw_constant(name: str, value: np.ndarray) -> np.ndarray:
    """Turn an NHWC-broadcasting constant into the NCHW one that broadcasts the same way."""
    value = np.asarray(value, np.float32)
    if value.ndim == 0:
        return value
    if value.ndim == 1:
        return value.reshape(-1, 1, 1)      # last (channel) axis
    if value.ndim == 4:
        return value.transpose(0, 3, 1, 2)
    raise UnsupportedGraph(f'{name}: element-wise constant of shape {value.shape} '
                           '(only scalars, per-channel vectors and rank-4 tensors)')


def _resize_coordinates(node: TfjsNode) -> Dict[str, str]:
    """Map TF's resize flags onto ONNX's coordinate_transformation_mode."""
    if node.attrs.get('align_corners'):
        return {'coordinate_transformation_mode': 'align_corners'}
    if node.attrs.get('half_pixel_centers'):
        return {'coordinate_transformation_mode': 'half_pixel'}
    return {'coordinate_transformation_mode': 'asymmetric'}


def _resize_target(graph: TfjsGraph, by_name: Dict[str, TfjsNode], node: TfjsNode,
                   initializer) -> List[str]:
    """ONNX Resize's scales or sizes input for a ResizeBilinear's size operand.

    Two forms: a constant [h, w], or Keras' UpSampling2D pattern Shape(x)[1:3] * [fy, fx] of
    the resized tensor x itself (constant scales, so any input size works).
    """
    size = by_name[source_node(node.inputs[1])]
    if size.op == 'Const':
        h, w = (int(v) for v in np.asarray(graph.weights[size.name]).reshape(2))
        return ['', initializer(f'{node.name}/sizes', np.array([0, 0, h, w], np.int64))]
    try:
        shape_slice, factor = (by_name[i] for i in size.inputs)
        if shape_slice.op == 'Const':
            shape_slice, factor = factor, shape_slice
        shape = by_name[shape_slice.inputs[0]]
        begin, end, step = (np.asarray(graph.weights[i]).reshape(-1).tolist()
                            for i in shape_slice.inputs[1:])
        scales = np.asarray(graph.weights[factor.name], np.float32).reshape(2)
        matches = (size.op == 'Mul' and shape_slice.op == 'StridedSlice'
                   and shape.op == 'Shape' and shape.inputs[0] == node.inputs[0]
                   and (begin, end, step) == ([1], [3], [1])
                   and not any(shape_slice.attrs.get(f'{m}_mask', 0) for m in
                               ('begin', 'end', 'ellipsis', 'new_axis', 'shrink_axis')))
    except (KeyError, ValueError):
        matches = False
    if not matches:
        raise UnsupportedGraph(f'{node.name}: ResizeBilinear size must be a constant or '
                               'Shape(input)[1:3] * constant')
    return [initializer(f'{node.name}/scales',
                        np.array([1.0, 1.0, scales[0], scales[1]], np.float32))]


def _data_inputs(node: TfjsNode) -> List[str]:
    """Return the inputs whose values the translated node reads.

    A resize's size is read from its graph pattern at conversion time, not computed.
    """
    if node.op == 'ResizeBilinear':
        return node.inputs[:1]
    return node.inputs


def _topological(graph: TfjsGraph, roots: Optional[Sequence[str]] = None) -> List[TfjsNode]:
    """Order the roots (default: all nodes) and what they read, each after its inputs."""
    by_name = {n.name: n for n in graph.nodes}
    order: List[TfjsNode] = []
    state: Dict[str, int] = {}
    for root in (roots if roots is not None else [n.name for n in graph.nodes]):
        stack = [(root, False)]
        while stack:
            name, done = stack.pop()
            if done:
                state[name] = 2
                order.append(by_name[name])
                continue
            if state.get(name):
                continue  # reached again via another path
            if name not in by_name:
                raise UnsupportedGraph(f'input {name!r} names no node of the graph')
            state[name] = 1
            stack.append((name, True))
            for i in reversed(_data_inputs(by_name[name])):
                if source_node(i) != i:
                    raise UnsupportedGraph(f'{name}: reads {i!r}, a later output of a node; '
                                           'only first outputs can be translated')
                if not state.get(i):
                    stack.append((i, False))
    return order


def tfjs_to_onnx(graph: TfjsGraph, outputs: Optional[Sequence[str]] = None,
                 input_name: str = 'image', output_names: Optional[Sequence[str]] = None,
                 metadata: Optional[Dict[str, str]] = None,
                 doc: str = '') -> onnx.ModelProto:
    """Translate the graph into an ONNX model.

    outputs: TF node names to expose (default: the graph's own outputs); output_names: their
    ONNX names (default: the node names). metadata becomes the model's metadata_props.
    """
    outputs = list(outputs or graph.outputs())
    output_names = list(output_names or outputs)
    if len(output_names) != len(outputs):
        raise ValueError('outputs and output_names differ in length')
    readers = graph.consumers()
    by_name = {n.name: n for n in graph.nodes}
    onnx_nodes: List[onnx.NodeProto] = []
    initializers: List[onnx.TensorProto] = []
    tensor: Dict[str, str] = {}  # TF node name -> ONNX tensor name (NCHW)
    inputs: List[onnx.ValueInfoProto] = []
    fused_bias: Dict[str, str] = {}  # conv node -> BiasAdd node whose bias it takes

    def constant(name: str) -> np.ndarray:
        node = by_name[name]
        if node.op != 'Const':
            raise UnsupportedGraph(f'{name}: expected a constant, got op {node.op}')
        return graph.weights[name]

    def initializer(name: str, value: np.ndarray) -> str:
        initializers.append(numpy_helper.from_array(np.ascontiguousarray(value), name))
        return name

    # What the outputs need, in the order a walk from every node in file order gives (the
    # order earlier conversions wrote, so their files stay byte-identical).
    needed = {n.name for n in _topological(graph, [source_node(o) for o in outputs])}
    order = _topological(graph, [n.name for n in graph.nodes if n.name in needed])
    for node in order:
        if node.op in ('Conv2D', 'DepthwiseConv2dNative'):
            users = [u for u in readers[node.name] if u in needed]
            if len(users) == 1 and by_name[users[0]].op == 'BiasAdd' \
                    and node.name not in outputs:
                fused_bias[node.name] = users[0]

    def emit(op_type, node_inputs, name, **attrs):
        onnx_nodes.append(helper.make_node(op_type, node_inputs, [name], name=name, **attrs))
        tensor[name] = name
        return name

    def operand(name: str) -> str:
        """ONNX tensor of an element-wise operand: a computed tensor or a constant (NCHW)."""
        if by_name[name].op != 'Const':
            return tensor[name]
        return initializer(f'{name}/nchw', _nchw_constant(name, constant(name)))

    def convolution(node: TfjsNode, bias: Optional[np.ndarray], out_node: str,
                    bias_name: str):
        kernel = constant(node.inputs[1]).astype(np.float32)
        if node.op in ('Conv2D', '_FusedConv2D'):
            weight = kernel.transpose(3, 2, 0, 1)  # HWIO -> OIHW
            group = 1
        else:
            kh, kw, channels, multiplier = kernel.shape
            weight = kernel.transpose(2, 3, 0, 1).reshape(channels * multiplier, 1, kh, kw)
            group = channels
        conv_inputs = [tensor[node.inputs[0]], initializer(f'{node.name}/W', weight)]
        if bias is not None:
            conv_inputs.append(initializer(f'{bias_name}/B', bias.astype(np.float32)))
        return emit('Conv', conv_inputs, out_node, kernel_shape=list(weight.shape[2:]),
                    strides=_spatial(node, 'strides'), dilations=_spatial(node, 'dilations'),
                    group=group, auto_pad=_padding(node))

    def activation(kind: str, source: str, name: str) -> str:
        if kind == 'Relu6':
            low = initializer(f'{name}/min', np.array(0.0, np.float32))
            high = initializer(f'{name}/max', np.array(6.0, np.float32))
            return emit('Clip', [source, low, high], name)
        return emit(kind, [source], name)

    for node in order:
        op = node.op
        if op == 'Const':
            continue
        if op == 'Placeholder':
            if inputs:
                raise UnsupportedGraph(f'{node.name}: more than one input placeholder')
            shape = node.attrs.get('shape', [-1, -1, -1, 3])
            channels = shape[3] if len(shape) == 4 and shape[3] > 0 else 3
            inputs.append(helper.make_tensor_value_info(
                input_name, TensorProto.FLOAT, ['N', 'H', 'W', channels]))
            emit('Transpose', [input_name], f'{node.name}__nchw', perm=[0, 3, 1, 2])
            tensor[node.name] = f'{node.name}__nchw'
            continue
        data = [tensor[i] for i in _data_inputs(node) if by_name[i].op != 'Const']
        if op in ('Conv2D', 'DepthwiseConv2dNative'):
            out_node = node.name
            bias = None
            if node.name in fused_bias:
                bias_node = by_name[fused_bias[node.name]]
                bias = constant(bias_node.inputs[1])
                out_node = bias_node.name
            convolution(node, bias, out_node, out_node)
            tensor[node.name] = out_node
        elif op in ('_FusedConv2D', 'FusedDepthwiseConv2dNative'):
            fused = list(node.attrs.get('fused_ops', []))
            if not fused or fused[0] != 'BiasAdd' or len(node.inputs) != 3 or len(fused) > 2 \
                    or (len(fused) == 2 and fused[1] not in ('Relu', 'Relu6')):
                raise UnsupportedGraph(f'{node.name}: {op} with fused ops {fused} is not '
                                       'supported (only BiasAdd [+ Relu / Relu6])')
            bias = constant(node.inputs[2])
            if len(fused) == 1:
                convolution(node, bias, node.name, node.name)
            else:
                convolution(node, bias, f'{node.name}/conv', node.name)
                activation(fused[1], f'{node.name}/conv', node.name)
        elif op == 'BiasAdd':
            if node.inputs[0] in fused_bias and fused_bias[node.inputs[0]] == node.name:
                continue  # already folded into its convolution
            bias = constant(node.inputs[1]).astype(np.float32).reshape(1, -1, 1, 1)
            emit('Add', [tensor[node.inputs[0]], initializer(f'{node.name}/B', bias)],
                 node.name)
        elif op in ('Relu', 'Relu6', 'Sigmoid'):
            activation(op, data[0], node.name)
        elif op == 'Identity':
            emit('Identity', data[:1], node.name)
        elif op == 'Cast':
            if node.attrs.get('DstT') != 'DT_FLOAT':
                raise UnsupportedGraph(f"{node.name}: Cast to {node.attrs.get('DstT')}")
            emit('Cast', data[:1], node.name, to=TensorProto.FLOAT)
        elif op in ('MaxPool', 'AvgPool'):
            onnx_op = 'MaxPool' if op == 'MaxPool' else 'AveragePool'
            extra = {} if op == 'MaxPool' else {'count_include_pad': 0}
            emit(onnx_op, data[:1], node.name, kernel_shape=_spatial(node, 'ksize'),
                 strides=_spatial(node, 'strides'), auto_pad=_padding(node), **extra)
        elif op == 'ConcatV2':
            axis = int(np.asarray(constant(node.inputs[-1])).reshape(()))
            if axis not in _NHWC_TO_NCHW_AXIS:
                raise UnsupportedGraph(f'{node.name}: concat axis {axis}')
            emit('Concat', [tensor[i] for i in node.inputs[:-1]], node.name,
                 axis=_NHWC_TO_NCHW_AXIS[axis])
        elif op in _BINARY and len(node.inputs) == 2 and data:
            emit(_BINARY[op], [operand(i) for i in node.inputs], node.name)
        elif op == 'ResizeBilinear':
            emit('Resize', [data[0], '', *_resize_target(graph, by_name, node, initializer)],
                 node.name, mode='linear', **_resize_coordinates(node))
        else:
            raise UnsupportedGraph(f'{node.name}: op {op} is not supported by the converter')
    if not inputs:
        raise UnsupportedGraph('the graph has no Placeholder input')
    graph_outputs = []
    for source, name in zip(outputs, output_names):
        if source not in tensor:
            raise UnsupportedGraph(f'output {source!r} is not computed by the graph')
        onnx_nodes.append(helper.make_node('Identity', [tensor[source]], [name],
                                           name=f'{name}__output'))
        graph_outputs.append(helper.make_tensor_value_info(
            name, TensorProto.FLOAT, ['N', None, None, None]))
    onnx_graph = helper.make_graph(onnx_nodes, 'tfjs_graph', inputs, graph_outputs,
                                   initializer=initializers, doc_string=doc)
    model = helper.make_model(onnx_graph, opset_imports=[helper.make_opsetid('', OPSET)],
                              producer_name='mvbayes_ros.vision.onnx_export')
    model.ir_version = 8  # readable by onnxruntime >= 1.10
    for key, value in (metadata or {}).items():
        entry = model.metadata_props.add()
        entry.key, entry.value = str(key), str(value)
    onnx.checker.check_model(model)
    return model
