# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""replay: publish a rosbag2 bag on its topics with its timing, like `ros2 bag play`.

    replay BAG [--rate 1.0] [--start S] [--end E] [--loop] [--topics T ...] [--clock [HZ]]
           [--qos-overrides FILE] [--step-topic T [--step-report PATH]]

Reads MCAP and sqlite3 bags of every rosbag2 metadata version (1-9; written by `ros2 bag
record` or by `convert_dataset`) with the `rosbags` library, which needs no ROS install
(`data.bag_reading`). Message types are resolved from the bag's type names ("pkg/msg/Name"
-> `pkg.msg.Name`, so the package must be importable, e.g. mvbayes_msgs from the colcon
workspace); the recorded CDR bytes are published as they are, without deserialising. A bag
that plays no message is an error (exit 2), never a silent success.

Timing: message i goes out at wall time t0 + (log_time_i - first) / rate, where `first` is the
bag start plus `--start` seconds; `--end` stops that many seconds after the bag start. With
`--loop` playback restarts after the last message (stamps inside the messages are unchanged, so
they jump backwards: the tracker's synchroniser resets on that). `--clock [HZ]` publishes
/clock (rosgraph_msgs/Clock, best effort) with the bag time being played, at HZ (40) and with
every message, so nodes run with use_sim_time:=true get their timers firing; in lock step
the clock stands still while replay waits for an answer.

QoS: as `ros2 bag play`, each topic is published with its recorded publishers' QoS
(metadata offered_qos_profiles): reliable unless one was best effort, transient-local when all
were (a /tf_static bag stays latched; it keeps all its messages for late subscribers),
keep-last `--depth`. A topic recorded without QoS (convert_dataset bags, metadata older than
version 4) is reliable and volatile: a reliable publisher matches both reliable and
best-effort subscriptions (the tracker subscribes best effort, the sensor-data convention).
`--best-effort` makes every topic best effort; `--qos-overrides FILE` sets any topic's
reliability / durability / history / depth (ros2 bag play's override file layout).

`--step-topic T` plays in lock step instead: after the messages of one stamp it waits (up to
`--step-timeout`) for a message with that header stamp on T (e.g. the tracker's output), so a
consumer slower than real time still gets every frame; `--rate` still caps the speed. Every
frame is accounted for: a frame without answer is logged, and `--step-report PATH` writes the
answered and unanswered stamps.

Start of playback: `--wait-for-subscribers N` holds it until every topic whose name matches
`--wait-topics` (default: part_fields topics) has N matched subscriptions; in lock step also
until the answer topic's publisher is matched; `--wait-ready-file PATH` until that file
exists (`record --ready-file` writes it once the recorder is matched to the tracker), so a
pipeline started at the same time sees the first frame. `--publish-log PATH` writes a JSON
line per bag log time (s; the header stamp in bags from convert_dataset) with the wall time
when its last message went out, which the Shelf benchmark uses to measure the latency.
"""
import argparse
import fnmatch
import importlib
import json
from pathlib import Path
import sys
import time
from typing import Dict, List, Optional

from ..data.bag_reading import BagContents, load_qos_overrides, playback_qos, PlaybackQos
from ..data.bag_upgrade import upgrader_for
from ..data.bags import make_typestore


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
    """Lock-step helper: waits until a message stamped like the last frame comes back.

    Every frame is accounted for: `answered` and `unanswered` list the log times (ns) that
    did and did not get an answer within the timeout.
    """

    def __init__(self, node, topic: str, type_name: str, timeout: float):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.node = node
        self.topic = topic
        self.timeout = float(timeout)
        self.seen = set()
        self.answered: List[int] = []
        self.unanswered: List[int] = []
        self.subscription = node.create_subscription(
            resolve_message_type(type_name), topic, self._on_message,
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))

    @property
    def timeouts(self) -> int:
        """Frames without an answer."""
        return len(self.unanswered)

    def _on_message(self, msg):
        stamp = (msg.header if hasattr(msg, 'header') else msg).stamp  # or a bare Header
        self.seen.add(int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec))

    def matched(self) -> bool:
        """Return True once our answer subscription sees the answering publisher."""
        return self.subscription.get_publisher_count() > 0

    def __call__(self, log_time_ns: int):
        """Spin until the answer for log_time_ns arrived or the timeout passed."""
        import rclpy
        deadline = time.monotonic() + self.timeout
        while log_time_ns not in self.seen and time.monotonic() < deadline and rclpy.ok():
            rclpy.spin_once(self.node, timeout_sec=0.01)
        if log_time_ns in self.seen:
            self.answered.append(log_time_ns)
        else:
            self.unanswered.append(log_time_ns)
        self.seen.discard(log_time_ns)

    def report(self) -> dict:
        """Per-frame account of the lock step (stamps in seconds)."""
        return {'topic': self.topic, 'timeout_s': self.timeout,
                'answered': [t / 1e9 for t in self.answered],
                'unanswered': [t / 1e9 for t in self.unanswered],
                'unanswered_reason': f'no message with that stamp on {self.topic} within '
                                     f'{self.timeout:g} s (the tracker dropped or failed it; '
                                     'see its log and /diagnostics)'}


class PlaybackClock:
    """Publishes /clock (rosgraph_msgs/Clock) with the bag time being played.

    A node with use_sim_time:=true then runs its timers on bag time, as with
    `ros2 bag play --clock`. Best effort, depth 1, like rclcpp's ClockQoS.
    """

    def __init__(self, node, rate_hz: float, topic: str = '/clock'):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        if not rate_hz > 0:
            raise ValueError(f'--clock rate must be > 0 Hz, got {rate_hz}')
        self.period = 1.0 / float(rate_hz)
        self.message = Clock()
        self.publisher = node.create_publisher(
            Clock, topic, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.next_due = 0.0

    def publish(self, bag_time_ns: int, force: bool = False):
        """Publish bag_time_ns if a period has passed since the last one (or force)."""
        now = time.monotonic()
        if not force and now < self.next_due:
            return
        self.next_due = now + self.period
        sec, nanosec = divmod(int(bag_time_ns), 1_000_000_000)
        self.message.clock.sec, self.message.clock.nanosec = int(sec), int(nanosec)
        self.publisher.publish(self.message)


def _qos_profile(qos: PlaybackQos):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(
        depth=qos.depth,
        history=(HistoryPolicy.KEEP_ALL if qos.history == 'keep_all'
                 else HistoryPolicy.KEEP_LAST),
        reliability=(ReliabilityPolicy.BEST_EFFORT if qos.reliability == 'best_effort'
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if qos.durability == 'transient_local'
                    else DurabilityPolicy.VOLATILE))


class BagPlayer:
    """Publishes the messages of one bag; the ROS node is created by the caller."""

    def __init__(self, node, bag_path, topics=None, rate: float = 1.0, start: float = 0.0,
                 end=None, depth: int = 10, best_effort: bool = False, logger=None,
                 qos_overrides: Optional[Dict[str, dict]] = None, clock=None):
        if not rate > 0:
            raise ValueError(f'--rate must be > 0, got {rate}')
        self.node = node
        self.path = Path(bag_path)
        self.rate = float(rate)
        self.clock = clock
        self.log = logger or (lambda text: print(text, file=sys.stderr))
        self.bag = BagContents(self.path)
        overrides = dict(qos_overrides or {})
        self.publishers = {}
        self.types = {}
        self.qos: Dict[str, PlaybackQos] = {}
        self.upgrades = {}
        self._store = None
        for topic in self.bag.topics.values():
            if topics and not any(fnmatch.fnmatch(topic.name, t) for t in topics):
                continue
            try:
                msg_type = resolve_message_type(topic.msgtype)
            except ValueError as err:
                self.log(f'replay: skipping topic {topic.name}: {err}')
                continue
            qos = playback_qos(topic.qos, topic.message_count, depth, overrides.pop(
                topic.name, None), best_effort)
            upgrade = self._upgrader(topic)
            if upgrade is not None:
                self.upgrades[topic.name] = upgrade
            self.types[topic.name] = msg_type
            self.qos[topic.name] = qos
            self.publishers[topic.name] = node.create_publisher(msg_type, topic.name,
                                                                _qos_profile(qos))
        if overrides:
            self.log(f'replay: QoS overrides for topics not played: {sorted(overrides)}')
        if not self.publishers:
            raise ValueError(f'bag {self.path}: no topic to play (topics {topics}; the bag '
                             f'has {sorted(self.bag.topics)})')
        self.windowed = bool(start) or end is not None
        self.bag_start = self.bag.start_ns if self.bag.start_ns is not None else 0
        self.first = self.bag_start + int(round(start * 1e9))
        self.last = None if end is None else self.bag_start + int(round(end * 1e9))
        if self.last is not None and self.last < self.first:
            raise ValueError(f'--end {end} lies before --start {start}')

    def _upgrader(self, topic):
        """Return a converter for a topic recorded with another definition of its type."""
        if not topic.msgdef:
            return None
        try:
            if self._store is None:
                self._store = make_typestore()
            upgrade = upgrader_for(topic.msgtype, topic.msgdef, self._store)
        except Exception as err:  # noqa: B902 - rosbags parse errors of odd definitions
            self.log(f'replay: cannot compare the recorded definition of {topic.msgtype} on '
                     f'{topic.name} with the current one ({err}); playing it as recorded')
            return None
        if upgrade is not None:
            self.log(f'replay: {topic.name} was recorded with another definition of '
                     f'{topic.msgtype} (e.g. message version 1); converting every message to '
                     'the current definition')
        return upgrade

    def wait_for_subscribers(self, count: int, pattern: str, timeout: float, spin) -> bool:
        """Wait until each topic matching pattern has `count` matched subscriptions."""
        watched = [p for t, p in self.publishers.items() if fnmatch.fnmatch(t, pattern)]
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() >= count for p in watched):
                return True
            self._tick_clock(self.first)
            spin(0.05)
        return False

    def _tick_clock(self, bag_time_ns: int, force: bool = False):
        if self.clock is not None:
            self.clock.publish(bag_time_ns, force)

    def _sleep_until(self, wall: float, began: Optional[float]):
        """Sleep until monotonic time `wall`, publishing the clock in between.

        began: wall time of the bag's `first` (the clock runs from there), or None to hold
        the clock at `first` (before playback starts: sim time must not run ahead and jump
        back).
        """
        while True:
            now = time.monotonic()
            if now >= wall:
                return
            if self.clock is None:
                time.sleep(wall - now)
                return
            elapsed = 0.0 if began is None else now - began
            self._tick_clock(self.first + int(elapsed * self.rate * 1e9))
            time.sleep(min(wall - now, self.clock.period))

    def hold(self, seconds: float):
        """Wait before playback, the clock (if any) standing at the bag's start."""
        self._sleep_until(time.monotonic() + seconds, None)

    def play_once(self, publish_log=None, should_stop=lambda: False, step=None) -> int:
        """Play [first, last] once in real time scaled by rate; return messages published.

        step: optional callable(log_time_ns) run after the last message of every log time
        (lock-step playback: it waits for the consumer's answer). Time spent in it shifts the
        schedule of the following messages instead of being made up for.
        """
        began = time.monotonic()
        sent = 0
        group_stamp, group_time = None, None
        self._tick_clock(self.first, force=True)
        messages = self.bag.messages(list(self.publishers), start=self.first,
                                     stop=None if self.last is None else self.last + 1)
        for topic, log_time, raw in messages:
            if should_stop():
                break
            if group_stamp is not None and log_time != group_stamp:
                # The previous stamp is complete: log it, then (lock step) wait for its answer.
                if publish_log is not None:
                    _log_line(publish_log, group_stamp, group_time)
                if step is not None:
                    waited = time.monotonic()
                    step(group_stamp)
                    began += time.monotonic() - waited
            self._sleep_until(began + (log_time - self.first) / 1e9 / self.rate, began)
            self._tick_clock(log_time)
            upgrade = self.upgrades.get(topic)
            self.publishers[topic].publish(upgrade(raw) if upgrade else bytes(raw))
            sent += 1
            group_stamp, group_time = log_time, time.time()
        if group_stamp is not None:
            if publish_log is not None:
                _log_line(publish_log, group_stamp, group_time)
            if step is not None:
                step(group_stamp)
        self.bag.check_played(list(self.publishers), sent, self.windowed)
        return sent

    def close(self):
        """Close the bag."""
        self.bag.close()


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
    parser.add_argument('--qos-overrides', metavar='YAML',
                        help='per-topic QoS (ros2 bag play layout: {topic: {reliability, '
                        'durability, history, depth}})')
    parser.add_argument('--clock', type=float, nargs='?', const=40.0, default=None,
                        metavar='HZ', help='publish /clock with the bag time (default 40 Hz)')
    parser.add_argument('--clock-topic', default='/clock', help=argparse.SUPPRESS)
    parser.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N')
    parser.add_argument('--wait-topics', default='*/part_fields', metavar='PATTERN')
    parser.add_argument('--wait-timeout', type=float, default=30.0, metavar='SECONDS')
    parser.add_argument('--wait-ready-file', metavar='PATH',
                        help='hold playback until this file exists (record --ready-file)')
    parser.add_argument('--delay', type=float, default=0.0,
                        help='seconds to sleep after discovery before the first message')
    parser.add_argument('--publish-log', help='write the publish time of every stamp here')
    parser.add_argument('--step-topic', help='lock-step: after each stamp, wait for a message '
                        'with that header stamp on this topic')
    parser.add_argument('--step-type', default='mvbayes_msgs/msg/TrackedSkeletonArray')
    parser.add_argument('--step-timeout', type=float, default=10.0, metavar='SECONDS')
    parser.add_argument('--step-report', metavar='PATH',
                        help='lock step: write the answered and unanswered stamps (JSON)')
    return parser


def _open_output(path, what: str):
    """Open an output file or raise ValueError naming the option and the cause."""
    try:
        return open(path, 'w')
    except OSError as err:
        raise ValueError(f'cannot write {what} {path}: {err.strerror or err}') from err


def _wait_ready(node, args, player, step) -> Optional[str]:
    """Hold playback until the pipeline is matched; return an error text on timeout."""
    import rclpy
    deadline = time.monotonic() + args.wait_timeout

    def spin(seconds):
        rclpy.spin_once(node, timeout_sec=seconds)
    if args.wait_for_subscribers > 0 and not player.wait_for_subscribers(
            args.wait_for_subscribers, args.wait_topics, args.wait_timeout, spin):
        return f'no {args.wait_for_subscribers} subscribers on {args.wait_topics} after ' \
               f'{args.wait_timeout} s'
    # Lock step: our answer subscription must be matched to the tracker's publisher, and a
    # recorder must have said that it is matched to it too, or frame 0 may go unheard.
    while step is not None and not step.matched():
        if time.monotonic() > deadline:
            return f'no publisher on {args.step_topic} after {args.wait_timeout} s'
        spin(0.05)
    while args.wait_ready_file and not Path(args.wait_ready_file).exists():
        if time.monotonic() > deadline:
            return f'{args.wait_ready_file} did not appear within {args.wait_timeout} s'
        spin(0.05)
    return None


def main(argv=None) -> int:
    """Entry point."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.utilities import remove_ros_args
    # ROS arguments (--ros-args -r __ns:=/x, as `ros2 run` passes them) go to rclpy.
    argv = remove_ros_args(sys.argv)[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    bag = Path(args.bag)
    if bag.is_file() and bag.suffix in ('.mcap', '.db3') and \
            (bag.parent / 'metadata.yaml').is_file():
        bag = bag.parent
    log = None
    try:
        overrides = load_qos_overrides(args.qos_overrides) if args.qos_overrides else None
        log = _open_output(args.publish_log, '--publish-log') if args.publish_log else None
        report = _open_output(args.step_report, '--step-report') if args.step_report else None
    except ValueError as err:
        print(f'replay: error: {err}', file=sys.stderr)
        return 2
    rclpy.init(args=sys.argv)
    node = rclpy.create_node('replay')
    player = None
    step = None
    try:
        clock = PlaybackClock(node, args.clock, args.clock_topic) if args.clock else None
        player = BagPlayer(node, bag, topics=args.topics, rate=args.rate, start=args.start,
                           end=args.end, depth=args.depth, best_effort=args.best_effort,
                           logger=lambda text: node.get_logger().warning(text),
                           qos_overrides=overrides, clock=clock)
        step = (StepWaiter(node, args.step_topic, args.step_type, args.step_timeout)
                if args.step_topic else None)
        problem = _wait_ready(node, args, player, step)
        if problem:
            node.get_logger().error(problem)
            return 3
        if args.delay > 0:
            player.hold(args.delay)
        while True:
            began = time.monotonic()
            sent = player.play_once(log, should_stop=lambda: not rclpy.ok(), step=step)
            node.get_logger().info(f'published {sent} messages from {bag} in '
                                   f'{time.monotonic() - began:.1f} s')
            if step is not None and step.timeouts:
                node.get_logger().warning(
                    f'{step.timeouts} of {step.timeouts + len(step.answered)} frames got no '
                    f'answer on {args.step_topic} within {args.step_timeout} s (stamps '
                    f'{", ".join(f"{t / 1e9:.3f}" for t in step.unanswered[:10])})')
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
        if report is not None:
            json.dump(step.report() if step is not None else {}, report)
            report.close()
        if log is not None:
            log.close()
        if player is not None:
            player.close()
        node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
