# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The calibration's camera poses (and optionally the world frame's pose) on /tf_static.

Frames (docs/frames.md): the calibration's world frame is ``world_frame``; each camera gets an
optical frame (REP 103: z forward, x right, y down, the pinhole convention of the calibration's
x_cam = R x_world + t), so a camera's transform in TF is rotation R^T and translation -R^T t.
With ``world_parent_frame`` set, the world frame is itself placed in that frame (e.g. ``map``)
at ``world_pose``, so skeletons can be looked up in a robot's frames.

One latched message (tf2_msgs/TFMessage, transient-local, depth 1) as tf2_ros'
StaticTransformBroadcaster sends it, without needing tf2_ros. tf2_msgs is not on PyPI: where it
is missing, the node says so once and runs without TF.
"""
from typing import Dict, List, Optional, Sequence

from geometry_msgs.msg import TransformStamped
import numpy as np
from rcl_interfaces.msg import ParameterType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from scipy.spatial.transform import Rotation

from .node_common import ParameterSpec

TF_STATIC_TOPIC = '/tf_static'
OPTICAL_SUFFIX = '_optical_frame'

P = ParameterType
TF_PARAMETERS = (
    ParameterSpec('publish_tf', P.PARAMETER_BOOL, True,
                  "Publish every camera's pose in world_frame on /tf_static (transient "
                  'local), from the calibration file.'),
    ParameterSpec('camera_frames', P.PARAMETER_STRING_ARRAY, None,
                  'TF frame per camera (same length as cameras); unset: '
                  '<camera namespace>_optical_frame, e.g. cam0_optical_frame. Optical '
                  'frames: z forward, x right, y down.'),
    ParameterSpec('world_parent_frame', P.PARAMETER_STRING, '',
                  'If set (e.g. map or base_link), also publish world_frame in this frame at '
                  'world_pose.'),
    ParameterSpec('world_pose', P.PARAMETER_DOUBLE_ARRAY, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                  'Pose of world_frame in world_parent_frame: [x, y, z, qx, qy, qz, qw] '
                  '(metres, unit quaternion) or [x, y, z, roll, pitch, yaw] (radians).'),
)


def camera_frame_names(values: Dict, namespaces: Sequence[str]) -> List[str]:
    """TF frame per camera: camera_frames, or each namespace made a frame id."""
    given = values.get('camera_frames')
    if given:
        return [str(f) for f in given]
    return [namespace.strip('/').replace('/', '_') + OPTICAL_SUFFIX for namespace in namespaces]


def pose_rotation(pose: Sequence[float]) -> Rotation:
    """Rotation of a 7-value (quaternion) or 6-value (roll, pitch, yaw) pose."""
    if len(pose) == 7:
        return Rotation.from_quat(pose[3:])
    return Rotation.from_euler('xyz', pose[3:])


def validate_tf_values(values: Dict, namespaces: Sequence[str]):
    """Raise ValueError for inconsistent TF parameters."""
    frames = camera_frame_names(values, namespaces)
    if len(frames) != len(namespaces):
        raise ValueError(f'parameter camera_frames has {len(frames)} entries for '
                         f'{len(namespaces)} cameras')
    if len(set(frames)) != len(frames) or values['world_frame'] in frames:
        raise ValueError(f'camera frames must be distinct and differ from world_frame, got '
                         f'{frames}')
    pose = list(values.get('world_pose') or [])
    if len(pose) not in (6, 7) or not np.all(np.isfinite(pose)):
        raise ValueError('parameter world_pose must be 7 numbers [x, y, z, qx, qy, qz, qw] or '
                         f'6 [x, y, z, roll, pitch, yaw], got {pose}')
    if len(pose) == 7 and abs(np.linalg.norm(pose[3:]) - 1.0) > 1e-3:
        raise ValueError(f'parameter world_pose: quaternion {pose[3:]} is not of unit length')
    if values.get('world_parent_frame') == values['world_frame']:
        raise ValueError('parameter world_parent_frame must differ from world_frame')


def _transform(parent: str, child: str, rotation: Rotation, translation, stamp):
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = (
        float(v) for v in translation)
    q = rotation.as_quat()  # x, y, z, w
    (msg.transform.rotation.x, msg.transform.rotation.y, msg.transform.rotation.z,
     msg.transform.rotation.w) = (float(v) for v in q)
    return msg


def static_transforms(rig, world_frame: str, camera_frames: Sequence[str], stamp,
                      world_parent_frame: str = '', world_pose=None) -> List[TransformStamped]:
    """Camera optical frames in world_frame (and world_frame in world_parent_frame if given)."""
    rotations = Rotation.from_matrix(np.transpose(rig.R, (0, 2, 1)))   # camera -> world
    centres = -np.einsum('nji,nj->ni', rig.R, rig.t)                    # -R^T t
    transforms = [_transform(world_frame, frame, rotations[i], centres[i], stamp)
                  for i, frame in enumerate(camera_frames)]
    if world_parent_frame:
        pose = list(world_pose)
        transforms.insert(0, _transform(world_parent_frame, world_frame, pose_rotation(pose),
                                        pose[:3], stamp))
    return transforms


def tf_static_qos() -> QoSProfile:
    """Return the QoS of /tf_static as tf2_ros uses it: reliable, transient local, depth 1."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def publish_static_transforms(node, transforms) -> Optional[object]:
    """Publish the transforms once, latched; return the publisher, or None without tf2_msgs."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        node.get_logger().warning(
            'tf2_msgs is not installed: camera poses are not published on /tf_static '
            '(install ros-jazzy-tf2-msgs, or set publish_tf:=false to silence this)')
        return None
    publisher = node.create_publisher(TFMessage, TF_STATIC_TOPIC, tf_static_qos())
    publisher.publish(TFMessage(transforms=list(transforms)))
    return publisher
