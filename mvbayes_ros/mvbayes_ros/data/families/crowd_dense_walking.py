# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The dense crowd of `crowd_dense` with walkers among the people who mill about.

Same floor, people, stays and one-view spells; the clips are all the bundled ones, walking
included. A walker crosses the 3 m floor in 150 frames, so the layout (best body clearance of
its tries) cannot keep every walker clear of everyone: arms and shoulders brush through a
neighbour by a few centimetres at the closest approach (`extra_metrics`). What it adds over
`crowd_dense` is people who walk past others, in and out of occlusions, at crowd density.
"""
from . import crowd_dense
from ..synthetic import load_motion_clips, SyntheticScene

NAME = 'crowd_dense_walking'
DESCRIPTION = ('crowd_dense with walkers: 16 people, 12-14 in view on average, walking and '
               'milling on 0.6 m^2 each under 4 cameras')
TUNE_SEEDS = (0, 1, 2)
CHECK_SEEDS = (5, 6, 7)
DEFAULT_FRAMES = crowd_dense.DEFAULT_FRAMES
extra_metrics = crowd_dense.extra_metrics


class WalkingClearanceScene(crowd_dense.ClearanceScene):
    """`crowd_dense.ClearanceScene` with every bundled clip, walking ones included."""

    def __init__(self, rig, config=None, seed: int = 0, clips=None):
        """Lay out the scene with all clips by default."""
        super().__init__(rig, config, seed, clips=load_motion_clips() if clips is None else clips)


def make_scene(seed: int, detection_model: str = 'shelf_measured',
               num_frames: int = DEFAULT_FRAMES) -> SyntheticScene:
    """Return the family's scene for `seed` (the family interface of `data.families`)."""
    return crowd_dense.make_scene(seed, detection_model, num_frames,
                                  scene_type=WalkingClearanceScene)
