# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The studio with four cameras whose calibration is a little off the geometry that rendered them.

Rotations off by 0.1-0.2 degrees and optical centres by 0.5-1.5 cm (`data.miscalibration`):
a few pixels of reprojection error. 8 people come and go on a 3 x 3 m floor, each with two
spells of 15 frames in which one camera alone sees them.
"""
from . import _miscalibrated
from ..synthetic import SyntheticScene

NAME = 'miscalibrated_four'
DESCRIPTION = ('4 cameras at head height, the tracker given a calibration 0.1-0.2 deg and '
               '~1 cm off; 8 people, one-view spells')
TUNE_SEEDS = (0, 1, 2)
CHECK_SEEDS = (5, 6, 7)
DEFAULT_FRAMES = 300
extra_metrics = _miscalibrated.extra_metrics


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`)."""
    return _miscalibrated.make_miscalibrated_scene(4, seed, detection_model, num_frames)
