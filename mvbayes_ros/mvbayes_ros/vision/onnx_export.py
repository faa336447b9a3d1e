# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""TF.js graph model -> ONNX graph, for convolutional networks such as OpenPose.

Supported ops: Placeholder (one NHWC float input), Const (weights), Conv2D,
DepthwiseConv2dNative, BiasAdd, Relu, Relu6, Identity, MaxPool, AvgPool, ConcatV2, Add/AddV2
of two tensors. Anything else raises `UnsupportedGraph` naming the node.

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

from .tfjs_graph import TfjsGraph, TfjsNode

OPSET = 17
_NHWC_TO_NCHW_AXIS = {0: 0, 1: 2, 2: 3, 3: 1, -1: 1, -2: 3, -3: 2, -4: 0}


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


def _topological(graph: TfjsGraph) -> List[TfjsNode]:
    """Nodes ordered so that every node comes after its inputs."""
    by_name = {n.name: n for n in graph.nodes}
    order: List[TfjsNode] = []
    state: Dict[str, int] = {}
    for root in graph.nodes:
        stack = [(root.name, False)]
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
            stack.extend((i, False) for i in reversed(by_name[name].inputs)
                         if not state.get(i))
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

    for node in graph.nodes:
        if node.op in ('Conv2D', 'DepthwiseConv2dNative'):
            users = readers[node.name]
            if len(users) == 1 and by_name[users[0]].op == 'BiasAdd' \
                    and node.name not in outputs:
                fused_bias[node.name] = users[0]

    for node in _topological(graph):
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
            out = f'{node.name}__nchw'
            onnx_nodes.append(helper.make_node('Transpose', [input_name], [out],
                                               perm=[0, 3, 1, 2], name=out))
            tensor[node.name] = out
            continue
        data = [tensor[i] for i in node.inputs if by_name[i].op != 'Const']
        if op in ('Conv2D', 'DepthwiseConv2dNative'):
            kernel = constant(node.inputs[1]).astype(np.float32)
            strides = _spatial(node, 'strides')
            dilations = _spatial(node, 'dilations')
            if op == 'Conv2D':
                weight = kernel.transpose(3, 2, 0, 1)  # HWIO -> OIHW
                group = 1
            else:
                kh, kw, channels, multiplier = kernel.shape
                weight = kernel.transpose(2, 3, 0, 1).reshape(channels * multiplier, 1, kh, kw)
                group = channels
            conv_inputs = [tensor[node.inputs[0]], initializer(f'{node.name}/W', weight)]
            out_node = node.name
            if node.name in fused_bias:
                bias_node = by_name[fused_bias[node.name]]
                bias = constant(bias_node.inputs[1]).astype(np.float32)
                conv_inputs.append(initializer(f'{bias_node.name}/B', bias))
                out_node = bias_node.name
            onnx_nodes.append(helper.make_node(
                'Conv', conv_inputs, [out_node], name=out_node,
                kernel_shape=list(weight.shape[2:]), strides=strides, dilations=dilations,
                group=group, auto_pad=_padding(node)))
            tensor[out_node] = out_node
            tensor[node.name] = out_node
        elif op == 'BiasAdd':
            if node.inputs[0] in fused_bias and fused_bias[node.inputs[0]] == node.name:
                continue  # already folded into its convolution
            bias = constant(node.inputs[1]).astype(np.float32).reshape(1, -1, 1, 1)
            onnx_nodes.append(helper.make_node(
                'Add', [tensor[node.inputs[0]], initializer(f'{node.name}/B', bias)],
                [node.name], name=node.name))
            tensor[node.name] = node.name
        elif op in ('Relu', 'Identity'):
            onnx_nodes.append(helper.make_node(op, data[:1], [node.name], name=node.name))
            tensor[node.name] = node.name
        elif op == 'Relu6':
            low = initializer(f'{node.name}/min', np.array(0.0, np.float32))
            high = initializer(f'{node.name}/max', np.array(6.0, np.float32))
            onnx_nodes.append(helper.make_node('Clip', [data[0], low, high], [node.name],
                                               name=node.name))
            tensor[node.name] = node.name
        elif op in ('MaxPool', 'AvgPool'):
            onnx_op = 'MaxPool' if op == 'MaxPool' else 'AveragePool'
            extra = {} if op == 'MaxPool' else {'count_include_pad': 0}
            onnx_nodes.append(helper.make_node(
                onnx_op, data[:1], [node.name], name=node.name,
                kernel_shape=_spatial(node, 'ksize'), strides=_spatial(node, 'strides'),
                auto_pad=_padding(node), **extra))
            tensor[node.name] = node.name
        elif op == 'ConcatV2':
            axis = int(np.asarray(constant(node.inputs[-1])).reshape(()))
            if axis not in _NHWC_TO_NCHW_AXIS:
                raise UnsupportedGraph(f'{node.name}: concat axis {axis}')
            parts = [tensor[i] for i in node.inputs[:-1]]
            onnx_nodes.append(helper.make_node('Concat', parts, [node.name], name=node.name,
                                               axis=_NHWC_TO_NCHW_AXIS[axis]))
            tensor[node.name] = node.name
        elif op in ('Add', 'AddV2') and len(data) == 2:
            onnx_nodes.append(helper.make_node('Add', data, [node.name], name=node.name))
            tensor[node.name] = node.name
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
