# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Save and load the learned models' weights files.

A weights file is a torch pickle of plain data (loaded with weights_only=True):
``{'format': FORMAT, 'model': 'motion_gru' | 'pose_generator' | 'subtraction',
'hparams': {...architecture...}, 'state_dict': {...}, 'metrics': {...}, 'training': {...}}``.
The architecture is rebuilt from 'hparams', so a file carries everything needed to use it.
"""
import os
from typing import Dict, Optional

import torch

from .motion_gru import GRUMotionModel, MotionGRU
from .pose_generator import LearnedPoseGenerator, PoseGeneratorNet
from .subtraction_net import LearnedSubtractor, SubtractionNet

FORMAT = 'mvbayes_ros.models/1'
WEIGHTS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'weights')
NETWORKS = {'motion_gru': MotionGRU, 'pose_generator': PoseGeneratorNet,
            'subtraction': SubtractionNet}
DEFAULT_WEIGHTS = {name: os.path.join(WEIGHTS_DIR, name + '.pt') for name in NETWORKS}


def save_weights(path: str, name: str, network: torch.nn.Module, metrics: Dict,
                 training: Dict):
    """Write a weights file for `network` (a NETWORKS[name] instance)."""
    if name not in NETWORKS or not isinstance(network, NETWORKS[name]):
        raise ValueError(f'cannot save a {type(network).__name__} as {name!r}')
    state = {k: v.detach().cpu().clone() for k, v in network.state_dict().items()}
    torch.save({'format': FORMAT, 'model': name, 'hparams': dict(network.hparams),
                'state_dict': state, 'metrics': metrics, 'training': training}, path)


def read_weights(path: str, name: str) -> Dict:
    """Read and check the weights file of model `name`; return its dictionary."""
    if not os.path.isfile(path):
        raise FileNotFoundError(
            f'{name} weights file not found: {path} (ship it in models/weights/ or train one '
            f'with "train_models {_train_command(name)} --out DIR")')
    try:
        saved = torch.load(path, map_location='cpu', weights_only=True)
    except Exception as error:  # torch raises several unrelated types for a bad file
        raise ValueError(f'{path} is not a readable weights file: {error}') from error
    if not isinstance(saved, dict) or saved.get('format') != FORMAT:
        raise ValueError(f'{path} is not a mvbayes_ros weights file (expected format {FORMAT})')
    if saved.get('model') != name:
        raise ValueError(f'{path} holds {saved.get("model")!r} weights, expected {name!r}')
    return saved


def load_network(path: str, name: str, device='cpu') -> torch.nn.Module:
    """Rebuild network `name` from its weights file, on `device`, in eval mode."""
    saved = read_weights(path, name)
    try:
        network = NETWORKS[name](**saved['hparams'])
    except (TypeError, ValueError) as error:
        raise ValueError(f'{path}: hyper-parameters {saved["hparams"]} do not fit the '
                         f'{name} architecture: {error}') from error
    try:
        network.load_state_dict(saved['state_dict'])
    except RuntimeError as error:
        raise ValueError(f'{path}: weights do not match the {name} architecture '
                         f'{saved["hparams"]}: {error}') from error
    return network.to(device).eval()


def load_motion_model(path: Optional[str] = None, device='cpu',
                      generator: Optional[torch.Generator] = None) -> GRUMotionModel:
    """Load the GRU motion model (core.interfaces.MotionModel); default: shipped weights."""
    path = path or DEFAULT_WEIGHTS['motion_gru']
    return GRUMotionModel(load_network(path, 'motion_gru', device), device, generator)


def load_pose_generator(path: Optional[str] = None, device='cpu',
                        generator: Optional[torch.Generator] = None) -> LearnedPoseGenerator:
    """Load the pose generator g (core.interfaces.PoseGenerator); default: shipped weights."""
    path = path or DEFAULT_WEIGHTS['pose_generator']
    return LearnedPoseGenerator(load_network(path, 'pose_generator', device), device, generator)


def load_subtractor(path: Optional[str] = None, device='cpu') -> LearnedSubtractor:
    """Load the confidence-subtraction network (core.interfaces.ConfidenceSubtractor)."""
    path = path or DEFAULT_WEIGHTS['subtraction']
    return LearnedSubtractor(load_network(path, 'subtraction', device), device)


def _train_command(name: str) -> str:
    return {'motion_gru': 'motion', 'pose_generator': 'generator'}.get(name, name)
