# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Can the triangulated points of a frame hold a person at all? A test before assembly.

Limb assembly joins points only along the skeleton's limbs, so every assembled person's
joints are a connected part of the limb graph. When the joint types that have any point
form no connected part of `min_joints` joints, no candidate can come out of clustering,
assembly and scoring, and they can be skipped: the answer is the same (no candidates). On
Shelf the peaks no track explains are mostly one joint type's (the head's) and a few
strays, so initialisation ends here in most frames.
"""
from .skeleton import LIMBS, NUM_JOINTS


def largest_connected_joints(has_points) -> int:
    """Joints in the largest connected part of the limb graph among `has_points` (J,) bool."""
    label = list(range(NUM_JOINTS))

    def root(joint):
        while label[joint] != joint:
            joint = label[joint]
        return joint
    for a, b in LIMBS:
        if has_points[a] and has_points[b]:
            label[root(a)] = root(b)
    sizes = [0] * NUM_JOINTS
    for joint in range(NUM_JOINTS):
        if has_points[joint]:
            sizes[root(joint)] += 1
    return max(sizes)


def could_hold_person(per_joint, min_joints: int) -> bool:
    """Whether the per-joint (points, ...) tuples could assemble a person of min_joints."""
    return largest_connected_joints([len(entry[0]) > 0 for entry in per_joint]) >= min_joints
