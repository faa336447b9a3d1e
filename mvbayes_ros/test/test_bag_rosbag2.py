# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""replay on bags rosbag2 itself wrote (metadata version 4), QoS, /clock and lock step."""
import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from mvbayes_ros.data.bag_reading import BagContents, playback_qos
import pytest

PACKAGE_SOURCE_DIR = Path(__file__).resolve().parents[1]
ROSBAG2_BAGS = Path(__file__).resolve().parent / 'data' / 'rosbag2'
TALKER_BAGS = ['talker_sqlite3_v4', 'talker_mcap_v4']
TALKER_START_NS = 1585866235112411371


def _env():
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(PACKAGE_SOURCE_DIR), env.get('PYTHONPATH', '')])
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _replay(*args, timeout=60):
    return subprocess.run([sys.executable, '-m', 'mvbayes_ros.ros.replay', *map(str, args)],
                          env=_env(), capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize('name', TALKER_BAGS)
def test_rosbag2_version_4_bags_are_read(name):
    bag = BagContents(ROSBAG2_BAGS / name)
    try:
        assert bag.version == 4
        assert {t.name: t.message_count for t in bag.topics.values()} == {
            '/topic': 10, '/rosout': 10, '/parameter_events': 0}
        messages = list(bag.messages(['/topic', '/rosout']))
        assert len(messages) == 20
        times = [t for _, t, _ in messages]
        assert times == sorted(times) and times[0] == TALKER_START_NS
        from rclpy.serialization import deserialize_message
        from std_msgs.msg import String
        texts = [deserialize_message(bytes(raw), String).data
                 for topic, _, raw in messages if topic == '/topic']
        assert texts[0] == 'Hello, world! 0' and texts[-1] == 'Hello, world! 9'
        # Recorded QoS: /rosout was transient-local, /topic volatile; both reliable.
        rosout = playback_qos(bag.topics['/rosout'].qos, 10)
        topic = playback_qos(bag.topics['/topic'].qos, 10)
        assert (rosout.durability, rosout.reliability, rosout.depth) == \
            ('transient_local', 'reliable', 10)
        assert (topic.durability, topic.reliability) == ('volatile', 'reliable')
    finally:
        bag.close()


@pytest.mark.parametrize('name, version, counts', [
    ('seek_mcap_v6', 6, {'topic1': 5}),
    ('cdr_test_sqlite3_v7', 7, {'/array_topic': 4, '/test_topic': 3})])
def test_rosbag2_version_6_and_7_bags_are_read(name, version, counts):
    bag = BagContents(ROSBAG2_BAGS / name)
    try:
        assert bag.version == version
        assert {t.name: t.message_count for t in bag.topics.values()} == counts
        messages = list(bag.messages(list(counts)))
        assert len(messages) == sum(counts.values())
        assert all(bag.topics[t].msgdef for t in counts)   # definitions are stored
    finally:
        bag.close()
    # Their test_msgs types are not installed here: a clear error, not "0 messages".
    result = _replay(ROSBAG2_BAGS / name)
    assert result.returncode == 2 and 'no topic to play' in result.stderr


def test_playback_qos_rules_and_overrides():
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, \
        QosReliability, QosTime

    def recorded(reliability, durability):
        zero = QosTime(0, 0)
        return Qos(QosHistory.KEEP_LAST, 1, reliability, durability, zero, zero,
                   QosLiveliness.AUTOMATIC, zero, False)
    latched = recorded(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL)
    lossy = recorded(QosReliability.BEST_EFFORT, QosDurability.VOLATILE)
    assert playback_qos([latched, latched], 3).durability == 'transient_local'
    assert playback_qos([latched], 5000).depth == 1000      # keeps every latched message
    mixed = playback_qos([latched, lossy], 3)
    assert (mixed.reliability, mixed.durability) == ('best_effort', 'volatile')
    assert playback_qos([], 3).reliability == 'reliable'    # no recorded QoS
    assert playback_qos([latched], 3, best_effort=True).reliability == 'best_effort'
    forced = playback_qos([latched], 3, override={'durability': 'volatile', 'depth': 4})
    assert (forced.durability, forced.depth) == ('volatile', 4)
    with pytest.raises(ValueError, match='not one of'):
        playback_qos([], 1, override={'reliability': 'sometimes'})
    with pytest.raises(ValueError, match='unknown QoS override key'):
        playback_qos([], 1, override={'lifespan': 3})


def test_replay_plays_a_rosbag2_bag_with_clock_for_sim_time_nodes(tmp_path):
    """The talker bag over DDS; a use_sim_time node's timer runs on the replayed /clock."""
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node('sim_time_listener', parameter_overrides=[
        Parameter('use_sim_time', Parameter.Type.BOOL, True)])
    texts, fired = [], []
    node.create_subscription(String, '/topic', lambda m: texts.append(m.data),
                             QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    node.create_timer(0.25, lambda: fired.append(node.get_clock().now().nanoseconds))
    replay = subprocess.Popen(
        [sys.executable, '-m', 'mvbayes_ros.ros.replay', str(ROSBAG2_BAGS / 'talker_sqlite3_v4'),
         '--topics', '/topic', '--rate', '2', '--clock', '50', '--wait-for-subscribers', '1',
         '--wait-topics', '/topic', '--wait-timeout', '30'],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60
        while replay.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        for _ in range(10):
            rclpy.spin_once(node, timeout_sec=0.05)
        output = replay.stdout.read()
    finally:
        if replay.poll() is None:
            replay.kill()
        node.destroy_node()
        rclpy.try_shutdown()
    assert replay.returncode == 0, output
    assert 'published 10 messages' in output, output
    assert texts == [f'Hello, world! {i}' for i in range(10)]
    # 4.5 s of bag time at rate 2: a 0.25 s sim-time timer fires about 18 times.
    assert len(fired) >= 8, fired
    assert all(TALKER_START_NS <= t <= TALKER_START_NS + 5_000_000_000 for t in fired)
    assert fired == sorted(fired)   # bag time never runs backwards


def test_replay_bags_that_play_nothing_are_errors(tmp_path):
    empty = tmp_path / 'empty'
    shutil.copytree(ROSBAG2_BAGS / 'talker_mcap_v4', empty)
    meta = empty / 'metadata.yaml'
    # Metadata that lists messages whose type is not in the storage file.
    meta.write_text(meta.read_text().replace('type: std_msgs/msg/String',
                                             'type: std_msgs/msg/Header'))
    result = _replay(empty, '--topics', '/topic')
    assert result.returncode == 2, result.stderr
    assert 'metadata version 4' in result.stderr and 'none could be read' in result.stderr
    newer = tmp_path / 'newer'
    shutil.copytree(ROSBAG2_BAGS / 'talker_mcap_v4', newer)
    meta = newer / 'metadata.yaml'
    meta.write_text(meta.read_text().replace('version: 4', 'version: 99'))
    result = _replay(newer)
    assert result.returncode == 2 and 'cannot open bag' in result.stderr
    assert 'version 99' in result.stderr
    result = _replay(ROSBAG2_BAGS / 'talker_mcap_v4', '--start', '100')
    assert result.returncode == 2 and 'window' in result.stderr


def test_unwritable_outputs_are_one_clear_line():
    result = _replay(ROSBAG2_BAGS / 'talker_mcap_v4', '--publish-log', '/no/such/x.jsonl')
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        'replay: error: cannot write --publish-log /no/such/x.jsonl: No such file or directory']
    record = subprocess.run([sys.executable, '-m', 'mvbayes_ros.ros.exporter', '--output',
                             '/no/such/dir/x.jsonl', '--timeout', '1'], env=_env(),
                            capture_output=True, text=True, timeout=60)
    assert record.returncode == 2, record.stderr
    assert record.stderr.strip().splitlines() == [
        'record: error: cannot write --output /no/such/dir/x.jsonl: No such file or directory']


def _write_latched_bag(path):
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, \
        QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    zero = QosTime(0, 0)
    latched = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE,
                  QosDurability.TRANSIENT_LOCAL, zero, zero, QosLiveliness.AUTOMATIC, zero,
                  False)
    string = store.types['std_msgs/msg/String']
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection('/static_config', 'std_msgs/msg/String', typestore=store,
                                     offered_qos_profiles=[latched])
        for seconds, text in ((1, 'first'), (61, 'second')):
            writer.write(conn, seconds * 1_000_000_000,
                         store.serialize_cdr(string(data=text), 'std_msgs/msg/String'))


def test_transient_local_topic_reaches_a_late_subscriber(tmp_path):
    """Like /tf_static: a subscriber that joins after the message went out still gets it."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    bag = tmp_path / 'latched'
    _write_latched_bag(bag)
    log = tmp_path / 'published.jsonl'
    replay = subprocess.Popen(
        [sys.executable, '-m', 'mvbayes_ros.ros.replay', str(bag), '--publish-log', str(log)],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init()
    node = rclpy.create_node('late_subscriber')
    received = []
    try:
        deadline = time.monotonic() + 30
        # The first message is out once the second one is due (60 s later): wait for the
        # replay to be past its first message, with nobody subscribed.
        while not (log.is_file() and log.read_text()) and time.monotonic() < deadline:
            assert replay.poll() is None, replay.stdout.read()
            time.sleep(0.1)
        time.sleep(0.5)
        qos = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(String, '/static_config', lambda m: received.append(m.data),
                                 qos)
        deadline = time.monotonic() + 15
        while not received and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        replay.send_signal(signal.SIGINT)
        replay.communicate(timeout=20)
        node.destroy_node()
        rclpy.try_shutdown()
    assert received == ['first']


ECHO_NODE = """
import json, sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String, Header
rclpy.init()
node = rclpy.create_node('echo')
qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
pub = node.create_publisher(Header, '/echo', qos)
log = open(sys.argv[1], 'w')
def answer(msg):
    log.write(json.dumps(time.monotonic()) + '\\n'); log.flush()
    time.sleep(0.3)  # much slower than the talker at rate 10
    pub.publish(Header(stamp=node.get_clock().now().to_msg()))
node.create_subscription(String, '/topic', answer, qos)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""


def test_lock_step_without_publish_log(tmp_path):
    """--step-topic alone holds every frame until it is answered, and reports each one.

    The echo answers with its own stamps, never the bag's: every frame is unanswered, and
    replay must wait the step timeout after each before the next goes out.
    """
    arrivals = tmp_path / 'arrivals.jsonl'
    echo = subprocess.Popen([sys.executable, '-c', ECHO_NODE, str(arrivals)], env=_env())
    try:
        result = _replay(ROSBAG2_BAGS / 'talker_mcap_v4', '--topics', '/topic', '--end', '1.6',
                         '--rate', '10', '--wait-for-subscribers', '1', '--wait-topics',
                         '/topic', '--step-topic', '/echo', '--step-type',
                         'std_msgs/msg/Header', '--step-timeout', '0.6', '--step-report',
                         tmp_path / 'report.json')
    finally:
        echo.send_signal(signal.SIGINT)
        echo.wait(timeout=10)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / 'report.json').read_text())
    assert len(report['unanswered']) == 4 and report['answered'] == []
    assert 'no message with that stamp' in report['unanswered_reason']
    assert '4 of 4 frames got no answer' in result.stderr
    times = [json.loads(line) for line in arrivals.read_text().splitlines()]
    assert len(times) == 4
    # Without lock step these four messages would come 50 ms apart (rate 10).
    assert min(b - a for a, b in zip(times, times[1:])) > 0.5
