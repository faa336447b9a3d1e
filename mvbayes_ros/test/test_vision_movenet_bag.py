# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Photos of people in an image bag -> replay -> tracker node (MoveNet front end) -> skeletons.

The bag (MCAP, rosbags) holds a photo-billboard scene (data.billboard_scene): two people (the
upper-body photo of test_vision_photo.py on upright planes, moving sideways at 0.25 m/s) seen
by three calibrated 640 x 480 cameras, as sensor_msgs/Image (rgb8) and CameraInfo. The
tracker node runs ``input_mode: images`` with ``part_network: movenet``: MoveNet MultiPose
finds the people, the COCO-17 keypoints become part fields, and the tracker must follow both
with stable IDs and put their head, neck and shoulders within 10 cm of the photo's
hand-checked joints in 3D. With four joints a person scores far less (Eq. 7) than a whole
body, so the track start and kill thresholds are lowered. `replay` plays the bag in lock step
with the node's output. Skips when the MoveNet model is not installed.
"""

import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_msgs.msg import TrackedSkeleton  # noqa: E402, I100
from mvbayes_ros.core.skeleton import JOINT_INDEX  # noqa: E402
from mvbayes_ros.data.billboard_scene import make_billboard_scene  # noqa: E402
from mvbayes_ros.vision import movenet_store  # noqa: E402
from mvbayes_ros.vision.model_store import ModelUnavailable  # noqa: E402
from image_bag_run import track_image_bag, write_calibration, write_image_bag  # noqa: E402, I100
import numpy as np  # noqa: E402

NUM_FRAMES = 16
CHECKED = ('nose', 'neck', 'left_shoulder', 'right_shoulder')


def test_movenet_front_end_tracks_an_image_bag_end_to_end(tmp_path):
    try:
        model = movenet_store.ensure_movenet_model(download=False)
    except ModelUnavailable as err:
        pytest.skip(f'MoveNet model not installed: {err}')
    scene = make_billboard_scene(num_cameras=3, num_people=2, num_frames=NUM_FRAMES)
    bag = tmp_path / 'images'
    write_image_bag(scene.rig, (scene.images(k) for k in range(scene.num_frames)), scene.fps,
                    bag)
    calibration = write_calibration(scene.rig, tmp_path / 'calibration.json')
    received, node_output = track_image_bag(
        bag, scene.rig, calibration,
        ['part_network:=movenet', f'part_network_model_path:={model}',
         'sync_max_delay:=0.5', 'sync_camera_timeout:=5.0',
         # Four joints per person (upper-body photo): a track starts and lives on them.
         'tracker.min_joints:=4', 'tracker.trigger_threshold:=0.2',
         'tracker.kill_threshold:=0.1'],
        'mvbayes_test_movenet_bag_listener', replay_timeout=60.0)
    assert len(received) >= NUM_FRAMES - 1, node_output[-3000:]
    late = [m for m in received if m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 > 0.3]
    ids = [sorted(s.track_id for s in m.skeletons if s.state == TrackedSkeleton.CONFIRMED)
           for m in late]
    assert ids and all(i == ids[0] for i in ids) and len(ids[0]) == 2, (ids, node_output[-3000:])
    errors = []
    for message in late:
        k = int(round((message.header.stamp.sec + message.header.stamp.nanosec * 1e-9)
                      * scene.fps))
        truth = scene.joints(k)
        for skeleton in message.skeletons:
            if skeleton.state != TrackedSkeleton.CONFIRMED:
                continue
            joints = np.array([[p.x, p.y, p.z] for p in skeleton.joints])
            picked = joints[[JOINT_INDEX[n] for n in CHECKED]]
            per_person = [np.linalg.norm(picked - np.stack([truth[n][p] for n in CHECKED]),
                                         axis=1).mean() for p in range(2)]
            errors.append(min(per_person))
    assert errors and max(errors) < 0.1, errors
    assert 'Traceback' not in node_output
