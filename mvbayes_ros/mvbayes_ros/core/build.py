# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Build a tracker from a flat parameter dictionary (the node's parameters, a benchmark's flags).

Keys: every `TrackerConfig` field, plus the model choices below. Unknown keys are an error, so a
typo in a YAML file or on a command line does not silently fall back to a default.
"""
from dataclasses import fields
from typing import Any, Dict

import torch

from .cameras import CameraRig
from .generation import GaussianPoseGenerator
from .motion import ConstantVelocityMotion, GaussianMotion, ZeroVelocityMotion
from .subtraction import AnalyticSubtractor
from .tracker import Tracker, TrackerConfig

MODEL_PARAMETERS = {
    'motion_model': ('gru', "prediction model: 'gru' (learned, MC dropout), 'zero_velocity' or "
                            "'gaussian' (the paper's ablations), 'constant_velocity'"),
    'motion_model_path': ('', 'GRU weights file; empty: the shipped weights'),
    'gaussian_motion_std': (0.02, "per-joint std in metres of the 'gaussian' and "
                                  "'constant_velocity' motion models"),
    'motion_dropout': (-1.0, 'MC dropout rate of the GRU at inference; -1: the trained rate, '
                             '0: no dropout (deterministic forecasts, an ablation)'),
    'pose_generator': ('learned', "generator g of new tracks: 'learned' (dropout network) or "
                                  "'gaussian' (template completion + Gaussian noise)"),
    'pose_generator_path': ('', 'generator weights file; empty: the shipped weights'),
    'generator_dropout': (-1.0, 'dropout rate of the generator g at inference; -1: the '
                                'trained rate'),
    'subtractor': ('analytic', "confidence subtraction: 'analytic' (mask around the projected "
                               "samples) or 'learned' (the subtraction network)"),
    'subtraction_model_path': ('', 'subtraction-network weights file; empty: the shipped weights'),
    'device': ('cpu', "torch device, e.g. 'cpu' or 'cuda:0'"),
    'num_threads': (1, "torch intra-op threads (also the 2D network's in input_mode images); "
                       "0 keeps torch's default of one per core, which a busy machine "
                       'oversubscribes (on two loaded cores 5-12x slower than 1, '
                       'docs/bounded_input.md)'),
    'seed': (0, 'random seed; the same seed and input give the same tracks'),
}

CHOICES = {
    'motion_model': ('gru', 'zero_velocity', 'gaussian', 'constant_velocity'),
    'pose_generator': ('learned', 'gaussian'),
    'subtractor': ('analytic', 'learned'),
}


def default_parameters() -> Dict[str, Any]:
    """Every parameter build_tracker understands, with its default."""
    params = {f.name: f.default for f in fields(TrackerConfig)}
    params.update({name: default for name, (default, _) in MODEL_PARAMETERS.items()})
    return params


def build_tracker(rig: CameraRig, params: Dict[str, Any] = None) -> Tracker:
    """Create a Tracker for `rig`; `params` overrides any subset of default_parameters()."""
    merged = default_parameters()
    unknown = set(params or {}) - set(merged)
    if unknown:
        raise ValueError(f'unknown tracker parameters: {sorted(unknown)}')
    merged.update(params or {})
    for key, options in CHOICES.items():
        if merged[key] not in options:
            raise ValueError(f'{key} must be one of {options}, got {merged[key]!r}')
    config = TrackerConfig(**{f.name: merged[f.name] for f in fields(TrackerConfig)})
    if merged['num_threads']:
        torch.set_num_threads(int(merged['num_threads']))
    device = torch.device(merged['device'])
    motion, generator, subtractor = _models(merged, config, device)
    return Tracker(rig, config, motion, generator, subtractor, device, int(merged['seed']))


def _models(params, config, device):
    # The learned models import the models package (and load weights) only when chosen.
    if params['motion_model'] == 'gru':
        from ..models.loading import load_motion_model
        motion = load_motion_model(params['motion_model_path'] or None, device)
        if params['motion_dropout'] >= 0:
            motion.network.dropout = float(params['motion_dropout'])
            motion.stochastic = params['motion_dropout'] > 0
    elif params['motion_model'] == 'gaussian':
        motion = GaussianMotion(float(params['gaussian_motion_std']))
    elif params['motion_model'] == 'constant_velocity':
        motion = ConstantVelocityMotion(float(params['gaussian_motion_std']))
    else:
        motion = ZeroVelocityMotion()
    if params['pose_generator'] == 'learned':
        from ..models.loading import load_pose_generator
        generator = load_pose_generator(params['pose_generator_path'] or None, device)
        if params['generator_dropout'] >= 0:
            generator.network.dropout = float(params['generator_dropout'])
    else:
        generator = GaussianPoseGenerator()
    if params['subtractor'] == 'learned':
        from ..models.loading import load_subtractor
        subtractor = load_subtractor(params['subtraction_model_path'] or None, device)
    else:
        subtractor = AnalyticSubtractor(config.subtraction_radius_px)
    return motion, generator, subtractor
