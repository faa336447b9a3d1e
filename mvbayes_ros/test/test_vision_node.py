# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node in image mode, end to end over DDS, in its own process.

The node runs with ``input_mode: images`` and the field-codec network (vision.field_codec):
this process plays a synthetic 3-camera scene with two people as sensor_msgs/Image messages
(rgb8, bgr8 and bgra8, one encoding per camera) that carry the scene's part fields, plus
camera_info. The node decodes the images, runs the network on all cameras of a frame in one
onnxruntime call, maps the COCO-18 output onto the 14-joint model and tracks. Bad images on one
frame (unsupported encoding, wrong size, empty) are rejected with counts and warnings, and the
node keeps tracking.
"""
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from mvbayes_msgs.msg import TrackedSkeleton, TrackedSkeletonArray  # noqa: E402
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.ros.conversions import camera_namespace  # noqa: E402
from mvbayes_ros.vision import field_codec  # noqa: E402
from mvbayes_ros.vision.images import encode_raw  # noqa: E402
from node_process import (kill_if_running, package_env, PACKAGE_SOURCE_DIR,  # noqa: E402, I100
                          quick_tracker_command, spin_for, stamp_of, stop_node,
                          wait_for_node, wait_for_results)
import rclpy  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

NUM_FRAMES = 30
FPS = 25.0
IMAGE_SIZE = (480, 360)
ENCODINGS = ('rgb8', 'bgr8', 'bgra8')
DISCOVERY_TIMEOUT_S = 25.0
RESULT_TIMEOUT_S = 20.0


def write_calibration(rig, path):
    import json
    data = {}
    for camera in rig.cameras:
        rt = np.hstack([camera.R, camera.t[:, None]])
        data[camera.name] = {'K': camera.K.ravel().tolist(), 'RT': rt.ravel().tolist(),
                             'imgSize': [camera.width, camera.height]}
    path.write_text(json.dumps(data))


def image_msg(image_rgb, encoding, stamp):
    width, height, step, data = encode_raw(image_rgb, encoding, channel_order='rgb')
    msg = Image(width=width, height=height, step=step, encoding=encoding, data=data)
    msg.header.stamp = stamp
    return msg


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('image_node')
    rig = make_ring_rig(3, image_size=IMAGE_SIZE)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=NUM_FRAMES, fps=FPS),
                           seed=1)
    frames = [scene.frame(k) for k in range(NUM_FRAMES)]
    images = [[field_codec.encode_image(field_codec.coco_raw_from_fields(PartFields(
        f.fields.conf[c], f.fields.paf[c], 8.0))) for c in range(3)] for f in frames]
    calibration = tmp / 'calibration.json'
    write_calibration(rig, calibration)
    model = field_codec.write_decoder(tmp / 'codec.onnx', IMAGE_SIZE[0])
    namespaces = [camera_namespace(c.name) for c in rig.cameras]
    env = package_env()
    command = quick_tracker_command(
        [c.name for c in rig.cameras], calibration, sync_max_delay=0.5,
        sync_camera_timeout=5.0, diagnostics_period=0.5,
        extra=['-p', 'input_mode:=images', '-p', f'part_network_model_path:={model}'])
    node_process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    player = Node('mvbayes_test_image_player', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player)
    results = {'skeletons': [], 'diagnostics': []}
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    player.create_subscription(TrackedSkeletonArray, '/skeletons',
                               results['skeletons'].append, qos)
    player.create_subscription(DiagnosticArray, '/diagnostics', results['diagnostics'].append,
                               10)
    image_pubs = [player.create_publisher(Image, f'/{n}/image_raw', qos) for n in namespaces]
    info_pubs = [player.create_publisher(CameraInfo, f'/{n}/camera_info', qos)
                 for n in namespaces]
    output = ''
    bad_at = NUM_FRAMES // 2
    try:
        wait_for_node(player, executor, node_process, image_pubs + info_pubs,
                      DISCOVERY_TIMEOUT_S)
        for k in range(NUM_FRAMES):
            stamp = Header().stamp
            stamp.sec, stamp.nanosec = divmod(int(round(k * 1e9 / FPS)), 1_000_000_000)
            for c, camera in enumerate(rig.cameras):
                info = CameraInfo(width=camera.width, height=camera.height)
                info.header.stamp = stamp
                info.k = camera.K.ravel().tolist()
                info_pubs[c].publish(info)
                if k == bad_at and c == 0:
                    bayer = image_msg(images[k][c], 'rgb8', stamp)
                    bayer.encoding = 'bayer_rggb8'
                    image_pubs[c].publish(bayer)
                    small = image_msg(np.ascontiguousarray(images[k][c][:200, :320]), 'rgb8',
                                      stamp)
                    image_pubs[c].publish(small)
                    empty = Image(encoding='rgb8')
                    empty.header.stamp = stamp
                    image_pubs[c].publish(empty)
                    continue
                image_pubs[c].publish(image_msg(images[k][c], ENCODINGS[c], stamp))
            spin_for(executor, 0.12)
        wait_for_results(executor, lambda: len(results['skeletons']) >= NUM_FRAMES
                         and len(results['diagnostics']) >= 2, RESULT_TIMEOUT_S)
        assert node_process.poll() is None, 'node died during the run'
        output = stop_node(node_process)
    finally:
        output = kill_if_running(node_process, output)
        executor.shutdown()
        player.destroy_node()
        rclpy.shutdown(context=context)
    results.update(frames=frames, returncode=node_process.returncode, output=output,
                   bad_at=bad_at)
    return results


def test_image_mode_tracks_both_people(run):
    skeletons = run['skeletons']
    assert len(skeletons) >= NUM_FRAMES - 2, run['output'][-3000:]
    late = [m for m in skeletons if stamp_of(m) > 0.5]
    assert late
    ids = [sorted(s.track_id for s in m.skeletons if s.state == TrackedSkeleton.CONFIRMED)
           for m in late]
    assert all(i == ids[0] for i in ids) and len(ids[0]) == 2, ids
    for message in late:
        truth = run['frames'][int(round(stamp_of(message) * FPS))].joints
        for skeleton in message.skeletons:
            if skeleton.state != TrackedSkeleton.CONFIRMED:
                continue
            joints = np.array([[p.x, p.y, p.z] for p in skeleton.joints])
            valid = np.array(skeleton.joint_valid)
            assert valid.sum() >= 10
            errors = [np.linalg.norm(joints[valid] - t[valid], axis=1).mean() for t in truth]
            assert min(errors) < 0.1, errors


def test_bad_images_are_rejected_counted_and_survived(run):
    statuses = {s.name: {kv.key: kv.value for kv in s.values}
                for s in run['diagnostics'][-1].status}
    camera0 = statuses['mvbayes_tracker: camera 0']
    assert int(camera0['rejected_bad_encoding']) == 1
    assert int(camera0['rejected_image_size_mismatch']) == 1
    assert int(camera0['rejected_empty_image']) == 1
    assert 'image rejected: unsupported image encoding' in run['output']
    assert 'image is 320x200, but the calibration is 480x360' in run['output']
    # The frame with only bad images on camera 0 was tracked from the other two.
    bad_stamp = run['bad_at'] / FPS
    assert any(abs(stamp_of(m) - bad_stamp) < 1e-6 for m in run['skeletons'])
    assert int(statuses['mvbayes_tracker: tracking']['frames_incomplete']) >= 1


def test_clean_shutdown(run):
    assert run['returncode'] == 0, run['output'][-3000:]
    assert 'Traceback' not in run['output'], run['output'][-3000:]


def test_images_mode_without_a_model_path_says_what_to_set(monkeypatch):
    monkeypatch.chdir(PACKAGE_SOURCE_DIR.parent)
    env = package_env()
    for extra, message in ((['-p', 'part_network_model_path:=/nonexistent/net.onnx'],
                            'does not exist'), ([], 'set part_network_model_path')):
        result = subprocess.run(
            [sys.executable, '-m', 'mvbayes_ros.ros.tracker_node', '--ros-args',
             '-p', "cameras:=['0']", '-p', 'calibration_file:=data/shelf/calibration.json',
             '-p', 'input_mode:=images', *extra],
            env=env, capture_output=True, text=True, timeout=30)
        assert result.returncode == 1
        assert message in result.stdout + result.stderr
        assert 'Traceback' not in result.stderr
