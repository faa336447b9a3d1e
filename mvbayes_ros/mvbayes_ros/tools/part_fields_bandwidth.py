# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""part_fields_bandwidth: bytes on the wire and accuracy cost of the part-field encodings.

    part_fields_bandwidth [--last-frame 450] [--runs 1] [--seed 0] [--output out/bandwidth.json]
                          [--encodings float32,uint8,uint8/2,uint8/4] [--no-accuracy]
                          [--param name:=value]

For every encoding of the part_fields node (ros.part_fields_node.encode_fields: ``float32``,
``uint8``, and ``<encoding>/<k>`` for the fields at k x the stride), the Shelf part fields
(rendered from the bundled OpenPose detections at stride 8, 1032 x 776 images, as the bag and
shelf_benchmark use them before quantisation) of frames 300..last are encoded into real
mvbayes_msgs/PartFields messages, serialised with rclpy (CDR: the bytes DDS carries per
camera-frame), decoded again with the tracker's own conversions.part_fields_from_msg, and
tracked with the in-process core tracker (shelf_benchmark.run_in_process, same seeds for every
encoding) and scored with the Shelf PCP protocol. Printed per encoding: bytes per camera-frame,
MB/s and Mbit/s at 25 Hz for 5 and 8 cameras, what zlib level 1 would make of the payload (not
an encoding the message offers: a reference for a future one), and the PCP (A1, A3, aAvg,
gAvg) and its difference to float32.

With the default network converted by scripts/setup.sh present, it also prints the field size
that network gives a 1032 x 776 image (its input width rescales the image, so its fields are
coarser than the stride-8 renders) and that size's bytes per encoding.
"""
import argparse
import json
from pathlib import Path
import sys
import time
import zlib

import numpy as np

from .cli_params import add_param_argument, parse_params

FRAME_RATE = 25.0
CAMERA_COUNTS = (5, 8)
DEFAULT_ENCODINGS = 'float32,uint8,uint8/2,uint8/4'


def parse_encodings(text: str):
    """'float32,uint8/2' -> [('float32', 1), ('uint8', 2)]."""
    from ..ros.part_fields_node import ENCODINGS
    result = []
    for item in text.split(','):
        name, _, factor = item.strip().partition('/')
        if name not in ENCODINGS:
            raise ValueError(f'unknown encoding {name!r} (one of {sorted(ENCODINGS)})')
        factor = int(factor or 1)
        if not 1 <= factor <= 8:
            raise ValueError(f'downsample factor must lie in 1..8, got {factor}')
        result.append((name, factor))
    return result


def label(encoding) -> str:
    """('uint8', 2) -> 'uint8/2'."""
    name, factor = encoding
    return name if factor == 1 else f'{name}/{factor}'


def wire_sizes(fields, image_size, encoding):
    """Return (CDR bytes of the message, zlib-1 bytes of its payload, decoded PartFields)."""
    from rclpy.serialization import serialize_message
    from ..ros.conversions import part_fields_from_msg
    from ..ros.part_fields_node import encode_fields
    msg = encode_fields(fields, image_size, None, *encoding)
    wire = len(serialize_message(msg))
    payload = bytes(msg.confidence) + bytes(msg.pafs)
    compressed = wire - len(payload) + len(zlib.compress(payload, 1))
    return wire, compressed, part_fields_from_msg(msg)


def encode_dataset(dataset, encodings, last: int, log=print):
    """Per encoding: (frame inputs for run_in_process, [CDR bytes], [zlib bytes])."""
    from ..core.fields import FrameFields
    from ..data import bags
    from ..data.body25 import to_part_fields
    from .shelf_benchmark import FIRST_SCORED
    inputs = {e: [] for e in encodings}
    wire = {e: [] for e in encodings}
    packed = {e: [] for e in encodings}
    began = time.perf_counter()
    for index, frame in enumerate(dataset.frames):
        if not FIRST_SCORED <= frame <= last:
            continue
        raw = [to_part_fields(dets, (cam.width, cam.height))
               for dets, cam in zip(dataset.frame_detections(index), dataset.rig.cameras)]
        stamp = bags.frame_stamp_ns(frame, FRAME_RATE) / 1e9
        for encoding in encodings:
            decoded = []
            for fields, cam in zip(raw, dataset.rig.cameras):
                size, compressed, back = wire_sizes(fields, (cam.width, cam.height), encoding)
                wire[encoding].append(size)
                packed[encoding].append(compressed)
                decoded.append(back)
            inputs[encoding].append((frame, stamp, FrameFields.stack(decoded, stamp=stamp)))
    log(f'encoded {len(inputs[encodings[0]])} frames x {len(dataset.rig.cameras)} cameras in '
        f'{len(encodings)} encodings ({time.perf_counter() - began:.1f} s)')
    return inputs, wire, packed


def network_field_sizes(image_size, encodings):
    """Field size and CDR bytes per encoding for the default network's output, or None."""
    try:
        from ..vision.model_store import default_model_path
        from ..vision.part_network import PartNetwork
        path = default_model_path()
        if not path.is_file():
            return None
        network = PartNetwork(path, num_threads=1)
    except (ImportError, OSError, ValueError):
        return None
    width, height = image_size
    image = np.zeros((height, width, 3), np.uint8)
    fields = network.fields([image])[0]
    sizes = {label(e): wire_sizes(fields, image_size, e)[0] for e in encodings}
    return {'model': path.name, 'input_width': network.spec.input_width,
            'stride_px': float(fields.stride), 'cells': list(fields.conf.shape[1:]),
            'bytes': sizes}


def bandwidth_rows(wire, packed):
    """Per encoding label: bytes per camera-frame and the 25 Hz rates."""
    rows = {}
    for encoding, sizes in wire.items():
        per_frame = float(np.mean(sizes))
        row = {'bytes_per_camera_frame': per_frame,
               'zlib1_bytes_per_camera_frame': float(np.mean(packed[encoding]))}
        for cameras in CAMERA_COUNTS:
            rate = per_frame * FRAME_RATE * cameras
            row[f'MB_per_s_{cameras}_cameras'] = rate / 1e6
            row[f'Mbit_per_s_{cameras}_cameras'] = rate * 8 / 1e6
        rows[label(encoding)] = row
    return rows


def format_table(rows, accuracy) -> str:
    """Format the printed table: bandwidth and PCP per encoding."""
    head = (f'{"encoding":10s} {"B/camera-frame":>15s} {"5 cams MB/s":>12s} {"Mbit/s":>8s} '
            f'{"8 cams MB/s":>12s} {"Mbit/s":>8s} {"zlib-1 B":>10s}')
    if accuracy:
        head += f' {"A1":>6s} {"A3":>6s} {"aAvg":>6s} {"gAvg":>6s} {"d aAvg":>7s}'
    lines = [head]
    reference = accuracy.get('float32', {}).get('aavg') if accuracy else None
    for name, row in rows.items():
        line = (f'{name:10s} {row["bytes_per_camera_frame"]:15,.0f} '
                f'{row["MB_per_s_5_cameras"]:12.2f} {row["Mbit_per_s_5_cameras"]:8.1f} '
                f'{row["MB_per_s_8_cameras"]:12.2f} {row["Mbit_per_s_8_cameras"]:8.1f} '
                f'{row["zlib1_bytes_per_camera_frame"]:10,.0f}')
        if accuracy and name in accuracy:
            acc = accuracy[name]
            delta = acc['aavg'] - reference if reference is not None else float('nan')
            line += (f' {acc["A1"]:6.2f} {acc["A3"]:6.2f} {acc["aavg"]:6.2f} '
                     f'{acc["gavg"]:6.2f} {delta:+7.2f}')
        lines.append(line)
    return '\n'.join(lines)


def build_parser():
    """Return the command line parser."""
    from .shelf_benchmark import LAST_SCORED
    parser = argparse.ArgumentParser(prog='part_fields_bandwidth', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--encodings', default=DEFAULT_ENCODINGS,
                        help=f'comma-separated, <encoding>[/<downsample>] (default '
                        f'{DEFAULT_ENCODINGS})')
    parser.add_argument('--last-frame', type=int, default=LAST_SCORED,
                        help='last tracked and scored frame (301..450)')
    parser.add_argument('--runs', type=int, default=1, help='seeds per encoding')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--no-accuracy', action='store_true', help='bandwidth only')
    parser.add_argument('--workdir', default='out/part_fields_bandwidth',
                        help='tracks files of the runs')
    parser.add_argument('--output', help='write the results as JSON here')
    add_param_argument(parser)
    return parser


def main(argv=None) -> int:
    """Entry point."""
    from .shelf_benchmark import FIRST_SCORED, LAST_SCORED, run_in_process
    args = build_parser().parse_args(argv)
    try:
        encodings = parse_encodings(args.encodings)
        if not FIRST_SCORED < args.last_frame <= LAST_SCORED:
            raise ValueError(f'--last-frame must lie in {FIRST_SCORED + 1}..{LAST_SCORED}')
        if args.runs < 1:
            raise ValueError('--runs must be >= 1')
        params = parse_params(args.param)
        from .benchmark_datasets import shelf_dataset
        args.benchmark = shelf_dataset(args.last_frame)  # what run_in_process scores against
        dataset = args.benchmark.source.dataset
    except ValueError as err:
        print(f'part_fields_bandwidth: error: {err}', file=sys.stderr)
        return 2
    args.smooth_sigma = 0.0
    inputs, wire, packed = encode_dataset(dataset, encodings, args.last_frame)
    rows = bandwidth_rows(wire, packed)
    accuracy = {}
    if not args.no_accuracy:
        workdir = Path(args.workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        for encoding in encodings:
            name = label(encoding)
            results = []
            for run in range(args.runs):
                seed = args.seed + run
                out = workdir / f'{name.replace("/", "_")}.seed{seed}.jsonl'
                results.append(run_in_process(dataset, inputs[encoding], out, seed, params,
                                              args))
            accuracy[name] = {
                'A1': float(np.mean([r.pcp.per_actor.get(0, np.nan) for r in results])),
                'A3': float(np.mean([r.pcp.per_actor.get(2, np.nan) for r in results])),
                'aavg': float(np.mean([r.pcp.aavg for r in results])),
                'gavg': float(np.mean([r.pcp.gavg for r in results])),
                'runs': len(results), 'seeds': [r.seed for r in results],
                'step_ms_mean': float(1e3 * np.mean(np.concatenate(
                    [r.latencies for r in results]))),
            }
            print(f'{name}: aAvg {accuracy[name]["aavg"]:.2f} ({args.runs} run(s))',
                  flush=True)
    cameras = dataset.rig.cameras
    size = (cameras[0].width, cameras[0].height)
    print(f'\nShelf part fields, frames {FIRST_SCORED}..{args.last_frame}, {len(cameras)} '
          f'cameras of {size[0]}x{size[1]} px at stride 8 (<enc>/k: k x the stride); '
          f'bytes = serialised message (CDR), rates at {FRAME_RATE:g} Hz:')
    print(format_table(rows, accuracy))
    network = network_field_sizes(size, encodings)
    if network:
        print(f'\ndefault network {network["model"]} (input width {network["input_width"]}) '
              f'on a {size[0]}x{size[1]} image: fields {network["cells"][0]}x'
              f'{network["cells"][1]} at stride {network["stride_px"]:.1f} px; bytes per '
              'camera-frame: ' + ', '.join(f'{k} {v:,}' for k, v in network['bytes'].items()))
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        Path(args.output).write_text(json.dumps(
            {'frames': [FIRST_SCORED, args.last_frame], 'frame_rate_hz': FRAME_RATE,
             'image_size': list(size), 'bandwidth': rows, 'accuracy': accuracy,
             'default_network': network}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
