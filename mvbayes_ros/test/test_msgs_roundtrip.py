# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Round trip of the project's messages between two processes over DDS.

A publisher process and a receiver process (msgs_roundtrip_peer.py) exchange a
TrackedSkeletonArray and a PartFields; the receiver hands back what it got, serialized, and the
test compares it field by field with the reference messages.
"""
from pathlib import Path
import subprocess
import sys
import time

import msgs_roundtrip_peer as peer
from mvbayes_msgs.msg import PartFields, TrackedSkeleton, TrackedSkeletonArray
import pytest
from rclpy.serialization import deserialize_message

PEER = str(Path(__file__).resolve().parent / 'msgs_roundtrip_peer.py')
RECEIVE_TIMEOUT_S = 45.0


@pytest.fixture(scope='module')
def received(tmp_path_factory):
    """Run receiver and publisher processes; return the two received messages."""
    output_dir = tmp_path_factory.mktemp('roundtrip')
    receiver = subprocess.Popen([sys.executable, PEER, 'receive', str(output_dir)],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    publisher = subprocess.Popen([sys.executable, PEER, 'publish'],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + RECEIVE_TIMEOUT_S
    try:
        # Stop early when the publisher dies (e.g. an import error) instead of waiting it out.
        while receiver.poll() is None and publisher.poll() is None \
                and time.monotonic() < deadline:
            time.sleep(0.1)
    finally:
        if receiver.poll() is None:
            receiver.kill()
        publisher.kill()
        receiver_output, _ = receiver.communicate()
        publisher_output, _ = publisher.communicate()
    assert receiver.returncode == 0, (
        f'receiver did not get both messages (rc {receiver.returncode}, publisher rc '
        f'{publisher.returncode})\n'
        f'receiver:\n{receiver_output[-2000:]}\npublisher:\n{publisher_output[-2000:]}')
    return (
        deserialize_message((output_dir / 'skeletons.cdr').read_bytes(), TrackedSkeletonArray),
        deserialize_message((output_dir / 'part_fields.cdr').read_bytes(), PartFields),
    )


def test_tracked_skeleton_array_roundtrip(received):
    """Every field of the skeleton array arrives unchanged."""
    message, expected = received[0], peer.reference_skeleton_array()
    assert message.header == expected.header
    assert list(message.joint_names) == peer.JOINT_NAMES
    assert len(message.skeletons) == 2
    for got, want in zip(message.skeletons, expected.skeletons):
        assert (got.track_id, got.state, got.age, got.frames_unobserved) == (
            want.track_id, want.state, want.age, want.frames_unobserved)
        assert got.score == want.score
        assert [(p.x, p.y, p.z) for p in got.joints] == [(p.x, p.y, p.z) for p in want.joints]
        assert list(got.position_std) == list(want.position_std)
        assert list(got.joint_confidence) == list(want.joint_confidence)
        assert list(got.joint_valid) == list(want.joint_valid)
    assert message.skeletons[1].state == message.skeletons[1].LOST == 2
    assert message == expected


def test_part_fields_roundtrip(received):
    """Every field of the part fields arrives unchanged, payload bytes included."""
    message, expected = received[1], peer.reference_part_fields()
    assert message.header == expected.header
    assert (message.image_width, message.image_height, message.stride) == (72, 44, 8.0)
    assert (message.height, message.width) == (6, 9)
    assert list(message.limb_names) == ['neck-nose', 'left_hip-left_knee']
    assert message.encoding == PartFields.ENCODING_UINT8 == 1
    assert bytes(message.confidence) == bytes(expected.confidence)
    assert bytes(message.pafs) == bytes(expected.pafs)
    assert len(message.confidence) == len(peer.JOINT_NAMES) * 6 * 9
    assert message == expected


def test_message_constants():
    """The documented constants have their documented values."""
    assert (TrackedSkeleton.TENTATIVE, TrackedSkeleton.CONFIRMED, TrackedSkeleton.LOST) == (
        0, 1, 2)
    assert (PartFields.ENCODING_FLOAT32, PartFields.ENCODING_UINT8) == (0, 1)
