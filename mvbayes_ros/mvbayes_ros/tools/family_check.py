# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Run the tracker on a scene family's seeds: MOTA, switches and the family's own metrics.

    python -m mvbayes_ros.tools.family_check --family edge_of_coverage --seeds check
        [--frames N] [--param name:=value ...] [--json PATH]

`--seeds tune`, `check` or a comma list. MOTA as in `tracking_benchmark` (nose, wrists and
ankles within 10 cm, joints with over 10 cm spread not scored); the family's
`extra_metrics` see every joint, whatever its spread.
"""
import argparse
import json
import time
from typing import Optional, Sequence

import numpy as np

from .cli_params import add_param_argument, parse_params
from .speed_benchmark import make_tracker
from ..data.families import family_names, load_family
from ..evaluation.mot import evaluate_tracking, JOINT_THRESHOLD_M, predictions_from_estimates


def run_family_scene(family, seed: int, params: dict, num_frames: Optional[int] = None):
    """Track one scene of `family`; return (report dict, per-frame unfiltered predictions)."""
    scene = family.make_scene(seed, num_frames=num_frames or family.DEFAULT_FRAMES)
    tracker = make_tracker(scene.rig, params)
    truth, scored, every_joint, times = [], [], [], []
    for t in range(len(scene)):
        frame = scene.frame(t)
        truth.append((frame.person_ids, frame.joints))
        start = time.perf_counter()
        estimates = tracker.step(frame.fields)
        times.append(1000.0 * (time.perf_counter() - start))
        kept = [e for e in estimates if getattr(e, 'state', 'confirmed') != 'lost']
        scored.append(predictions_from_estimates(kept, JOINT_THRESHOLD_M))
        every_joint.append(predictions_from_estimates(estimates))
    report = evaluate_tracking(truth, scored)
    result = {'seed': seed, 'mota_mean': report.average['mota'],
              'person_id_switches': int(report.person.id_switches),
              'median_ms': float(np.median(times))}
    if hasattr(family, 'extra_metrics'):
        result.update(family.extra_metrics(scene, truth, every_joint))
    return result, (scene, truth, every_joint)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--family', choices=family_names(), default='edge_of_coverage')
    parser.add_argument('--seeds', default='check', help="'tune', 'check' or e.g. 0,1,2")
    parser.add_argument('--frames', type=int, default=None)
    parser.add_argument('--json', metavar='PATH')
    add_param_argument(parser)
    args = parser.parse_args(argv)
    family = load_family(args.family)
    seeds = {'tune': family.TUNE_SEEDS, 'check': family.CHECK_SEEDS}.get(args.seeds)
    if seeds is None:
        seeds = [int(s) for s in args.seeds.split(',')]
    params = parse_params(args.param)
    results = []
    for seed in seeds:
        result, _ = run_family_scene(family, seed, params, args.frames)
        results.append(result)
        print(' '.join(f'{k}={v:.3f}' if isinstance(v, float) else f'{k}={v}'
                       for k, v in result.items()), flush=True)
    numeric = [k for k, v in results[0].items() if isinstance(v, (int, float)) and k != 'seed']
    print('mean ' + ' '.join(f'{k}={np.nanmean([r[k] for r in results]):.3f}'
                             for k in numeric))
    if args.json:
        with open(args.json, 'w') as out:
            json.dump(results, out, indent=1)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
