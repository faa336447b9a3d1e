# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Studio benchmark over every scene family, with the 4D Association peer's row where given.

    studio_benchmark [--families a,b] [--seeds check|tune|5,6] [--scenes N] [--frames N]
                     [--param name:=value] [--json PATH]
                     [--peer PATH [--peer-settings shelf|demo]] [--no-ears-and-toes]

Every family of `data.families` (or those named) is run on its CHECK_SEEDS (default: seeds
nothing was tuned on), its TUNE_SEEDS or the seeds given, the first `--scenes` of them (default
2; 0: all), with the family's default length (`--frames` shortens). Per family and tracker
(`evaluation.family_score`): MOTA per joint (nose, wrists, ankles within 10 cm) and their mean,
person-level ID switches (and per 300 frames), MPJPE of matched people, time to converge of
people who enter, milliseconds per frame, and the family's own `extra_metrics` where it
defines them. A scene's `tracker_rig` (a
miscalibrated family's calibration) is what the trackers get.

Detections are the families' default, `shelf_measured` (real Shelf statistics), with ears and
big toes among them, as OpenPose reports them and as the peer's skeleton fitting needs
(`--no-ears-and-toes`: without; our tracker then sees the same detections as
tracking_benchmark's). With `--peer PATH` (the peer's batch driver, docs/benchmarks/peer.md)
each scene is also written in the Shelf detection layout and tracked by the peer, and scored
alike; without it the peer's row is left out, and the output says so. Our joints whose sample
spread is over 10 cm are not scored (as in tracking_benchmark; `--max-joint-std 0`: all).
"""
import argparse
from dataclasses import replace
import json
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from .cli_params import add_param_argument, parse_params
from .scene_runs import run_tracker, SceneDifficulty
from .tracking_benchmark import MAX_JOINT_STD
from ..data.detection_model import DETECTION_MODELS
from ..data.families import family_names, load_family
from ..data.head_map import DEFAULT_HEAD_MAP, HEAD_MAPS
from ..evaluation.family_score import combine_scenes, score_scene

OURS = 'mvbayes_ros'
PEER = 'peer'
GOAL_MOTA = 0.90
GOAL_SWITCHES_PER_300 = 2.0
"""Issue 21's goals with real limb statistics: mean MOTA >= 0.90, <= 2 switches / 300 frames."""
DEFAULT_SCENES = 2
"""Scenes per family by default: a 300-frame scene takes about a minute per tracker on an idle
2-core machine, and the run covers every family."""


def family_seeds(family, choice: str) -> List[int]:
    """Seeds of a family for `--seeds`: 'check', 'tune' or a comma-separated list."""
    if choice == 'check':
        return list(family.CHECK_SEEDS)
    if choice == 'tune':
        return list(family.TUNE_SEEDS)
    try:
        return [int(s) for s in choice.split(',') if s.strip()]
    except ValueError:
        raise ValueError(f"--seeds must be 'check', 'tune' or seeds like 5,6; got {choice!r}")


def build_scene(family, seed: int, frames: Optional[int], detections: str,
                ears_and_toes: bool, head_map: str = DEFAULT_HEAD_MAP):
    """Make one scene of a family (its default length unless `frames`)."""
    scene = family.make_scene(seed, detection_model=detections,
                              num_frames=frames or family.DEFAULT_FRAMES)
    # Frames are drawn when asked for, so the flag applies to every frame of the scene; a
    # copy of the config, in case a family shares one between its scenes.
    wanted = ears_and_toes and scene.config.detection_model != 'synthetic'
    scene.config = replace(scene.config, ears_and_toes=wanted, head_map=head_map)
    return scene


def extra_figures(family, scene, truth, predictions) -> Optional[dict]:
    """Return the family's own `extra_metrics`, if it defines them."""
    extra = getattr(family, 'extra_metrics', None)
    return None if extra is None else dict(extra(scene, truth, predictions))


def mean_extras(extras: Sequence[Optional[dict]]) -> Optional[dict]:
    """Mean over scenes of each numeric extra metric (None where a family has none)."""
    extras = [e for e in extras if e]
    if not extras:
        return None
    keys = [k for k, v in extras[0].items() if isinstance(v, (int, float)) and
            not isinstance(v, bool)]
    return {k: float(np.nanmean([float(e[k]) for e in extras if e.get(k) is not None]))
            for k in keys if any(e.get(k) is not None for e in extras)}


def run_family(name: str, args, params: dict, log=print) -> dict:
    """Run one family on its seeds with our tracker (and the peer); return its record."""
    family = load_family(name)
    seeds = family_seeds(family, args.seeds)
    seeds = seeds[:args.scenes] if args.scenes else seeds
    max_std = args.max_joint_std if args.max_joint_std > 0 else None
    started = time.monotonic()
    scenes, per_tracker, extras = {}, {OURS: [], PEER: []}, {OURS: [], PEER: []}
    for seed in seeds:
        scene = build_scene(family, seed, args.frames, args.detections,
                            not args.no_ears_and_toes, args.head_map)
        difficulty = SceneDifficulty(scene)
        predictions, ms = run_tracker(scene, params, max_std=max_std, observe=difficulty.add)
        truth = scene.ground_truth()
        entry = {'difficulty': difficulty.as_dict(), 'trackers': {}}
        runs = [(OURS, predictions, ms)]
        if args.peer:
            from .peer_4d_association import PeerError, run_peer
            try:
                peer_predictions, peer_ms = run_peer(args.peer, scene, args.peer_settings,
                                                     threads=args.peer_threads)
                runs.append((PEER, peer_predictions, peer_ms))
            except PeerError as err:   # the peer failing leaves our row standing
                entry['peer_error'] = str(err)
                log(f'  {name} seed {seed} peer FAILED: {err}')
        for tracker, frames, tracker_ms in runs:
            score = score_scene(truth, frames, tracker_ms)
            score['extra'] = extra_figures(family, scene, truth, frames)
            entry['trackers'][tracker] = score
            per_tracker[tracker].append(score)
            extras[tracker].append(score['extra'])
            log(f'  {name} seed {seed} {tracker:11s} MOTA {score["mota"]:.3f}  ID switches '
                f'{score["person_id_switches"]}  MPJPE {1000 * score["mpjpe_m"]:.0f} mm  '
                f'{_ms(tracker_ms)}')
        scenes[str(seed)] = entry
    summary = {tracker: dict(combine_scenes(scores), extra=mean_extras(extras[tracker]))
               for tracker, scores in per_tracker.items() if scores}
    return {'description': family.DESCRIPTION, 'seeds': seeds, 'seed_set': args.seeds,
            'frames': args.frames or family.DEFAULT_FRAMES, 'scenes': scenes,
            'summary': summary, 'wall_s': round(time.monotonic() - started, 1)}


def _ms(value: Optional[float]) -> str:
    return f'{value:.0f} ms/frame' if value is not None else 'ms/frame unknown'


def _number(value: Optional[float], form: str) -> str:
    return '-' if value is None or (isinstance(value, float) and np.isnan(value)) \
        else format(value, form)


def table(families: Dict[str, dict]) -> str:
    """Markdown table: one row per family and tracker."""
    joints = None
    rows = []
    for name, record in families.items():
        for tracker, s in record['summary'].items():
            joints = joints or list(s['joints'])
            conv = s['convergence']
            share = None if conv['converged'] is None else 100 * conv['converged']
            converge = (f'{_number(conv["median_frames"], ".0f")} / '
                        f'{_number(conv["p90_frames"], ".0f")} ({_number(share, ".0f")} %)')
            per_joint = ' | '.join(f'{s["joints"][j]["mota"]:.3f}' for j in joints)
            rows.append(f'| {name} | {tracker} | {s["mota"]:.3f} | {per_joint} | '
                        f'{s["person_id_switches"]} | {s["switches_per_300_frames"]:.2f} | '
                        f'{_number(1000 * s["mpjpe_m"], ".0f")} | {converge} | '
                        f'{_number(s["ms_per_frame"], ".0f")} |')
    if joints is None:
        return '(no family was run)'
    head = (f'| family | tracker | mean MOTA | {" | ".join(joints)} | ID switches | per 300 '
            'frames | MPJPE mm | converge median / p90 frames (share) | ms/frame |')
    rule = '|' + '---|' * (head.count('|') - 1)
    return '\n'.join([head, rule] + rows)


def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='studio_benchmark',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--families', default='',
                        help=f'families to run, comma-separated (default all: '
                             f'{", ".join(family_names())})')
    parser.add_argument('--seeds', default='check',
                        help="'check' (default: the CHECK_SEEDS, never tuned on), 'tune', or "
                             'seeds like 5,6')
    parser.add_argument('--scenes', type=int, default=DEFAULT_SCENES, metavar='N',
                        help='the first N seeds of the set per family (default '
                             f'{DEFAULT_SCENES}, to keep a run over every family short; 0: all)')
    parser.add_argument('--frames', type=int, default=None,
                        help="frames per scene (default: each family's DEFAULT_FRAMES)")
    parser.add_argument('--detections', choices=DETECTION_MODELS, default='shelf_measured',
                        help="detection model (default shelf_measured, the families' own)")
    parser.add_argument('--no-ears-and-toes', action='store_true',
                        help='leave ears and big toes out of the detections (the peer needs '
                             'them)')
    add_param_argument(parser)
    parser.add_argument('--head-map', choices=HEAD_MAPS, default=DEFAULT_HEAD_MAP,
                        help='how nose, eyes and ears make the nose map (data.head_map)')
    parser.add_argument('--max-joint-std', type=float, default=MAX_JOINT_STD, metavar='M',
                        help='score only our joints whose sample spread is at most M metres '
                             f'(default {MAX_JOINT_STD}; 0: every joint)')
    parser.add_argument('--peer', metavar='PATH',
                        help="the 4D Association peer's batch driver (built by "
                             'scripts/peer/, docs/benchmarks/peer.md); without it no peer row')
    parser.add_argument('--peer-settings', choices=('shelf', 'demo'), default='shelf',
                        help="the peer's settings: its Shelf evaluation's (default) or its "
                             "demo's")
    parser.add_argument('--peer-threads', type=int, default=1,
                        help="the peer's OpenMP threads (default 1, as our num_threads)")
    parser.add_argument('--json', metavar='PATH', help='write the record as JSON')
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run every family (or those named) and print the table."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        params = parse_params(args.param)
        names = [n.strip() for n in args.families.split(',') if n.strip()] or family_names()
        for name in names:
            family_seeds(load_family(name), args.seeds)
    except (ValueError, TypeError) as err:
        parser.error(str(err))
    if args.frames is not None and args.frames < 1:
        parser.error('--frames must be >= 1')
    if args.scenes < 0:
        parser.error('--scenes must be >= 0')
    if args.peer:
        from .peer_4d_association import check_peer_binary
        try:
            check_peer_binary(args.peer)
        except ValueError as err:
            parser.error(str(err))
        peer_note = f'peer: {args.peer} (settings {args.peer_settings})'
    else:
        peer_note = 'peer: not run (no --peer PATH given; docs/benchmarks/peer.md builds it)'
    print(f'studio_benchmark: families {", ".join(names)}, seeds {args.seeds}, detections '
          f'{args.detections}; {peer_note}', flush=True)
    started = time.monotonic()
    families = {}
    for name in names:
        families[name] = run_family(name, args, params, log=lambda m: print(m, flush=True))
        print(f'{name}: {families[name]["wall_s"]:.0f} s', flush=True)
    print()
    print(table(families))
    for name, record in families.items():
        for tracker, s in record['summary'].items():
            if s['extra']:
                shown = ', '.join(f'{k} {v:.3f}' for k, v in s['extra'].items())
                print(f'{name} {tracker}: {shown}')
    print(f'goal (issue 21): mean MOTA >= {GOAL_MOTA}, <= {GOAL_SWITCHES_PER_300:g} person ID '
          'switches per 300 frames')
    if args.json:
        record = {'families': families, 'params': params, 'detections': args.detections,
                  'ears_and_toes': not args.no_ears_and_toes, 'head_map': args.head_map,
                  'max_joint_std': args.max_joint_std,
                  'peer': {'binary': args.peer, 'settings': args.peer_settings,
                           'threads': args.peer_threads} if args.peer else None,
                  'wall_s': round(time.monotonic() - started, 1)}
        with open(args.json, 'w') as out:
            json.dump(record, out, indent=1)
        print(f'wrote {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
