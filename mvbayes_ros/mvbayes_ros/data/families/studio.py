# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The crowded studio: 4 cameras at head height, 6 people coming and going, one-view spells.

The scene `tracking_benchmark` has always scored (its defaults), as a scene family.
"""
from dataclasses import replace

import numpy as np

from ..synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene

NAME = 'studio'
DESCRIPTION = ('4 cameras at head height, 6 people entering and leaving a 2.6 m floor, '
               'two one-view spells of 15 frames per person')
TUNE_SEEDS = (0, 1, 2, 3, 4)
CHECK_SEEDS = (5, 6, 7, 8, 9)
DEFAULT_FRAMES = 300


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`)."""
    return make_studio_scene(num_frames=num_frames, seed=seed, detection_model=detection_model)


def make_studio_scene(num_people: int = 6, num_cameras: int = 4, num_frames: int = 300,
                      seed: int = 0, half_side: float = 1.3, hide_events: int = 2,
                      hide_frames: int = 15, detection_model: str = 'synthetic',
                      min_presence: int = 60, min_separation: float = 0.5,
                      scene_type: type = SyntheticScene) -> SyntheticScene:
    """Build the crowded studio: small floor, people coming and going, occlusion and noise.

    Cameras are at head height (1.8 m), so people hide each other more than from above. On
    top of that, every person has `hide_events` spells of `hide_frames` frames in which all
    cameras but one lose them (as behind furniture): initialisation alone cannot triangulate
    from a single view, tracking has to carry them through. Each person stays at least
    `min_presence` frames (all of them if the scene is shorter); `min_separation` is the
    layout's `SceneConfig.min_separation`, which `scene_type` (a `SyntheticScene` subclass)
    may measure by another rule.
    """
    rig = make_ring_rig(num_cameras, radius=half_side + 3.0, height=1.8,
                        image_size=(1032, 776))
    noise = replace(NoiseConfig.realistic(), occlusion_scale=1.2)
    config = SceneConfig(num_people=num_people, num_frames=num_frames,
                         volume=((-half_side, half_side), (-half_side, half_side)),
                         min_separation=min_separation, enter_exit=True,
                         min_presence=min(min_presence, num_frames), noise=noise,
                         detection_model=detection_model)
    scene = scene_type(rig, config, seed=seed)
    rng = np.random.default_rng([seed, 0x41DE])
    for person, (enter, leave) in enumerate(scene.presence):
        starts = []
        for _ in range(hide_events):
            if leave - enter <= hide_frames + 10:
                break
            # Not in the first frames of a stay, so that the person has been found first;
            # and not overlapping another spell, whose view would then be lost too.
            start = int(rng.integers(enter + 10, leave - hide_frames + 1))
            for _ in range(20):
                if all(abs(start - other) >= hide_frames for other in starts):
                    break
                start = int(rng.integers(enter + 10, leave - hide_frames + 1))
            else:
                continue
            starts.append(start)
            seeing = int(rng.integers(num_cameras))
            scene.hide(person, [c for c in range(num_cameras) if c != seeing],
                       range(start, start + hide_frames))
    return scene
