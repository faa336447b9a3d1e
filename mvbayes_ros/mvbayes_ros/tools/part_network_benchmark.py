# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Speed and accuracy of the 2D part-field network versus its input size.

Speed: for every network input width and camera count, one frame of C camera images
(``--image-size``, default Shelf's 1032 x 776) goes through `PartNetwork.fields` (resize and
normalise, one batched onnxruntime call, resampling and the 14-joint mapping); printed is the
median over ``--repeats`` frames after a warm-up, split into prepare / inference / map, and
the process CPU time per frame (with ``--threads 1`` the single-core cost, which stays
meaningful when other processes share the machine; wall times then do not).

Accuracy: matplotlib's grace_hopper.jpg with joints read off by hand (the points of
test_vision_photo.py), shrunk by ``--person-scale`` and pasted into an image of
``--image-size`` as a person seen by a room camera would be. Per input width: how many of the
six joints (nose, eyes, neck, shoulders) have a confidence peak (> 0.2) within
``--tolerance`` px (in the full-size image), and the mean pixel error of those found.

    python -m mvbayes_ros.tools.part_network_benchmark [--quick] [--widths 256 432 656]
        [--cameras 3 5] [--model PATH] [--threads N] [--json PATH]

``--compare [options]``: both 2D front ends (OpenPose, MoveNet) side by side instead, per
image and per frame at 1 and 2 threads and end to end through the tracker node in image mode
(tools/front_end_benchmark.py; the options after it are its own).
"""
import argparse
import json
import os
from pathlib import Path
import platform
import statistics
import sys
import time
from typing import Dict, List

import cv2
import matplotlib
import numpy as np

from ..core.skeleton import JOINT_INDEX
from ..vision.model_store import ensure_default_model, ModelUnavailable
from ..vision.part_network import _peaks, PartNetwork

PHOTO = Path(matplotlib.get_data_path()) / 'sample_data' / 'grace_hopper.jpg'
# Hand-checked pixels of the photo (512 x 600), as in test/test_vision_photo.py.
HAND_POINTS = {
    'nose': [(265, 236), (220, 188), (304, 186)],   # the head map peaks on nose and eyes
    'neck': [(266, 420)], 'right_shoulder': [(80, 410)], 'left_shoulder': [(455, 420)],
}
WIDTHS = (256, 320, 432, 528, 656)
CAMERAS = (1, 3, 5)


def parse_size(text: str):
    """'1032x776' -> (1032, 776)."""
    width, _, height = text.lower().partition('x')
    return int(width), int(height)


def scene_images(image_size, count: int, person_scale: float, rng) -> List[np.ndarray]:
    """Camera images with the photo pasted at a random place (not timed)."""
    photo = cv2.imread(str(PHOTO))
    if photo is None:
        raise SystemExit(f'cannot read {PHOTO}')
    small = cv2.resize(photo, None, fx=person_scale, fy=person_scale,
                       interpolation=cv2.INTER_AREA)
    images = []
    for _ in range(count):
        canvas = np.full((image_size[1], image_size[0], 3), 90, np.uint8)
        x = int(rng.integers(0, image_size[0] - small.shape[1] + 1))
        y = int(rng.integers(0, image_size[1] - small.shape[0] + 1))
        canvas[y:y + small.shape[0], x:x + small.shape[1]] = small
        images.append(canvas)
    return images


def time_frames(network: PartNetwork, images, repeats: int) -> Dict[str, float]:
    """Median per-frame milliseconds of each stage over repeats (after one warm-up)."""
    network.fields(images)
    samples = []
    for _ in range(repeats):
        cpu = time.process_time()
        network.fields(images)
        samples.append(dict(network.last_timing_ms, cpu=1e3 * (time.process_time() - cpu)))
    return {key: statistics.median(s[key] for s in samples) for key in samples[0]}


def accuracy(network: PartNetwork, image_size, person_scale: float, tolerance: float):
    """(found, total, mean error px) of the hand-checked joints in a pasted photo."""
    photo = cv2.imread(str(PHOTO))
    small = cv2.resize(photo, None, fx=person_scale, fy=person_scale,
                       interpolation=cv2.INTER_AREA)
    canvas = np.full((image_size[1], image_size[0], 3), 90, np.uint8)
    x0 = (image_size[0] - small.shape[1]) // 2
    y0 = (image_size[1] - small.shape[0]) // 2
    canvas[y0:y0 + small.shape[0], x0:x0 + small.shape[1]] = small
    (fields,) = network.fields([canvas])
    found, errors, total = 0, [], 0
    for joint, points in HAND_POINTS.items():
        peaks = _peaks(fields.conf[JOINT_INDEX[joint]], 0.2, fields.stride)
        for u, v in points:
            total += 1
            target = np.array([x0 + u * person_scale, y0 + v * person_scale])
            if not len(peaks):
                continue
            error = float(np.linalg.norm(peaks - target, axis=1).min())
            if error <= tolerance:
                found += 1
                errors.append(error)
    return found, total, (float(np.mean(errors)) if errors else float('nan'))


def main(argv=None) -> int:
    """Print the speed and accuracy tables (and write them as JSON with --json)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ['--compare']:
        from .front_end_benchmark import main as compare
        return compare(argv[1:])
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--model', type=Path, default=None,
                        help='ONNX model (default: the network scripts/setup.sh converts)')
    parser.add_argument('--widths', type=int, nargs='+', default=list(WIDTHS))
    parser.add_argument('--cameras', type=int, nargs='+', default=list(CAMERAS))
    parser.add_argument('--image-size', type=parse_size, default=(1032, 776))
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--threads', type=int, default=0, help='onnxruntime threads (0: all)')
    parser.add_argument('--device', default='cpu')
    parser.add_argument('--person-scale', type=float, default=0.5,
                        help='scale of the photo pasted for the accuracy table')
    parser.add_argument('--tolerance', type=float, default=20.0)
    parser.add_argument('--quick', action='store_true', help='2 repeats, widths 256 and 432')
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args(argv)
    if args.quick:
        args.repeats, args.widths = 2, [256, 432]
    try:
        model = args.model or ensure_default_model()
    except ModelUnavailable as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    rng = np.random.default_rng(0)
    images = scene_images(args.image_size, max(args.cameras), args.person_scale, rng)
    print(f'load average {os.getloadavg()[0]:.1f}; model {model}; '
          f'images {args.image_size[0]}x{args.image_size[1]}; '
          f'{os.cpu_count()} CPU cores ({platform.processor() or platform.machine()}); '
          f'threads {args.threads or "default"}')
    rows = []
    for width in args.widths:
        network = PartNetwork(model, input_width=width, device=args.device,
                              num_threads=args.threads)
        size = network.input_size([args.image_size])
        found, total, error = accuracy(network, args.image_size, args.person_scale,
                                       args.tolerance)
        for cameras in args.cameras:
            timing = time_frames(network, images[:cameras], args.repeats)
            rows.append({'input_width': width, 'input_height': size[1], 'cameras': cameras,
                         **{f'{k}_ms': round(v, 1) for k, v in timing.items()},
                         'joints_found': found, 'joints_total': total,
                         'mean_error_px': round(error, 1),
                         'providers': network.providers})
            print(f'input {width:4d}x{size[1]:<4d} cameras {cameras}: '
                  f"{timing['total']:7.1f} ms/frame (prepare {timing['prepare']:.1f}, "
                  f"inference {timing['inference']:.1f}, map {timing['map']:.1f}; "
                  f"CPU {timing['cpu']:.0f} ms); "
                  f'joints {found}/{total} within {args.tolerance:g} px, mean error '
                  f'{error:.1f} px')
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
