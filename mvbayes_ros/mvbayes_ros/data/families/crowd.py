# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A crowd: 10-16 people (the seed draws how many) under four cameras, most there throughout.

The floor grows with the crowd (0.8 m^2 a person, a packed room), cameras at head
height around it, so people hide each other often; a few enter or leave during the scene.
"""
import numpy as np

from ..synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene

NAME = 'crowd'
DESCRIPTION = '10-16 people (seed draws the count) on a floor of 0.8 m^2 each, 4 cameras'
TUNE_SEEDS = (0, 1, 2)
CHECK_SEEDS = (5, 6, 7)
DEFAULT_FRAMES = 150
PEOPLE_RANGE = (10, 16)
FLOOR_PER_PERSON_M2 = 0.8


def crowd_size(seed: int) -> int:
    """Return how many people the scene of `seed` has (PEOPLE_RANGE, inclusive)."""
    low, high = PEOPLE_RANGE
    return int(np.random.default_rng([int(seed), 0xC20D]).integers(low, high + 1))


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`)."""
    num_people = crowd_size(seed)
    half_side = 0.5 * np.sqrt(FLOOR_PER_PERSON_M2 * num_people)
    rig = make_ring_rig(4, radius=half_side + 3.0, height=1.8, image_size=(1032, 776))
    noise = NoiseConfig(jitter_px=2.0, miss_rate=0.05, false_peaks=0.3, score_range=(0.6, 1.0),
                        paf_range=(0.6, 1.0), occlusion=True, occlusion_scale=1.2)
    # Most people stay for the whole scene (a crowd is there, it does not pass by): at least
    # 80 % of it, so that the average number in view is about 0.9 times the count.
    config = SceneConfig(num_people=num_people, num_frames=num_frames,
                         volume=((-half_side, half_side), (-half_side, half_side)),
                         min_separation=0.5, enter_exit=True,
                         min_presence=int(0.8 * num_frames), noise=noise,
                         detection_model=detection_model)
    return SyntheticScene(rig, config, seed=seed)


def extra_metrics(scene, truth, predictions) -> dict:
    """How crowded the scene is: the mean and largest number of people present per frame."""
    counts = [len(ids) for ids, _ in truth]
    return {'people': int(scene.config.num_people), 'people_in_view_mean': float(np.mean(counts)),
            'people_in_view_max': int(np.max(counts))}
