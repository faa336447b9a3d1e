# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Time to converge per joint for people who enter, on a scene family's scenes.

A person who walks in is born from the initialisation, often from a partial view (part of the
body hidden, arms near another person). This tool runs the tracker on a family's scenes and
reports, per joint, how many frames after a person's first frame its track's joint is right
(within 10 cm) and stays right for 5 frames (`evaluation.convergence`, entering people only),
with mean MOTA and person ID switches beside it.

    python -m mvbayes_ros.tools.convergence_benchmark --family entering_hidden \
        [--seeds tune|check|all|0,1,2] [--frames N] [--param name:=value] \
        [--variant name:=value] [--json PATH]

`--variant` runs a second tracker with those overrides (on top of `--param`) on the very same
frames, stepped in turn with the first, and reports both: an on/off comparison in one run.
`convergence_record(truth, predictions)` is the measurement for other benchmarks.
"""
import argparse
import json
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from .cli_params import add_param_argument, parse_params
from .scene_runs import tracker_rig
from .speed_benchmark import make_tracker
from .tracking_benchmark import MAX_JOINT_STD
from ..core.skeleton import JOINT_NAMES
from ..data.families import family_names, load_family
from ..evaluation.convergence import Convergence, time_to_converge
from ..evaluation.mot import evaluate_tracking, predictions_from_estimates

WITHIN_FRAMES = 10
"""A joint counts as converged early when it takes at most this many frames (0.4 s at 25 Hz)."""


def convergence_record(truth, predictions) -> Dict:
    """Time to converge of the entering people as a JSON-ready dict, with its raw table."""
    return convergence_dict(time_to_converge(truth, predictions, entering_only=True))


def convergence_dict(result: Convergence) -> Dict:
    """Per joint summary, the overall figures and the raw (person, joint) frames."""
    frames = result.frames
    done = frames[~np.isnan(frames)]
    overall = {
        'person_joints': int(frames.size),
        'converged': float(len(done) / frames.size) if frames.size else None,
        'within_frames': WITHIN_FRAMES,
        'converged_within': float(np.mean(np.nan_to_num(frames, nan=np.inf) <= WITHIN_FRAMES))
        if frames.size else None,
        'mean_frames': float(done.mean()) if len(done) else None,
        'p90_frames': float(np.percentile(done, 90)) if len(done) else None}
    return {'overall': overall, 'per_joint': result.summary(),
            'person_ids': result.person_ids.tolist(), 'first_frames': result.first_frames.tolist(),
            'frames': [[None if np.isnan(v) else float(v) for v in row] for row in frames]}


def combine(results: Sequence[Convergence]) -> Convergence:
    """Stack several scenes' results (person ids stay per scene)."""
    return Convergence(np.concatenate([r.person_ids for r in results]),
                       np.concatenate([r.first_frames for r in results]),
                       np.concatenate([r.frames for r in results]))


def resolve_seeds(family, text: str) -> List[int]:
    """'tune', 'check', 'all' or a comma list of integers."""
    if text == 'tune':
        return list(family.TUNE_SEEDS)
    if text == 'check':
        return list(family.CHECK_SEEDS)
    if text == 'all':
        return list(family.TUNE_SEEDS) + list(family.CHECK_SEEDS)
    return [int(s) for s in text.split(',') if s.strip()]


def run_scene(scene, runs: Dict[str, dict]) -> Dict:
    """Step one tracker per run through the scene's frames (each frame rendered once).

    Returns per run: Convergence of the entering people (every joint of the tracks not
    lost), the MOTA report (joints with a spread over 10 cm not scored, as
    tracking_benchmark does) and the median ms per frame.
    """
    trackers = {name: make_tracker(tracker_rig(scene), params) for name, params in runs.items()}
    predictions = {name: [] for name in runs}
    scored = {name: [] for name in runs}
    times = {name: [] for name in runs}
    for t in range(len(scene)):
        fields = scene.frame(t).fields
        for name, tracker in trackers.items():
            start = time.perf_counter()
            estimates = tracker.step(fields)
            times[name].append(1000.0 * (time.perf_counter() - start))
            kept = [e for e in estimates if e.state != 'lost']
            predictions[name].append(predictions_from_estimates(kept))
            scored[name].append(predictions_from_estimates(kept, MAX_JOINT_STD))
    truth = scene.ground_truth()
    out = {}
    for name in runs:
        out[name] = {
            'convergence': time_to_converge(truth, predictions[name], entering_only=True),
            'mot': evaluate_tracking(truth, scored[name]),
            'median_ms': float(np.median(times[name]))}
    return out


def print_comparison(per_run: Dict[str, Convergence]):
    """Per joint: converged share and median frames of every run, side by side."""
    names = list(per_run)
    print(f'{"joint":16s} ' + ' '.join(f'{n[:18]:>18s}' for n in names)
          + '   (converged %, median frames)')
    summaries = {n: r.summary() for n, r in per_run.items()}
    for joint in JOINT_NAMES:
        cells = []
        for n in names:
            row = summaries[n][joint]
            share = 100 * row['converged'] if row['converged'] is not None else 0.0
            median = f'{row["median_frames"]:.0f}' if row['median_frames'] is not None else '-'
            cells.append(f'{share:6.0f}% {median:>5s} fr')
        print(f'{joint:16s} ' + ' '.join(f'{c:>18s}' for c in cells))


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the family's scenes and print time to converge (and MOTA) per run."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--family', required=True, choices=family_names())
    parser.add_argument('--seeds', default='tune',
                        help="'tune' (default), 'check', 'all' or a comma list of seeds")
    parser.add_argument('--frames', type=int, default=None,
                        help="frames per scene (default: the family's)")
    add_param_argument(parser)
    parser.add_argument('--variant', action='append', default=[], metavar='NAME:=VALUE',
                        help='also run a tracker with this override (repeatable), in turn')
    parser.add_argument('--json', metavar='PATH', help='write the report as JSON')
    args = parser.parse_args(argv)
    try:
        params = parse_params(args.param)
        variant = parse_params(args.variant)
    except ValueError as err:
        parser.error(str(err))
    family = load_family(args.family)
    seeds = resolve_seeds(family, args.seeds)
    frames = args.frames or family.DEFAULT_FRAMES
    runs = {'base': params}
    if variant:
        runs['variant ' + ' '.join(args.variant)] = dict(params, **variant)
    per_seed = {}
    for seed in seeds:
        scene = family.make_scene(seed, num_frames=frames)
        per_seed[seed] = run_scene(scene, runs)
        line = ', '.join(
            f'{name}: MOTA {r["mot"].average["mota"]:.3f}, converged within {WITHIN_FRAMES} fr '
            f'{convergence_dict(r["convergence"])["overall"]["converged_within"]:.2f}'
            for name, r in per_seed[seed].items())
        print(f'{args.family} seed {seed}: {line}', flush=True)
    combined = {name: combine([per_seed[s][name]['convergence'] for s in seeds]) for name in runs}
    print(f'\n{args.family}, seeds {",".join(map(str, seeds))}, {frames} frames, entering '
          'people only:')
    print_comparison(combined)
    record = {'family': args.family, 'seeds': seeds, 'frames': frames, 'params': params,
              'runs': {}}
    for name in runs:
        mota = [per_seed[s][name]['mot'].average['mota'] for s in seeds]
        switches = [per_seed[s][name]['mot'].id_switches_per_1000 for s in seeds]
        overall = convergence_dict(combined[name])
        record['runs'][name] = {
            'overrides': runs[name], 'convergence': overall,
            'mota': float(np.mean(mota)), 'mota_per_seed': mota,
            'person_id_switches_per_1000': float(np.mean(switches)),
            'median_ms': float(np.median([per_seed[s][name]['median_ms'] for s in seeds]))}
        o = overall['overall']
        print(f'{name}: mean MOTA {np.mean(mota):.3f}, person ID switches per 1000 '
              f'{np.mean(switches):.2f}; person-joints converged {o["converged"]:.3f}, '
              f'within {WITHIN_FRAMES} frames {o["converged_within"]:.3f}, mean frames '
              f'{o["mean_frames"] if o["mean_frames"] is None else round(o["mean_frames"], 1)}')
    if args.json:
        with open(args.json, 'w') as out:
            json.dump(record, out, indent=1)
        print(f'wrote {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
