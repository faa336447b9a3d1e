# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Replay and record as separate processes over DDS, on small hand-made bags."""
import json
import os
from pathlib import Path
import subprocess
import sys
import time

from mvbayes_ros.core.skeleton import JOINT_NAMES, LIMB_NAMES
from mvbayes_ros.data import bags
import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='needs the colcon-built mvbayes_msgs '
                    '(source scripts/env.sh)')

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parents[1]
TOPIC = '/skeletons'


def _env():
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(PACKAGE_SOURCE_DIR), env.get('PYTHONPATH', '')])
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _skeleton_array(store, stamp_ns, tracks, version=2):
    types = store.types
    header = bags.MessageFactory(store).header(stamp_ns, 'world')
    skeletons = []
    for track_id, offset in tracks:
        points = [types['geometry_msgs/msg/Point'](x=float(offset + j), y=0.5, z=1.0)
                  for j in range(len(JOINT_NAMES))]
        valid = [True] * len(JOINT_NAMES)
        valid[-1] = False  # the nose is flagged invalid
        fields = {
            'track_id': track_id, 'state': 1, 'age': 3, 'frames_unobserved': 0, 'score': 2.5,
            'joints': points, 'position_std': np.full(len(JOINT_NAMES), 0.02, np.float32),
            'joint_confidence': np.ones(len(JOINT_NAMES), np.float32),
            'joint_valid': np.array(valid, bool)}
        if version >= 2:
            covariance = np.tile(np.diag([1e-4, 2e-4, 9e-4]).ravel(), len(JOINT_NAMES))
            fields.update(
                root_position=types['geometry_msgs/msg/Point'](x=offset + 1.5, y=0.5, z=1.0),
                heading=0.25, velocity=types['geometry_msgs/msg/Vector3'](x=0.5, y=0.0, z=0.0),
                position_covariance=covariance.astype(np.float32), confidence=0.75)
        skeletons.append(types['mvbayes_msgs/msg/TrackedSkeleton'](**fields))
    array = {'header': header, 'joint_names': list(JOINT_NAMES), 'skeletons': skeletons}
    if version >= 2:
        array.update(limb_names=list(LIMB_NAMES), ended_track_ids=np.array([5], np.uint32))
    return types['mvbayes_msgs/msg/TrackedSkeletonArray'](**array)


def _write_bag(path, storage, frames=(300, 301, 302, 303, 304)):
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = bags.make_typestore()
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(TOPIC, 'mvbayes_msgs/msg/TrackedSkeletonArray',
                                     typestore=store)
        for frame in frames:
            stamp = bags.frame_stamp_ns(frame, 25.0)
            msg = _skeleton_array(store, stamp, [(7, 0.0), (9, 10.0)] if frame % 2 else [(7, 0)])
            writer.write(conn, stamp, store.serialize_cdr(
                msg, 'mvbayes_msgs/msg/TrackedSkeletonArray'))


def _assert_paced(times, period):
    """Messages went out `period` apart, allowing for a loaded machine.

    replay schedules every message on an absolute clock, so one late message is followed by
    quick ones that catch up: the median gap and the whole span are what must be right (both
    near zero when timing is ignored, half the period at twice the rate).
    """
    gaps = np.diff(times)
    assert 0.6 * period <= np.median(gaps) <= 2.0 * period, gaps
    assert times[-1] - times[0] >= 0.6 * period * len(gaps), gaps


def _run_pipeline(tmp_path, bag, replay_args, record_args, expected):
    out = tmp_path / 'tracks.jsonl'
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'mvbayes_ros.ros.exporter', '--output', str(out),
         '--max-messages', str(expected), '--timeout', '40'] + record_args,
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        replay = subprocess.run(
            [sys.executable, '-m', 'mvbayes_ros.ros.replay', str(bag),
             '--wait-for-subscribers', '1', '--wait-topics', TOPIC, '--wait-timeout', '30',
             '--publish-log', str(tmp_path / 'published.jsonl')] + replay_args,
            env=_env(), capture_output=True, text=True, timeout=60)
        assert replay.returncode == 0, replay.stdout + replay.stderr
        recorder.wait(timeout=45)
    finally:
        if recorder.poll() is None:
            recorder.kill()
    assert recorder.returncode == 0, recorder.stdout.read()
    return [json.loads(line) for line in out.read_text().splitlines()]


def test_skeletons_to_record_format():
    from mvbayes_ros.ros.exporter import FrameResolver, skeletons_to_record
    from rclpy.serialization import deserialize_message, serialize_message
    from mvbayes_msgs.msg import TrackedSkeletonArray
    store = bags.make_typestore()
    raw = bytes(store.serialize_cdr(_skeleton_array(store, 12_040_000_000, [(4, 1.0)]),
                                    'mvbayes_msgs/msg/TrackedSkeletonArray'))
    msg = deserialize_message(raw, TrackedSkeletonArray)
    # rclpy's bytes decode again with rosbags to the same message (padding bytes may differ).
    again = store.deserialize_cdr(serialize_message(msg), 'mvbayes_msgs/msg/TrackedSkeletonArray')
    assert again.skeletons[0].track_id == 4 and again.header.stamp.nanosec == 40_000_000
    resolver = FrameResolver(frame_rate=25.0)
    record = skeletons_to_record(msg, resolver.frame_of(msg.header.stamp))
    assert record['frame'] == 301 and record['stamp'] == pytest.approx(12.04)
    track = record['tracks'][0]
    assert track['id'] == 4
    assert list(track['joints']) == list(JOINT_NAMES)  # every finite joint by default
    valid_only = skeletons_to_record(msg, None, valid_only=True)['tracks'][0]
    assert list(valid_only['joints']) == list(valid_only['std']) == list(JOINT_NAMES[:-1])
    assert track['joints']['left_hip'] == [1.0, 0.5, 1.0]
    assert track['std']['neck'] == pytest.approx(0.02)
    assert skeletons_to_record(msg, None, states=['lost'])['tracks'] == []
    # Message version 2: the same keys plus the new summaries.
    assert record['ended_track_ids'] == [5]
    assert track['state'] == 'confirmed' and track['confidence'] == pytest.approx(0.75)
    assert track['root'] == pytest.approx([2.5, 0.5, 1.0]) and track['heading'] == 0.25
    assert track['velocity'] == pytest.approx([0.5, 0.0, 0.0])
    assert track['covariance']['neck'] == pytest.approx([1e-4, 0, 0, 0, 2e-4, 0, 0, 0, 9e-4])
    json.dumps(record)  # plain JSON types only


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_replay_to_record_over_dds(tmp_path, storage):
    bag = tmp_path / 'bag'
    _write_bag(bag, storage)
    copy = tmp_path / 'recorded'
    records = _run_pipeline(tmp_path, bag, [], ['--frame-rate', '25', '--bag', str(copy)],
                            expected=5)
    assert [r['frame'] for r in records] == [300, 301, 302, 303, 304]
    from rosbags.rosbag2 import Reader
    with Reader(copy) as reader:  # the recorder's own bag holds the same five messages
        assert [c.msgcount for c in reader.connections] == [5]
        assert reader.connections[0].msgtype == 'mvbayes_msgs/msg/TrackedSkeletonArray'
    assert [[t['id'] for t in r['tracks']] for r in records] == [[7], [7, 9], [7], [7, 9], [7]]
    assert records[1]['tracks'][1]['joints']['left_knee'] == [11.0, 0.5, 1.0]
    published = [json.loads(line) for line in (tmp_path / 'published.jsonl').open()]
    times = np.array([p['published'] for p in published])
    # Original timing: 25 Hz, i.e. 40 ms between frames.
    _assert_paced(times, 0.04)


def test_replay_rate_and_offsets(tmp_path):
    bag = tmp_path / 'bag'
    _write_bag(bag, 'mcap', frames=range(300, 306))
    began = time.monotonic()
    records = _run_pipeline(tmp_path, bag, ['--rate', '0.5', '--start', '0.04', '--end', '0.12'],
                            [], expected=3)
    assert time.monotonic() - began > 0.16  # three frames 40 ms apart at half speed
    assert [r['frame'] for r in records] == [None, None, None]  # no frame source given
    assert [r['stamp'] for r in records] == pytest.approx([12.04, 12.08, 12.12])
    published = [json.loads(line) for line in (tmp_path / 'published.jsonl').open()]
    _assert_paced([p['published'] for p in published], 0.08)


def test_frame_resolver_prefers_the_frame_topic():
    from builtin_interfaces.msg import Time
    from mvbayes_ros.ros.exporter import FrameResolver
    from std_msgs.msg import Header
    resolver = FrameResolver(frame_rate=25.0, frame_offset=1000)
    resolver.add_frame_message(Header(stamp=Time(sec=12, nanosec=0), frame_id='17'))
    resolver.add_frame_message(Header(stamp=Time(sec=13, nanosec=0), frame_id='cam0'))
    assert resolver.frame_of(Time(sec=12, nanosec=0)) == 17
    assert resolver.frame_of(Time(sec=12, nanosec=40_000_000)) == 1301
    assert FrameResolver().frame_of(Time(sec=12, nanosec=0)) is None


def test_replay_bad_bag(tmp_path):
    result = subprocess.run([sys.executable, '-m', 'mvbayes_ros.ros.replay',
                             str(tmp_path / 'missing')], env=_env(), capture_output=True,
                            text=True, timeout=30)
    assert result.returncode == 2 and 'cannot open bag' in result.stderr


ECHO_NODE = """
import time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header
rclpy.init()
node = rclpy.create_node('echo')
qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
pub = node.create_publisher(Header, '/echo', qos)
def answer(msg):
    time.sleep(0.2)  # a consumer five times slower than the 25 Hz bag
    pub.publish(msg)
node.create_subscription(Header, '/dataset/frame', answer, qos)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""


def test_lock_step_waits_for_the_consumer(tmp_path):
    src = bags.ShelfSource(Path(__file__).resolve().parents[2] / 'data' / 'shelf')
    bag = tmp_path / 'shelf'
    bags.write_bag(src, bag, count=4)
    echo = subprocess.Popen([sys.executable, '-c', ECHO_NODE], env=_env())
    try:
        replay = subprocess.run(
            [sys.executable, '-m', 'mvbayes_ros.ros.replay', str(bag), '--topics',
             '/dataset/frame', '--wait-for-subscribers', '1', '--wait-topics', '*',
             '--delay', '0.5', '--step-topic', '/echo', '--step-type', 'std_msgs/msg/Header',
             '--step-timeout', '5', '--publish-log', str(tmp_path / 'published.jsonl')],
            env=_env(), capture_output=True, text=True, timeout=60)
    finally:
        echo.send_signal(2)
        echo.wait(timeout=10)
    assert replay.returncode == 0, replay.stderr
    assert 'got no answer' not in replay.stderr
    published = [json.loads(line) for line in (tmp_path / 'published.jsonl').open()]
    assert [round(p['stamp'] * 25) for p in published] == [300, 301, 302, 303]
    gaps = np.diff([p['published'] for p in published])
    assert (gaps > 0.19).all() and (gaps < 2.0).all()


def _v1_typestore():
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    folder = Path(__file__).resolve().parent / 'data' / 'msg_v1'
    for name in ('TrackedSkeleton', 'TrackedSkeletonArray'):
        store.register(get_types_from_msg((folder / f'{name}.msg').read_text(),
                                          f'mvbayes_msgs/msg/{name}'))
    return store


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_version_1_skeleton_bag_still_replays(tmp_path, storage):
    """A bag the old code wrote (message version 1) replays as version 2 messages."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = _v1_typestore()
    assert 'root_position' not in [f for f, _ in store.fielddefs[
        'mvbayes_msgs/msg/TrackedSkeleton'][1]]
    bag = tmp_path / 'v1'
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(bag, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(TOPIC, 'mvbayes_msgs/msg/TrackedSkeletonArray',
                                     typestore=store)
        for frame in (300, 301, 302):
            stamp = bags.frame_stamp_ns(frame, 25.0)
            writer.write(conn, stamp, store.serialize_cdr(
                _skeleton_array(store, stamp, [(7, 0.0)], version=1),
                'mvbayes_msgs/msg/TrackedSkeletonArray'))
    records = _run_pipeline(tmp_path, bag, [], ['--frame-rate', '25'], expected=3)
    assert [r['frame'] for r in records] == [300, 301, 302]
    track = records[0]['tracks'][0]
    assert track['id'] == 7 and track['joints']['left_knee'] == [1.0, 0.5, 1.0]
    assert track['std']['neck'] == pytest.approx(0.02)
    # Derived from the old fields: hip centre of joints 0 and 3, facing +y, score 2.5.
    assert track['root'] == pytest.approx([1.5, 0.5, 1.0])
    assert track['heading'] == pytest.approx(np.pi / 2) and track['confidence'] == 1.0
    # Not in a version 1 message: unknown.
    assert track['velocity'] is None and track['covariance']['neck'] is None
    assert records[0]['ended_track_ids'] == []


def test_recorder_ready_file_waits_for_a_matched_publisher(tmp_path):
    """The lock-step handshake: record says when it hears the tracker; replay waits for it."""
    import rclpy
    from mvbayes_msgs.msg import TrackedSkeletonArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    ready = tmp_path / 'ready.json'
    # A topic of this test only: no publisher of another test (or a stale one) can match it.
    topic = f'/ready_test_{os.getpid()}/skeletons'
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'mvbayes_ros.ros.exporter', '--output', str(tmp_path / 'x.jsonl'),
         '--ready-file', str(ready), '--timeout', '60', '--topic', topic],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init()
    node = rclpy.create_node('fake_tracker')
    try:
        deadline = time.monotonic() + 90
        while node.count_subscribers(topic) == 0:   # the recorder is up ...
            assert recorder.poll() is None, recorder.stdout.read()
            assert time.monotonic() < deadline, 'recorder not discovered'
            rclpy.spin_once(node, timeout_sec=0.1)
        time.sleep(3.0)   # ... and nobody publishes the skeletons
        assert not ready.exists()
        node.create_publisher(TrackedSkeletonArray, topic,
                              QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        began = time.monotonic()
        deadline = began + 40
        while not ready.exists() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        assert ready.exists()
        assert time.monotonic() - began >= 1.0   # matched, then the settle second
        assert json.loads(ready.read_text())['publishers'] == 1
    finally:
        recorder.send_signal(2)
        recorder.communicate(timeout=20)
        node.destroy_node()
        rclpy.try_shutdown()
    bag = tmp_path / 'bag'
    _write_bag(bag, 'mcap')
    replay = subprocess.run(
        [sys.executable, '-m', 'mvbayes_ros.ros.replay', str(bag), '--wait-ready-file',
         str(tmp_path / 'never.json'), '--wait-timeout', '1'],
        env=_env(), capture_output=True, text=True, timeout=60)
    assert replay.returncode == 3 and 'did not appear within 1.0 s' in replay.stderr


def test_record_listens_in_its_namespace_and_its_bag_names_the_resolved_topic(tmp_path):
    """Relative like the tracker's output: under /robot7 it records /robot7/skeletons."""
    import rclpy
    from mvbayes_ros.ros.exporter import Recorder, SKELETONS_TOPIC
    from rosbags.rosbag2 import Reader
    assert not SKELETONS_TOPIC.startswith('/')
    rclpy.init()
    node = rclpy.create_node('record', namespace='/robot7')
    try:
        recorder = Recorder(node, None, SKELETONS_TOPIC, bag=tmp_path / 'bag')
        assert recorder.subscription.topic_name == '/robot7/skeletons'
        recorder.close()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    with Reader(tmp_path / 'bag') as reader:
        assert [c.topic for c in reader.connections] == ['/robot7/skeletons']
