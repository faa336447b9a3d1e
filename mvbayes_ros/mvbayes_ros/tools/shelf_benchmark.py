# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""shelf_benchmark: a recording replayed through the tracker node, scored with PCP (and MOT).

    shelf_benchmark [--output out/shelf/tracks.jsonl] [--runs 10] [--seed 0]
                    [--param name:=value ...] [--figure out/shelf.png] [--in-process]
    shelf_benchmark --dataset DIR --output out/mine.jsonl [--params-file mine.yaml]
    shelf_benchmark --dataset campus_synthetic --output out/campus.jsonl [--scene-seed 0]

`--dataset` (`tools.benchmark_datasets`): `shelf` (default, the bundled session, frames
300..450 in its own numbering, config/shelf.yaml), any folder DIR in the Shelf detection
layout (`data.detection_layout`: calibration.json, detections/<camera>.txt, optional ground
truth; any cameras, frames and image size; frames numbered from 0), or `campus_synthetic`
(synthetic people before the real Campus cameras, written in that layout to `--scene-dir`,
then run as a DIR with config/campus.yaml). With ground truth, PCP per person (Shelf: actors
A1..A3; a DIR: per ground-truth id) and, for a DIR, CLEAR MOT (`evaluation.mot`); without,
tracks and latency only. `--params-file` adds a node parameter file (in-process: its
tracker section and model choices).

Node mode (default), as in real use, three processes talking over DDS:
  replay (`ros.replay`, the bag from `convert_dataset`) -> tracker node (`ros.tracker_node`,
  with config/default.yaml + config/shelf.yaml) -> record (`ros.exporter`, JSON Lines).
Replay runs in lock step by default: after each frame it waits for the tracker's answer (at
most real time), so every frame is tracked however slow the machine; `--realtime` replays at
25 Hz x `--rate` without waiting, and the node drops what it cannot keep up with. The pipeline
runs in its own ROS domain (`--domain-id`, random by default) limited to this host, so it does
not disturb, and is not disturbed by, other ROS graphs. With Fast DDS (the default RMW) the
children get a profile with a 32 MB shared-memory segment (written beside `--output`), since
a Shelf part-field message (0.5 MB) does not fit the default one; a profile of the user's own
(FASTRTPS_DEFAULT_PROFILES_FILE) is left alone, and `--no-dds-profile` turns it off.

`--in-process` drives the core tracker (`core.build.build_tracker`) directly on the same
frames (the same uint8-quantised part fields the bag carries): fast ablations, no DDS.

The bag (`--bag`; Shelf: out/shelf_bag, a DIR: beside `--output`) is built from the
detections when missing, too short or (a DIR) made from other files. Shelf frames 300..450
are tracked and scored: the frames with ground truth, with the standard protocol of
docs/data_formats.md (`evaluation.pcp`): per actor A1, A3, aAvg and gAvg, per run and as
mean and standard deviation over `--runs` seeds (seed, seed + 1, ...).
With `--ground-truth` (the public actorsGT.mat or the Shelf text layout) Shelf frames 300..600
are tracked and scored, actors A1..A3 (`benchmark_datasets.shelf_dataset`). `--consistency DIR`
writes the ground-truth-free consistency report of the first run (`tools.consistency_report`).
Latency per frame: node mode, from the replay publishing a frame's last message to the
recorder receiving the tracker's answer; in-process, the tracker's step time.

`--param name:=value` overrides a tracker parameter (YAML value syntax). In node mode a
`TrackerConfig` field goes to the node as `tracker.<name>`, anything else under its own name;
in-process every name goes to `build_tracker` (TrackerConfig fields and its model choices such
as motion_model:=zero_velocity).

`--check` exits with status 3 when the mean over the runs misses the dataset's goal
(`tools.benchmark_goals`: Shelf A1 >= 99.0 and A3 >= 96.5, synthetic Campus aAvg >= 90.0;
`--goal NAME=VALUE` sets others, e.g. for a DIR).

`--ablations` runs the configurations of the paper's Table 3 (only initialisation, without
resampling, without refinement, zero-velocity and Gaussian prediction, prediction without
dropout) and analytic against learned subtraction, each with `--runs` seeds, and prints one
table beside the paper's Shelf A1/A3 figures. `--smooth-sigma S` scores after temporal Gaussian
smoothing of the tracks, as the paper's evaluation does (default off: raw tracks).
"""
import argparse
from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional

import numpy as np

from . import benchmark_datasets as datasets
from .benchmark_datasets import config_dir, frame_inputs, quantise_uint8  # noqa: F401
from .cli_params import add_param_argument, parse_param, parse_params  # noqa: F401
from .frame_accounting import describe, unaccounted_frames
from ..core.skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS
from ..data import bags
from ..data.head_map import DEFAULT_HEAD_MAP, HEAD_MAPS
from ..evaluation.pcp import evaluate_pcp, PCPResult

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parents[2]
FIRST_SCORED, LAST_SCORED = datasets.SHELF_FIRST, datasets.SHELF_LAST
FRAME_RATE = 25.0


@dataclass
class RunResult:
    """One run: its tracks file, PCP and per-frame latencies (seconds)."""

    seed: int
    tracks_path: Path
    pcp: Optional[PCPResult]         # None without ground truth
    latencies: np.ndarray
    frames_with_output: int
    wall_seconds: float
    extra: Dict[str, float] = field(default_factory=dict)
    mot: object = None               # evaluation.mot.TrackingReport, or None
    timings: object = None           # in-process: tools.stage_timing.StageTimings


# -- parameters -------------------------------------------------------------------------------

def node_parameter_args(params: Dict[str, object]) -> List[str]:
    """ROS arguments for the tracker node: TrackerConfig fields get the 'tracker.' prefix."""
    from dataclasses import fields
    from ..core.tracker import TrackerConfig
    config_fields = {f.name for f in fields(TrackerConfig)}
    args = []
    for name, value in params.items():
        key = f'tracker.{name}' if name in config_fields else name
        args += ['-p', f'{key}:={_ros_value(value)}']
    return args


def _ros_value(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_ros_value(v) for v in value) + ']'
    return str(value)


# -- data -------------------------------------------------------------------------------------

def read_tracks(path: Path):
    """Read exporter JSON Lines: {frame: (ids (P,), joints (P, 14, 3) NaN where absent)}."""
    frames = {}
    with open(path) as handle:
        for number, line in enumerate(handle, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                ids = [int(t['id']) for t in record['tracks']]
                joints = np.full((len(ids), NUM_JOINTS, 3), np.nan)
                for p, track in enumerate(record['tracks']):
                    for name, xyz in track['joints'].items():
                        joints[p, JOINT_INDEX[name]] = xyz
            except (ValueError, KeyError, TypeError) as err:
                raise ValueError(f'{path}:{number}: not an exporter record: {err}') from err
            if record['frame'] is not None:
                frames[int(record['frame'])] = (np.array(ids, int), joints)
    return frames


def write_record(handle, frame: int, stamp: float, estimates):
    """Write one exporter-format line for core TrackEstimates (in-process mode)."""
    tracks = []
    for est in estimates:
        joints, std = {}, {}
        for j, name in enumerate(JOINT_NAMES):
            if np.isfinite(est.joints[j]).all():
                joints[name] = [float(v) for v in est.joints[j]]
                std[name] = float(est.std[j]) if np.isfinite(est.std[j]) else None
        tracks.append({'id': int(est.track_id), 'joints': joints, 'std': std})
    handle.write(json.dumps({'frame': frame, 'stamp': stamp, 'tracks': tracks}) + '\n')


def smooth_tracks(tracks, sigma: float):
    """Gaussian-smooth every track's joints over time (sigma in frames; 0: unchanged).

    The paper evaluates with the temporal smoothing of Tanke and Gall; this is that
    post-processing, offline (non-causal), per track over its consecutive frames.
    """
    if not sigma > 0:
        return tracks
    from scipy.ndimage import gaussian_filter1d
    frames = sorted(tracks)
    by_id: Dict[int, Dict[int, np.ndarray]] = {}
    for frame in frames:
        for track_id, pose in zip(*tracks[frame]):
            by_id.setdefault(int(track_id), {})[frame] = pose
    smoothed = {f: (tracks[f][0], tracks[f][1].copy()) for f in frames}
    for track_id, poses in by_id.items():
        times = sorted(poses)
        # Split into runs of consecutive frames: no smoothing across gaps.
        breaks = np.flatnonzero(np.diff(times) != 1) + 1
        for run in np.split(np.array(times), breaks):
            stack = np.stack([poses[f] for f in run])          # (T, 14, 3)
            finite = np.isfinite(stack)
            weights = gaussian_filter1d(finite.astype(float), sigma, axis=0, mode='nearest')
            values = gaussian_filter1d(np.where(finite, stack, 0.0), sigma, axis=0,
                                       mode='nearest')
            with np.errstate(invalid='ignore', divide='ignore'):
                result = np.where(finite, values / weights, np.nan)
            for frame, pose in zip(run, result):
                ids = smoothed[frame][0]
                smoothed[frame][1][int(np.flatnonzero(ids == track_id)[0])] = pose
    return smoothed


def score(tracks, dataset, sigma: float = 0.0):
    """PCP over the dataset's ground-truth frames, CLEAR MOT where it has tracking truth.

    Returns (PCPResult or None, evaluation.mot.TrackingReport or None); `dataset` is a
    `benchmark_datasets.BenchmarkDataset` (its truth covers only the tracked frames).
    """
    tracks = smooth_tracks(tracks, sigma)
    pcp = None
    if dataset.has_ground_truth:
        predictions = {f: joints for f, (_, joints) in tracks.items()}
        pcp = evaluate_pcp(predictions, dataset.pcp_truth, actors=dataset.pcp_actors,
                           frames=sorted(dataset.pcp_truth))
    mot = None
    if dataset.tracking_truth:
        from ..data.detection_layout import annotated_joints
        from ..evaluation.mot import DEFAULT_JOINTS, evaluate_tracking
        frames = sorted(dataset.tracking_truth)
        empty = (np.zeros(0, int), np.zeros((0, NUM_JOINTS, 3)))
        truth = [dataset.tracking_truth[f] for f in frames]
        predicted = [tracks.get(f, empty) for f in frames]
        mot = evaluate_tracking(truth, predicted,
                                joints=annotated_joints(dataset.tracking_truth, DEFAULT_JOINTS))
    return pcp, mot


# -- node mode --------------------------------------------------------------------------------

# Fast DDS's default shared-memory segment (0.5 MB) cannot hold one 0.5 MB Shelf part-field
# message, so they would go over fragmented UDP, where a lost fragment stalls a reliable reader
# for a heartbeat period (seconds) and the tracker sees incomplete frames. A larger segment
# keeps the five cameras of a frame in shared memory; UDP stays for discovery and other hosts.
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def dds_profile_env() -> dict:
    """Environment that gives Fast DDS children the large-data profile, unless the user set one.

    Empty when another RMW is selected or a profile file is already configured.
    """
    if any(os.environ.get(v) for v in PROFILE_VARIABLES):
        return {}
    if os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') != 'rmw_fastrtps_cpp':
        return {}
    path = config_dir() / 'fastdds_large_data.xml'
    return {v: str(path) for v in PROFILE_VARIABLES}


def _child_env(domain_id: int, extra: dict = None) -> dict:
    env = dict(os.environ)
    env.update(extra or {})
    env['PYTHONPATH'] = os.pathsep.join(
        p for p in [str(PACKAGE_SOURCE_DIR), env.get('PYTHONPATH', '')] if p)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _stop(process: subprocess.Popen, timeout: float = 10.0):
    """Ask a child to stop with SIGINT (clean rclpy shutdown), kill it if it hangs."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def run_node(bag: Path, out: Path, seed: int, params: dict, args, log=print) -> RunResult:
    """One run through replay -> tracker node -> record as separate processes."""
    workdir = out.parent
    publish_log = workdir / f'{out.stem}.published.jsonl'
    timing = workdir / f'{out.stem}.timing.jsonl'
    ready = workdir / f'{out.stem}.record_ready.json'
    step_report = workdir / f'{out.stem}.step_report.json'
    env = _child_env(args.domain_id, {} if args.no_dds_profile else dds_profile_env())
    python = sys.executable
    dataset = args.benchmark
    rate = dataset.frame_rate
    files = [config_dir() / 'default.yaml'] + list(dataset.params_files) \
        + [write_dataset_parameters(workdir / f'{out.stem}.dataset.yaml', dataset)] \
        + [Path(p) for p in args.params_file]
    logs = {name: open(workdir / f'{out.stem}.{name}.log', 'w')
            for name in ('tracker', 'record', 'replay')}
    tracker_cmd = [python, '-m', args.tracker_module, '--ros-args']
    for path in files:
        tracker_cmd += ['--params-file', str(path)]
    tracker_cmd += ['-p', f'seed:={seed}',
                    # A recording should arrive complete: a best-effort reader loses whole
                    # 0.5 MB part-field messages when a fragment drops (--param overrides).
                    '-p', 'qos_reliability:=reliable']
    if not args.realtime:
        # In lock step the cameras pause while the tracker works: not a dead camera; and a
        # frame is complete once its five 0.5 MB messages are through, which may take longer
        # than the live default wait (0.1 s) on a loaded machine.
        tracker_cmd += ['-p', f'sync_camera_timeout:={args.step_timeout + 5.0}',
                        '-p', 'sync_max_delay:=2.0']
    tracker_cmd += node_parameter_args(params)
    stages = workdir / f'{out.stem}.stages.jsonl'
    if args.timing:
        tracker_cmd += ['-p', f'stage_timing_file:={stages}']
    record_cmd = [python, '-m', 'mvbayes_ros.ros.exporter', '--output', str(out),
                  '--frame-topic', bags.FRAME_TOPIC, '--frame-rate', str(rate),
                  '--timing', str(timing), '--timeout', str(args.timeout),
                  '--ready-file', str(ready)]
    end = (dataset.frames[-1] - dataset.frames[0] + 0.5) / rate
    replay_cmd = [python, '-m', 'mvbayes_ros.ros.replay', str(bag), '--rate', str(args.rate),
                  '--end', f'{end:.4f}', '--wait-for-subscribers', '1', '--wait-topics', '*',
                  '--wait-timeout', str(args.timeout), '--delay', '1.5',
                  '--publish-log', str(publish_log),
                  # Start once the recorder is matched to the tracker's output (replay
                  # itself checks its own publishers and, in lock step, the answer topic).
                  '--wait-ready-file', str(ready)]
    if not args.realtime:
        replay_cmd += ['--step-topic', '/skeletons', '--step-timeout',
                       str(args.step_timeout), '--step-report', str(step_report)]
    began = time.monotonic()
    tracker = subprocess.Popen(tracker_cmd, env=env, stdout=logs['tracker'],
                               stderr=subprocess.STDOUT)
    record = subprocess.Popen(record_cmd, env=env, stdout=logs['record'],
                              stderr=subprocess.STDOUT)
    replay = None
    try:
        replay = subprocess.Popen(replay_cmd, env=env, stdout=logs['replay'],
                                  stderr=subprocess.STDOUT)
        # Watch all three: a child that dies early (bad parameters, missing weights) ends the
        # run at once with its log instead of a timeout.
        while replay.poll() is None:
            for name, child in (('tracker node', tracker), ('recorder', record)):
                if child.poll() is not None:
                    log_path = logs['tracker' if child is tracker else 'record'].name
                    raise RuntimeError(f'{name} exited with {child.returncode}:\n'
                                       f'{_tail(log_path)}\n(full log: {log_path})')
            if time.monotonic() - began > args.timeout:
                raise RuntimeError(f'run timed out after {args.timeout} s')
            time.sleep(0.2)
        if replay.returncode != 0:
            raise RuntimeError(f'replay failed (exit {replay.returncode}):\n'
                               f'{_tail(logs["replay"].name)}')
        time.sleep(args.drain)  # answers still on their way (real-time mode)
    finally:
        if replay is not None:
            _stop(replay)
        _stop(record)
        _stop(tracker)
        for handle in logs.values():
            handle.close()
    wall = time.monotonic() - began
    if not out.is_file():
        raise RuntimeError(f'the recorder wrote nothing; see {workdir / out.stem}.record.log')
    latencies = _join_latency(publish_log, timing, rate)
    extra = {}
    if not args.realtime:
        missing = unaccounted_frames(dataset.frames, out, step_report, rate)
        extra['frames_not_tracked'] = float(len(missing))
        if missing:
            log(f'lock step, seed {seed}: {describe(missing)}')
    result = _finish_run(seed, out, latencies, wall, args, extra)
    if args.timing and stages.is_file():
        from .stage_timing import StageTimings
        result.timings = StageTimings.from_node_log(stages)
    return result


def write_dataset_parameters(path: Path, dataset) -> Path:
    """Node parameter file of the dataset: its cameras (in the bag's order), its calibration."""
    import yaml
    values = {'cameras': [str(c.name) for c in dataset.rig.cameras],
              'calibration_file': str(Path(dataset.calibration_file).resolve())}
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': values}}))
    return path


def _tail(path, lines: int = 8) -> str:
    try:
        return '\n'.join(Path(path).read_text(errors='replace').splitlines()[-lines:])
    except OSError:
        return ''


def _join_latency(publish_log: Path, timing: Path, rate: float = FRAME_RATE) -> np.ndarray:
    published = {}
    if publish_log.is_file():
        for line in publish_log.read_text().splitlines():
            entry = json.loads(line)
            published[round(entry['stamp'] * rate)] = entry['published']
    latencies = []
    if timing.is_file():
        for line in timing.read_text().splitlines():
            entry = json.loads(line)
            key = round(entry['stamp'] * rate)
            if key in published:
                latencies.append(entry['received'] - published[key])
    return np.array(latencies)


def _finish_run(seed, out, latencies, wall, args, extra=None) -> RunResult:
    """Score a run's tracks file against `args.benchmark` (a BenchmarkDataset)."""
    tracks = read_tracks(out)
    pcp, mot = score(tracks, args.benchmark, args.smooth_sigma)
    tracked = set(args.benchmark.frames)
    in_range = sum(1 for f in tracks if f in tracked)
    return RunResult(seed, out, pcp, latencies, in_range, wall, extra or {}, mot)


# -- in-process mode --------------------------------------------------------------------------

def run_in_process(dataset, inputs, out: Path, seed: int, params: dict, args) -> RunResult:
    """One run of the core tracker on precomputed frames, writing the exporter's format.

    `dataset` gives the rig (a BenchmarkDataset or a data.shelf.ShelfDataset); the run is
    scored against `args.benchmark`.
    """
    from ..core.build import build_tracker
    from .stage_timing import StageTimings
    tracker = build_tracker(dataset.rig, dict(params, seed=seed))
    timings = StageTimings()
    began = time.monotonic()
    latencies = []
    with open(out, 'w') as handle:
        for frame, stamp, frame_fields in inputs:
            start = time.perf_counter()
            estimates = tracker.step(frame_fields)
            latencies.append(time.perf_counter() - start)
            timings.add(tracker, 1000.0 * latencies[-1])
            write_record(handle, frame, stamp, estimates)
    result = _finish_run(seed, out, np.array(latencies), time.monotonic() - began, args)
    result.timings = timings
    return result


# -- ablations --------------------------------------------------------------------------------

# (name, parameters, the paper's Shelf A1 and A3 PCP from its Table 3 or None)
ABLATIONS = (
    ('proposed', {}, (99.49, 97.83)),
    ('only pose initialisation', {'tracking': False}, (99.51, 97.69)),
    ('w/o pose resampling', {'resampling': False}, (97.47, 97.83)),
    ('w/o joint refinement', {'refinement': False}, (90.96, 91.89)),
    ('w/o pose prediction (zero velocity)', {'motion_model': 'zero_velocity'}, (99.16, 97.73)),
    ('pose prediction N(0, 0.01^2)', {'motion_model': 'gaussian', 'gaussian_motion_std': 0.01},
     (99.12, 97.71)),
    ('pose prediction w/o dropout', {'motion_dropout': 0.0}, (99.29, 97.76)),
    ('analytic subtraction', {'subtractor': 'analytic'}, None),
    ('learned subtraction', {'subtractor': 'learned'}, None),
)


def ablation_table(rows) -> str:
    """rows: (name, [RunResult] or a reason string, paper (A1, A3) or None)."""
    lines = [f'{"configuration":38s} {"A1":>13s} {"A3":>13s} {"mean":>13s} {"gAvg":>13s}'
             f'   paper A1 / A3']

    def cell(values):
        values = np.array(values, float)
        return f'{values.mean():6.2f}+-{values.std():5.2f}'
    for name, results, paper in rows:
        ref = f'{paper[0]:.2f} / {paper[1]:.2f}' if paper else '-'
        if isinstance(results, str):
            lines.append(f'{name:38s} {results:>55s}   {ref}')
            continue
        a1 = [r.pcp.per_actor.get(0, np.nan) for r in results]
        a3 = [r.pcp.per_actor.get(2, np.nan) for r in results]
        lines.append(f'{name:38s} {cell(a1):>13s} {cell(a3):>13s} '
                     f'{cell([r.pcp.aavg for r in results]):>13s} '
                     f'{cell([r.pcp.gavg for r in results]):>13s}   {ref}')
    return '\n'.join(lines)


def run_ablations(args, params, dataset, runner) -> str:
    """Run every ablation (on top of --param) with --runs seeds; return the table."""
    from ..core.build import default_parameters
    known = set(default_parameters())
    rows = []
    output = Path(args.output)
    for number, (name, overrides, paper) in enumerate(ABLATIONS):
        unknown = sorted(set(overrides) - known)
        if unknown:
            rows.append((name, f'not available (no parameter {", ".join(unknown)})', paper))
            continue
        merged = {**params, **overrides}
        results = []
        try:
            for run in range(args.runs):
                seed = args.seed + run
                out = output.with_name(f'{output.stem}.ablation{number}.seed{seed}'
                                       f'{output.suffix}')
                results.append(runner(out, seed, merged))
        except (RuntimeError, ValueError, OSError) as err:
            rows.append((name, f'failed: {str(err).splitlines()[0][:44]}', paper))
            continue
        rows.append((name, results, paper))
        print(f'{name}: A1 {np.mean([r.pcp.per_actor.get(0, np.nan) for r in results]):.2f} '
              f'A3 {np.mean([r.pcp.per_actor.get(2, np.nan) for r in results]):.2f}',
              flush=True)
    return ablation_table(rows)


# -- report -----------------------------------------------------------------------------------

def summary_table(results: List[RunResult], label=lambda a: f'A{a + 1}') -> str:
    """Per-run rows and mean +- std over runs of the actors' PCP, aAvg and gAvg.

    Without ground truth (pcp None) only the frames and the latency per run.
    """
    scored = results[0].pcp is not None
    actors = sorted(results[0].pcp.per_actor) if scored else []
    head = ['seed'.rjust(6)] + [label(a).rjust(8) for a in actors] + \
        (['aAvg'.rjust(8), 'gAvg'.rjust(8)] if scored else []) + \
        ['frames'.rjust(7), 'lat ms'.rjust(8)]
    lines = [' '.join(head)]
    for r in results:
        lat = 1000 * float(np.median(r.latencies)) if len(r.latencies) else float('nan')
        pcp = ([f'{r.pcp.per_actor[a]:8.2f}' for a in actors]
               + [f'{r.pcp.aavg:8.2f}', f'{r.pcp.gavg:8.2f}']) if scored else []
        lines.append(' '.join([f'{r.seed:6d}'] + pcp
                              + [f'{r.frames_with_output:7d}', f'{lat:8.1f}']))
    if len(results) > 1 and scored:
        def stat(values):
            values = np.array(values, float)
            return f'{values.mean():5.2f}+-{values.std(ddof=0):4.2f}'
        lines.append(' '.join(['mean'.rjust(6)]
                              + [stat([r.pcp.per_actor[a] for r in results]) for a in actors]
                              + [stat([r.pcp.aavg for r in results]),
                                 stat([r.pcp.gavg for r in results])]))
    return '\n'.join(lines)


def mot_table(results: List[RunResult]) -> str:
    """CLEAR MOT of the first run (table) and the mean MOTA over runs."""
    from ..evaluation.mot import summarise
    lines = [results[0].mot.table()]
    if len(results) > 1:
        lines += [f'seed {r.seed}: {summarise(r.mot)}' for r in results]
        mota = np.array([r.mot.average['mota'] for r in results])
        lines.append(f'mean MOTA over {len(results)} runs: {mota.mean():.3f} +- '
                     f'{mota.std(ddof=0):.3f}')
    return '\n'.join(lines)


def latency_line(results: List[RunResult]) -> str:
    """Latency statistics over all runs' frames."""
    values = np.concatenate([r.latencies for r in results]) * 1000
    if not len(values):
        return 'latency: no matched frames'
    return (f'latency per frame (ms): mean {values.mean():.1f}, median {np.median(values):.1f}, '
            f'p95 {np.percentile(values, 95):.1f}, max {values.max():.1f} over {len(values)} '
            f'frames')


def summary_dict(results: List[RunResult], mode: str, params: dict, dataset) -> dict:
    """JSON summary of all runs (`dataset`: the BenchmarkDataset they ran on)."""
    def mean_std(values):
        values = np.array(values, float)
        return {'mean': float(values.mean()), 'std': float(values.std(ddof=0))}
    label = dataset.actor_label
    summary = {
        'dataset': dataset.name, 'title': dataset.title, 'mode': mode, 'params': params,
        'frames': [dataset.frames[0], dataset.frames[-1]],
        'runs': [dict(seed=r.seed, tracks=str(r.tracks_path), wall_s=r.wall_seconds,
                      frames_with_output=r.frames_with_output,
                      latency_ms_median=(float(np.median(r.latencies) * 1000)
                                         if len(r.latencies) else None),
                      **(r.pcp.as_dict(label) if r.pcp is not None else {}),
                      **({'mot': r.mot.as_dict()} if r.mot is not None else {}))
                 for r in results],
    }
    if results[0].pcp is not None:
        actors = sorted(results[0].pcp.per_actor)
        summary['mean'] = {**{label(a): mean_std([r.pcp.per_actor[a] for r in results])
                              for a in actors},
                           'aAvg': mean_std([r.pcp.aavg for r in results]),
                           'gAvg': mean_std([r.pcp.gavg for r in results])}
    if results[0].mot is not None:
        summary['mean_mota'] = mean_std([r.mot.average['mota'] for r in results])
    return summary


def run_line(result: RunResult, label) -> str:
    """One line per finished run: the actors' PCP, aAvg and gAvg (or the frames tracked)."""
    if result.pcp is None:
        return f'{result.frames_with_output} frames tracked'
    cells = [f'{label(a)} {v:.2f}' for a, v in sorted(result.pcp.per_actor.items())]
    text = '  '.join(cells + [f'aAvg {result.pcp.aavg:.2f}', f'gAvg {result.pcp.gavg:.2f}'])
    if result.mot is not None:
        text += f'  MOTA {result.mot.average["mota"]:.3f}'
    return text


# -- main -------------------------------------------------------------------------------------

def build_parser():
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='shelf_benchmark', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--output', default=None,
                        help='JSON Lines of the (first) run (default: out/<dataset>/'
                        'tracks.jsonl, <dataset> shelf, campus_synthetic or the name of DIR)')
    parser.add_argument('--dataset', default='shelf', metavar='shelf|campus_synthetic|DIR',
                        help='what to track: the bundled Shelf session (default), the '
                        'synthetic Campus scene, or a folder in the Shelf detection layout')
    parser.add_argument('--ground-truth', metavar='FILE',
                        help='DIR: ground-truth file (.json, Shelf .txt or actorsGT.mat) '
                        'instead of the one found in DIR; shelf: actorsGT.mat or the Shelf '
                        'text file, scores frames 300..600 (the full protocol)')
    parser.add_argument('--no-ground-truth', action='store_true',
                        help='DIR: do not score, even when DIR has ground truth; shelf: '
                        'track frames 300..600 unscored (e.g. for --consistency)')
    parser.add_argument('--frame-rate', type=float, default=FRAME_RATE,
                        help='DIR: frames per second of the recording (stamps)')
    parser.add_argument('--params-file', action='append', default=[], metavar='YAML',
                        help="extra node parameter file, after the dataset's (repeatable)")
    parser.add_argument('--runs', type=int, default=1, help='runs with seeds seed, seed+1, ..')
    parser.add_argument('--seed', type=int, default=0)
    add_param_argument(parser)
    parser.add_argument('--figure', help='write the picture here (PNG)')
    parser.add_argument('--summary', help='write a JSON summary here')
    parser.add_argument('--consistency', metavar='DIR',
                        help='write the ground-truth-free consistency report of the first run '
                        'here (tools.consistency_report: tables, picture; with ground truth '
                        'also its flags against the parts PCP scores wrong)')
    parser.add_argument('--in-process', action='store_true', help='core tracker, no ROS')
    parser.add_argument('--timing', metavar='JSON',
                        help='print per-stage milliseconds per frame (median, p95, mean, '
                        'share) and write them, with every frame, to this JSON; node mode adds '
                        'decode, sync and publish (tools.stage_timing; docs/speed.md)')
    parser.add_argument('--bag', default=None,
                        help='bag folder, built if missing (default: out/shelf_bag for Shelf, '
                        'else <output>.bag)')
    parser.add_argument('--rebuild-bag', action='store_true')
    parser.add_argument('--realtime', action='store_true',
                        help='replay at the frame rate x rate without waiting for the tracker')
    parser.add_argument('--rate', type=float, default=1.0, help='replay speed factor')
    # Long: a frame normally always gets an answer (an empty array too), so the timeout only
    # matters for a lost one, while a frame on a loaded machine took over 10 s (shipped
    # models, load average 14).
    parser.add_argument('--step-timeout', type=float, default=60.0,
                        help='lock step: longest wait for the answer to a frame (s)')
    parser.add_argument('--drain', type=float, default=1.0,
                        help='seconds to wait for late answers after the replay ended')
    parser.add_argument('--timeout', type=float, default=1800.0, help='per run, seconds')
    parser.add_argument('--smooth-sigma', type=float, default=0.0, metavar='FRAMES',
                        help='score after temporal Gaussian smoothing of the tracks (the '
                        "paper's evaluation; 0: raw tracks, the default)")
    parser.add_argument('--check', action='store_true',
                        help='exit with status 3 when the mean over the runs misses the '
                             "dataset's goal (tools.benchmark_goals; with --goal: those)")
    parser.add_argument('--goal', action='append', default=[], metavar='NAME=VALUE',
                        help='with --check: minimum of a figure (A1, aAvg, gAvg, mota, ...)')
    parser.add_argument('--ablations', action='store_true',
                        help="Shelf: the paper's Table 3 ablations (plus --param) in one table")
    parser.add_argument('--last-frame', type=int, default=None,
                        help='last tracked and scored frame (Shelf: 301..450, default 450; '
                        'Shelf with --ground-truth: up to 600, default 600; else default: the '
                        'last one)')
    campus = parser.add_argument_group('campus_synthetic')
    campus.add_argument('--people', type=int, default=3, help='people in the scene')
    campus.add_argument('--num-frames', type=int, default=200, help='frames in the scene')
    campus.add_argument('--scene-seed', type=int, default=0, help='seed of the scene')
    campus.add_argument('--scene-dir', default=None,
                        help='where the scene is written in the detection layout (default: '
                        'out/campus_synthetic/seed<S>_p<P>_f<F>)')
    parser.add_argument('--no-dds-profile', action='store_true',
                        help='do not give the children the Fast DDS large-data profile')
    parser.add_argument('--head-map', choices=HEAD_MAPS, default=DEFAULT_HEAD_MAP,
                        help='Shelf: how nose, eyes and ears make the nose map (data.head_map)')
    parser.add_argument('--tracker-module', default='mvbayes_ros.ros.tracker_node',
                        help='Python module run as the tracker node (python -m MODULE)')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS domain of the pipeline (default: random 1..101)')
    return parser


def load_benchmark_dataset(args):
    """Return the BenchmarkDataset named by --dataset (ValueError: a readable message)."""
    if args.dataset == 'shelf':
        # The user's ground truth (actorsGT.mat, Shelf .txt) scores frames 300..600.
        if args.ablations and args.no_ground_truth:
            raise ValueError('--ablations scores PCP: not with --no-ground-truth')
        return datasets.shelf_dataset(args.last_frame, args.ground_truth,
                                      not args.no_ground_truth, args.head_map)
    if args.ablations:
        raise ValueError("--ablations compares with the paper's Shelf table: only with "
                         '--dataset shelf')
    if args.dataset == 'campus_synthetic':
        folder = args.scene_dir or (f'out/campus_synthetic/seed{args.scene_seed}_'
                                    f'p{args.people}_f{args.num_frames}')
        return datasets.campus_synthetic_dataset(folder, args.people, args.num_frames,
                                                 args.scene_seed, args.last_frame)
    if args.frame_rate <= 0:
        raise ValueError('--frame-rate must be positive')
    return datasets.recording_dataset(args.dataset, args.last_frame, args.ground_truth,
                                      not args.no_ground_truth, args.frame_rate)


def default_output(dataset: str) -> Path:
    """Tracks file when --output is not given: out/<dataset>/tracks.jsonl (git ignores out/)."""
    name = dataset if dataset in ('shelf', 'campus_synthetic') else \
        (Path(dataset).resolve().name or 'dataset')
    return Path('out') / name / 'tracks.jsonl'


def main(argv=None) -> int:
    """Entry point."""
    args = build_parser().parse_args(argv)
    args.output = args.output or str(default_output(args.dataset))
    try:
        params = parse_params(args.param)
        if args.runs < 1:
            raise ValueError('--runs must be >= 1')
        for path in args.params_file:
            if not Path(path).is_file():
                raise ValueError(f'--params-file {path}: no such file')
        dataset = load_benchmark_dataset(args)
        run_params = dict(params)
        if args.in_process:  # what the node would read from the dataset's and the user's files
            run_params = {}
            for path in list(dataset.params_files) + list(args.params_file):
                run_params.update(datasets.yaml_tracker_params(path))
            run_params.update(params)
    except ValueError as err:
        print(f'shelf_benchmark: error: {err}', file=sys.stderr)
        return 2
    args.benchmark = dataset
    if args.domain_id is None:
        args.domain_id = random.SystemRandom().randint(1, 101)
    output = Path(args.output)
    output.parent.mkdir(parents=True, exist_ok=True)
    mode = 'in-process' if args.in_process else 'node'
    first, last = dataset.frames[0], dataset.frames[-1]
    print(f'shelf_benchmark: {dataset.title}, {mode} mode, frames {first}..{last}, '
          f'{len(dataset.rig)} cameras, {args.runs} run(s) from seed {args.seed}, params '
          f'{params or "default"}')
    for note in dataset.notes:
        print(f'  {note}')
    results = []
    try:
        if args.in_process:
            inputs = list(frame_inputs(dataset))
        else:
            bag = Path(args.bag) if args.bag else dataset.default_bag or \
                output.with_name(f'{output.stem}.bag')
            bag = datasets.ensure_bag(dataset, bag, args.rebuild_bag)

        def runner(out, seed, overrides):
            if args.in_process:
                return run_in_process(dataset, inputs, out, seed, overrides, args)
            return run_node(bag, out, seed, overrides, args)
        if args.ablations:
            table = run_ablations(args, run_params, dataset, runner)
            print(f'\nablations ({mode}, {args.runs} run(s) each, frames {first}..{last}; '
                  'paper: Table 3, Shelf, 10 runs):')
            print(table)
            return 0
        for run in range(args.runs):
            seed = args.seed + run
            out = output if run == 0 else output.with_name(
                f'{output.stem}.seed{seed}{output.suffix}')
            result = runner(out, seed, run_params)
            results.append(result)
            print(f'run {run + 1}/{args.runs} (seed {seed}): '
                  f'{run_line(result, dataset.actor_label)}  ({result.wall_seconds:.0f} s)',
                  flush=True)
    except (RuntimeError, ValueError, OSError) as err:
        print(f'shelf_benchmark: error: {err}', file=sys.stderr)
        return 1
    first_run = results[0]
    if first_run.pcp is not None:
        protocol = 'standard Shelf protocol' if dataset.name == 'shelf' else \
            'Shelf protocol, per ground-truth id'
        print(f'\nPCP of the first run, per part ({protocol}; {dataset.title}):')
        print(first_run.pcp.table(dataset.actor_label))
    if first_run.mot is not None:
        print(f'\nCLEAR MOT of the first run (within 10 cm per joint, 0.2 m per person; '
              f'{dataset.title}):')
        print(mot_table(results))
    print(f'\nruns ({mode}; frames {first}..{last}):')
    print(summary_table(results, dataset.actor_label))
    print(latency_line(results))
    if args.timing:
        write_timing(args, results, mode, run_params, argv)
    if dataset.reference:
        print(dataset.reference)
    if args.summary:
        summary = summary_dict(results, mode, params, dataset)
        Path(args.summary).write_text(json.dumps(summary, indent=1))
    if args.figure:
        from .benchmark_figure import make_figure
        make_figure(Path(args.figure), dataset, read_tracks(first_run.tracks_path))
        print(f'figure: {args.figure}')
    if args.consistency:
        from .consistency_report import report_dataset
        try:
            report_dataset(dataset, first_run.tracks_path, Path(args.consistency))
        except (ValueError, OSError) as err:
            print(f'shelf_benchmark: error: consistency report: {err}', file=sys.stderr)
            return 1
    print(f'tracks: {first_run.tracks_path}')
    if args.check:
        return check_goal(args, results, mode, params, dataset)
    return 0


def write_timing(args, results, mode, params, argv):
    """Print the first run's per-stage table and write every run's timings to --timing."""
    results = [r for r in results if r.timings is not None and r.timings.frames]
    if not results:
        print(f'timing: no stage timings came back; nothing written to {args.timing}')
        return
    threads = tracker_threads(mode, params)
    print(f'\nper-stage milliseconds per frame (first run, tracker torch threads {threads}):')
    print(results[0].timings.table())
    runs = [{'seed': r.seed, 'summary': r.timings.summary(), 'per_frame': r.timings.frames}
            for r in results]
    record = {'command': 'shelf_benchmark ' + ' '.join(sys.argv[1:] if argv is None else argv),
              'mode': mode, 'params': params, 'torch_threads': threads,
              'frames': [args.benchmark.frames[0], args.benchmark.frames[-1]],
              'summary': results[0].timings.summary(), 'runs': runs}
    Path(args.timing).parent.mkdir(parents=True, exist_ok=True)
    Path(args.timing).write_text(json.dumps(record, indent=1))
    print(f'timing: {args.timing}')


def tracker_threads(mode: str, params: dict):
    """Return the torch thread count the tracker ran with, or 'default' where torch chose it.

    In-process the tracker set this process's count; in node mode it ran in the node's
    process, which applied the num_threads parameter (0 leaves torch's default there).
    """
    import torch
    if mode == 'in-process':
        return torch.get_num_threads()
    from ..core.build import default_parameters
    threads = int(params.get('num_threads', default_parameters()['num_threads']))
    return threads if threads > 0 else 'default'


def check_goal(args, results, mode, params, dataset) -> int:
    """Print whether the runs meet the goal; return 0, or GOAL_MISSED (or 2: no goal)."""
    from .benchmark_goals import check, GOAL_MISSED, GOALS, parse_goals
    try:
        goals = parse_goals(args.goal) or GOALS.get(dataset.name)
        if not goals:
            raise ValueError(f'no goal for the dataset {dataset.name!r}: give --goal NAME=VALUE')
        met, lines = check(summary_dict(results, mode, params, dataset), goals)
    except ValueError as err:
        print(f'shelf_benchmark: error: {err}', file=sys.stderr)
        return 2
    print(f'goal (mean over {len(results)} run(s)): {"met" if met else "NOT met"}')
    print('\n'.join(lines))
    return 0 if met else GOAL_MISSED


if __name__ == '__main__':
    sys.exit(main())
