# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The 14-joint body model shared by the whole project.

Joint order is the order of the exporter's JSON and of every (..., 14, 3) array in the code.
Limbs are the part-affinity-field limbs of the model: every array with a limb axis uses this
order, and the part fields of every source (synthetic, Shelf BODY_25, COCO networks) are mapped
onto it.
"""

JOINT_NAMES = (
    'left_hip', 'left_knee', 'left_ankle',
    'right_hip', 'right_knee', 'right_ankle',
    'left_shoulder', 'left_elbow', 'left_wrist',
    'right_shoulder', 'right_elbow', 'right_wrist',
    'neck', 'nose',
)
NUM_JOINTS = len(JOINT_NAMES)
JOINT_INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}

LEFT_HIP = JOINT_INDEX['left_hip']
RIGHT_HIP = JOINT_INDEX['right_hip']
NECK = JOINT_INDEX['neck']
NOSE = JOINT_INDEX['nose']

# (from, to) joint pairs, OpenPose-style: a tree rooted at the neck plus the hip-hip bar,
# so that every joint is reached by at least one limb.
LIMB_JOINT_NAMES = (
    ('neck', 'right_shoulder'), ('right_shoulder', 'right_elbow'), ('right_elbow', 'right_wrist'),
    ('neck', 'left_shoulder'), ('left_shoulder', 'left_elbow'), ('left_elbow', 'left_wrist'),
    ('neck', 'right_hip'), ('right_hip', 'right_knee'), ('right_knee', 'right_ankle'),
    ('neck', 'left_hip'), ('left_hip', 'left_knee'), ('left_knee', 'left_ankle'),
    ('neck', 'nose'), ('left_hip', 'right_hip'),
)
LIMBS = tuple((JOINT_INDEX[a], JOINT_INDEX[b]) for a, b in LIMB_JOINT_NAMES)
NUM_LIMBS = len(LIMBS)
LIMB_NAMES = tuple(f'{a}-{b}' for a, b in LIMB_JOINT_NAMES)

# Plausible 3D limb lengths in metres (min, max), generous enough for children and for
# detector noise; used to drop limbs of unreasonable length when poses are assembled.
LIMB_LENGTH_RANGE = (
    (0.08, 0.35), (0.15, 0.45), (0.12, 0.45),
    (0.08, 0.35), (0.15, 0.45), (0.12, 0.45),
    (0.30, 0.80), (0.25, 0.65), (0.25, 0.65),
    (0.30, 0.80), (0.25, 0.65), (0.25, 0.65),
    (0.08, 0.40), (0.10, 0.45),
)
