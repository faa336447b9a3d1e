# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the dataset -> rosbag2 conversion (rosbags only, no ROS needed)."""
import io
from pathlib import Path
import sys

from mvbayes_ros.data import bags
from mvbayes_ros.data.body25 import to_part_fields
from mvbayes_ros.tools import convert_dataset
import numpy as np
import pytest

SHELF = Path(__file__).resolve().parents[2] / 'data' / 'shelf'


@pytest.fixture(scope='module')
def shelf_source():
    """Return the bundled Shelf data as a conversion source."""
    return bags.ShelfSource(SHELF)


def _read(path):
    from rosbags.rosbag2 import Reader
    store = bags.make_typestore()
    out = {}
    with Reader(path) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (stamp, store.deserialize_cdr(raw, conn.msgtype)))
    return out


def _decode(msg):
    count = len(msg.joint_names) * msg.height * msg.width
    if msg.encoding == bags.ENCODING_UINT8:
        conf = msg.confidence.astype(np.float32) / 255.0
        paf = (msg.pafs.astype(np.float32) - 128.0) / 127.0
    else:
        conf = np.frombuffer(msg.confidence.tobytes(), '<f4')
        paf = np.frombuffer(msg.pafs.tobytes(), '<f4')
    assert conf.size == count
    return (conf.reshape(-1, msg.height, msg.width),
            paf.reshape(len(msg.limb_names), 2, msg.height, msg.width))


def test_stamp_frame_mapping():
    assert bags.frame_stamp_ns(300, 25.0) == 12_000_000_000
    assert bags.stamp_to_frame(12.04, 25.0) == 301
    assert all(bags.stamp_to_frame(bags.frame_stamp_ns(f, 25.0) / 1e9, 25.0) == f
               for f in range(0, 5000, 7))
    assert bags.camera_namespace('0') == 'cam0' and bags.camera_namespace('left cam') == 'left_cam'


@pytest.mark.parametrize('encoding', ['uint8', 'float32'])
def test_shelf_frames_round_trip(tmp_path, shelf_source, encoding):
    out = tmp_path / 'bag'
    stats = bags.write_bag(shelf_source, out, encoding=encoding, start=2, count=3)
    assert stats.frames == 3 and stats.messages == 3 * 11
    topics = _read(out)
    assert sorted(topics) == sorted([f'/cam{c}/{t}' for c in range(5)
                                     for t in ('camera_info', 'part_fields')]
                                    + ['/dataset/frame'])
    frames = [int(msg.frame_id) for _, msg in topics['/dataset/frame']]
    assert frames == [302, 303, 304]
    stamps = [stamp for stamp, _ in topics['/cam3/part_fields']]
    assert stamps == [bags.frame_stamp_ns(f, 25.0) for f in frames]
    stamp, info = topics['/cam1/camera_info'][0]
    camera = shelf_source.rig.cameras[1]
    assert info.header.frame_id == 'cam1_optical_frame'
    assert (info.width, info.height) == (1032, 776)
    np.testing.assert_allclose(info.k.reshape(3, 3), camera.K)
    np.testing.assert_allclose(info.p.reshape(3, 4)[:, :3], camera.K)
    assert info.header.stamp.sec == 12 and info.header.stamp.nanosec == 80_000_000
    _, msg = topics['/cam1/part_fields'][1]
    assert msg.header.frame_id == 'cam1_optical_frame' and msg.stride == 8.0
    assert (msg.height, msg.width, msg.image_width) == (97, 129, 1032)
    conf, paf = _decode(msg)
    expected = to_part_fields(shelf_source.dataset.frame_detections(3)[1], (1032, 776))
    tol = 0.5 / 127 + 1e-6 if encoding == 'uint8' else 1e-7
    np.testing.assert_allclose(conf, expected.conf, atol=tol)
    np.testing.assert_allclose(paf, expected.paf, atol=tol)
    meta = bags.read_bag_metadata(out)
    assert meta['mvbayes.first_frame'] == '302' and meta['mvbayes.frame_rate'] == '25.0'


def test_errors(tmp_path, shelf_source):
    out = tmp_path / 'bag'
    bags.write_bag(shelf_source, out, count=1)
    with pytest.raises(ValueError, match='exists'):
        bags.write_bag(shelf_source, out, count=1)
    with pytest.raises(ValueError, match='encoding'):
        bags.write_bag(shelf_source, tmp_path / 'other', encoding='png')
    with pytest.raises(ValueError, match='no frames'):
        bags.write_bag(shelf_source, tmp_path / 'other', start=400)


def test_convert_dataset_command(tmp_path, capsys):
    out = tmp_path / 'shelf_bag'
    assert convert_dataset.main(['--dataset', 'shelf', '--frames', '300:302',
                                 '--output', str(out)]) == 0
    assert 'wrote' in capsys.readouterr().out
    assert [int(m.frame_id) for _, m in _read(out)['/dataset/frame']] == [300, 301]
    assert convert_dataset.main(['--dataset', 'shelf', '--frames', '299:302',
                                 '--output', str(tmp_path / 'x')]) == 2
    assert 'frame 299 not in the dataset' in capsys.readouterr().err


def test_node_decodes_the_converted_messages(tmp_path, shelf_source):
    """The tracker node's decoder reads the converter's bytes back to the rendered fields."""
    pytest.importorskip('mvbayes_msgs.msg', reason='needs the colcon-built mvbayes_msgs')
    from mvbayes_msgs.msg import PartFields as PartFieldsMsg
    from mvbayes_ros.ros.conversions import check_camera_info, part_fields_from_msg
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader
    from sensor_msgs.msg import CameraInfo
    out = tmp_path / 'bag'
    bags.write_bag(shelf_source, out, count=1)
    with Reader(out) as reader:
        raw = {conn.topic: bytes(data) for conn, _, data in reader.messages()}
    fields = part_fields_from_msg(deserialize_message(raw['/cam2/part_fields'], PartFieldsMsg))
    expected = to_part_fields(shelf_source.dataset.frame_detections(0)[2], (1032, 776))
    np.testing.assert_allclose(fields.conf, expected.conf, atol=0.5 / 255 + 1e-6)
    np.testing.assert_allclose(fields.paf, expected.paf, atol=0.5 / 127 + 1e-6)
    info = deserialize_message(raw['/cam2/camera_info'], CameraInfo)
    assert check_camera_info(info, shelf_source.rig.cameras[2]) is None


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_convert_dataset_shows_progress_on_a_terminal(tmp_path, monkeypatch):
    terminal = _Terminal()
    monkeypatch.setattr(sys, 'stderr', terminal)
    assert convert_dataset.main(['--dataset', 'campus_synthetic', '--num-frames', '3',
                                 '--output', str(tmp_path / 'bag')]) == 0
    assert '3/3' in terminal.getvalue() and 'frame' in terminal.getvalue()
    quiet = _Terminal()
    monkeypatch.setattr(sys, 'stderr', quiet)
    assert convert_dataset.main(['--dataset', 'campus_synthetic', '--num-frames', '3',
                                 '--output', str(tmp_path / 'bag2'), '--no-progress']) == 0
    assert quiet.getvalue() == ''
