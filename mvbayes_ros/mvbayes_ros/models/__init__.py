# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Learned models of the filter (torch) and the adapters to core/interfaces.py.

- mocap: the positions format for training data, the Human3.6M 17 -> 14 joint mapping, split.
- normalisation: Eq. 2-5 of the paper (hip-root centring and yaw normalisation).
- motion_gru: GRU motion model with MC dropout -> GRUMotionModel (MotionModel).
- pose_generator: pose generator g -> LearnedPoseGenerator (PoseGenerator).
- subtraction_net: confidence-subtraction network -> LearnedSubtractor (ConfidenceSubtractor).
- loading: weights files; load_motion_model, load_pose_generator, load_subtractor.
- train: the train_models command. Shipped weights: weights/, model cards: docs/models/.
"""
