"""shelf_benchmark: the Shelf session replayed through the tracker node, scored with PCP.

    shelf_benchmark --output out/shelf_tracks.jsonl [--runs 10] [--seed 0]
                    [--param name:=value ...] [--figure out/shelf.png] [--in-process]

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

The bag (`--bag`, default out/shelf_bag) is built from the bundled detections when missing
or too short (frames 300..450, about 6 s). Frames 300..450 are tracked and scored: the frames
with ground truth, with the standard protocol of ../shared/data/README.md (`evaluation.pcp`):
per actor A1, A3, aAvg and gAvg, per run and as mean and standard deviation over `--runs`
seeds (seed, seed + 1, ...).
Latency per frame: node mode, from the replay publishing a frame's last message to the
recorder receiving the tracker's answer; in-process, the tracker's step time.

`--param name:=value` overrides a tracker parameter (YAML value syntax). In node mode a
`TrackerConfig` field goes to the node as `tracker.<name>`, anything else under its own name;
in-process every name goes to `build_tracker` (TrackerConfig fields and its model choices such
as motion_model:=zero_velocity).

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
from typing import Dict, List

import numpy as np

from ..core.skeleton import JOINT_INDEX, JOINT_NAMES, LIMBS, NUM_JOINTS
from ..data import bags
from ..data.paths import data_root
from ..evaluation.pcp import evaluate_pcp, PCPResult

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parents[2]
FIRST_SCORED, LAST_SCORED = 300, 450
FRAME_RATE = 25.0


@dataclass
class RunResult:
    """One run: its tracks file, PCP and per-frame latencies (seconds)."""

    seed: int
    tracks_path: Path
    pcp: PCPResult
    latencies: np.ndarray
    frames_with_output: int
    wall_seconds: float
    extra: Dict[str, float] = field(default_factory=dict)


# -- parameters -------------------------------------------------------------------------------

def parse_param(text: str):
    """Parse 'name:=value' (value in YAML syntax: 0.5, true, gru, [1, 2])."""
    import yaml
    if ':=' not in text:
        raise ValueError(f'--param expects name:=value, got {text!r}')
    name, value = text.split(':=', 1)
    name = name.strip()
    if not name:
        raise ValueError(f'--param {text!r} has no name')
    try:
        return name, yaml.safe_load(value)
    except yaml.YAMLError as err:
        raise ValueError(f'--param {text!r}: bad value: {err}') from err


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


def config_dir() -> Path:
    """Return the package's config/ folder (source checkout or installed share)."""
    source = PACKAGE_SOURCE_DIR / 'config'
    if (source / 'shelf.yaml').is_file():
        return source
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('mvbayes_ros')) / 'config'


# -- data -------------------------------------------------------------------------------------

def ensure_bag(bag: Path, last_frame: int = LAST_SCORED, rebuild: bool = False,
               log=print) -> Path:
    """Build the Shelf bag (frames 300..last_frame) from the bundled detections if needed.

    An existing bag is reused when its metadata says it starts at frame 300 and reaches
    last_frame (the benchmark never plays frames after 450: they have no public ground truth).
    """
    needed = last_frame - FIRST_SCORED + 1
    if bag.is_dir() and (bag / 'metadata.yaml').is_file() and not rebuild:
        meta = bags.read_bag_metadata(bag)
        if (meta.get('mvbayes.first_frame') == str(FIRST_SCORED)
                and int(meta.get('mvbayes.num_frames', 0)) >= needed):
            return bag
    began = time.perf_counter()
    source = bags.ShelfSource(data_root() / 'shelf')
    bag.parent.mkdir(parents=True, exist_ok=True)
    stats = bags.write_bag(source, bag, overwrite=True, count=needed)
    log(f'built {bag} ({stats.frames} frames, {stats.size_bytes / 1e6:.1f} MB) in '
        f'{time.perf_counter() - began:.1f} s')
    return bag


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


def score(tracks, ground_truth, last: int = LAST_SCORED, sigma: float = 0.0) -> PCPResult:
    """PCP over every ground-truth frame in the scored range (up to `last`)."""
    tracks = smooth_tracks(tracks, sigma)
    predictions = {f: joints for f, (_, joints) in tracks.items()}
    scored = [f for f in sorted(ground_truth) if FIRST_SCORED <= f <= last]
    return evaluate_pcp(predictions, ground_truth, frames=scored)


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
    env = _child_env(args.domain_id, {} if args.no_dds_profile else dds_profile_env())
    python = sys.executable
    cfg = config_dir()
    calibration = data_root() / 'shelf' / 'calibration.json'
    logs = {name: open(workdir / f'{out.stem}.{name}.log', 'w')
            for name in ('tracker', 'record', 'replay')}
    tracker_cmd = [python, '-m', args.tracker_module, '--ros-args',
                   '--params-file', str(cfg / 'default.yaml'),
                   '--params-file', str(cfg / 'shelf.yaml'),
                   '-p', f'calibration_file:={calibration}', '-p', f'seed:={seed}',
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
    record_cmd = [python, '-m', 'mvbayes_ros.ros.exporter', '--output', str(out),
                  '--frame-topic', bags.FRAME_TOPIC, '--frame-rate', str(FRAME_RATE),
                  '--timing', str(timing), '--timeout', str(args.timeout)]
    end = (args.last_frame - FIRST_SCORED) / FRAME_RATE + 0.5 / FRAME_RATE
    replay_cmd = [python, '-m', 'mvbayes_ros.ros.replay', str(bag), '--rate', str(args.rate),
                  '--end', f'{end:.4f}', '--wait-for-subscribers', '1', '--wait-topics', '*',
                  '--wait-timeout', '60', '--delay', '1.5', '--publish-log', str(publish_log)]
    if not args.realtime:
        replay_cmd += ['--step-topic', '/mvbayes/skeletons', '--step-timeout',
                       str(args.step_timeout)]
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
    latencies = _join_latency(publish_log, timing)
    return _finish_run(seed, out, latencies, wall, args)


def _tail(path, lines: int = 8) -> str:
    try:
        return '\n'.join(Path(path).read_text(errors='replace').splitlines()[-lines:])
    except OSError:
        return ''


def _join_latency(publish_log: Path, timing: Path) -> np.ndarray:
    published = {}
    if publish_log.is_file():
        for line in publish_log.read_text().splitlines():
            entry = json.loads(line)
            published[round(entry['stamp'] * FRAME_RATE)] = entry['published']
    latencies = []
    if timing.is_file():
        for line in timing.read_text().splitlines():
            entry = json.loads(line)
            key = round(entry['stamp'] * FRAME_RATE)
            if key in published:
                latencies.append(entry['received'] - published[key])
    return np.array(latencies)


def _finish_run(seed, out, latencies, wall, args, extra=None) -> RunResult:
    tracks = read_tracks(out)
    result = score(tracks, args.ground_truth, args.last_frame, args.smooth_sigma)
    in_range = sum(1 for f in tracks if FIRST_SCORED <= f <= args.last_frame)
    return RunResult(seed, out, result, latencies, in_range, wall, extra or {})


# -- in-process mode --------------------------------------------------------------------------

def quantise_uint8(fields):
    """Apply the bag's uint8 encoding and decoding, so in-process input equals the node's."""
    from ..core.fields import PartFields
    conf = np.clip(np.rint(fields.conf * 255.0), 0, 255) / 255.0
    paf = (np.clip(np.rint(fields.paf * 127.0 + 128.0), 1, 255) - 128.0) / 127.0
    return PartFields(conf.astype(np.float32), paf.astype(np.float32), fields.stride)


def frame_inputs(dataset, last: int = LAST_SCORED):
    """Yield (frame number, stamp, FrameFields) for the scored frames up to `last`."""
    from ..core.fields import FrameFields
    from ..data.body25 import to_part_fields
    for index, frame in enumerate(dataset.frames):
        if not FIRST_SCORED <= frame <= last:
            continue
        fields = [quantise_uint8(to_part_fields(dets, (cam.width, cam.height)))
                  for dets, cam in zip(dataset.frame_detections(index), dataset.rig.cameras)]
        stamp = bags.frame_stamp_ns(frame, FRAME_RATE) / 1e9
        yield frame, stamp, FrameFields.stack(fields, stamp=stamp)


def run_in_process(dataset, inputs, out: Path, seed: int, params: dict, args) -> RunResult:
    """One run of the core tracker on precomputed frames, writing the exporter's format."""
    from ..core.build import build_tracker
    tracker = build_tracker(dataset.rig, dict(params, seed=seed))
    began = time.monotonic()
    latencies = []
    with open(out, 'w') as handle:
        for frame, stamp, frame_fields in inputs:
            start = time.perf_counter()
            estimates = tracker.step(frame_fields)
            latencies.append(time.perf_counter() - start)
            write_record(handle, frame, stamp, estimates)
    return _finish_run(seed, out, np.array(latencies), time.monotonic() - began, args)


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

def summary_table(results: List[RunResult]) -> str:
    """Per-run rows and mean +- std over runs of A1, A3, their mean (aAvg) and gAvg."""
    actors = sorted(results[0].pcp.per_actor)
    head = ['seed'.rjust(6)] + [f'A{a + 1}'.rjust(8) for a in actors] + \
        ['aAvg'.rjust(8), 'gAvg'.rjust(8), 'frames'.rjust(7), 'lat ms'.rjust(8)]
    lines = [' '.join(head)]
    for r in results:
        lat = 1000 * float(np.median(r.latencies)) if len(r.latencies) else float('nan')
        lines.append(' '.join([f'{r.seed:6d}'] + [f'{r.pcp.per_actor[a]:8.2f}' for a in actors]
                              + [f'{r.pcp.aavg:8.2f}', f'{r.pcp.gavg:8.2f}',
                                 f'{r.frames_with_output:7d}', f'{lat:8.1f}']))
    if len(results) > 1:
        def stat(values):
            values = np.array(values, float)
            return f'{values.mean():5.2f}+-{values.std(ddof=0):4.2f}'
        lines.append(' '.join(['mean'.rjust(6)]
                              + [stat([r.pcp.per_actor[a] for r in results]) for a in actors]
                              + [stat([r.pcp.aavg for r in results]),
                                 stat([r.pcp.gavg for r in results])]))
    return '\n'.join(lines)


def latency_line(results: List[RunResult]) -> str:
    """Latency statistics over all runs' frames."""
    values = np.concatenate([r.latencies for r in results]) * 1000
    if not len(values):
        return 'latency: no matched frames'
    return (f'latency per frame (ms): mean {values.mean():.1f}, median {np.median(values):.1f}, '
            f'p95 {np.percentile(values, 95):.1f}, max {values.max():.1f} over {len(values)} '
            f'frames')


def summary_dict(results: List[RunResult], mode: str, params: dict, last: int) -> dict:
    """JSON summary of all runs."""
    def mean_std(values):
        values = np.array(values, float)
        return {'mean': float(values.mean()), 'std': float(values.std(ddof=0))}
    actors = sorted(results[0].pcp.per_actor)
    return {
        'mode': mode, 'params': params, 'frames': [FIRST_SCORED, last],
        'runs': [dict(seed=r.seed, tracks=str(r.tracks_path), wall_s=r.wall_seconds,
                      frames_with_output=r.frames_with_output,
                      latency_ms_median=(float(np.median(r.latencies) * 1000)
                                         if len(r.latencies) else None),
                      **r.pcp.as_dict()) for r in results],
        'mean': {**{f'A{a + 1}': mean_std([r.pcp.per_actor[a] for r in results])
                    for a in actors},
                 'aAvg': mean_std([r.pcp.aavg for r in results]),
                 'gAvg': mean_std([r.pcp.gavg for r in results])},
    }


# -- figure -----------------------------------------------------------------------------------

def make_figure(path: Path, dataset, tracks, ground_truth, frames=None):
    """Per camera the detections with the tracked skeletons on top, plus 3D tracks over time."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from ..data.body25 import to_part_fields
    rig = dataset.rig
    frames = frames or [f for f in (320, 380, 440) if f in tracks] or sorted(tracks)[:3]
    colours = plt.get_cmap('tab10')
    cams = len(rig)
    fig = plt.figure(figsize=(3.2 * cams, 2.5 * len(frames) + 4.2))
    grid = fig.add_gridspec(len(frames) + 1, cams, height_ratios=[1] * len(frames) + [1.7])
    for row, frame in enumerate(frames):
        index = dataset.frames.index(frame)
        ids, joints = tracks.get(frame, (np.zeros(0, int), np.zeros((0, NUM_JOINTS, 3))))
        uv, _ = rig.project(joints) if len(ids) else (None, None)
        for cam, camera in enumerate(rig.cameras):
            ax = fig.add_subplot(grid[row, cam])
            dets = dataset.frame_detections(index)[cam]
            fields = to_part_fields(dets, (camera.width, camera.height))
            # sqrt: makes the weaker detections visible beside the strong ones
            ax.imshow(np.sqrt(fields.conf.max(axis=0)), cmap='gray', vmin=0, vmax=1,
                      extent=(-fields.stride / 2, fields.conf.shape[2] * fields.stride
                              - fields.stride / 2, fields.conf.shape[1] * fields.stride
                              - fields.stride / 2, -fields.stride / 2))
            for p, track_id in enumerate(ids):
                colour = colours(int(track_id) % 10)
                for a, b in LIMBS:
                    ax.plot(uv[cam, p, [a, b], 0], uv[cam, p, [a, b], 1], '-', color=colour,
                            lw=1.6)
                ax.plot(uv[cam, p, :, 0], uv[cam, p, :, 1], 'o', color=colour, ms=2)
            ax.set_xlim(0, camera.width)
            ax.set_ylim(camera.height, 0)
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f'camera {camera.name}', fontsize=9)
            if cam == 0:
                ax.set_ylabel(f'frame {frame}', fontsize=9)
    half = max(1, cams // 2)
    ax3 = fig.add_subplot(grid[-1, :half], projection='3d')
    by_track: Dict[int, list] = {}
    for frame in sorted(tracks):
        for track_id, pose in zip(*tracks[frame]):
            hips = 0.5 * (pose[JOINT_INDEX['left_hip']] + pose[JOINT_INDEX['right_hip']])
            by_track.setdefault(int(track_id), []).append((frame, hips))
    for track_id, points in by_track.items():
        t = np.array([f for f, _ in points])
        xyz = np.array([h for _, h in points])
        ax3.plot(xyz[:, 0], xyz[:, 1], t, '-', color=colours(track_id % 10), lw=1.5,
                 label=f'track {track_id}')
    for frame, gt in sorted(ground_truth.items()):
        for actor, joints in gt.joints.items():
            ax3.scatter(joints[14, 0], joints[14, 1], frame, s=1, color='k', alpha=0.3)
    ax3.set_xlabel('x (m)')
    ax3.set_ylabel('y (m)')
    ax3.set_zlabel('frame')
    ax3.set_title('hip centre of every track over time (black: ground truth)', fontsize=9)
    if by_track:
        ax3.legend(fontsize=7, loc='upper left')
    ax_pose = fig.add_subplot(grid[-1, half:], projection='3d')
    for frame in frames:
        for track_id, pose in zip(*tracks.get(frame, ([], []))):
            for a, b in LIMBS:
                ax_pose.plot(pose[[a, b], 0], pose[[a, b], 1], pose[[a, b], 2], '-',
                             color=colours(int(track_id) % 10), lw=1.5)
        actors = ground_truth[frame].joints.values() if frame in ground_truth else []
        for joints in actors:
            for a, b in ((0, 1), (1, 2), (3, 4), (4, 5), (6, 7), (7, 8), (9, 10), (10, 11),
                         (12, 13), (2, 3), (8, 9), (14, 12)):
                ax_pose.plot(joints[[a, b], 0], joints[[a, b], 1], joints[[a, b], 2], ':',
                             color='k', lw=0.8)
    ax_pose.set_xlabel('x (m)')
    ax_pose.set_ylabel('y (m)')
    ax_pose.set_zlabel('z (m)')
    ax_pose.set_title(f'3D skeletons at frames {", ".join(map(str, frames))} '
                      '(dotted: ground truth)', fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


# -- main -------------------------------------------------------------------------------------

def build_parser():
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='shelf_benchmark', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--output', required=True, help='JSON Lines of the (first) run')
    parser.add_argument('--runs', type=int, default=1, help='runs with seeds seed, seed+1, ..')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--param', action='append', default=[], metavar='NAME:=VALUE')
    parser.add_argument('--figure', help='write the picture here (PNG)')
    parser.add_argument('--summary', help='write a JSON summary here')
    parser.add_argument('--in-process', action='store_true', help='core tracker, no ROS')
    parser.add_argument('--bag', default='out/shelf_bag', help='bag folder (built if missing)')
    parser.add_argument('--rebuild-bag', action='store_true')
    parser.add_argument('--realtime', action='store_true',
                        help='replay at 25 Hz x rate without waiting for the tracker')
    parser.add_argument('--rate', type=float, default=1.0, help='replay speed factor')
    parser.add_argument('--step-timeout', type=float, default=10.0,
                        help='lock step: longest wait for the answer to a frame (s)')
    parser.add_argument('--drain', type=float, default=1.0,
                        help='seconds to wait for late answers after the replay ended')
    parser.add_argument('--timeout', type=float, default=1800.0, help='per run, seconds')
    parser.add_argument('--smooth-sigma', type=float, default=0.0, metavar='FRAMES',
                        help='score after temporal Gaussian smoothing of the tracks (the '
                        "paper's evaluation; 0: raw tracks, the default)")
    parser.add_argument('--ablations', action='store_true',
                        help="run the paper's Table 3 ablations (plus --param) in one table")
    parser.add_argument('--last-frame', type=int, default=LAST_SCORED,
                        help='last tracked and scored frame (<= 450; shorter for smoke tests)')
    parser.add_argument('--no-dds-profile', action='store_true',
                        help='do not give the children the Fast DDS large-data profile')
    parser.add_argument('--tracker-module', default='mvbayes_ros.ros.tracker_node',
                        help='Python module run as the tracker node (python -m MODULE)')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS domain of the pipeline (default: random 1..101)')
    return parser


def main(argv=None) -> int:
    """Entry point."""
    args = build_parser().parse_args(argv)
    try:
        params = dict(parse_param(p) for p in args.param)
        if args.runs < 1:
            raise ValueError('--runs must be >= 1')
        if not FIRST_SCORED < args.last_frame <= LAST_SCORED:
            # Frames after 450 have no public ground truth: never scored, never tuned on.
            raise ValueError(f'--last-frame must lie in {FIRST_SCORED + 1}..{LAST_SCORED}')
        from ..data.shelf import load_shelf
        dataset = load_shelf(data_root() / 'shelf')
    except ValueError as err:
        print(f'shelf_benchmark: error: {err}', file=sys.stderr)
        return 2
    args.ground_truth = dataset.ground_truth
    if args.domain_id is None:
        args.domain_id = random.SystemRandom().randint(1, 101)
    output = Path(args.output)
    output.parent.mkdir(parents=True, exist_ok=True)
    mode = 'in-process' if args.in_process else 'node'
    print(f'shelf_benchmark: {mode} mode, frames {FIRST_SCORED}..{args.last_frame}, '
          f'{args.runs} run(s) from seed {args.seed}, params {params or "default"}')
    results = []
    try:
        if args.in_process:
            inputs = list(frame_inputs(dataset, args.last_frame))
        else:
            bag = ensure_bag(Path(args.bag), args.last_frame, args.rebuild_bag)

        def runner(out, seed, run_params):
            if args.in_process:
                return run_in_process(dataset, inputs, out, seed, run_params, args)
            return run_node(bag, out, seed, run_params, args)
        if args.ablations:
            table = run_ablations(args, params, dataset, runner)
            print(f'\nablations ({mode}, {args.runs} run(s) each, frames '
                  f'{FIRST_SCORED}..{args.last_frame}; paper: Table 3, Shelf, 10 runs):')
            print(table)
            return 0
        for run in range(args.runs):
            seed = args.seed + run
            out = output if run == 0 else output.with_name(
                f'{output.stem}.seed{seed}{output.suffix}')
            result = runner(out, seed, params)
            results.append(result)
            print(f'run {run + 1}/{args.runs} (seed {seed}): A1 '
                  f'{result.pcp.per_actor.get(0, float("nan")):.2f}  A3 '
                  f'{result.pcp.per_actor.get(2, float("nan")):.2f}  aAvg {result.pcp.aavg:.2f}'
                  f'  gAvg {result.pcp.gavg:.2f}  ({result.wall_seconds:.0f} s)', flush=True)
    except (RuntimeError, ValueError, OSError) as err:
        print(f'shelf_benchmark: error: {err}', file=sys.stderr)
        return 1
    print('\nPCP of the first run, per part (standard Shelf protocol):')
    print(results[0].pcp.table())
    print(f'\nruns ({mode}; frames {FIRST_SCORED}..{args.last_frame}):')
    print(summary_table(results))
    print(latency_line(results))
    print('paper (Kwon, Tanke and Gall, ACCV 2020) on Shelf: A1 99.5, A3 97.8')
    if args.summary:
        summary = summary_dict(results, mode, params, args.last_frame)
        Path(args.summary).write_text(json.dumps(summary, indent=1))
    if args.figure:
        make_figure(Path(args.figure), dataset, read_tracks(results[0].tracks_path),
                    dataset.ground_truth)
        print(f'figure: {args.figure}')
    print(f'tracks: {results[0].tracks_path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
