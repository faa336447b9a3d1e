# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node end to end over DDS, in its own process.

This test process plays a 3-camera synthetic scene with two people (camera_info + part fields
per camera), slips in bad input (wrong size, NaN, zero K, a wrong image size), and listens to
the node's skeletons, markers and diagnostics. The node must track both people with stable
IDs, reject the bad messages with counts in diagnostics, keep running, and exit cleanly on
SIGINT.
"""
import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402
from mvbayes_msgs.msg import TrackedSkeleton, TrackedSkeletonArray  # noqa: E402
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.ros.conversions import camera_namespace, part_fields_to_msg  # noqa: E402
from mvbayes_ros.ros.markers import JOINTS_NS, LIMBS_NS  # noqa: E402
from node_process import (kill_if_running, package_env, PACKAGE_SOURCE_DIR,  # noqa: E402, I100
                          quick_tracker_command, spin_for, stamp_of, stop_node,
                          wait_for_node, wait_for_results)
import rclpy  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import CameraInfo  # noqa: E402
from std_msgs.msg import Header  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

NUM_FRAMES = 40
LOOP_FRAMES = 6
FPS = 25.0
IMAGE_SIZE = (480, 360)
DISCOVERY_TIMEOUT_S = 25.0
RESULT_TIMEOUT_S = 20.0


def write_calibration(rig, path):
    """Write the rig in the Shelf calibration layout (K, RT, imgSize)."""
    data = {}
    for camera in rig.cameras:
        rt = np.hstack([camera.R, camera.t[:, None]])
        data[camera.name] = {'K': camera.K.ravel().tolist(), 'RT': rt.ravel().tolist(),
                             'imgSize': [camera.width, camera.height]}
    path.write_text(json.dumps(data))


def camera_info(camera, stamp, k=None):
    msg = CameraInfo(width=camera.width, height=camera.height)
    msg.header.stamp = stamp
    msg.k = (camera.K.ravel() if k is None else np.asarray(k, float)).tolist()
    return msg


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """Play the scene to a tracker node process; return what came back."""
    tmp = tmp_path_factory.mktemp('tracker_node')
    rig = make_ring_rig(3, image_size=IMAGE_SIZE)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=NUM_FRAMES, fps=FPS),
                           seed=1)
    frames = [scene.frame(k) for k in range(NUM_FRAMES)]
    calibration = tmp / 'calibration.json'
    write_calibration(rig, calibration)
    namespaces = [camera_namespace(c.name) for c in rig.cameras]
    env = package_env()
    stage_file = tmp / 'stages.jsonl'
    command = quick_tracker_command([c.name for c in rig.cameras], calibration,
                                    sync_max_delay=0.5, sync_camera_timeout=5.0,
                                    diagnostics_period=0.5,
                                    extra=['-p', f'stage_timing_file:={stage_file}'])
    node_process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    player = Node('mvbayes_test_player', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player)
    results = {'skeletons': [], 'markers': [], 'diagnostics': []}
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    player.create_subscription(TrackedSkeletonArray, '/skeletons',
                               results['skeletons'].append, qos)
    player.create_subscription(MarkerArray, '/markers', results['markers'].append, qos)
    player.create_subscription(DiagnosticArray, '/diagnostics', results['diagnostics'].append,
                               10)
    field_pubs = [player.create_publisher(PartFieldsMsg, f'/{n}/part_fields', qos)
                  for n in namespaces]
    info_pubs = [player.create_publisher(CameraInfo, f'/{n}/camera_info', qos)
                 for n in namespaces]
    output = ''
    try:
        wait_for_node(player, executor, node_process, field_pubs + info_pubs,
                      DISCOVERY_TIMEOUT_S)
        bad_at = NUM_FRAMES // 2
        # The whole scene, then its first frames again with their original stamps: a bag loop.
        for k, frame in list(enumerate(frames)) + list(enumerate(frames[:LOOP_FRAMES])):
            stamp = Header().stamp
            stamp.sec, stamp.nanosec = divmod(int(round(k * 1e9 / FPS)), 1_000_000_000)
            for c, camera in enumerate(rig.cameras):
                info_pubs[c].publish(camera_info(camera, stamp))
                fields = PartFields(frame.fields.conf[c], frame.fields.paf[c],
                                    float(frame.fields.stride[c]))
                msg = part_fields_to_msg(fields, IMAGE_SIZE, Header(stamp=stamp),
                                         encoding=PartFieldsMsg.ENCODING_UINT8)
                if k == bad_at and c == 0:
                    # Bad input on camera 0: the frame is tracked with cameras 1 and 2.
                    bad = part_fields_to_msg(fields, IMAGE_SIZE, Header(stamp=stamp))
                    nan_conf = np.frombuffer(bytes(bad.confidence), '<f4').copy()
                    nan_conf[5] = np.nan
                    bad.confidence = nan_conf.tobytes()
                    field_pubs[c].publish(bad)
                    short = part_fields_to_msg(fields, IMAGE_SIZE, Header(stamp=stamp))
                    short.pafs = bytes(short.pafs)[:-4]
                    field_pubs[c].publish(short)
                    wrong_image = part_fields_to_msg(fields, (IMAGE_SIZE[0] + 2, IMAGE_SIZE[1]),
                                                     Header(stamp=stamp))
                    field_pubs[c].publish(wrong_image)
                    info_pubs[c].publish(camera_info(camera, stamp, k=[0.0] * 9))
                    continue
                field_pubs[c].publish(msg)
            spin_for(executor, 0.08)
        expected = NUM_FRAMES + LOOP_FRAMES - 1
        wait_for_results(executor, lambda: len(results['skeletons']) >= expected
                         and len(results['diagnostics']) >= 2, RESULT_TIMEOUT_S)
        assert node_process.poll() is None, 'node died during the run'
        output = stop_node(node_process)
    finally:
        output = kill_if_running(node_process, output)
        executor.shutdown()
        player.destroy_node()
        rclpy.shutdown(context=context)
    results.update(frames=frames, returncode=node_process.returncode, output=output,
                   bad_at=bad_at, stage_file=stage_file)
    return results


def first_pass(run):
    """Skeleton messages before the bag loop."""
    messages = run['skeletons']
    stamps = [stamp_of(m) for m in messages]
    loop = next((i for i in range(1, len(stamps)) if stamps[i] < stamps[i - 1] - 0.5),
                len(stamps))
    return messages[:loop], messages[loop:]


def test_tracks_appear_with_stable_ids(run):
    skeletons, _ = first_pass(run)
    assert len(skeletons) >= NUM_FRAMES - 2, run['output'][-3000:]
    for message in skeletons:
        assert message.header.frame_id == 'world'
        assert len(message.joint_names) == 14
    # Stamps are those of the camera frames, in order.
    stamps = [stamp_of(m) for m in skeletons]
    assert stamps == sorted(stamps)
    assert all(abs(s * FPS - round(s * FPS)) < 1e-6 for s in stamps)
    late = [m for m in skeletons if stamp_of(m) > 0.6]
    assert late
    ids = [sorted(s.track_id for s in m.skeletons if s.state == TrackedSkeleton.CONFIRMED)
           for m in late]
    assert all(i == ids[0] for i in ids) and len(ids[0]) == 2, ids
    # Each confirmed track sits on one person.
    frames = run['frames']
    for message in late:
        k = int(round(stamp_of(message) * FPS))
        truth = frames[k].joints
        for skeleton in message.skeletons:
            if skeleton.state != TrackedSkeleton.CONFIRMED:
                continue
            joints = np.array([[p.x, p.y, p.z] for p in skeleton.joints])
            valid = np.array(skeleton.joint_valid)
            assert valid.sum() >= 10
            errors = [np.linalg.norm(joints[valid] - t[valid], axis=1).mean() for t in truth]
            assert min(errors) < 0.1, errors


def test_stage_timing_file_has_every_frame_and_stage(run):
    rows = [json.loads(line) for line in run['stage_file'].read_text().splitlines()]
    assert len(rows) == len(run['skeletons'])                  # one line per published frame
    assert np.allclose([r['stamp'] for r in rows], [stamp_of(m) for m in run['skeletons']])
    for row in rows:
        stages = row['stages']
        assert stages['decode'] > 0 and stages['sync'] >= 0 and stages['publish'] > 0
        assert {'field_checks', 'observe', 'initialise'} <= set(stages)
        tracked = sum(v for k, v in stages.items() if k not in ('decode', 'sync'))
        assert row['frame_ms'] >= 0.99 * tracked               # step and publish are inside
    tracking = [r for r in rows if r['tracks'] > 0]
    # A frame a track starts in (the first, the first after the bag loop) has no refine.
    assert len(tracking) > 10 and \
        sum('refine' in r['stages'] for r in tracking) >= len(tracking) - 2


def test_bag_loop_resets_tracks_and_keeps_tracking(run):
    before, after = first_pass(run)
    assert len(after) >= LOOP_FRAMES - 2, run['output'][-3000:]
    assert 'jumped back' in run['output'] and 'tracks reset' in run['output']
    old_ids = {s.track_id for m in before for s in m.skeletons}
    new_ids = {s.track_id for m in after for s in m.skeletons}
    assert new_ids and not new_ids & old_ids  # IDs are never reused
    # Markers of the tracks that the reset ended are deleted.
    deleted = {m.id for a in run['markers'] for m in a.markers if m.action == Marker.DELETE}
    assert {s.track_id for s in before[-1].skeletons} <= deleted


def test_skeleton_message_version_2_fields(run):
    """Root, velocity in m/s, covariance and confidence from the node; ended tracks listed."""
    before, after = first_pass(run)
    frames = run['frames']
    speeds = []
    for message in before:
        assert len(message.limb_names) == 14
        k = int(round(stamp_of(message) * FPS))
        for skeleton in message.skeletons:
            assert len(skeleton.position_covariance) == 9 * 14
            assert 0.0 <= skeleton.confidence <= 1.0
            if skeleton.state != TrackedSkeleton.CONFIRMED or stamp_of(message) < 0.6:
                continue
            root = np.array([skeleton.root_position.x, skeleton.root_position.y,
                             skeleton.root_position.z])
            hips = frames[k].joints[:, [0, 3]].mean(1)              # true hip centres
            assert np.linalg.norm(hips - root, axis=1).min() < 0.1
            velocity = np.array([skeleton.velocity.x, skeleton.velocity.y, skeleton.velocity.z])
            if np.isfinite(velocity).all():
                speeds.append(np.linalg.norm(velocity))
            cov = np.asarray(skeleton.position_covariance).reshape(14, 3, 3)
            np.testing.assert_allclose(np.trace(cov, axis1=1, axis2=2),
                                       np.square(skeleton.position_std), rtol=1e-3, atol=1e-8)
    # These people sway on the spot (true hip speed ~0.04 m/s): the velocity is known and
    # small (the m/frame -> m/s scaling is checked in test_msgs_version2).
    assert speeds and max(speeds) < 3.0, speeds
    ended = {t for m in after for t in m.ended_track_ids}
    assert {s.track_id for s in before[-1].skeletons} <= ended


def test_markers_are_well_formed(run):
    arrays = run['markers']
    assert arrays
    last_ids = {s.track_id for s in run['skeletons'][-1].skeletons}
    for array in arrays:
        keys = [(m.ns, m.id) for m in array.markers]
        assert len(keys) == len(set(keys))
        assert all(m.action != Marker.DELETEALL for m in array.markers)
        assert all(m.header.frame_id == 'world' for m in array.markers)
    final = {(m.ns, m.id) for m in arrays[-1].markers if m.action == Marker.ADD}
    assert {(JOINTS_NS, i) for i in last_ids} <= final
    assert {(LIMBS_NS, i) for i in last_ids} <= final


def test_bad_input_is_rejected_counted_and_survived(run):
    statuses = {s.name: {kv.key: kv.value for kv in s.values}
                for s in run['diagnostics'][-1].status}
    camera0 = statuses['mvbayes_tracker: camera 0']
    assert int(camera0['rejected_nan_or_inf']) == 1
    assert int(camera0['rejected_wrong_size']) == 1
    assert int(camera0['rejected_image_size_mismatch']) == 1
    assert int(camera0['rejected_zero_k']) == 1
    assert int(camera0['missing_from_frames']) >= 1
    tracking = statuses['mvbayes_tracker: tracking']
    assert int(tracking['frames']) >= NUM_FRAMES + LOOP_FRAMES - 2
    assert int(tracking['frames_incomplete']) >= 1
    assert float(tracking['latency_ms_max']) > 0
    # The frame with bad input on camera 0 was still tracked, from the other two cameras.
    bad_stamp = run['bad_at'] / FPS
    assert any(abs(stamp_of(m) - bad_stamp) < 1e-6 for m in first_pass(run)[0])
    assert 'part fields rejected' in run['output']
    assert 'camera_info rejected' in run['output']


def test_clean_shutdown_on_sigint(run):
    assert run['returncode'] == 0, run['output'][-3000:]
    assert 'Traceback' not in run['output'], run['output'][-3000:]


def start_node(*arguments):
    env = package_env()
    return subprocess.run([sys.executable, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args',
                           *arguments], env=env, capture_output=True, text=True, timeout=30)


@pytest.mark.parametrize('arguments, message', [
    (['-p', "cameras:=['0']", '-p', 'calibration_file:=/nonexistent/calibration.json'],
     'cannot load calibration_file'),
    (['-p', "cameras:=['0']", '-p', 'calibration_file:=data/shelf/calibration.json',
      '-p', 'input_mode:=images'], "input_mode 'images' needs the 2D part-field network"),
    (['-p', "cameras:=['0']", '-p', 'calibration_file:=data/shelf/calibration.json',
      '-p', 'sync_slop:=7.0'], 'invalid parameters'),
])
def test_startup_errors_exit_with_a_clear_message(arguments, message, monkeypatch):
    monkeypatch.chdir(PACKAGE_SOURCE_DIR.parent)  # data/ of the repository
    result = start_node(*arguments)
    assert result.returncode == 1, result.stdout + result.stderr
    assert message in result.stderr + result.stdout
    assert 'Traceback' not in result.stderr


class RecordingLogger:
    def __init__(self):
        self.messages = []

    def warning(self, message):
        self.messages.append(message)


def test_warnings_are_throttled_per_key():
    from mvbayes_ros.ros.tracker_node import ThrottledWarnings
    logger = RecordingLogger()
    warnings = ThrottledWarnings(logger, period=5.0)
    assert warnings.warn(('cam0', 'nan_or_inf'), 'bad 1', now=0.0)
    assert not warnings.warn(('cam0', 'nan_or_inf'), 'bad 2', now=1.0)
    assert not warnings.warn(('cam0', 'nan_or_inf'), 'bad 3', now=4.9)
    assert warnings.warn(('cam1', 'nan_or_inf'), 'other camera', now=2.0)
    assert warnings.warn(('cam0', 'nan_or_inf'), 'bad 4', now=5.0)
    assert logger.messages == ['bad 1', 'other camera', 'bad 4 (2 similar in the last 5 s)']
