# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Join the limb fragments greedy assembly leaves beside a person (`join_fragments`).

Greedy assembly (OpenPose-style) takes the limb types in a fixed order and connects each
limb only to the points the earlier limbs chose. When a joint has two 3D points a few
centimetres apart (one from the views that see it well, one pulled by a badly conditioned
pair), the neck-shoulder limb can take one and the shoulder-elbow limb the other: the arm
becomes a fragment of two or three joints, below `min_joints`, and is dropped, and g then
completes the person with a template arm. On Shelf (init only, both `multiview_joints` and
`limbs_by_all_views` on) this is the right arm of A1 and A3 in most of the frames where
it is missing from the candidate although every one of its joints was triangulated within
10 cm of the annotation.

Here each fragment (fewer than `min_joints` joints) joins the person that it continues:
every joint both have is within `max_distance` of each other, and at least one limb
between the person and the fragment's other joints passes assembly's own connection test
(`connects`: PAF support and plausible length). For a joint both have, the merged person
keeps the point whose limbs to its neighbours in the merged person the fields support
more. A fragment that joins nobody stays as it was (and `min_joints` drops it).
"""
from typing import Callable, List

import numpy as np

from .skeleton import LIMBS

# connects(limb, point a (3,), point b (3,)) -> PAF support if the limb connects, else None
Connects = Callable[[int, np.ndarray, np.ndarray], object]


def join_fragments(people: List[np.ndarray], joints, connects: Connects, min_joints: int,
                   max_distance: float) -> List[np.ndarray]:
    """People (J,) point indices (-1: none) with each joinable fragment merged into one.

    `joints`: per joint the (K, >=3) points the indices refer to. The fragments are tried
    largest first; each joins the person whose connecting limbs the fields support most.
    """
    people = [p.copy() for p in people if (p >= 0).any()]
    sizes = [int((p >= 0).sum()) for p in people]
    persons = [p for p, n in zip(people, sizes) if n >= min_joints]
    fragments = sorted((p for p, n in zip(people, sizes) if n < min_joints),
                       key=lambda p: -int((p >= 0).sum()))
    left = []
    for fragment in fragments:
        best, best_support = None, -np.inf
        for k, person in enumerate(persons):
            merged = _merge(person, fragment, joints, connects, max_distance)
            if merged is not None and merged[1] > best_support:
                best, best_support = (k, merged[0]), merged[1]
        if best is None:
            left.append(fragment)
        else:
            persons[best[0]] = best[1]
    return persons + left


def _merge(person, fragment, joints, connects, max_distance):
    """Return (merged person, its bridging limbs' support), or None if the fragment misfits."""
    own, theirs = person >= 0, fragment >= 0
    shared = np.flatnonzero(own & theirs)
    added = theirs & ~own
    if not added.any():
        return None
    for joint in shared:
        if _distance(joints, joint, person[joint], fragment[joint]) > max_distance:
            return None
    merged = np.where(own, person, fragment)
    for joint in shared:    # keep the better supported of the two points
        options = (person[joint], fragment[joint])
        support = [_support_through(merged, joint, point, joints, connects) for point in options]
        merged[joint] = options[int(np.argmax(support))]
    bridges = [_support(limb, merged, joints, connects) for limb, (a, b) in enumerate(LIMBS)
               if merged[a] >= 0 and merged[b] >= 0 and added[a] != added[b]]
    bridges = [s for s in bridges if s is not None]
    if not bridges:
        return None
    return merged, float(np.sum(bridges))


def _support_through(merged, joint, point, joints, connects) -> float:
    trial = merged.copy()
    trial[joint] = point
    total = 0.0
    for limb, (a, b) in enumerate(LIMBS):
        if joint in (a, b) and trial[a] >= 0 and trial[b] >= 0:
            support = _support(limb, trial, joints, connects)
            total += 0.0 if support is None else support
    return total


def _support(limb, person, joints, connects):
    a, b = LIMBS[limb]
    return connects(limb, joints[a][int(person[a]), :3], joints[b][int(person[b]), :3])


def _distance(joints, joint, first, second) -> float:
    return float(np.linalg.norm(joints[joint][int(first), :3] - joints[joint][int(second), :3]))
