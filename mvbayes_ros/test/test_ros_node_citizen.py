# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node as a ROS user runs it: renamed, namespaced, started wrongly, stopped.

- Two trackers renamed and namespaced (``-r __node:=``, ``-r __ns:=``) with the shipped '/**'
  parameter file run side by side in one graph: each reads its own namespace's cameras and
  publishes its own skeletons and diagnostics names.
- A bad start (empty, malformed or missing parameter file, unknown ROS argument, misspelt or
  wrongly typed parameter, kill_threshold above trigger_threshold) is one line and exit code 1.
- SIGINT and SIGTERM while starting and while tracking: exit code 0, no traceback, and the
  node's Fast DDS shared-memory segments are gone afterwards.
"""
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402
from mvbayes_msgs.msg import TrackedSkeletonArray  # noqa: E402
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.ros.conversions import part_fields_to_msg  # noqa: E402
from node_process import (kill_if_running, package_env, PACKAGE_SOURCE_DIR,  # noqa: E402, I100
                          quick_tracker_command, spin_for)
import rclpy  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Header  # noqa: E402
from test_ros_tracker_node import write_calibration  # noqa: E402

CONFIG = PACKAGE_SOURCE_DIR / 'config' / 'default.yaml'
IMAGE_SIZE = (320, 240)
FPS = 25.0
FRAMES = 12
TIMEOUT_S = 40.0
# Fast DDS' shared-memory segment of a participant (its port files are shared between them).
SEGMENT = re.compile(r'(/dev/shm/fastrtps_(?!port)[0-9a-f]+)\s*$')


def shm_segments(pid: int):
    """Return the Fast DDS segments a running process maps."""
    try:
        lines = Path(f'/proc/{pid}/maps').read_text().splitlines()
    except OSError:
        return set()
    return {m.group(1) for m in map(SEGMENT.search, lines) if m}


def entry_command(*ros_arguments):
    """Return the command of the `tracker` console script (quiet signals from the start)."""
    return [sys.executable, '-c', 'import sys; from mvbayes_ros.ros.startup import '
            'tracker_main; sys.exit(tracker_main())', '--ros-args', *ros_arguments]


def stop(process, signum, timeout=20.0) -> str:
    process.send_signal(signum)
    try:
        output, _ = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        output = kill_if_running(process, '')
        pytest.fail(f'no exit within {timeout:.0f} s of {signum!r}:\n{output[-3000:]}')
    return output


@pytest.fixture(scope='module')
def two_trackers(tmp_path_factory):
    """Two renamed, namespaced trackers; robot1 gets every frame, robot2 the first half."""
    tmp = tmp_path_factory.mktemp('citizen')
    rig = make_ring_rig(3, image_size=IMAGE_SIZE)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=FRAMES, fps=FPS), seed=3)
    calibration = tmp / 'calibration.json'
    write_calibration(rig, calibration)
    names = [c.name for c in rig.cameras]
    robots = {'robot1': 'tracker_a', 'robot2': 'tracker_b'}
    processes = {}
    for robot, node_name in robots.items():
        command = quick_tracker_command(
            names, calibration, sync_max_delay=0.5, sync_camera_timeout=5.0,
            diagnostics_period=0.3,
            extra=['--params-file', str(CONFIG), '-r', f'__ns:=/{robot}',
                   '-r', f'__node:={node_name}'])
        processes[robot] = subprocess.Popen(command, env=package_env(), stdout=subprocess.PIPE,
                                            stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    player = Node('citizen_player', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player)
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    received = {robot: [] for robot in robots}
    diagnostics = []
    for robot in robots:
        player.create_subscription(TrackedSkeletonArray, f'/{robot}/skeletons',
                                   received[robot].append, qos)
    root = []
    player.create_subscription(TrackedSkeletonArray, '/skeletons', root.append, qos)
    player.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 50)
    publishers = {robot: [player.create_publisher(PartFieldsMsg, f'/{robot}/cam{c}/part_fields',
                                                  qos) for c in range(len(names))]
                  for robot in robots}
    result = {'outputs': {}, 'codes': {}, 'segments': {}, 'left': {}, 'received': received}
    try:
        deadline = time.monotonic() + TIMEOUT_S
        everything = [p for pubs in publishers.values() for p in pubs]
        while not all(p.get_subscription_count() for p in everything):
            for robot, process in processes.items():
                assert process.poll() is None, f'{robot} exited: ' + process.stdout.read()
            assert time.monotonic() < deadline, 'trackers not discovered in time'
            spin_for(executor, 0.1)
        spin_for(executor, 0.5)
        for k in range(FRAMES):
            frame = scene.frame(k)
            stamp = Header().stamp
            stamp.sec, stamp.nanosec = divmod(int(round(k * 1e9 / FPS)), 1_000_000_000)
            for robot in robots:
                if robot == 'robot2' and k >= FRAMES // 2:
                    continue
                for c, publisher in enumerate(publishers[robot]):
                    fields = PartFields(frame.fields.conf[c], frame.fields.paf[c],
                                        float(frame.fields.stride[c]))
                    publisher.publish(part_fields_to_msg(fields, IMAGE_SIZE,
                                                         Header(stamp=stamp)))
            spin_for(executor, 0.1)
        while (len(received['robot1']) < FRAMES - 1 and time.monotonic() < deadline):
            spin_for(executor, 0.2)
        spin_for(executor, 1.0)
        result['segments'] = {robot: shm_segments(p.pid) for robot, p in processes.items()}
        result['received'] = {robot: list(messages) for robot, messages in received.items()}
        # Stop them in the middle of tracking: a burst of whole frames (robot1 then tracks for
        # a while, publishing after each), then robot1 gets SIGTERM and robot2 SIGINT.
        for k in range(FRAMES, FRAMES + 8):
            stamp.sec, stamp.nanosec = divmod(int(round(k * 1e9 / FPS)), 1_000_000_000)
            for robot in robots:
                for c, publisher in enumerate(publishers[robot]):
                    fields = PartFields(frame.fields.conf[c], frame.fields.paf[c],
                                        float(frame.fields.stride[c]))
                    publisher.publish(part_fields_to_msg(fields, IMAGE_SIZE,
                                                         Header(stamp=stamp)))
        spin_for(executor, 0.05)
        for robot, signum in (('robot1', signal.SIGTERM), ('robot2', signal.SIGINT)):
            result['outputs'][robot] = stop(processes[robot], signum)
            result['codes'][robot] = processes[robot].returncode
    finally:
        for robot, process in processes.items():
            result['outputs'][robot] = kill_if_running(process, result['outputs'].get(robot, ''))
        executor.shutdown()
        player.destroy_node()
        rclpy.shutdown(context=context)
    time.sleep(0.5)
    result['left'] = {robot: {s for s in segments if Path(s).exists()}
                      for robot, segments in result['segments'].items()}
    result.update(root=root, diagnostics=diagnostics)
    return result


def test_each_tracker_uses_its_own_namespace(two_trackers):
    received = two_trackers['received']
    stamps = {robot: sorted({round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 3)
                             for m in messages}) for robot, messages in received.items()}
    outputs = two_trackers['outputs']
    assert len(stamps['robot1']) >= FRAMES - 1, outputs['robot1'][-2000:]
    assert 1 <= len(stamps['robot2']) <= FRAMES // 2, outputs['robot2'][-2000:]
    assert max(stamps['robot2']) < (FRAMES // 2) / FPS
    assert any(m.skeletons for m in received['robot1'])
    assert two_trackers['root'] == []  # nothing on the un-namespaced /skeletons
    assert 'publishing /robot1/skeletons' in outputs['robot1']
    assert '/robot2/cam0/part_fields' in outputs['robot2']


def test_diagnostics_carry_each_nodes_real_name(two_trackers):
    names = {s.name for array in two_trackers['diagnostics'] for s in array.status}
    assert 'robot1/tracker_a: tracking' in names
    assert 'robot2/tracker_b: camera 0' in names
    assert not any(name.startswith('mvbayes_tracker') for name in names)


def test_signals_while_tracking_exit_cleanly_and_free_shared_memory(two_trackers):
    for robot in ('robot1', 'robot2'):
        output = two_trackers['outputs'][robot]
        assert two_trackers['codes'][robot] == 0, output[-3000:]
        assert 'Traceback' not in output, output[-3000:]
        assert two_trackers['segments'][robot], 'no Fast DDS segment seen (not Fast DDS?)'
        assert two_trackers['left'][robot] == set()


def _start(arguments, tmp_path, entry=True):
    command = entry_command(*arguments) if entry else [
        sys.executable, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args', *arguments]
    return subprocess.run(command, env=package_env(), capture_output=True, text=True,
                          timeout=60, cwd=PACKAGE_SOURCE_DIR.parent)


REQUIRED = ['-p', "cameras:=['0', '1']", '-p', 'calibration_file:=data/shelf/calibration.json']


@pytest.mark.parametrize('case, arguments, message', [
    ('empty file', ['--params-file', '{tmp}/empty.yaml'], 'empty.yaml is empty'),
    ('bad yaml', ['--params-file', '{tmp}/bad.yaml'],
     'bad.yaml: line 3: mapping values are not allowed here'),
    ('missing file', ['--params-file', '{tmp}/none.yaml'], 'No such file'),
    ('unknown flag', ['--bogus-flag'], 'unknown ROS argument'),
    ('misspelt', REQUIRED + ['-p', 'tracker.num_sample:=100'],
     "unknown parameter 'tracker.num_sample' (did you mean tracker.num_samples"),
    ('wrong type', REQUIRED + ['-p', 'sync_slop:=fast'], 'sync_slop'),
    ('thresholds', REQUIRED + ['-p', 'tracker.kill_threshold:=5.0'],
     'tracker.kill_threshold (5.0) is above tracker.trigger_threshold'),
])
def test_bad_start_is_one_line_and_exit_1(tmp_path, case, arguments, message):
    (tmp_path / 'empty.yaml').write_text('')
    (tmp_path / 'bad.yaml').write_text('/**:\n  ros__parameters:\n    cameras: a: b\n')
    arguments = [a.replace('{tmp}', str(tmp_path)) for a in arguments]
    result = _start(arguments, tmp_path)
    output = (result.stdout + result.stderr).strip()
    assert result.returncode == 1, output
    assert message in output, output
    assert len(output.splitlines()) == 1 and 'cannot start:' in output, output


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize('after_s', [0.3, 2.5])
def test_signal_during_start_up_exits_0_quietly(signum, after_s):
    """While Python imports torch (0.3 s) or while the node loads (2.5 s on this machine)."""
    process = subprocess.Popen(entry_command(*REQUIRED, '-p', 'publish_tf:=false'),
                               env=package_env(), stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True,
                               cwd=PACKAGE_SOURCE_DIR.parent)
    time.sleep(after_s)
    output = stop(process, signum)
    assert process.returncode == 0, output[-3000:]
    assert 'Traceback' not in output and 'KeyboardInterrupt' not in output, output[-3000:]


def test_segment_pattern_matches_fast_dds_names():
    line = '7f00-7f10 rw-s 00000000 00:1a 99 /dev/shm/fastrtps_b27705ac8864aae9'
    assert SEGMENT.search(line).group(1) == '/dev/shm/fastrtps_b27705ac8864aae9'
    assert SEGMENT.search('7f00-7f10 rw-s 0 0 0 /dev/shm/fastrtps_port7000') is None


def test_part_fields_node_rejects_unknown_parameters_too():
    from mvbayes_ros.ros.part_fields_node import declare
    from mvbayes_ros.ros.startup import StartupError
    from rclpy.parameter import Parameter
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node('part_fields_params', context=context, parameter_overrides=[
        Parameter('cameras', value=['0']), Parameter('encodng', value='uint8')])
    try:
        with pytest.raises(StartupError, match="unknown parameter 'encodng' "
                                               r'\(did you mean encoding'):
            declare(node)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_part_fields_diagnostics_carry_the_nodes_real_name():
    from mvbayes_ros.ros.part_fields_node import PartFieldsNode
    from mvbayes_ros.vision.model_store import default_model_path
    from rclpy.parameter import Parameter
    if not Path(default_model_path()).is_file():
        pytest.skip('no 2D network (bash scripts/setup.sh converts it)')
    context = rclpy.Context()
    rclpy.init(context=context)
    node = PartFieldsNode(context=context, namespace='/robot3',
                          parameter_overrides=[Parameter('cameras', value=['0'])])
    published = []
    node.diagnostics_pub.publish = published.append
    try:
        node._publish_diagnostics()
        topic = node._field_pubs['0'].topic_name
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert topic == '/robot3/cam0/part_fields'
    names = {s.name for s in published[0].status}
    assert names == {'robot3/mvbayes_part_fields: camera 0', 'robot3/mvbayes_part_fields: network'}


def test_display_parameters_change_a_running_tracker(tmp_path):
    from mvbayes_ros.ros.tracker_node import TrackerNode
    from rclpy.parameter import Parameter
    rig = make_ring_rig(2, image_size=IMAGE_SIZE)
    write_calibration(rig, tmp_path / 'calibration.json')
    context = rclpy.Context()
    rclpy.init(context=context)
    node = TrackerNode(context=context, parameter_overrides=[
        Parameter('cameras', value=[c.name for c in rig.cameras]),
        Parameter('calibration_file', value=str(tmp_path / 'calibration.json')),
        Parameter('motion_model', value='constant_velocity'),
        Parameter('pose_generator', value='gaussian'), Parameter('publish_tf', value=False)])
    try:
        results = node.set_parameters([
            Parameter('confidence_threshold', value=0.45), Parameter('marker_labels', value=False),
            Parameter('marker_lifetime', value=2.5), Parameter('diagnostics_period', value=0.25),
            Parameter('warning_throttle_period', value=1.5)])
        assert all(r.successful for r in results), results
        assert node.confidence_threshold == node.markers.confidence_threshold == 0.45
        assert node.markers.labels is False
        assert (node.markers.lifetime.sec, node.markers.lifetime.nanosec) == (2, 500_000_000)
        assert node.diagnostics_timer.timer_period_ns == 250_000_000
        assert node.warnings.period == 1.5
        refused = node.set_parameters([Parameter('confidence_threshold', value=float('nan'))])
        assert not refused[0].successful and node.confidence_threshold == 0.45
        assert not node.set_parameters([Parameter('tracker.num_samples', value=7)])[0].successful
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
