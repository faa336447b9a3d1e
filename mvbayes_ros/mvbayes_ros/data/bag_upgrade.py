# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Replay bags recorded with an older definition of a message type (e.g. TrackedSkeleton v1).

A rosbag2 bag stores each topic's message definition (MCAP schemas; the message_definitions
table of sqlite3 bags since metadata version 8). When it differs from the definition this
workspace builds, publishing the recorded CDR bytes as they are would make every subscriber
misread them. `upgrader_for` then returns a converter: it deserialises with the recorded
definition (rosbags), copies every field that still exists, fills the new ones, and
serialises with the current definition. The fields that version 2 of the skeleton messages
added are derived where the old message holds what they need (root position and heading from
the joints, the normalised confidence from the score with the tracker's default thresholds,
the limb list) and NaN / empty where it does not (velocity, covariance, ended_track_ids).

Bags without stored definitions (sqlite3 bags before metadata version 8) cannot be checked:
they are played as they are.
"""
import math
from typing import Callable, Optional

import numpy as np

from ..core.body_summary import headings, root_positions, track_confidences
from ..core.skeleton import JOINT_NAMES, LIMB_NAMES

SKELETON = 'mvbayes_msgs/msg/TrackedSkeleton'
SKELETON_ARRAY = 'mvbayes_msgs/msg/TrackedSkeletonArray'
# The tracker's default thresholds (core.tracker.TrackerConfig), for the confidence of an
# upgraded skeleton; repeated so that the bag tools need no torch.
DEFAULT_KILL_THRESHOLD = 0.5
DEFAULT_TRIGGER_THRESHOLD = 2.0

_NUMPY = {'float32': np.float32, 'float64': np.float64, 'int8': np.int8, 'uint8': np.uint8,
          'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
          'int64': np.int64, 'uint64': np.uint64, 'bool': np.bool_, 'byte': np.uint8,
          'char': np.uint8}


def recorded_fields(msgdef: str, msgtype: str) -> dict:
    """{type name: fields} of a stored ros2msg definition (with its dependencies)."""
    from rosbags.typesys import get_types_from_msg
    return {name: fields for name, (_, fields) in get_types_from_msg(msgdef, msgtype).items()}


def definition_differs(msgdef: str, msgtype: str, store) -> bool:
    """Whether a stored definition disagrees with the typestore's (constants ignored)."""
    recorded = recorded_fields(msgdef, msgtype)
    return any(name in store.fielddefs and store.fielddefs[name][1] != fields
               for name, fields in recorded.items())


class _Converter:
    """Copies a message of the recorded definition into the current one, field by field."""

    def __init__(self, store):
        from rosbags.typesys.store import Nodetype
        self.store = store
        self.nodetype = Nodetype

    def default(self, nodetype, detail):
        kinds = self.nodetype
        if nodetype == kinds.BASE:
            kind = detail[0]
            if kind == 'string':
                return ''
            if kind.startswith('float'):
                return math.nan
            return False if kind == 'bool' else 0
        if nodetype == kinds.NAME:
            return self.convert(None, detail)
        inner_type, inner_detail = detail[0]
        if inner_type == kinds.BASE and inner_detail[0] in _NUMPY:
            return np.array([], _NUMPY[inner_detail[0]])
        return []

    def convert(self, value, typename: str):
        kinds = self.nodetype
        _, fields = self.store.fielddefs[typename]
        values = {}
        for name, (nodetype, detail) in fields:
            if value is None or not hasattr(value, name):
                values[name] = self.default(nodetype, detail)
                continue
            item = getattr(value, name)
            if nodetype == kinds.NAME:
                item = self.convert(item, detail)
            elif nodetype in (kinds.ARRAY, kinds.SEQUENCE) and detail[0][0] == kinds.NAME:
                item = [self.convert(x, detail[0][1]) for x in item]
            values[name] = item
        message = self.store.types[typename](**values)
        hook = _HOOKS.get(typename)
        return message if hook is None or value is None else hook(value, message, self.store)


def _upgrade_skeleton(old, new, store):
    joints = np.array([[p.x, p.y, p.z] for p in old.joints], float).reshape(-1, 3)
    if len(joints) == len(JOINT_NAMES):
        root = root_positions(joints[None])[0]
        new.root_position = store.types['geometry_msgs/msg/Point'](
            x=float(root[0]), y=float(root[1]), z=float(root[2]))
        new.heading = float(headings(joints[None])[0])
    new.position_covariance = np.full(9 * len(joints), np.nan, np.float32)
    new.confidence = float(track_confidences([old.score], DEFAULT_KILL_THRESHOLD,
                                             DEFAULT_TRIGGER_THRESHOLD)[0])
    return new


def _upgrade_skeleton_array(old, new, store):
    if list(old.joint_names) == list(JOINT_NAMES) and not len(new.limb_names):
        new.limb_names = list(LIMB_NAMES)
    return new


_HOOKS = {SKELETON: _upgrade_skeleton, SKELETON_ARRAY: _upgrade_skeleton_array}


def upgrader_for(msgtype: str, msgdef: str, store) -> Optional[Callable[[bytes], bytes]]:
    """Return bytes -> bytes converting recorded messages to `store`'s definition, or None.

    None when nothing needs converting: no stored definition, a type the store does not know,
    or the same fields.
    """
    if not msgdef or msgtype not in store.fielddefs:
        return None
    if not definition_differs(msgdef, msgtype, store):
        return None
    from rosbags.typesys import get_typestore, Stores
    recorded = get_typestore(Stores.EMPTY)
    from rosbags.typesys import get_types_from_msg
    recorded.register(get_types_from_msg(msgdef, msgtype))
    converter = _Converter(store)

    def upgrade(raw: bytes) -> bytes:
        old = recorded.deserialize_cdr(bytes(raw), msgtype)
        return bytes(store.serialize_cdr(converter.convert(old, msgtype), msgtype))
    return upgrade
