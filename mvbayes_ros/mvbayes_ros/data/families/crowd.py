# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A crowd: the studio with 10-16 people (the seed draws how many) under four cameras.

People come and go (each stays at least 60 of the 150 frames, so about 0.7 times the count is
in view on average) on a floor of 0.6 m^2 a person, seen from head height, so that they hide
each other often and new people are born next to tracked ones; each has one 15-frame spell
in which one camera alone sees them.
"""
import numpy as np

from .studio import make_studio_scene
from ..synthetic import SyntheticScene

NAME = 'crowd'
DESCRIPTION = ('the studio with 10-16 people (seed draws the count) coming and going on '
               '0.6 m^2 each, 4 cameras, one one-view spell each')
TUNE_SEEDS = (0, 1, 2)
CHECK_SEEDS = (5, 6, 7)
DEFAULT_FRAMES = 150
PEOPLE_RANGE = (10, 16)
FLOOR_PER_PERSON_M2 = 0.6


def crowd_size(seed: int) -> int:
    """Return how many people the scene of `seed` has (PEOPLE_RANGE, inclusive)."""
    low, high = PEOPLE_RANGE
    return int(np.random.default_rng([int(seed), 0xC20D]).integers(low, high + 1))


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`)."""
    num_people = crowd_size(seed)
    half_side = 0.5 * np.sqrt(FLOOR_PER_PERSON_M2 * num_people)
    return make_studio_scene(num_people=num_people, num_cameras=4, num_frames=num_frames,
                             seed=seed, half_side=half_side, hide_events=1,
                             detection_model=detection_model)


def extra_metrics(scene, truth, predictions) -> dict:
    """How crowded the scene is: the mean and largest number of people present per frame."""
    counts = [len(ids) for ids, _ in truth]
    return {'people': int(scene.config.num_people), 'people_in_view_mean': float(np.mean(counts)),
            'people_in_view_max': int(np.max(counts))}
