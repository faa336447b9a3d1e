# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The two 2D front ends side by side: per-image and per-frame cost, and the node's rate.

Run as ``part_network_benchmark --compare`` (or this module). Images: a photo-billboard scene
(data.billboard_scene: two people, 5 cameras on an arc at different heights) rendered at
``--image-size`` (default Shelf's 1032 x 776).

1. Front end alone (`fields()` of vision.part_network.PartNetwork, OpenPose at its default
   432 input width, and of vision.movenet_network.MoveNetNetwork, MoveNet at its default 256
   long side and at 192, ``movenet:192``): images in, 14-joint part fields out, for 1
   (= ms per image), 3 and 5 cameras, at 1 and 2 onnxruntime threads. The settings run
   interleaved, ``--repeats`` times each; printed are medians of wall time and of this
   process's CPU time.
2. What a smaller MoveNet input costs: nose hits against the projected ground truth and
   keypoint distances to the 256 input (`keypoint_accuracy`).
3. End to end, images in over DDS (Fast DDS large-data profile), skeletons out, the shipped
   tracker defaults but for the upper-body thresholds the billboards need (min_joints 4,
   trigger_threshold 0.2, kill_threshold 0.1), in three layouts (``--layouts``):
   ``single``, the tracker node in ``input_mode: images`` (front end and tracking in one
   process, one after the other); ``pipeline``, a part_fields node (images -> uint8 part
   fields) feeding the tracker node in its part_fields mode, two processes working at once,
   so the rate is that of the slower one, not of the sum; ``split``, two part_fields nodes
   with half of the cameras each feeding the tracker node (three processes: on two cores
   the 2D work then fills what tracking leaves of the second core). ``--in-flight`` frames
   go out ahead of the skeletons (2, default: a pipeline's stages overlap; 1: lock step, the
   latency of the chain); ``--pin`` puts each process on a core of its own. Printed: frames
   per second over ``--node-frames`` frames after a warm-up (wall clock), the median latency
   (images sent -> skeletons back), each node process's CPU time per frame and, beside it,
   its share of a core while idle (measured for IDLE_SECONDS before the clock starts), and the CPU
   bound: 1000 / the busiest process's CPU ms per frame, the rate an idle machine with a
   core per process would reach. At the slow rates of a loaded machine the idle share
   inflates the CPU per frame (5% of a core at 1 Hz is 50 ms a frame), so each process's
   *busy* CPU per frame (its CPU less its idle share of the wall time) is printed too, and
   the busy bound: the rate at which the busiest process fills its core or all processes
   fill the machine's cores (min(1000 / max, 1000 cores / sum)), on an idle machine.

On a shared machine wall times follow the load (printed); CPU times per frame at 1 thread
stay meaningful. The node runs are interleaved too (layout, front end, then cameras),
``--node-repeats`` times. The benchmark's own process publishes the images; their messages
are made before the clock starts.

    python -m mvbayes_ros.tools.front_end_benchmark [--quick] [--json PATH]
"""
import argparse
import json
import os
from pathlib import Path
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, Sequence

import numpy as np

from ..data.billboard_scene import make_billboard_scene
from ..vision.model_store import ensure_default_model, ModelUnavailable
from ..vision.movenet_store import ensure_movenet_model

FRONT_ENDS = ('openpose', 'movenet', 'movenet:192')  # name[:input width]
CAMERAS = (1, 3, 5)
THREADS = (1, 2)
NODE_CAMERAS = (3, 5)
LAYOUTS = ('single', 'pipeline', 'split')
PRODUCERS = {'single': 0, 'pipeline': 1, 'split': 2}  # part_fields nodes per layout
IDLE_SECONDS = 3.0  # how long the idle CPU share of the nodes is measured
FULL_FRAME_WAIT_S = 5.0  # the tracker's sync_max_delay: frames are tracked with every camera
ACCURACY_VARIANTS = ('movenet', 'movenet:224', 'movenet:192', 'movenet:160')
UPPER_BODY = ('tracker.min_joints:=4', 'tracker.trigger_threshold:=0.2',
              'tracker.kill_threshold:=0.1')


def split(variant: str):
    """'movenet:192' -> ('movenet', 192); 'openpose' -> ('openpose', 0)."""
    name, _, width = variant.partition(':')
    return name, int(width or 0)


def load_network(variant: str, model: Path, threads: int):
    """Load a front end as the nodes do."""
    from ..ros.node_common import load_part_network
    name, width = split(variant)
    return load_part_network(str(model), 'cpu', threads, 'the benchmark', width, name)


def time_front_ends(models: Dict[str, Path], images: List[np.ndarray], cameras: Sequence[int],
                    threads: Sequence[int], repeats: int) -> List[dict]:
    """Median wall and CPU ms per frame for every (front end, threads, cameras), interleaved."""
    networks = {(fe, t): load_network(fe, models[fe], t) for fe in models for t in threads}
    for network in networks.values():  # warm-up: the first call allocates
        network.fields(images[:max(cameras)])
    samples: Dict[tuple, List[tuple]] = {}
    for _ in range(repeats):
        for c in cameras:
            for (fe, t), network in networks.items():
                wall, cpu = time.perf_counter(), time.process_time()
                network.fields(images[:c])
                samples.setdefault((fe, t, c), []).append(
                    (1e3 * (time.perf_counter() - wall), 1e3 * (time.process_time() - cpu)))
    rows = []
    for (fe, t, c), values in samples.items():
        rows.append({'front_end': fe, 'threads': t, 'cameras': c,
                     'wall_ms': round(statistics.median(v[0] for v in values), 1),
                     'cpu_ms': round(statistics.median(v[1] for v in values), 1)})
    return rows


def keypoint_accuracy(variants: Sequence[str], model: Path, scene, frames: Sequence[int],
                      tolerance_px: float = 15.0, min_score: float = 0.2) -> List[dict]:
    """Measure what a smaller MoveNet input costs in keypoints on the billboard images.

    Per variant: noses (the photo's sharp ground-truth point, projected into every camera)
    with a detected nose within tolerance_px, and their median error; and, for every COCO-17
    keypoint both this variant and the 256 input score >= min_score on (people matched by
    nose), the median and 95th percentile distance to the 256 input's keypoint. Image pixels.
    """
    from ..vision.movenet import COCO17_NAMES
    nose = COCO17_NAMES.index('nose')
    networks = {v: load_network(v, model, 1) for v in dict.fromkeys(['movenet', *variants])}
    people = {v: [] for v in networks}   # per variant: per (frame, camera) the People
    truth = []                           # per (frame, camera): (persons, 2) nose pixels
    for frame in frames:
        images = scene.images(frame)
        uv, _ = scene.rig.project(scene.joints(frame)['nose'])
        truth += list(uv)
        for v, network in networks.items():
            people[v] += network.people(images)
    rows = []
    for v in variants:
        errors, found, deviations = [], 0, []
        for view, gt in enumerate(truth):
            own, ref = people[v][view].keypoints, people['movenet'][view].keypoints
            for point in gt:
                seen = own[own[:, nose, 2] >= min_score, nose, :2]
                if len(seen):
                    error = float(np.linalg.norm(seen - point, axis=1).min())
                    found += error <= tolerance_px
                    errors += [error] if error <= tolerance_px else []
            if not len(own) or not len(ref):
                continue
            # the 256 input's person nearest by nose, per person of this variant
            match = np.linalg.norm(own[:, None, nose, :2] - ref[None, :, nose, :2],
                                   axis=2).argmin(axis=1)
            pair = ref[match]
            both = (own[..., 2] >= min_score) & (pair[..., 2] >= min_score)
            deviations += list(np.linalg.norm(own[..., :2] - pair[..., :2], axis=2)[both])
        rows.append({'front_end': v, 'noses_found': int(found),
                     'noses_total': int(sum(len(gt) for gt in truth)),
                     'nose_error_px': round(float(np.median(errors)), 1) if errors else None,
                     'vs_256_median_px': round(float(np.median(deviations)), 1)
                     if deviations else None,
                     'vs_256_p95_px': round(float(np.percentile(deviations, 95)), 1)
                     if deviations else None,
                     'input': list(networks[v].input_size(
                         [(c.width, c.height) for c in scene.rig.cameras]))})
    return rows


def _cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process (Linux /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _node_command(module: str, parameters: Sequence[str]) -> List[str]:
    command = [sys.executable, '-m', module, '--ros-args']
    for item in parameters:
        command += ['-p', item]
    return command


def _front_end_parameters(front_end: str, model: Path, threads: int) -> List[str]:
    return [f'part_network:={split(front_end)[0]}', f'part_network_model_path:={model}',
            f'num_threads:={threads}']


def node_commands(front_end: str, model: Path, camera_names: Sequence[str], calibration: Path,
                  threads: int, pipelined: bool, producers: int = 1) -> Dict[str, List[str]]:
    """Process name -> command line of the nodes under test.

    The tracker node alone in image mode, or (pipelined) `producers` part_fields nodes
    (images -> part fields, uint8; the cameras split between them in order) feeding the
    tracker node in its part_fields mode.
    """
    def listed(names):
        return f"cameras:=[{', '.join(repr(c) for c in names)}]"

    cameras = listed(camera_names)
    name, width = split(front_end)
    # The tracker waits for every camera (FULL_FRAME_WAIT_S): the part fields of two
    # part_fields nodes come apart by more than the default sync_max_delay on a loaded machine,
    # and partial frames would be tracked sooner and cheaper than the frames under test.
    tracker = [cameras, f'calibration_file:={calibration}', 'qos_reliability:=reliable',
               'qos_depth:=2', 'sync_camera_timeout:=30.0',
               f'sync_max_delay:={FULL_FRAME_WAIT_S}', f'num_threads:={threads}',
               'publish_markers:=false', *UPPER_BODY]
    if not pipelined:
        tracker += ['input_mode:=images', f'part_network_input_width:={width}',
                    *_front_end_parameters(front_end, model, threads)]
        return {'tracker': _node_command('mvbayes_ros.ros.tracker_node', tracker)}
    commands = {}
    for k, share in enumerate(np.array_split(np.array(list(camera_names), object),
                                             max(1, int(producers)))):
        producer = [listed(share), f'input_width:={width}', 'input_reliability:=reliable',
                    'input_depth:=2', 'encoding:=uint8',
                    *_front_end_parameters(front_end, model, threads)]
        name = 'part_fields' if k == 0 else f'part_fields_{k + 1}'
        # Two nodes of one name would clash in the ROS graph: the later ones are renamed.
        rename = [] if k == 0 else ['-r', f'__node:=mvbayes_part_fields_{k + 1}']
        commands[name] = _node_command('mvbayes_ros.ros.part_fields_node', producer) + rename
    commands['tracker'] = _node_command('mvbayes_ros.ros.tracker_node', tracker)
    return commands


def node_rate(front_end: str, model: Path, scene, frames: int, warmup: int, threads: int,
              workdir: Path, pipelined: bool = False, in_flight: int = 1,
              pin: bool = False, producers: int = 1) -> dict:
    """Frames per second and CPU ms per frame of each node process, images in, skeletons out.

    pipelined: the front end runs in `producers` part_fields nodes of their own, the tracker
    node takes their part fields. in_flight: frames sent ahead of the skeletons (1: lock step,
    the latency of the whole chain; 2: a pipeline runs its stages at once, throughput = the
    slowest stage).
    pin: each node process on a core of its own (part_fields on CPU 0, tracker on CPU 1).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image
    from mvbayes_msgs.msg import TrackedSkeletonArray
    from ..ros.conversions import camera_namespace
    from .shelf_benchmark import dds_profile_env
    rig = scene.rig
    calibration = workdir / 'calibration.json'
    calibration.write_text(json.dumps({c.name: {
        'K': c.K.ravel().tolist(), 'RT': np.hstack([c.R, c.t[:, None]]).ravel().tolist(),
        'imgSize': [c.width, c.height]} for c in rig.cameras}))
    env = dict(os.environ, **dds_profile_env())
    env['PYTHONPATH'] = os.pathsep.join(
        p for p in [str(Path(__file__).resolve().parents[2]), env.get('PYTHONPATH', '')] if p)
    commands = node_commands(front_end, model, [c.name for c in rig.cameras], calibration,
                             threads, pipelined, producers)
    cores = sorted(os.sched_getaffinity(0))
    processes = {}
    for k, (name, command) in enumerate(commands.items()):
        core = {cores[(k + len(cores) - len(commands)) % len(cores)]} if pin else None
        processes[name] = subprocess.Popen(
            command, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            preexec_fn=(lambda c=core: os.sched_setaffinity(0, c)) if core else None)
    os.environ.update(dds_profile_env())
    context = rclpy.Context()
    rclpy.init(context=context)
    player = Node('mvbayes_front_end_benchmark', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player)
    qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)
    publishers = [player.create_publisher(Image, f'/{camera_namespace(c.name)}/image_raw', qos)
                  for c in rig.cameras]
    answered: Dict[int, float] = {}  # stamp -> arrival (perf_counter)

    def on_skeletons(msg):
        answered[msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec] = time.perf_counter()

    player.create_subscription(TrackedSkeletonArray, '/skeletons', on_skeletons,
                               QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))

    def wait_for(stamp_ns: int, seconds: float) -> bool:
        deadline = time.monotonic() + seconds
        while stamp_ns not in answered and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.002)
        return stamp_ns in answered

    # The messages are made before the clock starts: rendering and copying 5 images a frame
    # would otherwise compete with the nodes for the cores.
    stamps = [int(round(k * 1e9 / scene.fps)) for k in range(warmup + frames)]
    frames_msgs = []
    for k, stamp_ns in enumerate(stamps):
        msgs = []
        for image in scene.images(k % scene.num_frames):
            msg = Image(height=image.shape[0], width=image.shape[1], encoding='rgb8',
                        step=3 * image.shape[1], data=image.tobytes())
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
            msgs.append(msg)
        frames_msgs.append(msgs)
    sent_at = {}
    try:
        deadline = time.monotonic() + 60
        while any(p.get_subscription_count() == 0 for p in publishers) \
                or player.count_publishers('/skeletons') == 0:
            if any(p.poll() is not None for p in processes.values()) \
                    or time.monotonic() > deadline:
                raise RuntimeError('nodes did not start: ' + ' | '.join(
                    (p.communicate()[0] or '')[-1000:] for p in processes.values()
                    if p.poll() is not None))
            executor.spin_once(timeout_sec=0.1)
        cpu_start = wall_start = None
        for k, stamp_ns in enumerate(stamps):
            if k == warmup:
                wait_for(stamps[k - 1], 30)  # the warm-up drains before the clock starts
                idle = _idle_cpu_share(processes, executor, IDLE_SECONDS)
                cpu_start = {n: _cpu_seconds(p.pid) for n, p in processes.items()}
                wall_start = time.perf_counter()
            if k - in_flight >= 0 and not wait_for(stamps[k - in_flight], 30):
                raise RuntimeError(f'no skeletons for frame {k - in_flight} within 30 s')
            sent_at[stamp_ns] = time.perf_counter()
            for publisher, msg in zip(publishers, frames_msgs[k]):
                publisher.publish(msg)
            executor.spin_once(timeout_sec=0)
        for stamp_ns in stamps[-in_flight:]:
            if not wait_for(stamp_ns, 30):
                raise RuntimeError('no skeletons for the last frames within 30 s')
        wall = time.perf_counter() - wall_start
        cpu = {n: _cpu_seconds(p.pid) - cpu_start[n] for n, p in processes.items()}
    finally:
        for process in processes.values():
            process.terminate()
        for process in processes.values():
            try:
                process.communicate(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
        executor.shutdown()
        player.destroy_node()
        rclpy.shutdown(context=context)
    latency = statistics.median(answered[t] - sent_at[t] for t in stamps[warmup:])
    record = {'front_end': front_end, 'cameras': len(rig.cameras), 'threads': threads,
              'pipelined': pipelined, 'producers': producers if pipelined else 0,
              'in_flight': in_flight, 'pinned': pin,
              'frames': frames, 'rate_hz': round(frames / wall, 2),
              'median_latency_ms': round(1e3 * latency, 1)}
    # CPU per frame is the whole CPU time of the process over the timed frames; its share of a
    # core while idle (timers, DDS, diagnostics; measured before the clock starts) is shown
    # beside it, as at the slow rates of a loaded machine it inflates the time per frame.
    for name, seconds in cpu.items():
        record[f'{name}_cpu_ms_per_frame'] = round(1e3 * seconds / frames, 1)
        record[f'{name}_idle_cpu_percent'] = round(100 * idle[name], 1)
    record['node_cpu_ms_per_frame'] = round(1e3 * sum(cpu.values()) / frames, 1)
    # What the CPU time allows on an idle machine with one core per process: the busiest bounds.
    record['cpu_bound_hz'] = round(1e3 / max(record[f'{n}_cpu_ms_per_frame'] for n in cpu), 1)
    busy = busy_cpu_ms_per_frame(cpu, idle, wall, frames)
    for name, value in busy.items():
        record[f'{name}_busy_cpu_ms_per_frame'] = round(value, 1)
    cores = len(os.sched_getaffinity(0))
    record['busy_cpu_bound_hz'] = round(cpu_bound_hz(busy.values(), cores), 1)
    return record


def busy_cpu_ms_per_frame(cpu_s: Dict[str, float], idle_share: Dict[str, float], wall_s: float,
                          frames: int) -> Dict[str, float]:
    """Per process the CPU ms per frame less what it spends idle over the same wall time."""
    return {name: max(0.0, 1e3 * (seconds - idle_share[name] * wall_s) / frames)
            for name, seconds in cpu_s.items()}


def cpu_bound_hz(cpu_ms_per_frame, cores: int) -> float:
    """Rate an idle machine allows: no process beyond its core, all within `cores` cores."""
    values = list(cpu_ms_per_frame)
    return min(1e3 / max(values), 1e3 * min(cores, len(values)) / sum(values))


def _idle_cpu_share(processes: Dict[str, subprocess.Popen], executor,
                    seconds: float) -> Dict[str, float]:
    """Share of a core each process spends while no images arrive (spinning the player)."""
    start = {n: _cpu_seconds(p.pid) for n, p in processes.items()}
    began = time.perf_counter()
    while time.perf_counter() - began < seconds:
        executor.spin_once(timeout_sec=0.05)
    wall = time.perf_counter() - began
    return {n: (_cpu_seconds(p.pid) - start[n]) / wall for n, p in processes.items()}


def variant(text: str) -> str:
    """Argument type of --front-ends: 'openpose' or 'movenet', optionally ':<input width>'."""
    name, _, width = text.partition(':')
    if name not in ('openpose', 'movenet') or (width and not width.isdigit()):
        raise argparse.ArgumentTypeError(f'{text!r}: expected openpose or movenet[:width]')
    return text


def format_node_record(record: dict, layout: str) -> str:
    """One printed line of a node_rate record."""
    names = [key[:-len('_idle_cpu_percent')] for key in record
             if key.endswith('_idle_cpu_percent')]
    cpu = ', '.join(f"{name} {record[f'{name}_cpu_ms_per_frame']:.0f} "
                    f"(idle {record[f'{name}_idle_cpu_percent']:.0f}%, busy "
                    f"{record[f'{name}_busy_cpu_ms_per_frame']:.0f})" for name in names)
    return (f"  {record['front_end']:11s} {record['cameras']} cameras {layout:8s}: "
            f"{record['rate_hz']:6.2f} Hz (median latency {record['median_latency_ms']:.0f} ms; "
            f"CPU ms per frame {cpu}; CPU bound {record['cpu_bound_hz']:.1f} Hz, busy "
            f"{record['busy_cpu_bound_hz']:.1f} Hz; load {record['load_average']})")


def main(argv=None) -> int:
    """Print both tables (and write them as JSON with --json)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--image-size', default='1032x776')
    parser.add_argument('--repeats', type=int, default=7)
    parser.add_argument('--node-frames', type=int, default=40)
    parser.add_argument('--node-warmup', type=int, default=5)
    parser.add_argument('--node-repeats', type=int, default=1)
    parser.add_argument('--node-threads', type=int, default=2)
    parser.add_argument('--front-ends', nargs='+', type=variant, default=list(FRONT_ENDS),
                        help='openpose or movenet, each optionally :input width')
    parser.add_argument('--no-node', action='store_true', help='front ends alone only')
    parser.add_argument('--nodes-only', action='store_true',
                        help='the node runs only (no front-end table, no keypoint accuracy)')
    parser.add_argument('--node-cameras', nargs='+', type=int, default=list(NODE_CAMERAS),
                        help='camera counts of the node runs')
    parser.add_argument('--node-front-ends', nargs='+', type=variant, default=None,
                        help='front ends of the node runs (default: --front-ends)')
    parser.add_argument('--layouts', nargs='+', choices=LAYOUTS, default=list(LAYOUTS),
                        help='single: the tracker node in image mode; pipeline: a part_fields '
                        'node feeding the tracker node; split: two part_fields nodes')
    parser.add_argument('--in-flight', type=int, default=2,
                        help='frames sent ahead of the skeletons (1: lock step)')
    parser.add_argument('--pin', action='store_true',
                        help='each node process on a core of its own')
    parser.add_argument('--quick', action='store_true',
                        help='3 repeats, 15 node frames, 3 cameras for the node')
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args(argv)
    width, _, height = args.image_size.lower().partition('x')
    image_size = (int(width), int(height))
    node_cameras = tuple(args.node_cameras)
    if args.quick:
        args.repeats, args.node_frames, node_cameras = 3, 15, (3,)
    try:
        models = {fe: (ensure_default_model() if split(fe)[0] == 'openpose'
                       else ensure_movenet_model())
                  for fe in dict.fromkeys(args.front_ends + (args.node_front_ends or []))}
    except ModelUnavailable as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    print(f'load average {os.getloadavg()[0]:.1f}; {os.cpu_count()} CPU cores '
          f'({platform.processor() or platform.machine()}); images {image_size[0]}x'
          f'{image_size[1]}; medians of {args.repeats}, interleaved')
    scene = make_billboard_scene(num_cameras=max(CAMERAS), image_size=image_size,
                                 num_frames=max(args.node_frames + args.node_warmup, 2))
    result = {'front_end': [], 'node': [], 'load_average': os.getloadavg()[0],
              'image_size': image_size}
    if not args.nodes_only:
        rows = result['front_end'] = time_front_ends(
            {fe: models[fe] for fe in args.front_ends}, scene.images(0), CAMERAS, THREADS,
            args.repeats)
        print('front end alone: ms per frame, wall (CPU)')
        header = 'threads cameras ' + ''.join(f'{fe:>22s}' for fe in args.front_ends)
        print(header)
        for t in THREADS:
            for c in CAMERAS:
                cells = []
                for fe in args.front_ends:
                    row = next(r for r in rows if (r['front_end'], r['threads'], r['cameras'])
                               == (fe, t, c))
                    cells.append(f"{row['wall_ms']:9.1f} ({row['cpu_ms']:7.1f})")
                print(f'{t:7d} {c:7d} ' + ''.join(f'{cell:>22s}' for cell in cells))
        if any(split(fe)[0] == 'movenet' for fe in args.front_ends):
            result['keypoints'] = keypoint_accuracy(ACCURACY_VARIANTS, ensure_movenet_model(),
                                                    scene, range(0, scene.num_frames, 7))
            print('movenet keypoints by input size (image pixels; noses: projected ground '
                  'truth, within 15 px; all keypoints: distance to those of the 256 input):')
            for row in result['keypoints']:
                print(f"  {row['front_end']:11s} input {row['input'][0]}x{row['input'][1]}: "
                      f"noses {row['noses_found']}/{row['noses_total']}, median error "
                      f"{row['nose_error_px']} px; keypoints vs 256: median "
                      f"{row['vs_256_median_px']} px, p95 {row['vs_256_p95_px']} px")
    if not args.no_node:
        print(f'nodes, images in, skeletons out, {args.node_frames} frames, '
              f'{args.in_flight} in flight, num_threads {args.node_threads}'
              f'{", pinned" if args.pin else ""}; CPU per frame (idle: the share of a core while '
              'no images come; busy: less that share of the wall time); CPU bound: 1000 / CPU '
              'ms per frame of the busiest process; busy bound: min(1000 / max, 1000 cores / '
              'sum) of the busy CPU ms):')
        with tempfile.TemporaryDirectory() as scratch:
            for _ in range(args.node_repeats):
                for c in node_cameras:
                    sub = make_billboard_scene(num_cameras=c, image_size=image_size,
                                               num_frames=args.node_frames + args.node_warmup)
                    for fe in args.node_front_ends or args.front_ends:
                        for layout in args.layouts:
                            record = node_rate(fe, models[fe], sub, args.node_frames,
                                               args.node_warmup, args.node_threads,
                                               Path(scratch), layout != 'single',
                                               args.in_flight, args.pin,
                                               PRODUCERS[layout])
                            record['load_average'] = round(os.getloadavg()[0], 1)
                            result['node'].append(record)
                            print(format_node_record(record, layout))
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
