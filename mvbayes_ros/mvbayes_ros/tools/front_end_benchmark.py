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
2. End to end: the tracker node (``input_mode: images``, ``part_network`` openpose or
   movenet, the shipped tracker defaults but for the upper-body thresholds the billboards
   need: min_joints 4, trigger_threshold 0.2, kill_threshold 0.1) in its own process over DDS
   (Fast DDS large-data profile), fed sensor_msgs/Image frames in lock step: each frame's
   images go out once the skeletons of the previous one came back. Printed: frames per second
   over ``--node-frames`` frames after a warm-up (wall clock: image transport, decoding, front
   end, tracking and publishing), and the node process's CPU time per frame.

On a shared machine wall times follow the load (printed); CPU times per frame at 1 thread
stay meaningful. The node runs are interleaved too (front end, then cameras), ``--node-repeats``
times.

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


def _cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process (Linux /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def node_rate(front_end: str, model: Path, scene, frames: int, warmup: int, threads: int,
              workdir: Path) -> dict:
    """Frames per second and node CPU ms per frame of the tracker node in image mode."""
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
    name, width = split(front_end)
    command = [sys.executable, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args',
               '-p', f"cameras:=[{', '.join(repr(c.name) for c in rig.cameras)}]",
               '-p', f'calibration_file:={calibration}', '-p', 'input_mode:=images',
               '-p', f'part_network:={name}', '-p', f'part_network_model_path:={model}',
               '-p', f'part_network_input_width:={width}',
               '-p', 'qos_reliability:=reliable', '-p', 'qos_depth:=2',
               '-p', 'sync_camera_timeout:=30.0', '-p', f'num_threads:={threads}',
               '-p', 'publish_markers:=false']
    for item in UPPER_BODY:
        command += ['-p', item]
    node = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    os.environ.update(dds_profile_env())
    context = rclpy.Context()
    rclpy.init(context=context)
    player = Node('mvbayes_front_end_benchmark', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player)
    qos = QoSProfile(depth=2, reliability=ReliabilityPolicy.RELIABLE)
    publishers = [player.create_publisher(Image, f'/{camera_namespace(c.name)}/image_raw', qos)
                  for c in rig.cameras]
    answered = set()
    player.create_subscription(
        TrackedSkeletonArray, '/skeletons',
        lambda m: answered.add(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec),
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    tracked = []
    try:
        deadline = time.monotonic() + 60
        while any(p.get_subscription_count() == 0 for p in publishers) \
                or player.count_publishers('/skeletons') == 0:
            if node.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError('tracker node did not start: '
                                   + (node.communicate()[0] or '')[-2000:])
            executor.spin_once(timeout_sec=0.1)
        times = []
        cpu_start = wall_start = None
        for k in range(warmup + frames):
            if k == warmup:
                cpu_start, wall_start = _cpu_seconds(node.pid), time.perf_counter()
            stamp_ns = int(round(k * 1e9 / scene.fps))
            msgs = []
            for image in scene.images(k % scene.num_frames):
                msg = Image(height=image.shape[0], width=image.shape[1], encoding='rgb8',
                            step=3 * image.shape[1], data=image.tobytes())
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
                msgs.append(msg)
            sent = time.perf_counter()
            for publisher, msg in zip(publishers, msgs):
                publisher.publish(msg)
            deadline = time.monotonic() + 30
            while stamp_ns not in answered and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.002)
            if stamp_ns not in answered:
                raise RuntimeError(f'no skeletons for frame {k} within 30 s')
            if k >= warmup:
                times.append(time.perf_counter() - sent)
            tracked.append(stamp_ns)
        wall = time.perf_counter() - wall_start
        cpu = _cpu_seconds(node.pid) - cpu_start
    finally:
        node.terminate()
        try:
            node.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            node.kill()
        executor.shutdown()
        player.destroy_node()
        rclpy.shutdown(context=context)
    return {'front_end': front_end, 'cameras': len(rig.cameras), 'threads': threads,
            'frames': frames, 'rate_hz': round(frames / wall, 2),
            'median_frame_ms': round(1e3 * statistics.median(times), 1),
            'node_cpu_ms_per_frame': round(1e3 * cpu / frames, 1)}


def main(argv=None) -> int:
    """Print both tables (and write them as JSON with --json)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--image-size', default='1032x776')
    parser.add_argument('--repeats', type=int, default=7)
    parser.add_argument('--node-frames', type=int, default=40)
    parser.add_argument('--node-warmup', type=int, default=5)
    parser.add_argument('--node-repeats', type=int, default=1)
    parser.add_argument('--node-threads', type=int, default=2)
    parser.add_argument('--front-ends', nargs='+', choices=FRONT_ENDS, default=list(FRONT_ENDS))
    parser.add_argument('--no-node', action='store_true', help='front ends alone only')
    parser.add_argument('--quick', action='store_true',
                        help='3 repeats, 15 node frames, 3 cameras for the node')
    parser.add_argument('--json', type=Path, default=None)
    args = parser.parse_args(argv)
    width, _, height = args.image_size.lower().partition('x')
    image_size = (int(width), int(height))
    node_cameras = NODE_CAMERAS
    if args.quick:
        args.repeats, args.node_frames, node_cameras = 3, 15, (3,)
    try:
        models = {fe: (ensure_default_model() if split(fe)[0] == 'openpose'
                       else ensure_movenet_model()) for fe in args.front_ends}
    except ModelUnavailable as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    print(f'load average {os.getloadavg()[0]:.1f}; {os.cpu_count()} CPU cores '
          f'({platform.processor() or platform.machine()}); images {image_size[0]}x'
          f'{image_size[1]}; medians of {args.repeats}, interleaved')
    scene = make_billboard_scene(num_cameras=max(CAMERAS), image_size=image_size,
                                 num_frames=max(args.node_frames + args.node_warmup, 2))
    rows = time_front_ends(models, scene.images(0), CAMERAS, THREADS, args.repeats)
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
    result = {'front_end': rows, 'node': [], 'load_average': os.getloadavg()[0],
              'image_size': image_size}
    if not args.no_node:
        print(f'tracker node, image mode, lock step, {args.node_frames} frames, '
              f'num_threads {args.node_threads}:')
        with tempfile.TemporaryDirectory() as scratch:
            for _ in range(args.node_repeats):
                for c in node_cameras:
                    sub = make_billboard_scene(num_cameras=c, image_size=image_size,
                                               num_frames=args.node_frames + args.node_warmup)
                    for fe in args.front_ends:
                        record = node_rate(fe, models[fe], sub, args.node_frames,
                                           args.node_warmup, args.node_threads, Path(scratch))
                        record['load_average'] = round(os.getloadavg()[0], 1)
                        result['node'].append(record)
                        print(f"  {fe:9s} {c} cameras: {record['rate_hz']:6.2f} Hz "
                              f"(median frame {record['median_frame_ms']:.0f} ms, node CPU "
                              f"{record['node_cpu_ms_per_frame']:.0f} ms per frame; load "
                              f"{record['load_average']})")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
