# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""One side of the message round trip of test_msgs_roundtrip, run in its own process.

`publish`: publishes the reference TrackedSkeletonArray and PartFields repeatedly until killed
or until its deadline. `receive OUTPUT_DIR`: waits for one message on each topic and writes
each one's serialized bytes to OUTPUT_DIR, then exits 0 (or 1 at its deadline).
"""
import sys
import time

from geometry_msgs.msg import Point
from mvbayes_msgs.msg import PartFields, TrackedSkeleton, TrackedSkeletonArray
import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

SKELETON_TOPIC = 'roundtrip/skeletons'
FIELDS_TOPIC = 'roundtrip/part_fields'
DEADLINE_S = 60.0
JOINT_NAMES = ['left_hip', 'left_knee', 'left_ankle', 'neck', 'nose']
QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)


def reference_skeleton_array():
    """Build the reference skeleton array: two tracks, every field set to a non-default value."""
    rng = np.random.default_rng(7)
    message = TrackedSkeletonArray()
    message.header.frame_id = 'world'
    message.header.stamp.sec = 1234
    message.header.stamp.nanosec = 567890
    message.joint_names = list(JOINT_NAMES)
    for track_id, state in ((3, TrackedSkeleton.CONFIRMED), (11, TrackedSkeleton.LOST)):
        skeleton = TrackedSkeleton()
        skeleton.track_id = track_id
        skeleton.state = state
        skeleton.age = 40 + track_id
        skeleton.frames_unobserved = 2 if state == TrackedSkeleton.LOST else 0
        skeleton.score = float(np.float32(-1.25 * track_id))
        joints = rng.uniform(-3.0, 3.0, (len(JOINT_NAMES), 3))
        skeleton.joints = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in joints]
        # float32 fields: values that float32 represents exactly, so equality is exact.
        skeleton.position_std = rng.uniform(0, 0.2, len(JOINT_NAMES)).astype(np.float32).tolist()
        skeleton.joint_confidence = rng.uniform(0, 1, len(JOINT_NAMES)).astype(
            np.float32).tolist()
        skeleton.joint_valid = [bool(v) for v in rng.integers(0, 2, len(JOINT_NAMES))]
        message.skeletons.append(skeleton)
    return message


def reference_part_fields():
    """Build reference part fields: 5 joints, 2 limbs on a 6 x 9 grid, uint8-encoded."""
    rng = np.random.default_rng(11)
    height, width = 6, 9
    message = PartFields()
    message.header.frame_id = 'camera_2_optical_frame'
    message.header.stamp.sec = 1234
    message.header.stamp.nanosec = 567890
    message.image_width, message.image_height = 72, 44
    message.stride = 8.0
    message.height, message.width = height, width
    message.joint_names = list(JOINT_NAMES)
    message.limb_names = ['neck-nose', 'left_hip-left_knee']
    message.encoding = PartFields.ENCODING_UINT8
    message.confidence = rng.integers(0, 256, len(JOINT_NAMES) * height * width,
                                      dtype=np.uint8).tobytes()
    message.pafs = rng.integers(0, 256, 2 * 2 * height * width, dtype=np.uint8).tobytes()
    return message


def publish():
    """Publish both reference messages at 20 Hz until the deadline."""
    node = rclpy.create_node('roundtrip_publisher')
    skeleton_publisher = node.create_publisher(TrackedSkeletonArray, SKELETON_TOPIC, QOS)
    fields_publisher = node.create_publisher(PartFields, FIELDS_TOPIC, QOS)
    skeletons, fields = reference_skeleton_array(), reference_part_fields()
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        skeleton_publisher.publish(skeletons)
        fields_publisher.publish(fields)
        time.sleep(0.05)
    return 0


def receive(output_dir):
    """Write the first message of each topic, serialized, into output_dir."""
    node = rclpy.create_node('roundtrip_receiver')
    received = {}

    def keep(name):
        return lambda message: received.setdefault(name, serialize_message(message))

    node.create_subscription(TrackedSkeletonArray, SKELETON_TOPIC, keep('skeletons'), QOS)
    node.create_subscription(PartFields, FIELDS_TOPIC, keep('part_fields'), QOS)
    deadline = time.monotonic() + DEADLINE_S
    while len(received) < 2 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    for name, data in received.items():
        with open(f'{output_dir}/{name}.cdr', 'wb') as stream:
            stream.write(data)
    return 0 if len(received) == 2 else 1


def main(argv):
    """Run the side named by argv[1]."""
    rclpy.init()
    try:
        if argv[1] == 'publish':
            return publish()
        return receive(argv[2])
    except KeyboardInterrupt:
        return 0
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main(sys.argv))
