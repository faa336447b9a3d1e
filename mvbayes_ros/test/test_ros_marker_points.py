# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Marker points: each drawn joint and each drawn limb's two ends, in skeleton order."""
from mvbayes_ros.core.skeleton import LIMBS, NUM_JOINTS
from mvbayes_ros.ros.markers import JOINTS_NS, LIMBS_NS, SkeletonMarkers
import numpy as np
from std_msgs.msg import Header
from test_ros_markers import by_key, person


def _xyz(points):
    return [(p.x, p.y, p.z) for p in points]


def test_points_are_the_valid_joints_and_limb_ends_in_order():
    confidence = np.ones(NUM_JOINTS)
    confidence[[1, 6, 11]] = 0.1          # below the threshold: not drawn
    estimate = person(4, confidence=confidence)
    estimate.joints[9, 2] = np.nan         # not finite: not drawn
    valid = (confidence > 0.3) & np.isfinite(estimate.joints).all(1)
    markers = by_key(SkeletonMarkers(confidence_threshold=0.3).build(
        [estimate], Header(frame_id='world')))
    joints = [tuple(map(float, j)) for j in estimate.joints]
    assert _xyz(markers[(JOINTS_NS, 4)].points) == [j for j, ok in zip(joints, valid) if ok]
    ends = [joints[end] for a, b in LIMBS if valid[a] and valid[b] for end in (a, b)]
    assert 0 < len(ends) < 2 * len(LIMBS)
    assert _xyz(markers[(LIMBS_NS, 4)].points) == ends
    assert all(type(v) is float for p in markers[(LIMBS_NS, 4)].points for v in (p.x, p.y, p.z))
