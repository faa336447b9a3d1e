# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""People who enter partly hidden, as behind furniture: the birth sees only part of them.

Five cameras around a 3 m floor (Shelf has five). One person is there from the start; three
more walk in at staggered frames. For its first 8-25 frames every newcomer is partly hidden
from all cameras but one or two: the lower body (behind a cabinet), one side (an arm and a
leg, behind a shelf or a door frame), or both. The initialisation then sees a partial body
in most views, and the young track has to get the hidden limbs right as the views come.
This is the birth the symptom of issue 20 item 3 is about: right from the first frames,
not tens of frames later.
"""
import numpy as np

from ..synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene
from ...core.skeleton import JOINT_INDEX

NAME = 'entering_hidden'
DESCRIPTION = ('5 cameras, 1 person then 3 entering; each newcomer starts with its lower '
               'body, one side or both hidden from all but 1-2 cameras for 8-25 frames')
TUNE_SEEDS = (0, 1, 2)
CHECK_SEEDS = (10, 11, 12)
DEFAULT_FRAMES = 200

_J = JOINT_INDEX
LOWER_BODY = tuple(_J[n] for n in ('left_hip', 'left_knee', 'left_ankle', 'right_hip',
                                   'right_knee', 'right_ankle'))
LEFT_SIDE = tuple(_J[n] for n in ('left_shoulder', 'left_elbow', 'left_wrist', 'left_hip',
                                  'left_knee', 'left_ankle'))
RIGHT_SIDE = tuple(_J[n] for n in ('right_shoulder', 'right_elbow', 'right_wrist',
                                   'right_hip', 'right_knee', 'right_ankle'))
HIDDEN_PARTS = {
    'lower': LOWER_BODY,
    'left': LEFT_SIDE,
    'right': RIGHT_SIDE,
    'lower_left': tuple(sorted(set(LOWER_BODY) | set(LEFT_SIDE))),
    'lower_right': tuple(sorted(set(LOWER_BODY) | set(RIGHT_SIDE))),
}


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`)."""
    rng = np.random.default_rng([seed, 0xE17E])
    num_people, num_cameras = 4, 5
    # Entries spread over the first two thirds, so that each newcomer stays a while.
    last_entry = max(2, (2 * num_frames) // 3)
    entries = np.sort(rng.integers(1, last_entry, num_people - 1))
    presence = [(0, num_frames)] + [(int(e), num_frames) for e in entries]
    rig = make_ring_rig(num_cameras, radius=4.3, height=2.2, image_size=(1032, 776),
                        start_angle=float(rng.uniform(0.0, 2.0 * np.pi)))
    noise = NoiseConfig.realistic()
    config = SceneConfig(num_people=num_people, num_frames=num_frames,
                         volume=((-1.5, 1.5), (-1.5, 1.5)), min_separation=0.6,
                         presence=presence, noise=noise, detection_model=detection_model)
    scene = SyntheticScene(rig, config, seed=seed)
    scene.hidden_entries = []     # (person, part, first frame, frames, cameras that see it)
    for person, (enter, leave) in enumerate(scene.presence):
        if enter == 0:
            continue
        part = str(rng.choice(sorted(HIDDEN_PARTS)))
        frames = int(rng.integers(8, 26))
        seeing = rng.choice(num_cameras, int(rng.integers(1, 3)), replace=False)
        blind = [c for c in range(num_cameras) if c not in seeing]
        spell = range(enter, min(enter + frames, leave))
        scene.hide(person, blind, spell, HIDDEN_PARTS[part])
        scene.hidden_entries.append((person, part, int(enter), len(spell),
                                     sorted(seeing.tolist())))
    return scene
