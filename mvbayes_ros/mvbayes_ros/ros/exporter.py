# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""record: write the tracker's output to JSON Lines (and optionally a rosbag2 bag).

    record --output tracks.jsonl [--topic skeletons] [--bag DIR]
           [--frame-rate 25 | --frame-topic /dataset/frame] [--max-messages N]

One line per received mvbayes_msgs/TrackedSkeletonArray:

    {"frame": <dataset frame number or null>, "stamp": <float seconds>,
     "tracks": [{"id": <int>, "joints": {"<joint name>": [x, y, z], ...},
                 "std": {"<joint name>": <metres>, ...},
                 "state": "tentative" | "confirmed" | "lost", "confidence": <0..1>,
                 "root": [x, y, z], "heading": <rad>, "velocity": [vx, vy, vz] (m/s),
                 "covariance": {"<joint name>": [9 values, row-major, m^2], ...}}],
     "ended_track_ids": [<int>, ...]}

The fields are those of mvbayes_msgs/TrackedSkeleton version 2 (documented there); a value
the message gives as NaN (unknown velocity, a joint without covariance) is null here.

Joint names are the message's (left_hip ... nose for the 14-joint model). Every joint with a
finite position is written, also those the tracker flags invalid (joint_valid false: low part
confidence, the position is the filter's prediction), as the evaluation protocols score every
joint; `--valid-only` leaves the invalid ones out. Non-finite joints are always left out of
both `joints` and `std` (JSON has no NaN). `--states` limits the tracks written (default all).

Frame number of a message, first match wins:
- `--frame-topic T` (std_msgs/Header, dataset frame number in frame_id, as `convert_dataset`
  writes on /dataset/frame): the frame whose stamp equals the message's stamp;
- `--frame-rate R` (with `--frame-offset K`): round(stamp * R) + K, which inverts the bag
  converter's stamps (stamp = frame / R);
- otherwise null.

`--timing PATH` writes, per message, its stamp and the wall time it was received (the Shelf
benchmark joins it with replay's publish log to measure latency). `--idle-timeout S` exits once
messages have stopped for S seconds (after the first one). `--ready-file PATH` is written once
the subscription is matched to `--ready-publishers` publishers (and a settle second has
passed): `replay --wait-ready-file PATH` starts only then, so the first frame is recorded.
"""
import argparse
import json
import math
from pathlib import Path
import sys
import time
from typing import Dict, Optional, Sequence

SKELETONS_TOPIC = 'skeletons'
"""Relative, as the tracker publishes it: `record --ros-args -r __ns:=/robot` records the
tracker running in /robot. The bag copy names the topic by its resolved name, as rosbag2 does."""
STATE_NAMES = {0: 'tentative', 1: 'confirmed', 2: 'lost'}


def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time -> float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_key(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact dictionary key)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _finite_or_none(value) -> Optional[float]:
    value = float(value)
    return value if math.isfinite(value) else None


def _vector_or_none(values) -> Optional[list]:
    values = [float(v) for v in values]
    return values if all(math.isfinite(v) for v in values) else None


def skeletons_to_record(msg, frame: Optional[int], states: Optional[Sequence[str]] = None,
                        valid_only: bool = False) -> dict:
    """Turn a TrackedSkeletonArray into the JSON Lines record (a dict)."""
    names = list(msg.joint_names)
    tracks = []
    for skeleton in msg.skeletons:
        if states is not None and STATE_NAMES.get(int(skeleton.state)) not in states:
            continue
        if len(skeleton.joints) != len(names) or len(skeleton.position_std) != len(names):
            raise ValueError(f'track {skeleton.track_id}: {len(skeleton.joints)} joints and '
                             f'{len(skeleton.position_std)} std for {len(names)} joint names')
        valid = list(skeleton.joint_valid) or [True] * len(names)
        covariance = list(skeleton.position_covariance)
        if len(covariance) != 9 * len(names):
            covariance = [math.nan] * (9 * len(names))
        joints, std, cov = {}, {}, {}
        for j, (name, point, spread, ok) in enumerate(zip(names, skeleton.joints,
                                                          skeleton.position_std, valid)):
            xyz = (float(point.x), float(point.y), float(point.z))
            if (valid_only and not ok) or not all(math.isfinite(v) for v in xyz):
                continue
            joints[name] = list(xyz)
            std[name] = _finite_or_none(spread)
            cov[name] = _vector_or_none(covariance[9 * j:9 * j + 9])
        root = skeleton.root_position
        speed = skeleton.velocity
        tracks.append({'id': int(skeleton.track_id), 'joints': joints, 'std': std,
                       'state': STATE_NAMES.get(int(skeleton.state), int(skeleton.state)),
                       'confidence': _finite_or_none(skeleton.confidence),
                       'root': _vector_or_none((root.x, root.y, root.z)),
                       'heading': _finite_or_none(skeleton.heading),
                       'velocity': _vector_or_none((speed.x, speed.y, speed.z)),
                       'covariance': cov})
    return {'frame': frame, 'stamp': stamp_seconds(msg.header.stamp), 'tracks': tracks,
            'ended_track_ids': [int(t) for t in msg.ended_track_ids]}


class FrameResolver:
    """Maps output stamps to dataset frame numbers (see the module docstring)."""

    def __init__(self, frame_rate: Optional[float] = None, frame_offset: int = 0):
        self.frame_rate = frame_rate
        self.frame_offset = int(frame_offset)
        self.by_stamp: Dict[int, int] = {}

    def add_frame_message(self, header):
        """Remember a /dataset/frame Header (frame number in frame_id)."""
        try:
            self.by_stamp[stamp_key(header.stamp)] = int(header.frame_id)
        except ValueError:
            pass  # not a frame-number header: ignore it

    def frame_of(self, stamp) -> Optional[int]:
        """Return the frame number of a stamp, or None when unknown."""
        key = stamp_key(stamp)
        if key in self.by_stamp:
            return self.by_stamp[key]
        if self.frame_rate:
            return int(round(stamp_seconds(stamp) * self.frame_rate)) + self.frame_offset
        return None


class Recorder:
    """Subscribes to the skeletons and writes records; optional bag copy with rosbags."""

    def __init__(self, node, output, topic: str = SKELETONS_TOPIC, bag=None,
                 resolver: Optional[FrameResolver] = None, frame_topic: Optional[str] = None,
                 states=None, timing=None, valid_only: bool = False):
        from mvbayes_msgs.msg import TrackedSkeletonArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Header
        self.node = node
        self.output = open(output, 'w') if output else None
        self.timing = open(timing, 'w') if timing else None
        self.resolver = resolver or FrameResolver()
        self.states = states
        self.valid_only = valid_only
        self.count = 0
        self.last_received = None
        self.bag_writer = None
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        if frame_topic:
            # Frame headers come from the replay at the same time as the camera messages, so
            # they normally arrive before the tracker's output for that stamp.
            node.create_subscription(Header, frame_topic, self.resolver.add_frame_message,
                                     reliable)
        self.subscription = node.create_subscription(TrackedSkeletonArray, topic,
                                                     self._on_skeletons, reliable)
        if bag:
            self._open_bag(bag, self.subscription.topic_name)

    def _open_bag(self, bag, topic):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from ..data.bags import make_typestore
        self.store = make_typestore()
        self.bag_writer = Writer(Path(bag), version=9, storage_plugin=StoragePlugin.MCAP)
        self.bag_writer.open()
        self.bag_conn = self.bag_writer.add_connection(
            topic, 'mvbayes_msgs/msg/TrackedSkeletonArray', typestore=self.store)

    def _on_skeletons(self, msg):
        from rclpy.serialization import serialize_message
        received = time.time()
        self.last_received = time.monotonic()
        record = skeletons_to_record(msg, self.resolver.frame_of(msg.header.stamp), self.states,
                                     self.valid_only)
        if self.output is not None:
            self.output.write(json.dumps(record) + '\n')
            self.output.flush()
        if self.timing is not None:
            self.timing.write(json.dumps({'stamp': record['stamp'], 'received': received})
                              + '\n')
            self.timing.flush()
        if self.bag_writer is not None:
            self.bag_writer.write(self.bag_conn, stamp_key(msg.header.stamp),
                                  serialize_message(msg))
        self.count += 1

    def close(self):
        """Flush and close the outputs."""
        for handle in (self.output, self.timing):
            if handle is not None:
                handle.close()
        if self.bag_writer is not None:
            self.bag_writer.close()
            self.bag_writer = None


def build_parser():
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='record', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--output', help='JSON Lines file to write')
    parser.add_argument('--topic', default=SKELETONS_TOPIC)
    parser.add_argument('--bag', help='also record the messages into this new MCAP bag')
    parser.add_argument('--frame-topic', help='std_msgs/Header topic with frame numbers')
    parser.add_argument('--frame-rate', type=float, help='frame = round(stamp * rate) + offset')
    parser.add_argument('--frame-offset', type=int, default=0)
    parser.add_argument('--states', nargs='*', choices=sorted(STATE_NAMES.values()),
                        help='track states to write (default: all)')
    parser.add_argument('--valid-only', action='store_true',
                        help='leave out joints the tracker flags invalid')
    parser.add_argument('--timing', help='write stamp and receive wall time per message')
    parser.add_argument('--max-messages', type=int, default=0, help='stop after N (0: never)')
    parser.add_argument('--idle-timeout', type=float, default=0.0,
                        help='stop when no message came for this long after the first')
    parser.add_argument('--timeout', type=float, default=0.0, help='stop after this long')
    parser.add_argument('--ready-file', metavar='PATH',
                        help='write this file once the subscription is matched to '
                        '--ready-publishers publishers (replay --wait-ready-file waits for it)')
    parser.add_argument('--ready-publishers', type=int, default=1, metavar='N')
    return parser


def _check_writable(path, option: str):
    """Fail early, in one line, on an output that cannot be written."""
    try:
        with open(path, 'w'):
            pass
    except OSError as err:
        raise ValueError(f'cannot write {option} {path}: {err.strerror or err}') from err


# Once our subscription sees the publisher, the publisher's side of the match follows within
# milliseconds (both come from one discovery exchange); this margin covers a loaded machine.
READY_SETTLE_S = 1.0


class ReadySignal:
    """Writes the ready file once the recorder has been matched for READY_SETTLE_S."""

    def __init__(self, path, subscription, publishers: int):
        self.path = Path(path)
        self.subscription = subscription
        self.publishers = int(publishers)
        self.matched_since = None
        self.done = False
        if self.path.exists():
            self.path.unlink()

    def poll(self, now: float):
        """Check the match; write the file when due."""
        if self.done:
            return
        if self.subscription.get_publisher_count() < self.publishers:
            self.matched_since = None
            return
        if self.matched_since is None:
            self.matched_since = now
        if now - self.matched_since >= READY_SETTLE_S:
            partial = self.path.with_name(self.path.name + '.part')
            partial.write_text(json.dumps({'publishers': self.subscription.get_publisher_count(),
                                           'topic': self.subscription.topic_name}) + '\n')
            partial.replace(self.path)  # atomic: a reader never sees a half-written file
            self.done = True


def main(argv=None) -> int:
    """Entry point: record until Ctrl-C, --max-messages, --idle-timeout or --timeout."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.utilities import remove_ros_args
    # ROS arguments (--ros-args -r __ns:=/x, as `ros2 run` passes them) go to rclpy.
    argv = remove_ros_args(sys.argv)[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    if not args.output and not args.bag:
        print('record: error: give --output and/or --bag', file=sys.stderr)
        return 2
    if args.bag and Path(args.bag).exists():
        print(f'record: error: bag {args.bag} exists', file=sys.stderr)
        return 2
    try:
        for option, path in (('--output', args.output), ('--timing', args.timing),
                             ('--ready-file', args.ready_file)):
            if path:
                _check_writable(path, option)
    except ValueError as err:
        print(f'record: error: {err}', file=sys.stderr)
        return 2
    rclpy.init(args=sys.argv)
    node = rclpy.create_node('record')
    recorder = None
    try:
        recorder = Recorder(node, args.output, args.topic, args.bag,
                            FrameResolver(args.frame_rate, args.frame_offset), args.frame_topic,
                            args.states, args.timing, args.valid_only)
        ready = (ReadySignal(args.ready_file, recorder.subscription, args.ready_publishers)
                 if args.ready_file else None)
        began = time.monotonic()
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1 if ready is None or ready.done else 0.02)
            if ready is not None:
                ready.poll(time.monotonic())
            if args.max_messages and recorder.count >= args.max_messages:
                break
            now = time.monotonic()
            if args.timeout and now - began > args.timeout:
                break
            if (args.idle_timeout and recorder.last_received is not None
                    and now - recorder.last_received > args.idle_timeout):
                break
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if recorder is not None:
            recorder.close()
            print(f'record: wrote {recorder.count} messages', file=sys.stderr)
        node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
