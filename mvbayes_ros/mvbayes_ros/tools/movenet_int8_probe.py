# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""What int8 MoveNet would buy on this CPU: onnxruntime's static quantisation against float.

The converted float model (vision.movenet_store) is quantised by onnxruntime.quantization
(static, per-channel weights, MinMax calibration on billboard-scene frames that the
comparison does not use) in one of three forms (``--forms``):

- ``qdq_reduced``: QDQ with 7-bit weights (reduce_range). On AVX2 without VNNI onnxruntime
  multiplies u8 x s8 with VPMADDUBSW, whose 16-bit sums saturate with full-range weights:
  that (not the calibration) is what lost every person in the first int8 attempt.
- ``qoperator_reduced``: the same as QLinearConv operators.
- ``qdq_u8u8``: unsigned weights (no saturation, a slower kernel).

Printed per form: CPU ms of one onnxruntime call on a 5-camera batch at 1 thread, float and
int8 interleaved (medians), and on the held-out frames the people found (person score >= 0.2)
and the distance of every keypoint both score >= 0.2 on, in image pixels, to the float
model's (people matched by nose).

    python -m mvbayes_ros.tools.movenet_int8_probe [--input-size 192] [--forms ...]
"""
import argparse
import json
import os
from pathlib import Path
import statistics
import tempfile
import time

import numpy as np

from ..data.billboard_scene import make_billboard_scene
from ..vision.movenet import decode, HEAD_NAMES, people_in_image
from ..vision.movenet_network import MoveNetNetwork
from ..vision.movenet_store import ensure_movenet_model

FORMS = ('qdq_reduced', 'qoperator_reduced', 'qdq_u8u8')
CALIBRATION_FRAMES = range(0, 30, 3)
TEST_FRAMES = (1, 8, 17, 26)


def quantise(source: Path, target: Path, form: str, calibration, input_name: str):
    """Write the int8 model of `form` (see the module docstring)."""
    from onnxruntime.quantization import (CalibrationDataReader, CalibrationMethod,
                                          QuantFormat, quantize_static, QuantType)
    from onnxruntime.quantization.shape_inference import quant_pre_process

    class Reader(CalibrationDataReader):
        def __init__(self):
            self.items = iter([{input_name: batch[k:k + 1]} for batch in calibration
                               for k in range(len(batch))])

        def get_next(self):
            return next(self.items, None)

    prepared = target.with_suffix('.pre.onnx')
    quant_pre_process(str(source), str(prepared), skip_symbolic_shape=True)
    quantize_static(str(prepared), str(target), Reader(),
                    quant_format=QuantFormat.QOperator if form == 'qoperator_reduced'
                    else QuantFormat.QDQ,
                    per_channel=True, reduce_range=form != 'qdq_u8u8',
                    activation_type=QuantType.QUInt8,
                    weight_type=QuantType.QUInt8 if form == 'qdq_u8u8' else QuantType.QInt8,
                    calibrate_method=CalibrationMethod.MinMax)


def keypoint_distances(reference, other):
    """Distances (px) of the keypoints both score >= 0.2 on, people matched by nose."""
    out = []
    for person in reference.keypoints:
        if not len(other.keypoints):
            continue
        match = other.keypoints[np.argmin(np.abs(other.keypoints[:, 0, :2]
                                                 - person[0, :2]).sum(axis=1))]
        both = (person[:, 2] >= 0.2) & (match[:, 2] >= 0.2)
        out += np.hypot(*(person[both, :2] - match[both, :2]).T).tolist()
    return out


def compare(float_net: MoveNetNetwork, int8_path: Path, batches, scales, canvas,
            repeats: int) -> dict:
    """CPU ms per batch (interleaved) and the keypoints of int8 against float."""
    from ..vision.onnx_session import open_session
    int8 = open_session(int8_path, 'cpu', 1, 'int8 MoveNet')
    name = float_net.input_name
    cpu = {'float': [], 'int8': []}
    people, distances = {'float': 0, 'int8': 0}, []
    for rep in range(repeats):
        for batch, scale in zip(batches, scales):
            heads = {}
            for key, session in (('float', float_net.session), ('int8', int8)):
                start = time.process_time()
                heads[key] = session.run(list(HEAD_NAMES), {name: batch})
                cpu[key].append(1e3 * (time.process_time() - start))
            if rep:
                continue
            found = {key: [people_in_image(out, canvas, s, 0.2) for out, s in
                           zip(decode(h, float_net.spec), scale)] for key, h in heads.items()}
            for key in people:
                people[key] += sum(len(p.scores) for p in found[key])
            for ref, other in zip(found['float'], found['int8']):
                distances += keypoint_distances(ref, other)
    return {'float_cpu_ms': round(statistics.median(cpu['float']), 1),
            'int8_cpu_ms': round(statistics.median(cpu['int8']), 1),
            'people_float': people['float'], 'people_int8': people['int8'],
            'keypoint_median_px': round(float(np.median(distances)), 2) if distances else None,
            'keypoint_p95_px': round(float(np.percentile(distances, 95)), 2)
            if distances else None}


def main(argv=None) -> int:
    """Quantise, compare, print (and write --json)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--input-size', type=int, default=192)
    parser.add_argument('--forms', nargs='+', choices=FORMS, default=list(FORMS))
    parser.add_argument('--repeats', type=int, default=4)
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args(argv)
    source = ensure_movenet_model()
    net = MoveNetNetwork(source, input_size=args.input_size, num_threads=1)
    scene = make_billboard_scene(num_cameras=5, image_size=(1032, 776), num_frames=30)
    calibration = [net.prepare(scene.images(k))[0] for k in CALIBRATION_FRAMES]
    prepared = [net.prepare(scene.images(k)) for k in TEST_FRAMES]
    batches = [p[0] for p in prepared]
    scales = [p[1] for p in prepared]
    canvas = prepared[0][2]
    print(f'load average {os.getloadavg()[0]:.1f}; input {canvas[0]}x{canvas[1]}, 5 cameras '
          f'1032x776, {len(TEST_FRAMES)} held-out frames')
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for form in args.forms:
            target = Path(scratch) / f'{form}.onnx'
            quantise(source, target, form, calibration, net.input_name)
            row = dict(form=form, **compare(net, target, batches, scales, canvas,
                                            args.repeats))
            rows.append(row)
            print(f"  {form:18s}: CPU ms per 5-camera call float {row['float_cpu_ms']}, int8 "
                  f"{row['int8_cpu_ms']}; people float {row['people_float']}, int8 "
                  f"{row['people_int8']}; keypoints vs float median {row['keypoint_median_px']}"
                  f" px, p95 {row['keypoint_p95_px']} px (image pixels)")
    if args.json:
        args.json.write_text(json.dumps({'input': canvas, 'rows': rows,
                                         'load_average': os.getloadavg()[0]}, indent=1))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
