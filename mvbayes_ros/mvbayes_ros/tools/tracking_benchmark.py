# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tracking benchmark on the synthetic studio: CLEAR MOT per joint and person-level figures.

The scene (defaults: 4 cameras, 6 people, 300 frames) has people entering and leaving at random
times, crowded onto a small floor and seen from head height so that they occlude each other,
spells in which only one camera sees a person, and detector-like noise (jitter, misses, false
peaks). The tracker runs twice on the same frames: with tracking, and
frame by frame with only pose initialisation (`tracking=False`, the paper's ablation). Both are
scored with `evaluation.mot` (nose, wrists, ankles within 10 cm; people within 0.2 m mean joint
distance; joints whose sample spread is over 10 cm are not predicted, `--max-joint-std 0`
scores them all); the goal is a mean MOTA of at least 0.90 and at most one person ID switch
per 1000 person-frames.

    tracking_benchmark [--frames 300] [--people 6] [--cameras 4] [--seed 0] [--scenes 5]
                       [--max-joint-std 0.1] [--include-lost] [--json PATH]
                       [--write-dataset DIR] [--param name:=value] [--check]

The goal is checked on the mean over `--scenes` scenes (seeds seed, seed + 1, ...): one
scene's MOTA swings by +-0.2 with who walks where. With `--check` a missed goal is exit
status 3.
"""
import argparse
import json
import sys
from typing import Optional, Sequence

import numpy as np

from .cli_params import add_param_argument, parse_params
from .scene_runs import run_tracker, scene_statistics
from ..data.detection_model import DETECTION_MODELS
from ..data.families.studio import make_studio_scene as make_scene
from ..data.synthetic import write_detection_layout
from ..evaluation.mot import evaluate_tracking, JOINT_THRESHOLD_M, summarise

GOAL_MOTA = 0.90
GOAL_SWITCHES_PER_1000 = 1.0
MAX_JOINT_STD = JOINT_THRESHOLD_M
"""Joints whose sample spread exceeds the scoring radius (10 cm) are not scored: the tracker
says it does not know them that well, as a consumer reading its uncertainty would."""


def run_scene(args, params, seed: int) -> dict:
    """Build one studio scene, run tracking (and the baseline), print and return the reports."""
    scene = make_scene(args.people, args.cameras, args.frames, seed,
                       hide_events=args.hide_events, detection_model=args.detections)
    truth, stats = scene_statistics(scene)
    print(f'scene {seed}: {args.cameras} cameras, {args.people} people, {args.frames} frames, '
          f'{stats["person_frames"]} person-frames, {stats["entries"]} entries, '
          f'{stats["exits"]} exits, {100 * stats["occluded_fraction"]:.1f} % of joints in view '
          f'occluded, {100 * stats["joints_in_at_most_one_view"]:.1f} % seen in <= 1 view')
    if args.write_dataset:
        out = args.write_dataset if args.scenes == 1 else f'{args.write_dataset}/scene{seed}'
        write_detection_layout(scene, out)
        print(f'wrote the detection layout to {out}')
    runs = [('tracking', dict(params, tracking=True), args.confirmed_only)]
    if not args.no_baseline:
        runs.append(('initialisation only', dict(params, tracking=False), False))
    results = {'scene': stats}
    max_std = args.max_joint_std if args.max_joint_std > 0 else None
    for name, run_params, confirmed_only in runs:
        predictions, ms = run_tracker(scene, run_params, confirmed_only, max_std,
                                      args.include_lost)
        report = evaluate_tracking(truth, predictions)
        results[name] = dict(report.as_dict(), median_ms=ms)
        print(f'\n== {name} ({ms:.0f} ms per frame)')
        print(report.table())
        print(summarise(report))
    print()
    return results


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run tracking and initialisation-only on the scenes and print the score tables."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--frames', type=int, default=300)
    parser.add_argument('--people', type=int, default=6)
    parser.add_argument('--cameras', type=int, default=4)
    parser.add_argument('--seed', type=int, default=0, help='seed of the first scene')
    parser.add_argument('--scenes', type=int, default=5,
                        help='scenes with seeds seed, seed + 1, ...; the goal is on their mean')
    parser.add_argument('--hide-events', type=int, default=2,
                        help='spells per person seen by one camera only (15 frames each)')
    parser.add_argument('--detections', choices=DETECTION_MODELS, default='synthetic',
                        help="detection model: the scenes' own or 'shelf_measured' (real Shelf "
                             'statistics, cross-person limb scores)')
    add_param_argument(parser)
    parser.add_argument('--confirmed-only', action='store_true',
                        help='score only confirmed tracks of the tracking run')
    parser.add_argument('--max-joint-std', type=float, default=MAX_JOINT_STD, metavar='M',
                        help='score only joints whose sample spread is at most M metres '
                             f'(default {MAX_JOINT_STD}; 0: every joint)')
    parser.add_argument('--include-lost', action='store_true',
                        help="also score tracks in state 'lost'")
    parser.add_argument('--no-baseline', action='store_true',
                        help='skip the initialisation-only run')
    parser.add_argument('--check', action='store_true',
                        help='exit with status 3 when the goal is not met')
    parser.add_argument('--json', metavar='PATH', help='write every report as JSON')
    parser.add_argument('--write-dataset', metavar='DIR',
                        help='also write the scenes in the Shelf detection layout')
    args = parser.parse_args(argv)
    if args.scenes < 1:
        parser.error('--scenes must be >= 1')
    try:
        params = parse_params(args.param)
    except ValueError as err:
        parser.error(str(err))

    seeds = range(args.seed, args.seed + args.scenes)
    scenes = {seed: run_scene(args, params, seed) for seed in seeds}
    names = ['tracking'] + ([] if args.no_baseline else ['initialisation only'])
    print(f'over {args.scenes} scene(s), seeds {seeds[0]}..{seeds[-1]}:')
    summary = {}
    for name in names:
        mota = [scenes[s][name]['average']['mota'] for s in seeds]
        switches = [scenes[s][name]['person_id_switches_per_1000'] for s in seeds]
        summary[name] = {'mota': float(np.mean(mota)), 'mota_per_scene': mota,
                         'person_id_switches_per_1000': float(np.mean(switches)),
                         'switches_per_scene': switches}
        print(f'  {name:20s} mean MOTA {np.mean(mota):.3f} (per scene '
              f'{" ".join(f"{m:.3f}" for m in mota)}), person ID switches per 1000 '
              f'person-frames {np.mean(switches):.2f}')
    tracked = summary['tracking']
    meets = tracked['mota'] >= GOAL_MOTA and \
        tracked['person_id_switches_per_1000'] <= GOAL_SWITCHES_PER_1000
    print(f'goal (mean MOTA >= {GOAL_MOTA}, <= {GOAL_SWITCHES_PER_1000} person ID switches per'
          f' 1000 person-frames): {"met" if meets else "NOT met"}')
    if args.json:
        with open(args.json, 'w') as out:
            json.dump({'scenes': {str(s): scenes[s] for s in seeds}, 'summary': summary,
                       'params': params}, out, indent=1)
        print(f'wrote {args.json}')
    if args.check and not meets:
        from .benchmark_goals import GOAL_MISSED
        return GOAL_MISSED
    return 0


if __name__ == '__main__':
    sys.exit(main())
