# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""vision.coco17_fields paints every limb of every person, per limb in person order.

limb_segments gathers all limbs' keypoint pairs at once; this checks it against a plain loop
over limbs, people and pairs (the order matters: the PAF renderer sums overlapping bands in
segment order), for every head map, with keypoints below the threshold left out.
"""
from mvbayes_ros.data.head_map import HEAD_MAPS
from mvbayes_ros.vision import coco17_fields
import numpy as np
import pytest


def reference_segments(keypoints, min_score, head_map):
    extended, _, limb_sources = coco17_fields._extended(keypoints, min_score, head_map)
    out = []
    for pairs in limb_sources:
        rows = []
        for person in extended:
            for a, b in pairs:
                if min(person[a, 2], person[b, 2]) >= min_score:
                    rows.append([*person[a, :2], *person[b, :2], 1.0])
        out.append(np.array(rows, float).reshape(-1, 5))
    return out


@pytest.mark.parametrize('head_map', HEAD_MAPS)
def test_limb_segments_match_a_loop_over_limbs_people_and_pairs(head_map):
    rng = np.random.default_rng(3)
    for people in (0, 1, 4):
        keypoints = np.concatenate([rng.uniform(0, 640, (people, 17, 2)),
                                    rng.uniform(0, 1, (people, 17, 1))], axis=2)
        got = coco17_fields.limb_segments(keypoints, 0.3, head_map)
        expected = reference_segments(keypoints, 0.3, head_map)
        assert len(got) == len(expected)
        for limb, (g, e) in enumerate(zip(got, expected)):
            np.testing.assert_array_equal(g, e, err_msg=f'limb {limb}, {people} people')
