# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Make movenet_reference.npz: MoveNet MultiPose's own outputs, run by TensorFlow.js.

Not used at run time; kept to show (and redo) how the fixture of test_vision_movenet.py was
made. Needs Node.js and, in a scratch directory TFJS_DIR,
``npm install @tensorflow/tfjs-core@4.22.0 @tensorflow/tfjs-converter@4.22.0
@tensorflow/tfjs-backend-cpu@4.22.0``; the graph is the one vision.movenet_store extracts.

    python movenet_reference.py --tfjs TFJS_DIR [--graph .../movenet-multipose.json]

Inputs (stored as uint8, fed as int32 as the graph's signature says):
- ``random``: uniform noise, 1 x 32 x 64 x 3; stored with every head (the tensors the ONNX
  conversion outputs) and the graph's final output (1, 6, 56);
- ``photo``: matplotlib's grace_hopper.jpg (public domain) scaled to 137 x 160, its middle 128
  columns, RGB; final output;
- ``pair``: two copies of the photo (one mirrored) side by side at 110 x 128 in a 128 x 224
  canvas; final output (two people).
"""
import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile

import cv2
import matplotlib
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[2]))
from mvbayes_ros.vision.model_store import model_dir  # noqa: E402, I100
from mvbayes_ros.vision.movenet import HEAD_NODES  # noqa: E402
from mvbayes_ros.vision.movenet_store import GRAPH_MEMBER, SOURCE_DIR  # noqa: E402

PHOTO = Path(matplotlib.get_data_path()) / 'sample_data' / 'grace_hopper.jpg'


def inputs():
    """Return the three stored inputs, (1, H, W, 3) uint8 RGB."""
    photo = cv2.imread(str(PHOTO))[:, :, ::-1]
    single = cv2.resize(photo, (137, 160), interpolation=cv2.INTER_AREA)[:, 4:132]
    small = cv2.resize(photo, (110, 128), interpolation=cv2.INTER_AREA)
    pair = np.zeros((128, 224, 3), np.uint8)
    pair[:, :110] = small
    pair[:, 112:222] = small[:, ::-1]
    rng = np.random.default_rng(18)
    return {'random': rng.integers(0, 256, (1, 32, 64, 3), dtype=np.uint8),
            'photo': single[None], 'pair': pair[None]}


def run_tfjs(tfjs_dir: Path, graph: Path, image: np.ndarray, nodes):
    """Run the TF.js graph: the outputs of nodes (float32, TF layout)."""
    with tempfile.TemporaryDirectory() as scratch:
        source = Path(scratch) / 'in.bin'
        image.astype('<i4').tofile(source)
        prefix = str(Path(scratch) / 'out')
        result = subprocess.run(
            ['node', str(HERE / 'movenet_reference.js'), str(graph), str(source), prefix,
             *map(str, image.shape[:3]), *nodes], capture_output=True, text=True,
            env=dict(os.environ, NODE_PATH=str(tfjs_dir / 'node_modules')), check=True)
        shapes = json.loads(result.stdout.strip().splitlines()[-1])
        return [np.fromfile(f'{prefix}{k}.bin', '<f4').reshape(shape)
                for k, shape in enumerate(shapes)]


def main(argv=None) -> int:
    """Write movenet_reference.npz next to this script."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--tfjs', type=Path, required=True)
    parser.add_argument('--graph', type=Path,
                        default=model_dir() / SOURCE_DIR / Path(GRAPH_MEMBER).name)
    parser.add_argument('--output', type=Path, default=HERE / 'movenet_reference.npz')
    args = parser.parse_args(argv)
    arrays = {}
    for name, image in inputs().items():
        nodes = list(HEAD_NODES.values()) if name == 'random' else []
        outputs = run_tfjs(args.tfjs, args.graph, image, nodes + ['Identity'])
        arrays[f'{name}_input'] = image
        arrays[f'{name}_output'] = outputs[-1]
        for head, value in zip(HEAD_NODES, outputs[:-1]):
            arrays[f'{name}_{head}'] = value
    np.savez_compressed(args.output, **arrays)
    print(f'{args.output}: ' + ', '.join(f'{k} {v.shape}' for k, v in arrays.items()))
    return 0


if __name__ == '__main__':
    sys.exit(main())
