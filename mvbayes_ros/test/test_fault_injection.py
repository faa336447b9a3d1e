# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Fault injection: the tracker node against misbehaving cameras, clocks and input floods.

Most scenarios drive the real node object in this process: its subscription callbacks
(``_on_part_fields``), its synchroniser timer and its diagnostics timer, exactly as the
executor would call them, with a scripted monotonic clock so that a 10 s scenario runs in a
second or two and timing is deterministic. A 3-camera synthetic scene with two people is played;
one camera misbehaves (its clock jumps back, it sends a far-future stamp and goes quiet, it
alternates between two clocks, it dies and returns, it floods, it duplicates and reorders), or
all stop, or one frame is slow or fails. Each test asserts that the good cameras keep being
tracked (a skeleton array with both people for every frame), that nothing crashes, and that the
diagnostics say what happened and return to OK once the fault is gone.

The last test runs the node as its own process over DDS with unknown topics, a wrong message
type on a known topic and a camera whose clock jumps back, and checks the same from outside.
"""
import json
import subprocess
import types

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402, I100
from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402
from mvbayes_msgs.msg import TrackedSkeleton, TrackedSkeletonArray  # noqa: E402
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.ros import tracker_node  # noqa: E402
from mvbayes_ros.ros.conversions import camera_namespace, part_fields_to_msg  # noqa: E402
from mvbayes_ros.ros.diagnostics import TrackerDiagnostics  # noqa: E402
from node_process import (kill_if_running, package_env, quick_tracker_command,  # noqa: E402
                          spin_for, stamp_of, stop_node, wait_for_node)
import rclpy  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Header, String  # noqa: E402

FPS = 25.0
PERIOD = 1.0 / FPS
IMAGE_SIZE = (480, 360)
NUM_FRAMES = 220
DIAGNOSTICS_WINDOW = 1.0  # seconds: short, so recovery shows within a short scenario
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


@pytest.fixture(scope='module')
def scene(tmp_path_factory):
    """Render the scene: names, calibration file, per-frame, per-camera part-field messages."""
    tmp = tmp_path_factory.mktemp('faults')
    rig = make_ring_rig(3, image_size=IMAGE_SIZE)
    synthetic = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=NUM_FRAMES, fps=FPS),
                               seed=1)
    messages = []
    for k in range(NUM_FRAMES):
        frame = synthetic.frame(k)
        messages.append([part_fields_to_msg(
            PartFields(frame.fields.conf[c], frame.fields.paf[c], float(frame.fields.stride[c])),
            IMAGE_SIZE, encoding=PartFieldsMsg.ENCODING_UINT8) for c in range(3)])
    data = {}
    for camera in rig.cameras:
        rt = np.hstack([camera.R, camera.t[:, None]])
        data[camera.name] = {'K': camera.K.ravel().tolist(), 'RT': rt.ravel().tolist(),
                             'imgSize': [camera.width, camera.height]}
    calibration = tmp / 'calibration.json'
    calibration.write_text(json.dumps(data))
    return types.SimpleNamespace(names=[c.name for c in rig.cameras], messages=messages,
                                 calibration=calibration)


class Log:
    """Stands in for the node's logger: keeps (level, message)."""

    def __init__(self):
        self.lines = []

    def warning(self, message):
        self.lines.append(('warning', message))

    def info(self, message):
        self.lines.append(('info', message))

    def error(self, message):
        self.lines.append(('error', message))

    def count(self, text, level='warning'):
        return sum(1 for lvl, m in self.lines if lvl == level and text in m)


class Harness:
    """The tracker node in this process with a scripted clock; records what it publishes."""

    def __init__(self, scene, monkeypatch, **parameters):
        """Create the node; parameters override the quick test configuration."""
        self.scene = scene
        self.now = 0.0
        self.next_diagnostics = 1.0
        monkeypatch.setattr(tracker_node, 'time', types.SimpleNamespace(monotonic=self.clock))
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        values = {'cameras': scene.names, 'calibration_file': str(scene.calibration),
                  'motion_model': 'constant_velocity', 'pose_generator': 'gaussian',
                  'tracker.num_samples': 60, 'tracker.refine_samples': 10, 'num_threads': 1,
                  'publish_markers': False, 'warning_throttle_period': 5.0,
                  'sync_camera_timeout': 0.5, 'seed': 0}
        values.update(parameters)
        self.node = tracker_node.TrackerNode(
            context=self.context,
            parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        self.log = Log()
        self.node.get_logger = lambda: self.log
        self.node.warnings.logger = self.log
        node_diagnostics = self.node.diagnostics
        self.node.diagnostics = TrackerDiagnostics(
            scene.names, node_name=node_diagnostics.node_name, window=DIAGNOSTICS_WINDOW,
            silence_timeout=node_diagnostics.silence_timeout)
        self.skeletons = []
        self.node.skeleton_pub.publish = self.skeletons.append
        self.arrays = []
        self.node.diagnostics_pub.publish = self.arrays.append

    def clock(self) -> float:
        return self.now

    def close(self):
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def send(self, camera: int, k: int, stamp: float):
        """Camera `camera` delivers the part fields of scene frame k with header stamp (s)."""
        msg = self.scene.messages[k][camera]
        header = Header()
        header.stamp.sec, header.stamp.nanosec = divmod(int(round(stamp * 1e9)), 1_000_000_000)
        msg.header = header  # a new header: the node keeps the old stamp object of a message
        self.node._on_part_fields(self.scene.names[camera], msg)

    def play(self, frames, stamp=lambda camera, k: k * PERIOD, sends=lambda camera, k: 1):
        """Play scene frames at 25 Hz on the scripted clock, the diagnostics timer at 1 Hz.

        stamp(camera, k): header stamp in seconds, or None for no message; sends(camera, k):
        how many times the message goes out.
        """
        for k in frames:
            self.now = k * PERIOD
            for camera in range(3):
                value = stamp(camera, k)
                if value is None:
                    continue
                for copy in range(sends(camera, k)):
                    self.now += 1e-4
                    self.send(camera, k, value)
            self.idle(self.now + 0.01)

    def idle(self, until: float):
        """Let the timers run (poll every 10 ms, diagnostics on every whole second)."""
        while self.now < until - 1e-9:
            self.now = min(until, self.now + 0.01)
            self.node._on_poll_timer()
            if self.now >= self.next_diagnostics:
                self.node._publish_diagnostics()
                self.next_diagnostics = float(int(self.now) + 1)

    def diagnostics(self) -> dict:
        """Publish diagnostics now; name suffix -> (level, message, values)."""
        self.node._publish_diagnostics()
        prefix = 'mvbayes_tracker: '
        return {s.name[len(prefix):]: (s.level, s.message, {v.key: v.value for v in s.values})
                for s in self.arrays[-1].status}

    def frame_stamps(self):
        return [round(stamp_of(m) * FPS) for m in self.skeletons]


@pytest.fixture
def harness(scene, monkeypatch):
    made = []

    def make(**parameters):
        made.append(Harness(scene, monkeypatch, **parameters))
        return made[-1]
    yield make
    for h in made:
        h.close()


def assert_tracked(h, frames, people=2):
    """Every frame in `frames` was published with `people` confirmed tracks of stable IDs."""
    published = h.frame_stamps()
    assert [k for k in frames if k not in published] == [], 'frames not published'
    ids = [sorted(s.track_id for s in m.skeletons if s.state == TrackedSkeleton.CONFIRMED)
           for m in h.skeletons if round(stamp_of(m) * FPS) in frames]
    assert all(len(i) == people for i in ids), ids
    assert all(i == ids[0] for i in ids), 'track IDs changed'
    return ids[0]


def levels(status) -> dict:
    return {name: level for name, (level, _, _) in status.items()}


def not_ok(status) -> dict:
    """Return the statuses that are not OK, name -> message (empty: everything is OK)."""
    return {name: message for name, (level, message, _) in status.items() if level != OK}


def test_one_camera_clock_jumping_back_is_quarantined_and_recovers(harness):
    h = harness()
    h.play(range(0, 40))
    ids = assert_tracked(h, range(20, 40))
    # Camera 2's clock restarts: stamp 0 for 10 frames, then counting up from 0.
    h.play(range(40, 100), stamp=lambda c, k: (max(0, k - 50) * PERIOD) if c == 2
           else k * PERIOD)
    during = h.diagnostics()
    assert levels(during)['camera 2'] == ERROR
    assert during['camera 2'][1].startswith('quarantined: camera 2: header stamp')
    assert 'behind the other cameras' in during['camera 2'][1]
    assert levels(during)['camera 0'] == OK and levels(during)['camera 1'] == OK
    assert levels(during)['tracking'] == WARN
    assert 'quarantined camera(s) 2' in during['tracking'][1]
    h.play(range(100, 160))
    # The good cameras were tracked throughout, with the same people and IDs; no reset.
    assert assert_tracked(h, range(20, 160)) == ids
    assert h.log.count('tracks reset') == 0
    assert h.log.count('quarantined, tracking without it') == 1
    assert h.log.count('agree with the other cameras again', level='info') == 1
    after = h.diagnostics()
    assert not_ok(after) == {}
    assert int(after['input validation'][2]['dropped_quarantined']) >= 50


def test_far_future_stamp_then_silence_does_not_stop_the_others(harness):
    h = harness()
    h.play(range(0, 40))
    ids = assert_tracked(h, range(20, 40))
    h.play(range(40, 41), stamp=lambda c, k: k * PERIOD + (3600.0 if c == 1 else 0.0))
    h.play(range(41, 100), stamp=lambda c, k: None if c == 1 else k * PERIOD)
    during = h.diagnostics()
    assert levels(during)['camera 1'] == ERROR and 'ahead of' in during['camera 1'][1]
    h.play(range(100, 160))
    assert assert_tracked(h, range(20, 160)) == ids
    after = h.diagnostics()
    assert after['input validation'][2].get('dropped_late', '0') == '0'
    assert not_ok(after) == {}


def test_camera_alternating_between_two_clocks(harness):
    h = harness()
    h.play(range(0, 40))
    ids = assert_tracked(h, range(20, 40))
    # Camera 0 alternates between the right clock and one 50 s behind, for 4 s.
    h.play(range(40, 140), stamp=lambda c, k: k * PERIOD - (50.0 if c == 0 and k % 2 else 0.0))
    during = h.diagnostics()
    assert levels(during)['camera 0'] == ERROR
    h.play(range(140, 180))
    assert assert_tracked(h, range(20, 180)) == ids
    assert h.log.count('tracks reset') == 0
    assert h.log.count('quarantined, tracking without it') == 1
    assert not_ok(h.diagnostics()) == {}


def test_duplicate_and_reordered_stamps(harness):
    h = harness()
    h.play(range(0, 40))
    ids = assert_tracked(h, range(20, 40))

    def swapped(camera, k):  # camera 1 delivers frames pairwise swapped
        if camera == 1 and 40 <= k < 100:
            return (k + 1 if k % 2 == 0 else k - 1) * PERIOD
        return k * PERIOD
    # Camera 0 sends everything twice; camera 1's swapped frames carry the other's fields.
    h.play(range(40, 100), stamp=swapped, sends=lambda c, k: 2 if c == 0 else 1)
    during = h.diagnostics()
    assert levels(during)['input validation'] == WARN
    assert int(during['input validation'][2]['dropped_duplicate']) >= 60
    h.play(range(100, 140))
    stamps = h.frame_stamps()
    assert stamps == sorted(set(stamps)), 'a frame was published twice or out of order'
    assert assert_tracked(h, range(20, 140)) == ids
    assert not_ok(h.diagnostics()) == {}


def test_camera_dying_and_returning(harness):
    h = harness()
    h.play(range(0, 40))
    ids = assert_tracked(h, range(20, 40))
    h.play(range(40, 100), stamp=lambda c, k: None if c == 2 else k * PERIOD)
    during = h.diagnostics()
    assert levels(during)['camera 2'] == WARN and during['camera 2'][1].startswith('silent for')
    assert levels(during)['tracking'] == OK
    h.play(range(100, 140))
    assert assert_tracked(h, range(20, 140)) == ids
    assert h.log.count('camera 2 silent for') == 1
    assert h.log.count('camera 2 is delivering again', level='info') == 1
    assert not_ok(h.diagnostics()) == {}


def test_all_cameras_stopping_and_resuming(harness):
    h = harness()
    h.play(range(0, 60))
    assert_tracked(h, range(20, 60))
    h.idle(60 * PERIOD + 3.0)  # nothing at all for 3 s
    during = h.diagnostics()
    assert all(during[f'camera {c}'][1].startswith('silent for') for c in range(3))
    assert levels(during)['tracking'] == OK, during['tracking']  # silence is not a stall
    h.play(range(60 + 75, 200))  # the cameras come back 3 s later, stamps too
    assert h.log.count('tracks reset') == 0
    assert_tracked(h, range(160, 200))
    assert not_ok(h.diagnostics()) == {}


def test_flood_from_one_camera(harness):
    h = harness()
    h.play(range(0, 40))
    ids = assert_tracked(h, range(20, 40))
    # Camera 1 sends 20 messages per frame period, stamped 2 ms apart (500 Hz).
    for k in range(40, 90):
        h.now = k * PERIOD
        for camera in range(3):
            for i in range(20 if camera == 1 else 1):
                h.now += 1e-4
                h.send(camera, k, k * PERIOD + 0.002 * i)
            pending = h.node.sync.pending()
            assert max(pending.values()) <= h.node.sync.queue_depth
        h.idle(h.now + 0.01)
    during = h.diagnostics()
    assert levels(during)['input validation'] == WARN
    h.play(range(90, 130))
    assert assert_tracked(h, range(20, 130)) == ids
    assert not_ok(h.diagnostics()) == {}


def test_bag_loop_resets_once_per_loop(harness):
    h = harness(warning_throttle_period=1.0)
    for loop in range(3):  # the first 60 frames, three times, with the original stamps
        h.now = loop * 60 * PERIOD
        for k in range(60):
            h.now = (loop * 60 + k) * PERIOD
            for camera in range(3):
                h.now += 1e-4
                h.send(camera, k, k * PERIOD)
            h.idle(h.now + 0.01)
    assert h.log.count('tracks reset') == 2
    assert h.log.count('not synchronised') == 0
    assert h.log.count('quarantined') == 0
    # Every loop is tracked, each with new track IDs (IDs are never reused).
    per_loop = [h.skeletons[60 * loop + 30:60 * loop + 60] for loop in range(3)]
    ids = [{s.track_id for m in loop for s in m.skeletons
            if s.state == TrackedSkeleton.CONFIRMED} for loop in per_loop]
    assert all(len(i) == 2 for i in ids), ids
    assert not (ids[0] & ids[1]) and not (ids[1] & ids[2])
    assert [round(stamp_of(m) * FPS) for m in h.skeletons] == list(range(60)) * 3
    assert h.node.diagnostics.time_jumps == 2


def test_long_frame_does_not_make_cameras_silent(harness):
    h = harness()
    h.play(range(0, 40))
    step = h.node.tracker.step
    calls = []

    def slow_step(frame):
        calls.append(1)
        if len(calls) == 5:
            h.now += 3.0  # this frame takes 3 s
        return step(frame)
    h.node.tracker.step = slow_step
    h.play(range(40, 45))
    status = h.diagnostics()
    assert all(status[f'camera {c}'][0] == OK for c in range(3)), status
    h.play(range(int(h.now * FPS) + 1, int(h.now * FPS) + 30))
    assert h.log.count('silent for') == 0 and h.log.count('never received') == 0


def test_one_failed_frame_warns_then_recovers(harness):
    h = harness()
    h.play(range(0, 40))
    step = h.node.tracker.step
    calls = []

    def failing_step(frame):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError('injected failure')
        return step(frame)
    h.node.tracker.step = failing_step
    h.play(range(40, 45))
    status = h.diagnostics()
    assert status['tracking'][0] == WARN and '1 of' in status['tracking'][1]
    h.play(range(45, 90))
    assert not_ok(h.diagnostics()) == {}
    assert h.log.count('injected failure') == 1


def test_invalid_messages_only_is_rejecting_not_silent(harness):
    h = harness()
    h.play(range(0, 40))
    for k in range(40, 80):
        h.now = k * PERIOD
        for camera in range(3):
            h.now += 1e-4
            if camera == 2:  # fields of a wrong image size: every message rejected
                msg = h.scene.messages[k][2]
                msg.image_width += 16
                try:
                    h.send(2, k, k * PERIOD)
                finally:
                    msg.image_width -= 16
            else:
                h.send(camera, k, k * PERIOD)
        h.idle(h.now + 0.01)
    status = h.diagnostics()
    assert status['camera 2'][0] == ERROR and status['camera 2'][1].startswith('rejecting')
    assert_tracked(h, range(40, 80))


# -- the node as its own process, over DDS -------------------------------------------------------

def test_node_process_survives_unknown_topics_wrong_types_and_a_jumping_clock(scene):
    env = package_env()
    command = quick_tracker_command(scene.names, scene.calibration, sync_max_delay=0.3,
                                    sync_camera_timeout=1.0, diagnostics_period=0.5)
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    player = Node('mvbayes_fault_player', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player)
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    skeletons, diagnostics = [], []
    player.create_subscription(TrackedSkeletonArray, '/skeletons', skeletons.append, qos)
    player.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    namespaces = [camera_namespace(n) for n in scene.names]
    field_pubs = [player.create_publisher(PartFieldsMsg, f'/{n}/part_fields', qos)
                  for n in namespaces]
    stranger = player.create_publisher(PartFieldsMsg, '/cam9/part_fields', qos)
    wrong_type = player.create_publisher(String, '/unrelated/part_fields', qos)
    output = ''
    try:
        wait_for_node(player, executor, process, field_pubs, 25.0)
        for k in range(120):
            for c in range(3):
                jumped = c == 2 and 40 <= k < 80  # camera 2's clock restarts at 0 for 1.6 s
                stamp = (k - 40) * PERIOD if jumped else k * PERIOD
                msg = scene.messages[k][c]
                header = Header()
                header.stamp.sec, header.stamp.nanosec = divmod(int(round(stamp * 1e9)),
                                                                1_000_000_000)
                msg.header = header
                field_pubs[c].publish(msg)
            stranger.publish(scene.messages[k][0])
            wrong_type.publish(String(data='not part fields'))
            spin_for(executor, 0.08)
        spin_for(executor, 2.0)
        if process.poll() is not None:
            output = process.communicate()[0]
            pytest.fail('node died during the run:\n' + output[-3000:])
        output = stop_node(process)
    finally:
        output = kill_if_running(process, output)
        executor.shutdown()
        player.destroy_node()
        rclpy.shutdown(context=context)
    assert process.returncode == 0 and 'Traceback' not in output, output[-3000:]
    frames = {round(stamp_of(m) * FPS) for m in skeletons}
    # Frames with camera 2 quarantined were tracked from cameras 0 and 1 (most of them: a
    # node on a loaded machine may drop a few, which reliable QoS with a bounded depth allows).
    assert len(frames & set(range(45, 80))) >= 20, sorted(frames)
    tracked = [m for m in skeletons if 50 <= stamp_of(m) * FPS < 80]
    assert tracked and all(len(m.skeletons) >= 2 for m in tracked)
    assert 'quarantined, tracking without it' in output and 'tracks reset' not in output
    camera2 = [(s.level, s.message) for a in diagnostics for s in a.status
               if s.name == 'mvbayes_tracker: camera 2']
    assert any(level == ERROR and message.startswith('quarantined') for level, message in camera2)
