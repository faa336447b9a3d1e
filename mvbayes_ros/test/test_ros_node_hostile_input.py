# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node with hostile part fields on one camera, in process (no DDS traffic)."""
import json

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402, I100
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene  # noqa
from mvbayes_ros.ros.conversions import part_fields_to_msg  # noqa: E402
import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

IMAGE_SIZE = (320, 240)
FRAMES = 8
HOSTILE_FROM = 4


def test_node_ignores_and_counts_a_saturated_camera_and_bad_geometry(tmp_path):
    from mvbayes_ros.ros.tracker_node import TrackerNode
    rig = make_ring_rig(3, image_size=IMAGE_SIZE)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=FRAMES), seed=1)
    calibration = tmp_path / 'calibration.json'
    calibration.write_text(json.dumps({c.name: {
        'K': c.K.ravel().tolist(), 'RT': np.hstack([c.R, c.t[:, None]]).ravel().tolist(),
        'imgSize': [c.width, c.height]} for c in rig.cameras}))
    names = [c.name for c in rig.cameras]
    context = rclpy.Context()
    rclpy.init(context=context)
    overrides = [Parameter('cameras', value=names),
                 Parameter('calibration_file', value=str(calibration)),
                 Parameter('motion_model', value='constant_velocity'),
                 Parameter('pose_generator', value='gaussian'),
                 Parameter('tracker.num_samples', value=50),
                 Parameter('tracker.refine_samples', value=10),
                 Parameter('publish_markers', value=False)]
    node = TrackerNode(context=context, parameter_overrides=overrides)
    log = []

    class Recorder:
        def warning(self, message):
            log.append(message)

        def info(self, message):
            pass

    node.get_logger = Recorder
    node.warnings.logger = Recorder()
    published = []
    node.skeleton_pub.publish = published.append
    try:
        for k in range(FRAMES):
            frame = scene.frame(k).fields
            for c, name in enumerate(names):
                header = Header()
                header.stamp.sec, header.stamp.nanosec = 10 + k // 25, (k % 25) * 40_000_000
                fields = PartFields(frame.conf[c], frame.paf[c], 8.0)
                msg = part_fields_to_msg(fields, IMAGE_SIZE, header,
                                         encoding=PartFieldsMsg.ENCODING_UINT8)
                if c == 0 and k >= HOSTILE_FROM:
                    msg.confidence = bytes([255]) * len(msg.confidence)   # stuck encoder
                    msg.pafs = bytes([255]) * len(msg.pafs)
                if c == 1 and k == HOSTILE_FROM:
                    bad = part_fields_to_msg(fields, IMAGE_SIZE, header)
                    bad.image_width = bad.image_height = 0          # no stated size
                    bad.height, bad.width = bad.width, bad.height   # transposed
                    node._on_part_fields(name, bad)
                node._on_part_fields(name, msg)
        node._on_poll_timer()
        rejected = node.diagnostics.rejected
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert rejected[names[0]]['flat_fields'] == FRAMES - HOSTILE_FROM, rejected
    assert rejected[names[1]]['wrong_size'] == 1, rejected
    assert any('part fields ignored' in m and 'flat confidence maps' in m for m in log), log
    assert any('looks transposed' in m for m in log), log
    # Every frame is still tracked, both people from the two good cameras.
    assert len(published) >= FRAMES - 1
    assert len(published[-1].skeletons) == 2
