# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A dense crowd: 16 people, 12-14 in view at once, four cameras, bodies that never overlap.

The `crowd` family reaches only 7-11 people in view on average (each of its people stays at
least 60 of the 150 frames). Here 16 people each stay at least `MIN_PRESENCE` frames, so that
12-14 are in view on average while people still come and go among the others (which is what
costs a tracker, not a still crowd). They are laid out by body clearance instead of the
studio's hip distance: the layout aims at every person's body capsules
(`synthetic.BODY_CAPSULES`) staying `MIN_CLEARANCE_M` clear of everyone else's while both are
present, and keeps the best of its tries where none reaches that (`extra_metrics` reports the
closest approach of each scene), so that arms swing past a neighbour, not through one. People
mill about (`MILLING_ACTIONS`): walkers would cross the whole floor through everyone else. The
floor is `FLOOR_PER_PERSON_M2` a person, seen from head height, so people hide each other
often; each has one 15-frame spell in which one camera alone sees them.
"""
import numpy as np

from .studio import make_studio_scene
from ..synthetic import _hip_centre, BODY_CAPSULES, load_motion_clips, MOTION_CLIPS_PATH, \
    SyntheticScene

NAME = 'crowd_dense'
DESCRIPTION = ('16 people, 12-14 in view on average, coming and going on 0.6 m^2 each under 4 '
               'cameras; bodies kept 5 cm apart; one one-view spell each')
TUNE_SEEDS = (0, 1, 2)
CHECK_SEEDS = (5, 6, 7)
DEFAULT_FRAMES = 150
NUM_PEOPLE = 16
MIN_PRESENCE = 100
FLOOR_PER_PERSON_M2 = 0.6
MIN_CLEARANCE_M = 0.05
MILLING_ACTIONS = ('directions_1', 'discussion_1', 'greeting_1', 'posing_1', 'purchases_1',
                   'waiting_1', 'takingphoto_1', 'eating_1')
"""Clips whose people move at most ~1-2 m in 150 frames: a crowd this dense mills about.
The walking clips cross the whole 3 m floor in 150 frames, through everyone else."""
EXACT_BELOW_M = 0.3
"""Frames whose bounding boxes are this far apart take the box gap (a lower bound) as the
clearance; closer ones are measured capsule to capsule."""

_CAPSULE_A = np.array([a for a, _, _ in BODY_CAPSULES])
_CAPSULE_B = np.array([b for _, b, _ in BODY_CAPSULES])
_CAPSULE_RADII = np.array([r for _, _, r in BODY_CAPSULES])


def _capsule_ends(poses: np.ndarray):
    """Capsule axis ends (T, K, 3) twice of poses (T, 14, 3), the hip midpoint appended."""
    extended = np.concatenate([poses, _hip_centre(poses)[..., None, :]], axis=-2)
    return extended[:, _CAPSULE_A], extended[:, _CAPSULE_B]


def segment_distances(p1, q1, p2, q2) -> np.ndarray:
    """Closest distance between segments p1-q1 (..., 3) and p2-q2 (..., 3), broadcast."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = (d1 * d1).sum(-1), (d2 * d2).sum(-1)
    b, c, f = (d1 * d2).sum(-1), (d1 * r).sum(-1), (d2 * r).sum(-1)
    a_safe, e_safe = np.maximum(a, 1e-12), np.maximum(e, 1e-12)
    denom = a * e - b * b
    # Parallel (or point) axes: any s will do, 0 is as good as the clamp below makes it.
    s = np.where(denom > 1e-12, np.clip((b * f - c * e) / np.maximum(denom, 1e-12), 0, 1), 0.0)
    t = (b * s + f) / e_safe
    # Clamp t to the second segment and recompute s for it (Ericson, Real-Time Collision
    # Detection, 5.1.9); a point segment (e = 0) has t = 0 and s from the first segment alone.
    t = np.where(e > 1e-12, t, 0.0)
    s = np.where(e > 1e-12, s, np.clip(-c / a_safe, 0, 1))
    s = np.where(t < 0, np.clip(-c / a_safe, 0, 1),
                 np.where(t > 1, np.clip((b - c) / a_safe, 0, 1), s))
    t = np.clip(t, 0, 1)
    s = np.where(a > 1e-12, s, 0.0)
    closest = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.linalg.norm(closest, axis=-1)


def _boxes(ends_a, ends_b):
    """Per frame axis-aligned box (T, 3) low and high around every capsule."""
    points = np.concatenate([ends_a, ends_b], axis=1)
    pad = _CAPSULE_RADII.max()
    return points.min(axis=1) - pad, points.max(axis=1) + pad


def body_clearance(poses_a: np.ndarray, poses_b: np.ndarray) -> np.ndarray:
    """Per frame, how far apart two bodies (T, 14, 3) are, surface to surface (m; < 0: overlap).

    Bodies are `synthetic.BODY_CAPSULES`. Where their boxes are EXACT_BELOW_M apart or more
    the box gap stands in (a lower bound), so the measurement stays cheap on a wide floor.
    """
    a1, b1 = _capsule_ends(poses_a)
    a2, b2 = _capsule_ends(poses_b)
    low1, high1 = _boxes(a1, b1)
    low2, high2 = _boxes(a2, b2)
    clearance = np.maximum(low2 - high1, low1 - high2).max(axis=-1)
    near = clearance < EXACT_BELOW_M
    if near.any():
        clearance[near] = _capsule_clearance(a1[near], b1[near], a2[near], b2[near])
    return clearance


def _capsule_clearance(a1, b1, a2, b2) -> np.ndarray:
    """Per frame the smallest surface distance of any capsule pair of two bodies (F, K, 3).

    A pair's bounding spheres bound its distance from below; only pairs whose bound is under
    EXACT_BELOW_M (a few of the K * K) are measured exactly.
    """
    centre1, centre2 = 0.5 * (a1 + b1), 0.5 * (a2 + b2)
    reach1 = 0.5 * np.linalg.norm(b1 - a1, axis=-1) + _CAPSULE_RADII
    reach2 = 0.5 * np.linalg.norm(b2 - a2, axis=-1) + _CAPSULE_RADII
    bound = np.linalg.norm(centre1[:, :, None] - centre2[:, None], axis=-1) \
        - reach1[:, :, None] - reach2[:, None]                      # (F, K, K)
    frame, i, j = np.nonzero(bound < EXACT_BELOW_M)
    gaps = np.full(bound.shape, EXACT_BELOW_M)
    gaps[frame, i, j] = segment_distances(a1[frame, i], b1[frame, i], a2[frame, j],
                                          b2[frame, j]) - _CAPSULE_RADII[i] - _CAPSULE_RADII[j]
    return np.minimum(gaps, np.maximum(bound, EXACT_BELOW_M)).min(axis=(1, 2))


class ClearanceScene(SyntheticScene):
    """The studio laid out by body clearance: `SceneConfig.min_separation` is that clearance.

    Its people play the MILLING_ACTIONS clips unless given others.
    """

    def __init__(self, rig, config=None, seed: int = 0, clips=None):
        """Lay out the scene (`SyntheticScene`), with milling clips by default."""
        super().__init__(rig, config, seed, clips=milling_clips() if clips is None else clips)

    def _separation(self, motion, person, placed) -> float:
        """Smallest body clearance to the people placed so far while both are present."""
        if not placed:
            return np.inf
        others = np.stack(placed)                                      # (Q, T, 14, 3)
        both = self._present_mask(person)[None] & self.presence_masks()[:len(placed)]
        if not both.any():
            return np.inf
        frames = np.nonzero(both)
        return float(body_clearance(motion[frames[1]], others[frames]).min())

    def presence_masks(self) -> np.ndarray:
        """(N, T) bool: who is present in which frame."""
        frames = np.arange(self.config.num_frames)
        return (frames >= self.presence[:, :1]) & (frames < self.presence[:, 1:])


def milling_clips():
    """Return the bundled clips of MILLING_ACTIONS."""
    with np.load(MOTION_CLIPS_PATH) as data:
        names = list(data['names'])
    return [clip for name, clip in zip(names, load_motion_clips()) if name in MILLING_ACTIONS]


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES,
               scene_type: type = ClearanceScene) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`).

    `scene_type`: the layout (`ClearanceScene` or a subclass with other clips).
    """
    half_side = 0.5 * np.sqrt(FLOOR_PER_PERSON_M2 * NUM_PEOPLE)
    return make_studio_scene(num_people=NUM_PEOPLE, num_cameras=4, num_frames=num_frames,
                             seed=seed, half_side=half_side, hide_events=1,
                             detection_model=detection_model,
                             min_presence=round(MIN_PRESENCE * num_frames / DEFAULT_FRAMES),
                             min_separation=MIN_CLEARANCE_M, scene_type=scene_type)


def closest_approach(scene: SyntheticScene) -> dict:
    """Smallest body clearance and hip distance of any two people present together (m)."""
    clearance, hips = np.inf, np.inf
    for i in range(len(scene.person_ids)):
        for j in range(i):
            both = scene._present_mask(i) & scene._present_mask(j)
            if both.any():
                a, b = scene.trajectories[i, both], scene.trajectories[j, both]
                clearance = min(clearance, body_clearance(a, b).min())
                hips = min(hips, np.linalg.norm(_hip_centre(a) - _hip_centre(b), axis=-1).min())
    return {'min_body_clearance_m': float(clearance), 'min_hip_distance_m': float(hips)}


def extra_metrics(scene, truth, predictions) -> dict:
    """How crowded the scene is: people in view per frame, and how close bodies come."""
    counts = [len(ids) for ids, _ in truth]
    return {'people': int(scene.config.num_people), 'people_in_view_mean': float(np.mean(counts)),
            'people_in_view_max': int(np.max(counts)), **closest_approach(scene)}
