# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""cost_guard: the per-frame cost of a fixed small scene, relative to a fixed numpy workload.

    python -m mvbayes_ros.tools.cost_guard [--repeats 5] [--write]

A fixed synthetic scene (2 people, 3 cameras, 12 frames, detector-like noise) is tracked by
the shipped tracker (learned models, one torch thread); the mean step time over the frames
after the first 4 (initialisation) is the scene's cost. The same run times a fixed numpy
workload of both kinds the tracker's frame is made of: large vectorised array passes and
many small calls whose cost is interpreter overhead. Their ratio stays put when the machine
is faster, slower or busy, where an absolute time would not; each is the minimum over
`--repeats` interleaved rounds, which a loaded machine only ever makes larger.

`test/test_cost_guard.py` fails when the ratio exceeds `ALLOWED_GROWTH` times the committed
reference (`test/data/cost_reference.json`); `--write` re-measures the reference there, for
a change that is meant to cost more (say so in its commit) or a new kind of CI machine.
"""
import argparse
import json
from pathlib import Path
import platform
import sys
import time

import numpy as np

REFERENCE = Path(__file__).resolve().parents[2] / 'test' / 'data' / 'cost_reference.json'
ALLOWED_GROWTH = 1.5
PEOPLE, CAMERAS, FRAMES, WARMUP = 2, 3, 12, 4


def numpy_workload(data: np.ndarray):
    """Run a fixed mix of large array passes and small calls (a few milliseconds)."""
    total = 0.0
    for _ in range(2):
        total += float(np.sort(data)[::997].sum())
        total += float((np.exp(-data) * data + np.sqrt(data)).sum())
    small = data[:64].reshape(8, 8)
    for _ in range(600):
        small = np.maximum(small @ small.T * 1e-3, 0.0) + data[:64].reshape(8, 8)
        total += float(small[0, 0])
    return total


def scene_frames():
    """Return the rig and the fixed scene's part fields, rendered once (outside any timing)."""
    from .speed_benchmark import make_scene
    rig, scene = make_scene(PEOPLE, CAMERAS, FRAMES, seed=0, detections='synthetic')
    return rig, [scene.frame(i).fields for i in range(FRAMES)]


def scene_cost(rig, frames) -> float:
    """Mean seconds per tracked frame after the warm-up, for a fresh tracker (seed 0)."""
    from ..core.build import build_tracker
    tracker = build_tracker(rig, {'num_threads': 1, 'seed': 0})
    elapsed = 0.0
    for index, fields in enumerate(frames):
        start = time.perf_counter()
        tracker.step(fields)
        if index >= WARMUP:
            elapsed += time.perf_counter() - start
    return elapsed / (len(frames) - WARMUP)


def measure(repeats: int = 5) -> dict:
    """Minimum scene cost, minimum workload time and their ratio over interleaved rounds."""
    rig, frames = scene_frames()
    data = np.random.default_rng(0).random(200_000)
    numpy_workload(data)                 # first calls allocate
    scene_cost(rig, frames[:WARMUP + 1])
    scene_times, workload_times = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        numpy_workload(data)
        workload_times.append(time.perf_counter() - start)
        scene_times.append(scene_cost(rig, frames))
    scene, workload = min(scene_times), min(workload_times)
    return {'scene_ms': 1000 * scene, 'workload_ms': 1000 * workload,
            'ratio': scene / workload, 'repeats': repeats,
            'scene': f'{PEOPLE} people, {CAMERAS} cameras, frames {WARMUP}..{FRAMES - 1}',
            'machine': f'{platform.machine()}, {platform.processor() or "?"}, '
                       f'python {platform.python_version()}, numpy {np.__version__}'}


def main(argv=None) -> int:
    """Print the measurement (and with --write store it as the reference)."""
    parser = argparse.ArgumentParser(prog='cost_guard', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--write', action='store_true',
                        help=f'store the measurement as the reference ({REFERENCE.name})')
    args = parser.parse_args(argv)
    result = measure(args.repeats)
    print(json.dumps(result, indent=1))
    if REFERENCE.is_file():
        reference = json.loads(REFERENCE.read_text())['ratio']
        print(f'ratio {result["ratio"]:.2f} against the reference {reference:.2f} '
              f'({result["ratio"] / reference:.2f}x; allowed {ALLOWED_GROWTH}x)')
    if args.write:
        REFERENCE.write_text(json.dumps(result, indent=1) + '\n')
        print(f'reference: {REFERENCE}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
