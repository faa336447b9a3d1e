# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""soak_benchmark: the bundled Shelf session in a bag loop at 2x real time, for a long time.

    soak_benchmark [--duration 600] [--rate 2.0] [--sample-period 5] [--json out/soak.json]
                   [--param name:=value ...] [--bag out/shelf_bag] [--best-effort]

Three processes, as in real use: `replay --loop` (the Shelf bag of shelf_benchmark, frames
300..450, at 25 Hz x `--rate`, not in lock step: a node that cannot keep up drops frames and
must say so), the tracker node (config/default.yaml + config/shelf.yaml) and this process,
which listens to /skeletons and /diagnostics and samples the node's resident memory
(VmRSS of /proc/PID/status) every `--sample-period` seconds. `--duration` counts from the
first skeletons the node publishes (start-up, loading the models, is not part of it).

Every bag loop restarts the stamps, so the node's synchroniser resets and the tracks start
over: per loop (from the replay's frame markers on /dataset/frame) the report gives the frames
the replay sent, the messages the node received (the fewest over the cameras), the frames it
tracked and this process received, the frames that failed, the messages dropped, and the
confirmed track IDs (new ones every loop: IDs are never reused). Answers are counted in the loop
being played when they arrive. Over the run: memory
at the start (after the first loop), its maximum, at the end and its growth (least squares over
the second half, MB/min), and how often each diagnostics status was not OK. Counters of the
node come from its diagnostics (every 0.5 s), so a loop's share is exact to about one period.
`--json` writes the whole record.
"""
import argparse
import json
import os
from pathlib import Path
import random
import subprocess
import sys
import time
from typing import Dict, List, Optional

import numpy as np

from . import benchmark_datasets as datasets
from .benchmark_datasets import config_dir
from .cli_params import add_param_argument
from .shelf_benchmark import (_child_env, _stop, _tail, dds_profile_env, node_parameter_args,
                              parse_param, write_dataset_parameters)
from ..data import bags

DIAGNOSTICS_PERIOD = 0.5
LOOP_JUMP = 1.0  # s: a frame stamp this much older than the last one starts a new loop


def rss_mb(pid: int) -> Optional[float]:
    """Resident memory of a process in MB (None when it is gone)."""
    try:
        with open(f'/proc/{pid}/status') as handle:
            for line in handle:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def growth_mb_per_min(samples: List[List[float]]) -> float:
    """Slope of RSS over the second half of the run (MB per minute, least squares)."""
    half = [s for s in samples if s[0] >= samples[-1][0] / 2.0] if samples else []
    if len(half) < 3:
        return 0.0
    t, mb = np.array(half, dtype=float).T
    return float(np.polyfit(t / 60.0, mb, 1)[0])


class Listener:
    """Counts what the node publishes, per bag loop, and keeps its latest diagnostics."""

    def __init__(self, node):
        """Subscribe on node."""
        from diagnostic_msgs.msg import DiagnosticArray
        from mvbayes_msgs.msg import TrackedSkeletonArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Header
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(TrackedSkeletonArray, '/skeletons', self._on_skeletons,
                                 qos)
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)
        # The replay's frame markers: what it sent, and where each bag loop starts.
        node.create_subscription(Header, bags.FRAME_TOPIC, self._on_frame, qos)
        self.loops: List[Dict] = []
        self.published = 0
        self._last_stamp = None
        self.diagnostics: Dict[str, Dict[str, str]] = {}
        self.not_ok: Dict[str, Dict[str, int]] = {}   # status -> {level: count}
        self.messages: Dict[str, str] = {}            # status -> last non-OK message

    def _new_loop(self):
        self.loops.append({'loop': len(self.loops), 'sent': 0, 'published': 0,
                           'with_tracks': 0, 'confirmed_ids': set(),
                           'started': time.monotonic(), 'counters_at_start': self.counters()})

    def _on_frame(self, header):
        stamp = header.stamp.sec + header.stamp.nanosec * 1e-9
        if self._last_stamp is None or stamp < self._last_stamp - LOOP_JUMP:
            self._new_loop()
        self._last_stamp = stamp
        self.loops[-1]['sent'] += 1

    def _on_skeletons(self, msg):
        self.published += 1
        if not self.loops:
            return
        loop = self.loops[-1]  # the loop being played when the answer came
        loop['published'] += 1
        confirmed = [s.track_id for s in msg.skeletons if s.state == s.CONFIRMED]
        loop['with_tracks'] += bool(confirmed)
        loop['confirmed_ids'].update(confirmed)

    def _on_diagnostics(self, msg):
        prefix = 'mvbayes_tracker: '
        for status in msg.status:
            if not status.name.startswith(prefix):
                continue
            name = status.name[len(prefix):]
            self.diagnostics[name] = {kv.key: kv.value for kv in status.values}
            level = {0: 'OK', 1: 'WARN', 2: 'ERROR'}.get(ord(status.level), 'STALE')
            if level != 'OK':
                counts = self.not_ok.setdefault(name, {})
                counts[level] = counts.get(level, 0) + 1
                self.messages[name] = status.message

    def counters(self) -> Dict[str, int]:
        """Return the node's cumulative counters from its latest diagnostics."""
        tracking = self.diagnostics.get('tracking', {})
        received = [int(v.get('received', 0)) for k, v in self.diagnostics.items()
                    if k.startswith('camera ')]
        return {'received': min(received) if received else 0,
                'tracked': int(tracking.get('frames', 0)),
                'failed': int(tracking.get('frames_failed', 0)),
                'dropped': int(tracking.get('dropped_messages', 0)),
                'time_jumps': int(tracking.get('time_jumps', 0))}

    def loop_rows(self) -> List[Dict]:
        """Per finished-or-current loop: sent, received, tracked, published, IDs."""
        rows = []
        for i, loop in enumerate(self.loops):
            start = loop['counters_at_start']
            end = self.loops[i + 1]['counters_at_start'] if i + 1 < len(self.loops) \
                else self.counters()
            delta = {k: end[k] - start[k] for k in start}
            rows.append({'loop': i, 'sent': loop['sent'], 'received': delta['received'],
                         'tracked': delta['tracked'], 'published': loop['published'],
                         'with_tracks': loop['with_tracks'], 'failed': delta['failed'],
                         'dropped_messages': delta['dropped'],
                         'confirmed_ids': sorted(loop['confirmed_ids']),
                         'complete': i + 1 < len(self.loops)})
        return rows


def build_parser():
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='soak_benchmark', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--duration', type=float, default=600.0, help='seconds (default 600)')
    parser.add_argument('--rate', type=float, default=2.0, help='replay speed (default 2)')
    parser.add_argument('--sample-period', type=float, default=5.0,
                        help='seconds between memory samples')
    parser.add_argument('--json', help='write the full record here')
    parser.add_argument('--bag', default='out/shelf_bag', help='Shelf bag, built if missing')
    add_param_argument(parser, 'tracker node parameter NAME:=VALUE (as in shelf_benchmark)')
    parser.add_argument('--best-effort', action='store_true',
                        help='node subscribes best effort (the live default) instead of '
                        'reliable: large messages may vanish, counted as stamp gaps')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--startup-timeout', type=float, default=180.0,
                        help='longest wait for the first skeletons (s)')
    parser.add_argument('--no-dds-profile', action='store_true',
                        help='do not give the children the Fast DDS large-data profile')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS domain of the pipeline (default: random 1..101)')
    return parser


def start_pipeline(args, workdir: Path, bag: Path, dataset, env):
    """Start the tracker node and the looping replay; return (tracker, replay, logs)."""
    python = sys.executable
    parameters = write_dataset_parameters(workdir / 'soak.dataset.yaml', dataset)
    tracker_cmd = [python, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args']
    for path in [config_dir() / 'default.yaml'] + list(dataset.params_files) + [parameters]:
        tracker_cmd += ['--params-file', str(path)]
    reliability = 'best_effort' if args.best_effort else 'reliable'
    tracker_cmd += ['-p', f'seed:={args.seed}', '-p', f'diagnostics_period:={DIAGNOSTICS_PERIOD}',
                    '-p', f'qos_reliability:={reliability}']
    tracker_cmd += node_parameter_args(dict(parse_param(p) for p in args.param))
    end = (dataset.frames[-1] - dataset.frames[0] + 0.5) / dataset.frame_rate
    replay_cmd = [python, '-m', 'mvbayes_ros.ros.replay', str(bag), '--rate', str(args.rate),
                  '--end', f'{end:.4f}', '--loop', '--wait-for-subscribers', '1',
                  '--wait-topics', '*/part_fields', '--wait-timeout', '60', '--delay', '1.0']
    logs = {name: open(workdir / f'soak.{name}.log', 'w') for name in ('tracker', 'replay')}
    tracker = subprocess.Popen(tracker_cmd, env=env, stdout=logs['tracker'],
                               stderr=subprocess.STDOUT)
    replay = subprocess.Popen(replay_cmd, env=env, stdout=logs['replay'],
                              stderr=subprocess.STDOUT)
    return tracker, replay, logs


def run(args) -> Dict:
    """Run the soak; return the record."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    dataset = datasets.shelf_dataset()
    bag = datasets.ensure_bag(dataset, Path(args.bag))
    workdir = Path(args.json).parent if args.json else Path('out')
    workdir.mkdir(parents=True, exist_ok=True)
    domain = args.domain_id if args.domain_id is not None else \
        random.SystemRandom().randint(1, 101)
    env = _child_env(domain, {} if args.no_dds_profile else dds_profile_env())
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    os.environ.pop('ROS_LOCALHOST_ONLY', None)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('soak_benchmark', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    listener = Listener(node)
    tracker, replay, logs = start_pipeline(args, workdir, bag, dataset, env)
    samples: List[List[float]] = []
    print(f'soak_benchmark: Shelf frames {dataset.frames[0]}..{dataset.frames[-1]} '
          f'({len(dataset.frames)} per loop) at {args.rate:g}x for {args.duration:g} s, '
          f'tracker pid {tracker.pid}, ROS domain {domain}', flush=True)

    def check_children():
        for name, child in (('tracker node', tracker), ('replay', replay)):
            if child.poll() is not None:
                log = logs['tracker' if child is tracker else 'replay'].name
                raise RuntimeError(f'{name} exited with {child.returncode}:\n{_tail(log)}')
    try:
        started = time.monotonic()
        while not listener.published:  # start-up: the clock starts with the first skeletons
            check_children()
            if time.monotonic() - started > args.startup_timeout:
                raise RuntimeError(f'no skeletons within {args.startup_timeout:g} s of start')
            executor.spin_once(timeout_sec=0.05)
        began = time.monotonic()
        print(f'  first skeletons {began - started:.1f} s after start; tracker rss '
              f'{rss_mb(tracker.pid) or 0:.1f} MB', flush=True)
        next_sample = began
        while time.monotonic() - began < args.duration:
            check_children()
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now >= next_sample:
                next_sample += args.sample_period
                memory = rss_mb(tracker.pid)
                if memory is not None:
                    samples.append([round(now - began, 2), round(memory, 1)])
                counters = listener.counters()
                print(f'  t={now - began:6.1f} s  rss {memory or 0:7.1f} MB  loops '
                      f'{len(listener.loops):3d}  tracked {counters["tracked"]:6d}  '
                      f'failed {counters["failed"]}  dropped {counters["dropped"]}', flush=True)
        spin_until = time.monotonic() + 2 * DIAGNOSTICS_PERIOD
        while time.monotonic() < spin_until:  # the last diagnostics of the run
            executor.spin_once(timeout_sec=0.05)
    finally:
        _stop(replay)
        _stop(tracker, timeout=20.0)
        for handle in logs.values():
            handle.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    rows = listener.loop_rows()
    record = {
        'duration_s': args.duration, 'startup_s': round(began - started, 2), 'rate': args.rate,
        'frames_per_loop': len(dataset.frames),
        'best_effort': bool(args.best_effort), 'params': args.param,
        'rss_mb': samples,
        'rss_summary': {
            'first_mb': samples[0][1] if samples else None,  # at the first skeletons
            'max_mb': max(s[1] for s in samples) if samples else None,
            'end_mb': samples[-1][1] if samples else None,
            'growth_mb_per_min_second_half': round(growth_mb_per_min(samples), 3)},
        'loops': rows,
        'totals': dict(listener.counters(), published=listener.published, loops=len(rows),
                       sent=sum(r['sent'] for r in rows)),
        'diagnostics_not_ok': listener.not_ok,
        'diagnostics_last_not_ok_message': listener.messages,
        'tracker_exit_code': tracker.returncode,
        'tracker_log_tail': _tail(logs['tracker'].name, 15),
    }
    return record


def summary(record: Dict) -> str:
    """Printable summary of a record."""
    lines = ['loop  sent  received  tracked  published  with_tracks  failed  dropped  IDs']
    for row in record['loops']:
        ids = row['confirmed_ids']
        shown = ','.join(str(i) for i in ids[:8]) + (',...' if len(ids) > 8 else '')
        lines.append(f"{row['loop']:4d}  {row['sent']:4d}  {row['received']:8d}  "
                     f"{row['tracked']:7d}  {row['published']:9d}  {row['with_tracks']:11d}  "
                     f"{row['failed']:6d}  {row['dropped_messages']:7d}  {len(ids)}: {shown}"
                     + ('' if row['complete'] else '  (cut off)'))
    rss = record['rss_summary']
    totals = record['totals']
    lines.append(f"memory (tracker RSS): at the first skeletons {rss['first_mb']} MB, "
                 f"max {rss['max_mb']} MB, end {rss['end_mb']} MB, growth over the second half "
                 f"{rss['growth_mb_per_min_second_half']:+.2f} MB/min")
    lines.append(f"totals: {totals['loops']} loops, {totals['sent']} frames sent, "
                 f"{totals['tracked']} tracked, {totals['published']} published, "
                 f"{totals['failed']} failed, {totals['dropped']} messages dropped, "
                 f"{totals['time_jumps']} time jumps; tracker exit code "
                 f"{record['tracker_exit_code']}")
    for name, counts in sorted(record['diagnostics_not_ok'].items()):
        lines.append(f'diagnostics {name}: {counts} (last: '
                     f"{record['diagnostics_last_not_ok_message'][name]})")
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Entry point."""
    args = build_parser().parse_args(argv)
    try:
        for text in args.param:
            parse_param(text)
        if not (args.duration > 0 and args.rate > 0 and args.sample_period > 0):
            raise ValueError('--duration, --rate and --sample-period must be positive')
    except ValueError as err:
        print(f'soak_benchmark: error: {err}', file=sys.stderr)
        return 2
    try:
        record = run(args)
    except RuntimeError as err:
        print(f'soak_benchmark: {err}', file=sys.stderr)
        return 1
    print(summary(record))
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=1))
        print(f'record: {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
