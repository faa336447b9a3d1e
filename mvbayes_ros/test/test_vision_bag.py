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
from mvbayes_ros.data.bags import camera_namespace, make_typestore, MessageFactory  # noqa
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.vision import field_codec  # noqa: E402
from image_bag_run import track_image_bag, write_calibration  # noqa: E402, I100
import numpy as np  # noqa: E402

NUM_FRAMES = 16
FPS = 25.0
IMAGE_SIZE = (320, 240)


def write_image_bag(rig, frames, path):
    """MCAP bag with /<ns>/image_raw (rgb8) and /<ns>/camera_info per frame and camera."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = make_typestore()
    factory = MessageFactory(store)
    image_type = store.types['sensor_msgs/msg/Image']
    names = [camera_namespace(c.name) for c in rig.cameras]
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        images = [writer.add_connection(f'/{n}/image_raw', 'sensor_msgs/msg/Image',
                                        typestore=store) for n in names]
        infos = [writer.add_connection(f'/{n}/camera_info', 'sensor_msgs/msg/CameraInfo',
                                       typestore=store) for n in names]
        for k, frame in enumerate(frames):
            stamp = int(round(k * 1e9 / FPS))
            for c, camera in enumerate(rig.cameras):
                fields = PartFields(frame.fields.conf[c], frame.fields.paf[c], 8.0)
                pixels = field_codec.encode_image(field_codec.coco_raw_from_fields(fields))
                header = factory.header(stamp, f'{names[c]}_optical_frame')
                msg = image_type(header=header, height=pixels.shape[0], width=pixels.shape[1],
                                 encoding='rgb8', is_bigendian=0, step=3 * pixels.shape[1],
                                 data=pixels.reshape(-1))
                writer.write(infos[c], stamp, store.serialize_cdr(
                    factory.camera_info(camera, stamp, header.frame_id),
                    'sensor_msgs/msg/CameraInfo'))
                writer.write(images[c], stamp, store.serialize_cdr(msg, 'sensor_msgs/msg/Image'))


def test_image_bag_is_tracked_end_to_end(tmp_path):
    rig = make_ring_rig(3, image_size=IMAGE_SIZE, radius=3.5)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=NUM_FRAMES, fps=FPS,
                                            volume=((-1.0, 1.0), (-1.0, 1.0))), seed=2)
    frames = [scene.frame(k) for k in range(NUM_FRAMES)]
    bag = tmp_path / 'images'
    write_image_bag(rig, frames, bag)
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
