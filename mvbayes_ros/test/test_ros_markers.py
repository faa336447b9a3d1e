# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the skeleton markers (mvbayes_ros.ros.markers)."""
from dataclasses import dataclass

from mvbayes_ros.core.skeleton import LIMBS, NUM_JOINTS
from mvbayes_ros.ros.markers import (JOINTS_NS, LABELS_NS, LIMBS_NS, SkeletonMarkers,
                                     track_color)
import numpy as np
from std_msgs.msg import Header
from visualization_msgs.msg import Marker


@dataclass
class Estimate:
    track_id: int
    joints: np.ndarray
    confidence: np.ndarray
    state: str = 'confirmed'


def person(track_id, offset=0.0, confidence=None, state='confirmed'):
    rng = np.random.default_rng(track_id)
    joints = rng.uniform(0, 1.8, (NUM_JOINTS, 3)) + offset
    conf = np.ones(NUM_JOINTS) if confidence is None else np.asarray(confidence, float)
    return Estimate(track_id, joints, conf, state)


def by_key(array):
    return {(m.ns, m.id): m for m in array.markers}


HEADER = Header(frame_id='world')


def test_markers_are_well_formed():
    builder = SkeletonMarkers(confidence_threshold=0.3, lifetime=0.5)
    array = builder.build([person(3), person(8, 2.0)], HEADER)
    markers = by_key(array)
    assert set(markers) == {(ns, i) for ns in (JOINTS_NS, LIMBS_NS, LABELS_NS) for i in (3, 8)}
    assert len(markers) == len(array.markers)  # no duplicate (ns, id) in one array
    spheres, lines = markers[(JOINTS_NS, 3)], markers[(LIMBS_NS, 3)]
    assert spheres.type == Marker.SPHERE_LIST and lines.type == Marker.LINE_LIST
    assert len(spheres.points) == NUM_JOINTS
    assert len(lines.points) == 2 * len(LIMBS)
    for marker in array.markers:
        assert marker.action == Marker.ADD
        assert marker.header.frame_id == 'world'
        assert marker.frame_locked is False
        assert marker.pose.orientation.w == 1.0
        assert (marker.lifetime.sec, marker.lifetime.nanosec) == (0, 500_000_000)
        text = marker.type == Marker.TEXT_VIEW_FACING
        assert (marker.scale.z if text else marker.scale.x) > 0 and marker.color.a > 0
    assert spheres.color == lines.color == track_color(3)
    assert markers[(JOINTS_NS, 3)].color != markers[(JOINTS_NS, 8)].color
    assert markers[(LABELS_NS, 8)].text == '8'


def test_colours_are_deterministic_and_distinct():
    assert track_color(5) == track_color(5)
    colours = {(round(c.r, 3), round(c.g, 3), round(c.b, 3))
               for c in (track_color(i) for i in range(20))}
    assert len(colours) == 20


def test_ids_are_stable_and_ended_tracks_are_deleted_once():
    builder = SkeletonMarkers(confidence_threshold=0.3, labels=False)
    first = builder.build([person(1), person(2)], HEADER)
    second = builder.build([person(1, 0.1), person(2, 0.1)], HEADER)
    assert set(by_key(first)) == set(by_key(second))
    third = builder.build([person(1, 0.2)], HEADER, ended_track_ids=[2])
    deletes = [m for m in third.markers if m.action == Marker.DELETE]
    assert {(m.ns, m.id) for m in deletes} == {(JOINTS_NS, 2), (LIMBS_NS, 2)}
    assert all(m.action != Marker.DELETEALL for m in third.markers)
    fourth = builder.build([person(1, 0.3)], HEADER, ended_track_ids=[2])
    assert all(m.action == Marker.ADD for m in fourth.markers)
    assert {m.id for m in fourth.markers} == {1}


def test_track_missing_from_estimates_is_deleted():
    builder = SkeletonMarkers(confidence_threshold=0.3)
    builder.build([person(4)], HEADER)
    array = builder.build([], HEADER)
    assert {(m.ns, m.id, m.action) for m in array.markers} == {
        (JOINTS_NS, 4, Marker.DELETE), (LIMBS_NS, 4, Marker.DELETE),
        (LABELS_NS, 4, Marker.DELETE)}
    assert builder.build([], HEADER).markers == []


def test_invalid_joints_are_not_drawn():
    confidence = np.ones(NUM_JOINTS)
    a, b = LIMBS[0]
    confidence[a] = 0.1
    builder = SkeletonMarkers(confidence_threshold=0.3)
    markers = by_key(builder.build([person(5, confidence=confidence)], HEADER))
    assert len(markers[(JOINTS_NS, 5)].points) == NUM_JOINTS - 1
    drawn_limbs = sum(1 for limb in LIMBS if a not in limb)
    assert len(markers[(LIMBS_NS, 5)].points) == 2 * drawn_limbs


def test_track_without_valid_joints_is_removed():
    builder = SkeletonMarkers(confidence_threshold=0.3, labels=False)
    builder.build([person(6)], HEADER)
    array = builder.build([person(6, confidence=np.zeros(NUM_JOINTS))], HEADER)
    assert {(m.ns, m.action) for m in array.markers} == {(JOINTS_NS, Marker.DELETE),
                                                         (LIMBS_NS, Marker.DELETE)}


def test_tentative_tracks_are_translucent():
    builder = SkeletonMarkers(confidence_threshold=0.3, tentative_alpha=0.4)
    markers = by_key(builder.build([person(7, state='tentative')], HEADER))
    assert markers[(JOINTS_NS, 7)].color.a == np.float32(0.4)
    assert markers[(LABELS_NS, 7)].text == '7 ?'
