# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""RViz markers of the tracked skeletons: one SPHERE_LIST and one LINE_LIST per track.

Markers of a track keep the namespace and id (= track ID) for the track's whole life, so RViz
updates them in place; a track that ends (or vanishes from the estimates) gets DELETE markers
once. DELETEALL is never sent per frame.
"""
import colorsys
from typing import Iterable, List, Optional, Set

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
import numpy as np
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..core.skeleton import LIMBS, NECK, NOSE

JOINTS_NS = 'skeleton_joints'
LIMBS_NS = 'skeleton_limbs'
LABELS_NS = 'skeleton_labels'
GOLDEN_RATIO_CONJUGATE = 0.618033988749895


def track_color(track_id: int, alpha: float = 1.0) -> ColorRGBA:
    """Deterministic, well separated colour per track ID (golden-ratio walk over hues)."""
    hue = (int(track_id) * GOLDEN_RATIO_CONJUGATE) % 1.0
    r, g, b = colorsys.hsv_to_rgb(hue, 0.85, 0.95)
    return ColorRGBA(r=float(r), g=float(g), b=float(b), a=float(alpha))


def _duration(seconds: float) -> Duration:
    sec = int(seconds)
    return Duration(sec=sec, nanosec=int(round((seconds - sec) * 1e9)))


class SkeletonMarkers:
    """Builds the MarkerArray of each frame and remembers which tracks have markers."""

    def __init__(self, confidence_threshold: float, joint_diameter: float = 0.06,
                 limb_width: float = 0.03, lifetime: float = 1.0, labels: bool = True,
                 tentative_alpha: float = 0.4):
        """
        Configure the marker style.

        :param confidence_threshold: joints at or below it are not drawn.
        :param lifetime: seconds RViz keeps a marker that is not refreshed (0 = forever); a
            positive value clears the display when the tracker stops.
        """
        self.confidence_threshold = float(confidence_threshold)
        self.joint_diameter = float(joint_diameter)
        self.limb_width = float(limb_width)
        self.lifetime = _duration(max(0.0, float(lifetime)))
        self.labels = bool(labels)
        self.tentative_alpha = float(tentative_alpha)
        self._drawn: Set[int] = set()

    def _marker(self, header, namespace: str, track_id: int, marker_type: int) -> Marker:
        marker = Marker()
        marker.header = header
        marker.ns = namespace
        marker.id = int(track_id)
        marker.type = marker_type
        marker.action = Marker.ADD
        marker.pose.orientation.w = 1.0
        marker.lifetime = self.lifetime
        marker.frame_locked = False
        return marker

    def _deletes(self, header, track_id: int) -> List[Marker]:
        deletes = []
        namespaces = (JOINTS_NS, LIMBS_NS, LABELS_NS) if self.labels else (JOINTS_NS, LIMBS_NS)
        for namespace in namespaces:
            marker = Marker()
            marker.header = header
            marker.ns = namespace
            marker.id = int(track_id)
            marker.action = Marker.DELETE
            deletes.append(marker)
        return deletes

    def build(self, estimates: Iterable, header,
              ended_track_ids: Optional[Iterable[int]] = None) -> MarkerArray:
        """Markers for one frame's estimates, plus DELETE for tracks that are gone."""
        array = MarkerArray()
        shown = set()
        ended = {int(t) for t in ended_track_ids or ()}
        for estimate in estimates:
            track_id = int(estimate.track_id)
            if track_id in ended:
                continue
            joints = np.asarray(estimate.joints, float)
            valid = (np.asarray(estimate.confidence, float) > self.confidence_threshold) \
                & np.isfinite(joints).all(axis=1)
            if not valid.any():
                continue  # nothing to draw: handled as gone below
            shown.add(track_id)
            tentative = str(estimate.state).lower() == 'tentative'
            color = track_color(track_id, self.tentative_alpha if tentative else 1.0)
            spheres = self._marker(header, JOINTS_NS, track_id, Marker.SPHERE_LIST)
            spheres.scale.x = spheres.scale.y = spheres.scale.z = self.joint_diameter
            spheres.color = color
            # Python floats and flags once: numpy indexing per limb cost more than the Points.
            coords, shown_joint = joints.tolist(), valid.tolist()
            spheres.points = [Point(x=x, y=y, z=z)
                              for (x, y, z), ok in zip(coords, shown_joint) if ok]
            lines = self._marker(header, LIMBS_NS, track_id, Marker.LINE_LIST)
            lines.scale.x = self.limb_width
            lines.color = color
            lines.points = [Point(x=x, y=y, z=z) for a, b in LIMBS
                            if shown_joint[a] and shown_joint[b]
                            for x, y, z in (coords[a], coords[b])]
            array.markers.append(spheres)
            if lines.points:
                array.markers.append(lines)
            else:  # RViz rejects an empty LINE_LIST; remove the previous one instead
                array.markers.append(self._deletes(header, track_id)[1])
            if self.labels:
                label = self._marker(header, LABELS_NS, track_id, Marker.TEXT_VIEW_FACING)
                top = NOSE if valid[NOSE] else NECK if valid[NECK] else int(np.argmax(
                    np.where(valid, joints[:, 2], -np.inf)))
                label.pose.position = Point(x=joints[top, 0], y=joints[top, 1],
                                            z=joints[top, 2] + 0.25)
                label.scale.z = 0.15
                label.color = color
                label.text = f'{track_id}' + (' ?' if tentative else '')
                array.markers.append(label)
        gone = self._drawn - shown
        for track_id in sorted(gone):
            array.markers += self._deletes(header, track_id)
        self._drawn = shown
        return array
