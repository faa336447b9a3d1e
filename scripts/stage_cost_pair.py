# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""What a mechanism costs per frame: the shipped tracker and one variant, interleaved.

    python scripts/stage_cost_pair.py --param ray_proposal_radius:=0 [--param ...]
                                      [--last-frame 360] [--repeats 3]

Both trackers (config/shelf.yaml parameters, one torch thread, seed 0) track the same bundled
Shelf frames 300..last_frame; on every frame each steps in turn (order alternating), so that
machine load falls on both alike. Printed: the median over frames of the step's thread CPU
milliseconds (load on other cores hardly moves it) and wall milliseconds, and of every stage
in `Tracker.last_stage_ms` (wall), for shipped and variant, with the variant / shipped
ratio of the CPU medians. `--repeats` runs every frame so many times per tracker pair.
"""
import argparse
import sys
import time

import numpy as np

from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.tools import benchmark_datasets as datasets
from mvbayes_ros.tools.cli_params import add_param_argument, parse_params


def _step(tracker, fields, rows):
    cpu, wall = time.thread_time(), time.perf_counter()
    tracker.step(fields)
    rows.append({'cpu': 1e3 * (time.thread_time() - cpu),
                 'wall': 1e3 * (time.perf_counter() - wall), **tracker.last_stage_ms})


def main(argv=None) -> int:
    """Track Shelf with the shipped and the varied tracker, interleaved; print the medians."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_param_argument(parser, 'a TrackerConfig value of the variant (repeatable)')
    parser.add_argument('--last-frame', type=int, default=360)
    parser.add_argument('--repeats', type=int, default=1)
    args = parser.parse_args(argv)
    variant = parse_params(args.param)
    if not variant:
        parser.error('give the variant with --param NAME:=VALUE')
    dataset = datasets.shelf_dataset(args.last_frame, None, True, 'nose_first')
    base = {}
    for path in dataset.params_files:
        base.update(datasets.yaml_tracker_params(path))
    configs = {'shipped': {}, 'variant': variant}
    rows = {name: [] for name in configs}
    inputs = [fields for _, _, fields in datasets.frame_inputs(dataset)]
    for repeat in range(args.repeats):
        trackers = {name: build_tracker(dataset.rig, {**base, **over, 'num_threads': 1,
                                                      'seed': 0})
                    for name, over in configs.items()}
        for t, fields in enumerate(inputs):
            order = list(configs) if (t + repeat) % 2 == 0 else list(configs)[::-1]
            for name in order:
                _step(trackers[name], fields, rows[name])
    keys = list(dict.fromkeys(k for r in rows['shipped'] + rows['variant'] for k in r))
    print(f'variant {variant}; Shelf 300..{args.last_frame}, {args.repeats} repeat(s), '
          f'median ms per frame')
    print(f'{"":14s} {"shipped":>9s} {"variant":>9s} {"ratio":>7s}')
    for key in keys:
        # A stage a frame skipped (no tracks yet) counts 0 ms in that frame.
        a = float(np.median([r.get(key, 0.0) for r in rows['shipped']]))
        b = float(np.median([r.get(key, 0.0) for r in rows['variant']]))
        print(f'{key:14s} {a:9.2f} {b:9.2f} {b / a if a else float("nan"):7.3f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
