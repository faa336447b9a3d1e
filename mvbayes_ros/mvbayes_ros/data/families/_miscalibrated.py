# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Shared by the miscalibrated families: the studio with a calibration a little off the truth."""
from .studio import make_studio_scene
from ..miscalibration import perturbed_rig
from ..synthetic import SyntheticScene

NUM_PEOPLE = 8
HALF_SIDE = 1.5  # a 3 x 3 m floor: 8 people, 1.1 m^2 each
ROTATION_DEG = (0.1, 0.2)
CENTRE_M = (0.005, 0.015)


def make_miscalibrated_scene(num_cameras: int, seed: int, detection_model: str,
                             num_frames: int) -> SyntheticScene:
    """Render the studio with the true rig; hand the tracker a perturbed one (`tracker_rig`)."""
    scene = make_studio_scene(num_people=NUM_PEOPLE, num_cameras=num_cameras,
                              num_frames=num_frames, seed=seed, half_side=HALF_SIDE,
                              detection_model=detection_model)
    scene.tracker_rig = perturbed_rig(scene.rig, seed, ROTATION_DEG, CENTRE_M)
    return scene


def extra_metrics(scene, truth, predictions) -> dict:
    """How far off the tracker's calibration is: reprojection error of the people, pixels."""
    import numpy as np
    from ..miscalibration import reprojection_error
    joints = np.concatenate([j.reshape(-1, 3) for _, j in truth if len(j)])
    error = reprojection_error(scene.rig, scene.tracker_rig, joints)
    return {'calibration_error_px_median': float(np.nanmedian(error)),
            'calibration_error_px_p90': float(np.nanpercentile(error, 90))}
