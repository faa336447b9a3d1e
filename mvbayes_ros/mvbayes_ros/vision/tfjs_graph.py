# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Reader of TensorFlow.js graph models (``model.json`` plus binary weight shards).

A graph model is a TensorFlow GraphDef written as JSON (``modelTopology.node``) and a weights
manifest that lays the constants out one after another in the concatenated shards of each
group. This module turns both into plain Python and numpy: a list of `TfjsNode` (op, inputs,
decoded attributes) and a dict of constant arrays. It reads a model directory or the npm
archive (``.tgz``) that ships one, without extracting it.
"""
import base64
from dataclasses import dataclass, field
import json
from pathlib import Path
import posixpath
import tarfile
from typing import Callable, Dict, List, Optional, Union

import numpy as np

_DTYPES = {
    'float32': np.float32, 'int32': np.int32, 'bool': np.bool_, 'float16': np.float16,
    'uint8': np.uint8, 'int8': np.int8, 'uint16': np.uint16, 'int16': np.int16,
}


@dataclass
class TfjsNode:
    """One GraphDef node: op name, data inputs (tensor names, no ':0'), decoded attributes."""

    name: str
    op: str
    inputs: List[str]
    attrs: Dict[str, object] = field(default_factory=dict)


@dataclass
class TfjsGraph:
    """A TF.js graph model: nodes in file order and the constants by node name."""

    nodes: List[TfjsNode]
    weights: Dict[str, np.ndarray]

    def node(self, name: str) -> TfjsNode:
        """Return the node called name (KeyError naming it when absent)."""
        for candidate in self.nodes:
            if candidate.name == name:
                return candidate
        raise KeyError(f'graph has no node {name!r}')

    def consumers(self) -> Dict[str, List[str]]:
        """Map every node name to the names of the nodes that read it."""
        readers: Dict[str, List[str]] = {n.name: [] for n in self.nodes}
        for n in self.nodes:
            for source in n.inputs:
                readers.setdefault(source_node(source), []).append(n.name)
        return readers

    def outputs(self) -> List[str]:
        """Names of the non-constant nodes nobody reads (the graph's outputs)."""
        readers = self.consumers()
        return [n.name for n in self.nodes if n.op != 'Const' and not readers[n.name]]


def _decode_attr(value: dict):
    """Decode one AttrValue of the JSON GraphDef into a Python value."""
    if 's' in value:
        return base64.b64decode(value['s']).decode('utf-8', 'replace')
    if 'i' in value:
        return int(value['i'])
    if 'f' in value:
        return float(value['f'])
    if 'b' in value:
        return bool(value['b'])
    if 'type' in value:
        return value['type']
    if 'list' in value:
        items = value['list']
        if 'i' in items:
            return [int(v) for v in items['i']]
        if 'f' in items:
            return [float(v) for v in items['f']]
        if 's' in items:
            return [base64.b64decode(v).decode('utf-8', 'replace') for v in items['s']]
        return []
    if 'shape' in value:
        return [int(d.get('size', -1)) for d in value['shape'].get('dim', [])]
    if 'tensor' in value:
        return value['tensor']
    return value


def _clean_input(name: str) -> Optional[str]:
    """Tensor reference -> 'node' (first output) or 'node:k' (k > 0); '^name' gives None.

    Control dependencies are dropped. Later outputs (e.g. TopKV2's indices) keep their index,
    so a graph with such nodes loads; the converter translates only what the requested
    outputs need (see `source_node`).
    """
    if name.startswith('^'):
        return None
    base, _, index = name.rpartition(':')
    if base and index.isdigit():
        return base if index == '0' else name
    return name


def source_node(reference: str) -> str:
    """Node name of an input reference ('node' or 'node:k')."""
    base, _, index = reference.rpartition(':')
    return base if base and index.isdigit() else reference


def _decode_weights(manifest: List[dict], read: Callable[[str], bytes]) -> Dict[str, np.ndarray]:
    """Cut each group's concatenated shards into its constants (dequantising if needed)."""
    weights: Dict[str, np.ndarray] = {}
    for group in manifest:
        buffer = b''.join(read(path) for path in group['paths'])
        offset = 0
        for spec in group['weights']:
            shape = [int(s) for s in spec['shape']]
            count = int(np.prod(shape)) if shape else 1
            quant = spec.get('quantization')
            stored = quant['dtype'] if quant else spec['dtype']
            if stored not in _DTYPES:
                raise ValueError(f"weight {spec['name']!r}: unsupported dtype {stored!r}")
            dtype = np.dtype(_DTYPES[stored]).newbyteorder('<')
            size = count * dtype.itemsize
            if offset + size > len(buffer):
                raise ValueError(f"weight {spec['name']!r} runs past the end of its shards "
                                 f'({offset + size} > {len(buffer)} bytes)')
            values = np.frombuffer(buffer, dtype=dtype, count=count, offset=offset)
            offset += size
            if quant and 'scale' in quant:
                values = values.astype(np.float32) * np.float32(quant['scale']) \
                    + np.float32(quant.get('min', 0.0))
            elif quant:
                values = values.astype(np.float32)
            else:
                values = values.astype(_DTYPES[spec['dtype']])
            weights[spec['name']] = values.reshape(shape)
        if offset != len(buffer):
            raise ValueError(f'weight group {group["paths"]}: {len(buffer) - offset} bytes '
                             'left over; manifest and shards disagree')
    return weights


def parse_tfjs_graph(model_json: Union[str, bytes, dict],
                     read: Callable[[str], bytes]) -> TfjsGraph:
    """Build a TfjsGraph from the model.json content and a reader of shard paths."""
    model = json.loads(model_json) if isinstance(model_json, (str, bytes)) else model_json
    topology = model.get('modelTopology')
    if not isinstance(topology, dict) or 'node' not in topology:
        raise ValueError('model.json is not a TF.js graph model (no modelTopology.node)')
    nodes = []
    for raw in topology['node']:
        inputs = [c for c in (_clean_input(i) for i in raw.get('input', [])) if c is not None]
        attrs = {k: _decode_attr(v) for k, v in raw.get('attr', {}).items()}
        nodes.append(TfjsNode(raw['name'], raw['op'], inputs, attrs))
    weights = _decode_weights(model.get('weightsManifest', []), read)
    missing = [n.name for n in nodes if n.op == 'Const' and n.name not in weights]
    if missing:
        raise ValueError(f'constants without weights in the manifest: {missing[:5]}')
    return TfjsGraph(nodes, weights)


def load_tfjs_graph(source: Union[str, Path], member: str = 'package/model/model.json'
                    ) -> TfjsGraph:
    """Load a graph model from its model.json, its directory, or an npm archive (.tgz).

    For an archive, ``member`` is the path of model.json inside it; shards are read from the
    same directory of the archive.
    """
    source = Path(source)
    if source.is_dir():
        source = source / 'model.json'
    if source.suffix in ('.tgz', '.gz') or tarfile.is_tarfile(source):
        with tarfile.open(source, 'r:gz') as archive:
            names = set(archive.getnames())
            if member not in names:
                raise ValueError(f'{source} has no {member}')
            base = posixpath.dirname(member)

            def read_member(path):
                name = posixpath.join(base, path)
                if name not in names:
                    raise ValueError(f'{source}: weight shard {name} missing')
                return archive.extractfile(name).read()

            return parse_tfjs_graph(archive.extractfile(member).read(), read_member)
    directory = source.parent
    return parse_tfjs_graph(source.read_text(), lambda p: (directory / p).read_bytes())
