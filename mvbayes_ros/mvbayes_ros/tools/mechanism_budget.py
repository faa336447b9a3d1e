# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""mechanism_budget: each mechanism beyond the paper, shipped against switched off.

    mechanism_budget [--only NAME ...] [--off-together NAME NAME ...]
                     [--benchmarks shelf,studio,family,family2] [--seeds 2]
                     [--row-seeds 1] [--shelf-last-frame 450] [--studio-scenes 2]
                     [--studio-frames 150] [--family entering_hidden] [--family-scenes 2]
                     [--family-frames 150] [--family2 reaching_past] [--family2-scenes 2]
                     [--family2-frames 150] [--head-map nose_first] [--frame-cache DIR]
                     [--json docs/benchmarks/mechanism_budget.json] [--markdown PATH]

Issue 20 item 5: a mechanism keeps its place only if it helps on Shelf 300-450, on the studio
and on a scene family nothing was tuned on. Every row of `MECHANISMS` is one mechanism and the
`TrackerConfig` values that switch it off (those of scripts/mutation_check.py's 'setting'
rows). Each row runs on three benchmarks, with one torch thread:

- shelf: the bundled Shelf frames 300..450 in-process (the node's config/shelf.yaml
  parameters, as `shelf_benchmark --in-process`), PCP of A1 and A3 and the number of track
  ids; score: the mean of A1 and A3;
- studio: the studio family's CHECK_SEEDS (the first `--studio-scenes`, `--studio-frames`
  frames each) with real detection statistics (shelf_measured, ears and toes, as
  `studio_benchmark`), mean MOTA and person ID switches over the scenes; score: MOTA;
- family: the same on a family nothing was tuned on (`--family`, its CHECK_SEEDS);
- family2: the same on a second untuned family (`--family2`).

`--off-together A B` adds a row with mechanisms A and B switched off at once (named 'A + B'):
a verdict that changes once another mechanism is off shows there, and so does a proposed
new default (every mechanism it switches off) against the shipped one.

The shipped row runs with tracker seeds 0..`--seeds`-1, every other row with
0..`--row-seeds`-1. The shipped score minus a row's (what switching the mechanism off loses)
is set against the seed noise: the standard deviation of the shipped row's seeds (at least
`MIN_NOISE`), scaled to the difference of the two means, times two. Per benchmark a
mechanism 'pays' (switching it off loses more than that), 'costs' (switching it off gains
more) or is 'neutral'; over the three its verdict is 'pays' (pays somewhere, costs nowhere),
'costs' (the reverse), 'mixed' or 'neutral'.

The JSON record is rewritten after every run (row, benchmark, seed): an interrupted run goes
on where it stopped when started again with the same settings, and runs benchmark by
benchmark, so that a partial record has whole columns. The markdown table is written at the
end (and by `--table-only` from a record). `--frame-cache DIR` keeps the rendered synthetic
frames on disk, so that each scene is rendered once for all rows (about 8 MB a frame).
"""
import argparse
from datetime import datetime, timezone
import json
from pathlib import Path
import pickle
import shlex
import shutil
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import benchmark_datasets as datasets
from ..data.head_map import HEAD_MAPS

SHIPPED = 'shipped'
MECHANISMS = (
    # (name, the TrackerConfig values that switch it off)
    ('wide candidates', {'refine_wide_fraction': 0.0}),
    ('move prior', {'refine_prior_std': 0.0}),
    ('exclusion prior', {'exclusion_radius': 0.0}),
    ('limb-length prior', {'limb_length_tolerance': 0.0}),
    ('own limb lengths', {'own_limb_margin': 0.0}),
    ('proposals', {'proposal_fraction': 0.0}),
    ('ray proposals', {'ray_proposal_radius': 0.0}),
    ('floor depth', {'floor_depth_gain': 0.0}),
    ('claimed peaks', {'claim_radius': 0.0}),
    ('one-view keeping', {'frames_kept_one_view': 0}),
    ('one-view confirmed', {'one_view_confirmed_frames': 0}),
    ('re-seeding', {'reseed_margin': 1e9}),
    ('re-acquire', {'reacquire_ray_distance': 0.0}),
    ('duplicate merge', {'merge_distance': 0.0}),
    ('body velocity', {'track_velocity': 0.0}),
    ('coverage pairs', {'coverage_pairs': False}),
)
SWITCHED_OFF = {
    # name: the values that switch on a mechanism the defaults leave off (its former default).
    # Its row, '<name> (on)', runs with these; its delta is on minus shipped (= on - off).
}
ON = ' (on)'
BENCHMARKS = ('shelf', 'studio', 'family', 'family2')
MIN_NOISE = {'shelf': 0.1, 'studio': 0.002, 'family': 0.002, 'family2': 0.002}
"""Smallest seed noise assumed per benchmark score (PCP points; MOTA): two seeds that happen
to agree do not make every difference significant."""
NOISE_FACTOR = 2.0
DEFAULT_JSON = Path('docs/benchmarks/mechanism_budget.json')


# -- benchmarks -------------------------------------------------------------------------------

def _digest(frames) -> float:
    """Return a number that changes with any change of the output poses (a fingerprint)."""
    total = 0.0
    for ids, joints in frames:
        joints = np.asarray(joints, float)
        total += float(np.nansum(joints)) + 1e-3 * float(np.sum(ids))
    return round(total, 6)


class ShelfBenchmark:
    """Shelf frames 300..last_frame in-process, as `shelf_benchmark --in-process`."""

    key = 'shelf'

    def __init__(self, last_frame: int, head_map: str):
        """Load the bundled session (frames are decoded on the first run)."""
        self.dataset = datasets.shelf_dataset(last_frame, None, True, head_map)
        self.base = {}
        for path in self.dataset.params_files:
            self.base.update(datasets.yaml_tracker_params(path))
        self.head_map = head_map
        self._inputs = None

    def settings(self) -> dict:
        """Return what a resumed run must share with the record."""
        return {'frames': [self.dataset.frames[0], self.dataset.frames[-1]],
                'head_map': self.head_map, 'base_params': self.base}

    def run(self, params: dict, seed: int) -> dict:
        """Track the session once; return PCP of A1 and A3, track ids and the score."""
        from ..core.build import build_tracker
        from .shelf_benchmark import score
        if self._inputs is None:
            self._inputs = list(datasets.frame_inputs(self.dataset))
        tracker = build_tracker(self.dataset.rig, {**self.base, **params, 'seed': seed})
        tracks = {}
        for frame, _, frame_fields in self._inputs:
            estimates = tracker.step(frame_fields)
            ids = np.array([e.track_id for e in estimates], int)
            joints = np.array([np.where(np.isfinite(e.joints), e.joints, np.nan)
                               for e in estimates]).reshape(len(ids), -1, 3)
            tracks[frame] = (ids, joints)
        pcp, _ = score(tracks, self.dataset)
        a1, a3 = float(pcp.per_actor.get(0, np.nan)), float(pcp.per_actor.get(2, np.nan))
        track_ids = len({int(i) for ids, _ in tracks.values() for i in ids})
        return {'score': (a1 + a3) / 2, 'A1': a1, 'A3': a3, 'track_ids': track_ids,
                'digest': _digest(tracks.values())}


class _CachedScene:
    """A synthetic scene whose rendered frames are kept on disk (rendered once for all rows)."""

    def __init__(self, scene, folder: Path):
        self._scene, self._folder = scene, folder
        folder.mkdir(parents=True, exist_ok=True)

    def __len__(self):
        return len(self._scene)

    def __getattr__(self, name):
        return getattr(self._scene, name)

    def frame(self, t: int):
        path = self._folder / f'{t:05d}.pkl'
        if path.exists():
            with open(path, 'rb') as handle:
                return pickle.load(handle)
        frame = self._scene.frame(t)
        partial = path.with_suffix('.part')
        with open(partial, 'wb') as handle:
            pickle.dump(frame, handle, protocol=pickle.HIGHEST_PROTOCOL)
        partial.replace(path)      # a killed run leaves no half-written frame behind
        return frame


class FamilyBenchmark:
    """A scene family's CHECK_SEEDS as `studio_benchmark` runs them (real detection statistics)."""

    def __init__(self, key: str, family: str, scenes: int, frames: Optional[int],
                 head_map: str, cache: Optional[Path] = None):
        """Pick the first `scenes` CHECK_SEEDS of `family`, `frames` frames each."""
        from ..data.families import load_family
        self.key, self.family_name = key, family
        self.family = load_family(family)
        self.scene_seeds = list(self.family.CHECK_SEEDS)[:scenes]
        if not self.scene_seeds or scenes < 1:
            raise ValueError(f'{key}: at least one scene of {family} must be run')
        self.frames = frames or self.family.DEFAULT_FRAMES
        self.head_map = head_map
        self.cache = cache
        self._scenes = {}

    def settings(self) -> dict:
        """Return what a resumed run must share with the record."""
        return {'family': self.family_name, 'check_seeds': self.scene_seeds,
                'frames': self.frames, 'head_map': self.head_map,
                'detections': 'shelf_measured', 'ears_and_toes': True}

    def _scene(self, seed: int):
        if seed not in self._scenes:
            from .studio_benchmark import build_scene
            scene = build_scene(self.family, seed, self.frames, 'shelf_measured', True,
                                self.head_map)
            truth = scene.ground_truth()
            if self.cache is not None:
                scene = _CachedScene(scene, self.cache / f'{self.family_name}_{seed}_'
                                     f'{self.frames}_{self.head_map}')
            self._scenes[seed] = (scene, truth)
        return self._scenes[seed]

    def run(self, params: dict, seed: int) -> dict:
        """Track every scene once; return mean MOTA, person ID switches and the score."""
        from ..evaluation.family_score import combine_scenes, score_scene
        from .scene_runs import run_tracker
        from .tracking_benchmark import MAX_JOINT_STD
        scores, outputs = [], []
        for scene_seed in self.scene_seeds:
            scene, truth = self._scene(scene_seed)
            predictions, ms = run_tracker(scene, {**params, 'seed': seed}, max_std=MAX_JOINT_STD)
            scores.append(score_scene(truth, predictions, ms))
            outputs.extend(predictions)
        combined = combine_scenes(scores)
        return {'score': combined['mota'], 'mota': combined['mota'],
                'switches': combined['person_id_switches'],
                'mota_per_scene': combined['mota_per_scene'], 'digest': _digest(outputs)}


# -- the record -------------------------------------------------------------------------------

JOINT = ' + '
"""Joins the names of mechanisms switched off together into one row's name."""


def row_overrides(name: str) -> dict:
    """Return the overrides of a row: one mechanism's, or those of 'a + b' merged."""
    if name.endswith(ON) and name[:-len(ON)] in SWITCHED_OFF:
        return dict(SWITCHED_OFF[name[:-len(ON)]])
    known = dict(MECHANISMS)
    parts = [] if name == SHIPPED else name.split(JOINT)
    unknown = sorted(set(parts) - set(known))
    if unknown:
        raise ValueError(f'unknown mechanisms {unknown}; known: {", ".join(known)}')
    merged = {}
    for part in parts:
        merged.update(known[part])
    return merged


def rows_of(only: Optional[Sequence[str]] = None,
            together: Sequence[Sequence[str]] = ()):
    """Return (name, overrides) of the shipped row, the mechanisms and the joint rows.

    The mechanisms are those named in `only` (all; none when only `together` is given); each
    group of `together` is one row that switches its mechanisms off at once.
    """
    names = [name for name, _ in MECHANISMS]
    unknown = sorted(set(only or ()) - set(names))
    if unknown:
        raise ValueError(f'unknown mechanisms {unknown}; known: {", ".join(names)}')
    chosen = [] if together and not only else \
        [(n + ON, SWITCHED_OFF[n]) if n in SWITCHED_OFF else (n, o)
         for n, o in MECHANISMS if not only or n in only]
    for group in together:
        if len(set(group)) < 2 or set(group) - set(names):
            raise ValueError(f'--off-together needs two known mechanisms or more, not {group}')
        name = JOINT.join(n for n in names if n in group)       # the table's order
        chosen.append((name, row_overrides(name)))
    return [(SHIPPED, {})] + chosen


def load_record(path: Path, settings: dict) -> dict:
    """Return the record at `path` if made with `settings` (per benchmark), else a new one."""
    record = {'settings': settings, 'runs': {}, 'commands': []}
    if path.exists():
        old = json.loads(path.read_text())
        for key, value in settings.items():
            if key in old.get('settings', {}) and old['settings'][key] != value:
                raise ValueError(f'{path}: made with other {key} settings '
                                 f'({old["settings"][key]}); give another --json or remove it')
        record['settings'] = {**old.get('settings', {}), **settings}
        record['runs'] = old.get('runs', {})
        record['commands'] = old.get('commands', [])
    return record


def merge_record(record: dict, other: dict, origin: str) -> None:
    """Add the runs of `other` to `record`; their shared benchmarks must have equal settings."""
    for key, value in other.get('settings', {}).items():
        if key in record['settings'] and record['settings'][key] != value:
            raise ValueError(f'{origin}: other {key} settings than the record')
        record['settings'][key] = value
    record['runs'].update(other.get('runs', {}))
    record['commands'] = record.get('commands', []) + [
        c for c in other.get('commands', []) if c not in record.get('commands', [])]


def run_key(row: str, benchmark: str, seed: int) -> str:
    """Key of one run in the record."""
    return f'{row}|{benchmark}|{seed}'


def row_runs(record: dict, row: str, benchmark: str) -> List[dict]:
    """Return the finished runs of a row on a benchmark, by seed."""
    runs = record['runs']
    found = [(int(k.rsplit('|', 1)[1]), v) for k, v in runs.items()
             if k.rsplit('|', 1)[0] == f'{row}|{benchmark}']
    return [v for _, v in sorted(found)]


def verdict_on(shipped: List[dict], off: List[dict], benchmark: str,
               switched_on: bool = False) -> Optional[dict]:
    """Shipped against a row on one benchmark: delta (on - off), margin and verdict.

    The delta is shipped - row, or row - shipped for a row that switches on a mechanism the
    defaults leave off (`switched_on`).
    """
    if not shipped or not off:
        return None
    ship = np.array([r['score'] for r in shipped], float)
    cut = np.array([r['score'] for r in off], float)
    noise = max(float(ship.std(ddof=1)) if len(ship) > 1 else 0.0, MIN_NOISE[benchmark])
    margin = NOISE_FACTOR * noise * float(np.sqrt(1.0 / len(ship) + 1.0 / len(cut)))
    delta = float(ship.mean() - cut.mean()) * (-1.0 if switched_on else 1.0)
    verdict = 'pays' if delta > margin else 'costs' if delta < -margin else 'neutral'
    # The same output poses as the shipped run of the same seed: the mechanism never acted.
    identical = all(o.get('digest') is not None and o.get('digest') == s.get('digest')
                    for o, s in zip(off, shipped))
    return {'delta': delta, 'margin': margin, 'noise': noise, 'verdict': verdict,
            'identical': identical}


def overall_verdict(verdicts: Sequence[Optional[str]]) -> str:
    """Return one word over the benchmarks: pays, costs, mixed or neutral ('-': none run)."""
    present = [v for v in verdicts if v]
    if not present:
        return '-'
    pays, costs = 'pays' in present, 'costs' in present
    word = 'mixed' if pays and costs else 'pays' if pays else 'costs' if costs else 'neutral'
    return word if len(present) == len(verdicts) else f'{word} (partial)'


def budget_rows(record: dict, benchmarks: Sequence[str]) -> List[dict]:
    """Return the table as data: per row the mean figures, deltas and verdicts."""
    together = sorted({k.split('|')[0] for k in record['runs'] if JOINT in k.split('|')[0]},
                      key=lambda n: (n.count(JOINT), n))
    names = [SHIPPED] + [n + ON if n in SWITCHED_OFF else n for n, _ in MECHANISMS]
    names += [n for n, _ in MECHANISMS if n in SWITCHED_OFF] + together    # older records
    rows = []
    for name in names:
        entry = {'row': name, 'benchmarks': {}}
        if not any(row_runs(record, name, b) for b in benchmarks):
            continue
        for bench in benchmarks:
            runs = row_runs(record, name, bench)
            figures = {k: float(np.mean([r[k] for r in runs])) for k in
                       (('A1', 'A3', 'track_ids') if bench == 'shelf' else ('mota', 'switches'))
                       } if runs else {}
            figures['seeds'] = len(runs)
            if name != SHIPPED:
                figures['vs_shipped'] = verdict_on(row_runs(record, SHIPPED, bench), runs, bench,
                                                   name.endswith(ON))
            entry['benchmarks'][bench] = figures
        if name != SHIPPED:
            entry['verdict'] = overall_verdict(
                [(entry['benchmarks'][b].get('vs_shipped') or {}).get('verdict')
                 for b in benchmarks])
        rows.append(entry)
    return rows


def _cell(value, form):
    return '-' if value is None or (isinstance(value, float) and np.isnan(value)) \
        else format(value, form)


def markdown_table(record: dict, benchmarks: Sequence[str]) -> str:
    """Return the markdown table: figures per benchmark, shipped minus off, verdicts."""
    head = ['mechanism', 'off']
    for bench in benchmarks:
        figures = 'A1 / A3' if bench == 'shelf' else 'MOTA'
        counts = 'ids' if bench == 'shelf' else 'switches'
        head += [f'{bench} {figures} (seeds)', f'{bench} {counts}',
                 f'{bench} on - off (margin)', bench]
    head.append('verdict')
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * (len(head))]
    for row in budget_rows(record, benchmarks):
        name = row['row']
        off = ', '.join(f'{k}: {v:g}' if not isinstance(v, bool) else f'{k}: {str(v).lower()}'
                        for k, v in row_overrides(name).items()) or '-'
        off = f'on: {off}' if name.endswith(ON) else off
        cells = [name, off]
        for bench in benchmarks:
            f = row['benchmarks'][bench]
            vs = f.get('vs_shipped')
            form = '.2f' if bench == 'shelf' else '.4f'
            same = ', output = shipped' if vs and vs['identical'] else ''
            compare = [f'{vs["delta"]:+{form}} ({vs["margin"]:{form}}{same})', vs['verdict']] \
                if vs else ['-', '-']
            if bench == 'shelf':
                cells += [f'{_cell(f.get("A1"), ".2f")} / {_cell(f.get("A3"), ".2f")} '
                          f'({f["seeds"]})', _cell(f.get('track_ids'), '.1f')] + compare
            else:
                cells += [f'{_cell(f.get("mota"), ".4f")} ({f["seeds"]})',
                          _cell(f.get('switches'), '.1f')] + compare
        cells.append(row.get('verdict', '(reference)'))
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def describe(record: dict) -> str:
    """Return what was run, for the markdown file."""
    s = record['settings']
    parts = []
    if 'shelf' in s:
        parts.append(f'shelf: Shelf frames {s["shelf"]["frames"][0]}..{s["shelf"]["frames"][1]}'
                     f' in-process, A1 / A3 PCP, head map {s["shelf"]["head_map"]}')
    for key in ('studio', 'family', 'family2'):
        if key in s:
            f = s[key]
            parts.append(f'{key}: family {f["family"]}, CHECK seeds {f["check_seeds"]}, '
                         f'{f["frames"]} frames each, shelf_measured detections with ears and '
                         f'toes, head map {f["head_map"]}, mean MOTA')
    return '\n'.join(f'- {p}' for p in parts)


# -- main -------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='mechanism_budget', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--only', nargs='+', metavar='NAME', help='these mechanisms only')
    parser.add_argument('--list', action='store_true', help='list the mechanisms and exit')
    parser.add_argument('--benchmarks', default=','.join(BENCHMARKS),
                        help='comma-separated, of shelf, studio, family, family2 '
                             '(default all)')
    parser.add_argument('--seeds', type=int, default=2,
                        help='tracker seeds of the shipped row (>= 2: they give the noise)')
    parser.add_argument('--row-seeds', type=int, default=1,
                        help='tracker seeds of every other row (default 1)')
    parser.add_argument('--shelf-last-frame', type=int, default=datasets.SHELF_LAST)
    parser.add_argument('--studio-scenes', type=int, default=2)
    parser.add_argument('--studio-frames', type=int, default=150)
    parser.add_argument('--family', default='entering_hidden',
                        help='the family nothing was tuned on (its CHECK_SEEDS are run)')
    parser.add_argument('--family-scenes', type=int, default=2)
    parser.add_argument('--family-frames', type=int, default=150)
    parser.add_argument('--family2', default='reaching_past',
                        help='a second family nothing was tuned on (benchmark family2)')
    parser.add_argument('--family2-scenes', type=int, default=2)
    parser.add_argument('--family2-frames', type=int, default=150)
    parser.add_argument('--off-together', nargs='+', action='append', default=[],
                        metavar='NAME', help='one more row with these mechanisms switched off '
                        'at once (repeatable; alone, without --only, no single rows)')
    parser.add_argument('--head-map', choices=HEAD_MAPS, default='nose_first')
    parser.add_argument('--frame-cache', metavar='DIR',
                        help='keep rendered synthetic frames here (removed at the end unless '
                             '--keep-cache)')
    parser.add_argument('--keep-cache', action='store_true')
    parser.add_argument('--json', default=str(DEFAULT_JSON), help='the record (resumed)')
    parser.add_argument('--markdown', default=None,
                        help='the table (default: the record with .md)')
    parser.add_argument('--table-only', action='store_true',
                        help='write the table from the record, run nothing')
    parser.add_argument('--merge', nargs='+', default=[], metavar='JSON',
                        help='with --table-only: first add the runs of these records (e.g. '
                             'of a benchmark run in another process)')
    return parser


def make_benchmarks(args, names: Sequence[str]) -> Dict[str, object]:
    """Return the benchmark objects named."""
    cache = Path(args.frame_cache) if args.frame_cache else None
    made = {}
    for name in names:
        if name == 'shelf':
            made[name] = ShelfBenchmark(args.shelf_last_frame, args.head_map)
        elif name == 'studio':
            made[name] = FamilyBenchmark('studio', 'studio', args.studio_scenes,
                                         args.studio_frames, args.head_map, cache)
        elif name == 'family':
            made[name] = FamilyBenchmark('family', args.family, args.family_scenes,
                                         args.family_frames, args.head_map, cache)
        else:
            made[name] = FamilyBenchmark('family2', args.family2, args.family2_scenes,
                                         args.family2_frames, args.head_map, cache)
    return made


def write_outputs(record: dict, json_path: Path, markdown_path: Path,
                  benchmarks: Sequence[str]) -> str:
    """Write the record and the markdown table; return the table."""
    table = markdown_table(record, benchmarks)
    record['table'] = budget_rows(record, benchmarks)
    # Provenance as the records index reads it (tools/regenerate_records.record_status).
    commands = record.get('commands') or ['mechanism_budget']
    record['command'] = commands[0]
    record['date'] = datetime.now(timezone.utc).isoformat(timespec='seconds')
    json_path.write_text(json.dumps(record, indent=1))
    run = '\n'.join(f'    {c}' for c in commands)
    markdown_path.write_text(
        '# Mechanism budget (issue 20 item 5)\n\nWritten by `mechanism_budget` '
        '(tools/mechanism_budget.py); do not edit by hand. On minus off above the margin: the '
        'mechanism pays. The verdicts and their reading: docs/tracker.md, "The mechanism '
        f'budget".\n\n{describe(record)}\n\nRun as:\n\n{run}\n\n{table}\n')
    return table


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the rows not yet in the record, benchmark by benchmark; write record and table."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.list:
        for name, overrides in MECHANISMS:
            print(f'{name:20s} {overrides}')
        return 0
    benchmarks = [b.strip() for b in args.benchmarks.split(',') if b.strip()]
    if not benchmarks or set(benchmarks) - set(BENCHMARKS):
        parser.error(f'--benchmarks: of {", ".join(BENCHMARKS)}')
    if args.seeds < 1 or args.row_seeds < 1:
        parser.error('--seeds and --row-seeds must be >= 1')
    json_path = Path(args.json)
    markdown_path = Path(args.markdown) if args.markdown else json_path.with_suffix('.md')
    json_path.parent.mkdir(parents=True, exist_ok=True)
    try:
        rows = rows_of(args.only, args.off_together)
        if args.table_only:
            record = json.loads(json_path.read_text()) if json_path.exists() else \
                {'settings': {}, 'runs': {}}
            for other in args.merge:
                merge_record(record, json.loads(Path(other).read_text()), other)
            print(write_outputs(record, json_path, markdown_path, benchmarks))
            return 0
        made = make_benchmarks(args, benchmarks)
        record = load_record(json_path, {k: b.settings() for k, b in made.items()})
        command = shlex.join(['mechanism_budget'] + list(sys.argv[1:] if argv is None else argv))
        if command not in record.setdefault('commands', []):
            record['commands'].append(command)
    except (ValueError, TypeError, OSError) as err:
        print(f'mechanism_budget: error: {err}', file=sys.stderr)
        return 2
    print(f'mechanism_budget: {len(rows)} rows on {", ".join(benchmarks)}; record {json_path}',
          flush=True)
    for bench in benchmarks:
        for name, overrides in rows:
            seeds = args.seeds if name == SHIPPED else args.row_seeds
            for seed in range(seeds):
                key = run_key(name, bench, seed)
                if key in record['runs']:
                    continue
                started = time.monotonic()
                result = made[bench].run({**overrides, 'num_threads': 1}, seed)
                result['wall_s'] = round(time.monotonic() - started, 1)
                record['runs'][key] = result
                write_outputs(record, json_path, markdown_path, benchmarks)
                shown = ', '.join(f'{k} {v:.4g}' for k, v in result.items()
                                  if isinstance(v, (int, float)) and k != 'digest')
                print(f'{name} | {bench} | seed {seed}: {shown}', flush=True)
    table = write_outputs(record, json_path, markdown_path, benchmarks)
    print(table)
    if args.frame_cache and not args.keep_cache:
        shutil.rmtree(args.frame_cache, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
