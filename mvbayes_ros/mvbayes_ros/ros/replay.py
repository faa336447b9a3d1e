# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""replay: publish a rosbag2 bag on its topics with its timing, like `ros2 bag play`.

    replay BAG [--rate 1.0] [--start S] [--end E] [--loop] [--topics T ...]

Reads MCAP and sqlite3 bags (written by `ros2 bag record` or by `convert_dataset`) with the
`rosbags` library, which needs no ROS install. Message types are resolved from the bag's type
names ("pkg/msg/Name" -> `pkg.msg.Name`, so the package must be importable, e.g. mvbayes_msgs
from the colcon workspace); the recorded CDR bytes are published as they are, without
deserialising.

Timing: message i goes out at wall time t0 + (log_time_i - first) / rate, where `first` is the
bag start plus `--start` seconds; `--end` stops that many seconds after the bag start. With
`--loop` playback restarts after the last message (stamps inside the messages are unchanged, so
they jump backwards: the tracker's synchroniser resets on that).

QoS: every topic is published reliable, volatile, keep-last `--depth`. A reliable publisher
matches both reliable and best-effort subscriptions (the tracker subscribes to its camera
topics best effort, the sensor-data convention), whereas a best-effort publisher would never
reach a reliable subscriber. `--best-effort` publishes best effort instead (true sensor-data
behaviour: messages may drop under load).

`--step-topic T` plays in lock step instead: after the messages of one stamp it waits (up to
`--step-timeout`) for a message with that header stamp on T (e.g. the tracker's output), so a
consumer slower than real time still gets every frame; `--rate` still caps the speed.

`--wait-for-subscribers N` holds playback until every topic whose name matches
`--wait-topics` (default: part_fields topics) has at least N subscribers, so a pipeline started
at the same time sees the first frame. `--publish-log PATH` writes a JSON line per bag log time
(s; the header stamp in bags from convert_dataset) with the wall time when its last message
went out, which the Shelf benchmark uses to measure the tracker's latency.
"""
import argparse
import fnmatch
import importlib
import json
from pathlib import Path
import sys
import time


def resolve_message_type(type_name: str):
    """Import the rclpy message class of a type name like 'sensor_msgs/msg/CameraInfo'."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f'cannot parse message type name {type_name!r}')
    package, kind, name = parts
    try:
        module = importlib.import_module(f'{package}.{kind}')
    except ImportError as err:
        raise ValueError(f'message package {package!r} for {type_name} is not importable '
                         f'({err}); source the workspace that provides it') from err
    try:
        return getattr(module, name)
    except AttributeError as err:
        raise ValueError(f'{package}.{kind} has no message {name!r}') from err


class StepWaiter:
    """Lock-step helper: waits until a message stamped like the last frame comes back."""

    def __init__(self, node, topic: str, type_name: str, timeout: float):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.node = node
        self.timeout = float(timeout)
        self.seen = set()
        self.timeouts = 0
        node.create_subscription(resolve_message_type(type_name), topic, self._on_message,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))

    def _on_message(self, msg):
        stamp = (msg.header if hasattr(msg, 'header') else msg).stamp  # or a bare Header
        self.seen.add(int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec))

    def __call__(self, log_time_ns: int):
        """Spin until the answer for log_time_ns arrived or the timeout passed."""
        import rclpy
        deadline = time.monotonic() + self.timeout
        while log_time_ns not in self.seen and time.monotonic() < deadline and rclpy.ok():
            rclpy.spin_once(self.node, timeout_sec=0.01)
        if log_time_ns not in self.seen:
            self.timeouts += 1
        self.seen.discard(log_time_ns)


class BagPlayer:
    """Publishes the messages of one bag; the ROS node is created by the caller."""

    def __init__(self, node, bag_path, topics=None, rate: float = 1.0, start: float = 0.0,
                 end=None, depth: int = 10, best_effort: bool = False, logger=None):
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rosbags.rosbag2 import Reader
        if not rate > 0:
            raise ValueError(f'--rate must be > 0, got {rate}')
        self.node = node
        self.path = Path(bag_path)
        self.rate = float(rate)
        self.log = logger or (lambda text: print(text, file=sys.stderr))
        try:
            self.reader = Reader(self.path)
            self.reader.open()
        except Exception as err:  # noqa: B902 - rosbags raises several unrelated errors
            raise ValueError(f'cannot open bag {self.path}: {err}') from err
        qos = QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                         reliability=(ReliabilityPolicy.BEST_EFFORT if best_effort
                                      else ReliabilityPolicy.RELIABLE))
        self.connections = []
        self.publishers = {}
        self.types = {}
        for conn in self.reader.connections:
            if topics and not any(fnmatch.fnmatch(conn.topic, t) for t in topics):
                continue
            if conn.topic in self.publishers:
                self.connections.append(conn)
                continue
            try:
                msg_type = resolve_message_type(conn.msgtype)
            except ValueError as err:
                self.log(f'replay: skipping topic {conn.topic}: {err}')
                continue
            self.types[conn.topic] = msg_type
            self.publishers[conn.topic] = node.create_publisher(msg_type, conn.topic, qos)
            self.connections.append(conn)
        if not self.connections:
            raise ValueError(f'bag {self.path}: no topic to play (topics {topics})')
        self.bag_start = self.reader.start_time
        self.first = self.bag_start + int(round(start * 1e9))
        self.last = None if end is None else self.bag_start + int(round(end * 1e9))
        if self.last is not None and self.last < self.first:
            raise ValueError(f'--end {end} lies before --start {start}')

    def wait_for_subscribers(self, count: int, pattern: str, timeout: float, spin) -> bool:
        """Wait until each topic matching pattern has `count` subscribers; False on timeout."""
        watched = [p for t, p in self.publishers.items() if fnmatch.fnmatch(t, pattern)]
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() >= count for p in watched):
                return True
            spin(0.05)
        return False

    def play_once(self, publish_log=None, should_stop=lambda: False, step=None) -> int:
        """Play [first, last] once in real time scaled by rate; return messages published.

        step: optional callable(log_time_ns) run after the last message of every log time
        (lock-step playback: it waits for the consumer's answer). Time spent in it shifts the
        schedule of the following messages instead of being made up for.
        """
        began = time.monotonic()
        sent = 0
        group_stamp, group_time = None, None
        messages = self.reader.messages(connections=self.connections, start=self.first,
                                        stop=None if self.last is None else self.last + 1)
        for conn, log_time, raw in messages:
            if should_stop():
                break
            if step is not None and group_stamp is not None and log_time != group_stamp:
                waited = time.monotonic()
                step(group_stamp)
                began += time.monotonic() - waited
            delay = began + (log_time - self.first) / 1e9 / self.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            self.publishers[conn.topic].publish(bytes(raw))
            sent += 1
            # Group by log time (lock step and the log): one stamp's messages, then the next.
            now = time.time()
            if publish_log is not None and group_stamp is not None and log_time != group_stamp:
                _log_line(publish_log, group_stamp, group_time)
            group_stamp, group_time = log_time, now
        if publish_log is not None and group_stamp is not None:
            _log_line(publish_log, group_stamp, group_time)
        if step is not None and group_stamp is not None:
            step(group_stamp)
        return sent

    def close(self):
        """Close the bag."""
        self.reader.close()


def _log_line(handle, log_time_ns, wall):
    handle.write(json.dumps({'stamp': log_time_ns / 1e9, 'published': wall}) + '\n')
    handle.flush()


def build_parser():
    """Return the command line parser."""
    parser = argparse.ArgumentParser(prog='replay', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', help='rosbag2 folder (or its .mcap / .db3 file)')
    parser.add_argument('--rate', type=float, default=1.0, help='speed factor (2 = twice)')
    parser.add_argument('--start', type=float, default=0.0, help='seconds after bag start')
    parser.add_argument('--end', type=float, default=None, help='seconds after bag start')
    parser.add_argument('--loop', action='store_true', help='restart after the last message')
    parser.add_argument('--topics', nargs='*', help='topics to play (shell patterns)')
    parser.add_argument('--depth', type=int, default=10, help='publisher queue depth')
    parser.add_argument('--best-effort', action='store_true', help='publish best effort')
    parser.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N')
    parser.add_argument('--wait-topics', default='*/part_fields', metavar='PATTERN')
    parser.add_argument('--wait-timeout', type=float, default=30.0, metavar='SECONDS')
    parser.add_argument('--delay', type=float, default=0.0,
                        help='seconds to sleep after discovery before the first message')
    parser.add_argument('--publish-log', help='write the publish time of every stamp here')
    parser.add_argument('--step-topic', help='lock-step: after each stamp, wait for a message '
                        'with that header stamp on this topic')
    parser.add_argument('--step-type', default='mvbayes_msgs/msg/TrackedSkeletonArray')
    parser.add_argument('--step-timeout', type=float, default=10.0, metavar='SECONDS')
    return parser


def main(argv=None) -> int:
    """Entry point."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.utilities import remove_ros_args
    # ROS arguments (--ros-args -r __ns:=/x, as `ros2 run` passes them) go to rclpy.
    argv = remove_ros_args(sys.argv)[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    bag = Path(args.bag)
    if bag.is_file() and bag.suffix in ('.mcap', '.db3'):
        bag = bag.parent
    rclpy.init(args=sys.argv)
    node = rclpy.create_node('replay')
    player = None
    log = open(args.publish_log, 'w') if args.publish_log else None
    try:
        player = BagPlayer(node, bag, topics=args.topics, rate=args.rate, start=args.start,
                           end=args.end, depth=args.depth, best_effort=args.best_effort,
                           logger=lambda text: node.get_logger().warning(text))
        if args.wait_for_subscribers > 0:
            ok = player.wait_for_subscribers(args.wait_for_subscribers, args.wait_topics,
                                             args.wait_timeout,
                                             lambda t: rclpy.spin_once(node, timeout_sec=t))
            if not ok:
                node.get_logger().error(f'no {args.wait_for_subscribers} subscribers on '
                                        f'{args.wait_topics} after {args.wait_timeout} s')
                return 3
        step = (StepWaiter(node, args.step_topic, args.step_type, args.step_timeout)
                if args.step_topic else None)
        if args.delay > 0:
            time.sleep(args.delay)
        while True:
            began = time.monotonic()
            sent = player.play_once(log, should_stop=lambda: not rclpy.ok(), step=step)
            node.get_logger().info(f'published {sent} messages from {bag} in '
                                   f'{time.monotonic() - began:.1f} s')
            if step is not None and step.timeouts:
                node.get_logger().warning(f'{step.timeouts} frames got no answer on '
                                          f'{args.step_topic} within {args.step_timeout} s')
            if not args.loop or not rclpy.ok():
                break
        # Give the middleware a moment to flush reliable traffic before the node goes away.
        time.sleep(0.5)
        return 0
    except ValueError as err:
        print(f'replay: error: {err}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if log is not None:
            log.close()
        if player is not None:
            player.close()
        node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
