# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""People standing close who reach an arm past or over a neighbour: limbs cross in the images.

Five cameras around a small floor (1.6 m square); four people with standing actions (talking,
waiting, giving directions, ...), two there from the start and two entering. Every person
reaches, now and then, the arm on a neighbour's side towards a point past that neighbour's
far shoulder, and every newcomer does so as it enters (as on Shelf, where the actor who
enters late does so among the others). A reaching wrist lies on the neighbour's body in
most views, the two people's arm peaks and PAFs mix, and a track born then can take a
neighbour's forearm. The arm keeps its own limb lengths throughout (the reach is blended in
and out over `RAMP_FRAMES`).
"""
import numpy as np

from ..synthetic import (load_motion_clips, make_ring_rig, MOTION_CLIPS_PATH, NoiseConfig,
                         SceneConfig, SyntheticScene)
from ...core.skeleton import JOINT_INDEX

NAME = 'reaching_past'
DESCRIPTION = ('5 cameras, 4 people standing close (2 entering); arms reach past a '
               "neighbour's far shoulder, newcomers as they enter")
TUNE_SEEDS = (0, 1, 2)
CHECK_SEEDS = (10, 11, 12)
DEFAULT_FRAMES = 200

STANDING_ACTIONS = ('directions_1', 'discussion_1', 'eating_1', 'posing_1', 'waiting_1',
                    'greeting_1')
REACH_FRAMES = (25, 50)
RAMP_FRAMES = 8
PAST_NEIGHBOUR_M = 0.25
"""How far beyond the neighbour's neck (away from the reaching person) the hand aims."""

_J = JOINT_INDEX
ARMS = {'left': (_J['left_shoulder'], _J['left_elbow'], _J['left_wrist']),
        'right': (_J['right_shoulder'], _J['right_elbow'], _J['right_wrist'])}


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`)."""
    rng = np.random.default_rng([seed, 0x2EAC])
    num_people, num_cameras = 4, 5
    last_entry = max(2, num_frames // 2)
    entries = np.sort(rng.integers(min(20, last_entry - 1), last_entry, 2))
    presence = [(0, num_frames), (0, num_frames)] + [(int(e), num_frames) for e in entries]
    rig = make_ring_rig(num_cameras, radius=4.0, height=2.2, image_size=(1032, 776),
                        start_angle=float(rng.uniform(0.0, 2.0 * np.pi)))
    noise = NoiseConfig.realistic()
    config = SceneConfig(num_people=num_people, num_frames=num_frames,
                         volume=((-0.8, 0.8), (-0.8, 0.8)), min_separation=0.6,
                         presence=presence, noise=noise, detection_model=detection_model)
    scene = SyntheticScene(rig, config, seed=seed, clips=standing_clips())
    scene.reaches = []     # (person, arm, neighbour, first frame, frames)
    for person, (enter, leave) in enumerate(scene.presence):
        starts = [int(enter)] if enter > 0 else []
        starts += sorted(int(s) for s in rng.integers(enter, max(enter + 1, leave - 20), 2))
        free_from = 0      # one reach at a time per person
        for start in starts:
            length = int(rng.integers(*REACH_FRAMES))
            if start < free_from:
                continue
            reach = add_reach(scene, person, start, min(start + length, leave))
            if reach is not None:
                scene.reaches.append(reach)
                free_from = start + reach[-1]
    return scene


def standing_clips():
    """Return the bundled clips of standing actions (no walking: the people stay close)."""
    with np.load(MOTION_CLIPS_PATH) as data:
        names = list(data['names'])
    clips = load_motion_clips()
    return [clip for name, clip in zip(names, clips) if name in STANDING_ACTIONS]


def add_reach(scene: SyntheticScene, person: int, start: int, stop: int):
    """Make `person` reach past its nearest neighbour over frames [start, stop).

    The arm on the neighbour's side aims at a point `PAST_NEIGHBOUR_M` beyond the neighbour's
    neck; the elbow and wrist are blended from the clip's towards the reach (ramps of
    `RAMP_FRAMES`) and put back at the clip's own limb lengths. Returns (person, arm,
    neighbour, start, frames), or None when nobody else is there at `start`.
    """
    motion = scene.trajectories
    others = [q for q in range(len(motion)) if q != person
              and scene.presence[q, 0] <= start < scene.presence[q, 1]]
    if not others or stop - start < 2 * RAMP_FRAMES:
        return None
    neck = _J['neck']
    gaps = [np.linalg.norm(motion[q, start, neck, :2] - motion[person, start, neck, :2])
            for q in others]
    neighbour = others[int(np.argmin(gaps))]
    frames = np.arange(start, stop)
    own, theirs = motion[person, frames], motion[neighbour, frames]      # (F, 14, 3)
    side = min(ARMS, key=lambda a: np.linalg.norm(
        own[0, ARMS[a][0]] - theirs[0, neck]))
    shoulder_j, elbow_j, wrist_j = ARMS[side]
    shoulder, elbow, wrist = own[:, shoulder_j], own[:, elbow_j], own[:, wrist_j]
    upper = np.linalg.norm(elbow - shoulder, axis=-1).mean()
    fore = np.linalg.norm(wrist - elbow, axis=-1).mean()
    away = theirs[:, neck] - own[:, neck]
    away[:, 2] = 0.0
    away /= np.maximum(np.linalg.norm(away, axis=-1, keepdims=True), 1e-6)
    target = theirs[:, neck] + PAST_NEIGHBOUR_M * away
    reach_elbow = shoulder + upper * _unit(target - shoulder + [0.0, 0.0, -0.15])
    reach_wrist = reach_elbow + fore * _unit(target - reach_elbow)
    ramp = np.minimum(np.arange(len(frames)) + 1, len(frames) - np.arange(len(frames)))
    weight = np.clip(ramp / RAMP_FRAMES, 0.0, 1.0)[:, None]
    new_elbow = shoulder + upper * _unit(elbow + weight * (reach_elbow - elbow) - shoulder)
    new_wrist = new_elbow + fore * _unit(wrist + weight * (reach_wrist - wrist) - new_elbow)
    motion[person, frames, elbow_j] = new_elbow
    motion[person, frames, wrist_j] = new_wrist
    return person, side, int(neighbour), int(start), len(frames)


def _unit(vectors):
    vectors = np.asarray(vectors, float)
    return vectors / np.maximum(np.linalg.norm(vectors, axis=-1, keepdims=True), 1e-9)
