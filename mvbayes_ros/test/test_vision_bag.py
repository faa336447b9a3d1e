# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""An image bag through replay -> tracker node (input_mode images) -> skeletons.

A short MCAP bag (rosbags, as `ros2 bag record` would write it) holds a synthetic 3-camera
scene with two people as sensor_msgs/Image (rgb8, the field-codec images of vision.field_codec)
and sensor_msgs/CameraInfo. The project's `replay` plays it in lock step with the tracker
node's output, so every frame is tracked whatever the machine's speed; the node must track both
people with stable IDs through the 2D network path. The node subscribes reliable: best-effort
Fast DDS drops many of these 230 KB images (fragmented samples) on a loaded machine.
"""

import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_msgs.msg import TrackedSkeleton  # noqa: E402, I100
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.vision import field_codec  # noqa: E402
from image_bag_run import track_image_bag, write_calibration, write_image_bag  # noqa: E402, I100
import numpy as np  # noqa: E402

NUM_FRAMES = 16
FPS = 25.0
IMAGE_SIZE = (320, 240)


def frame_images(rig, frames):
    """Per frame, each camera's part fields encoded as the codec network's RGB input."""
    for frame in frames:
        yield [field_codec.encode_image(field_codec.coco_raw_from_fields(
            PartFields(frame.fields.conf[c], frame.fields.paf[c], 8.0)))
            for c in range(len(rig.cameras))]


def test_image_bag_is_tracked_end_to_end(tmp_path):
    rig = make_ring_rig(3, image_size=IMAGE_SIZE, radius=3.5)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=NUM_FRAMES, fps=FPS,
                                            volume=((-1.0, 1.0), (-1.0, 1.0))), seed=2)
    frames = [scene.frame(k) for k in range(NUM_FRAMES)]
    bag = tmp_path / 'images'
    write_image_bag(rig, frame_images(rig, frames), FPS, bag)
    calibration = write_calibration(rig, tmp_path / 'calibration.json')
    model = field_codec.write_decoder(tmp_path / 'codec.onnx', IMAGE_SIZE[0])
    received, node_output = track_image_bag(
        bag, rig, calibration, [f'part_network_model_path:={model}', 'sync_max_delay:=0.5'],
        'mvbayes_test_bag_listener')
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in received]
    assert len(received) >= NUM_FRAMES - 1, (stamps, node_output[-3000:])
    late = [m for m in received if m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 > 0.3]
    ids = [sorted(s.track_id for s in m.skeletons if s.state == TrackedSkeleton.CONFIRMED)
           for m in late]
    assert ids and all(i == ids[0] for i in ids) and len(ids[0]) == 2, ids
    for message in late:
        k = int(round((message.header.stamp.sec + message.header.stamp.nanosec * 1e-9) * FPS))
        for skeleton in message.skeletons:
            joints = np.array([[p.x, p.y, p.z] for p in skeleton.joints])
            valid = np.array(skeleton.joint_valid)
            errors = [np.linalg.norm(joints[valid] - t[valid], axis=1).mean()
                      for t in frames[k].joints]
            assert min(errors) < 0.1, errors
    assert 'Traceback' not in node_output
