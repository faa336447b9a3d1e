# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Train the learned models: ``train_models {motion,generator,subtraction,all} [options]``.

Every run is reproducible from --seed (single-threaded CPU), writes a resumable checkpoint
``<out>/<model>.ckpt`` every --checkpoint-every steps (``--resume`` continues from it with the
same optimiser and random-number state, giving the same result as an uninterrupted run), and
finally writes the shippable weights ``<out>/<model>.pt`` and prints an evaluation on the
validation subject. Motion data come in the positions format of ``models.mocap`` (--data), so
AMASS, CMU or one's own capture can replace Human3.6M; --train-groups / --val-groups pick the
subjects (the first path component of each sequence key).
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch
from tqdm import tqdm

from . import mocap
from .loading import save_weights
from .motion_gru import evaluate_forecast, forecast_windows, MotionGRU
from .pose_generator import evaluate_generator, PoseGeneratorNet
from .subtraction_net import evaluate_subtraction, SubtractionNet, synthetic_batch
from ..data.paths import mocap_file

FILE_NAMES = {'motion': 'motion_gru', 'generator': 'pose_generator',
              'subtraction': 'subtraction'}
DEFAULTS = {  # per model; command-line options override them
    'motion': {'steps': 6000, 'width': 64, 'dropout': 0.5, 'batch': 64, 'lr': 1e-3,
               'huber_delta': 0.02},
    'generator': {'steps': 6000, 'width': 256, 'dropout': 0.5, 'batch': 256, 'lr': 1e-3,
                  'huber_delta': 0.1},
    'subtraction': {'steps': 4000, 'width': 8, 'dropout': 0.0, 'batch': 64, 'lr': 2e-3,
                    'huber_delta': 0.0},
}


def _build(kind, args):
    if kind == 'motion':
        return MotionGRU(width=args.width, dropout=args.dropout)
    if kind == 'generator':
        return PoseGeneratorNet(width=args.width, dropout=args.dropout)
    return SubtractionNet(base_channels=args.width, crop=args.crop, levels=args.levels)


def _optimiser(kind, network, args):
    # Paper: Adam 1e-3 / wd 1e-8 for the GRU; SGD 1e-3 / wd 1e-6 for g, replaced by Adam with
    # the same weight decay because SGD does not converge within a CPU budget of minutes.
    decay = {'motion': 1e-8, 'generator': 1e-6, 'subtraction': 0.0}[kind]
    return torch.optim.Adam(network.parameters(), lr=args.lr, weight_decay=decay)


class _Data:
    """Training / validation data of one model kind, drawn reproducibly."""

    def __init__(self, kind, args):
        self.kind = kind
        self.args = args
        if kind == 'subtraction':
            return
        sequences = mocap.load_positions(args.data, set(args.train_groups) | set(args.val_groups))
        self.train = mocap.select(sequences, args.train_groups)
        self.val = mocap.select(sequences, args.val_groups)
        length = args.warmup + args.free_steps + 1 if kind == 'motion' else 1
        self.sampler = mocap.WindowSampler(self.train, length)

    def batch(self, rng: np.random.Generator, generator: torch.Generator):
        if self.kind == 'subtraction':
            return synthetic_batch(self.args.batch, self.args.crop, generator)
        windows = torch.from_numpy(self.sampler.sample(self.args.batch, rng))
        windows = mocap.perturb_shape(windows, generator, self.args.shape_noise,
                                      self.args.scale_range)
        windows = mocap.augment(windows, generator)
        return windows if self.kind == 'motion' else windows[:, 0]


def _loss(kind, network, data, args, generator):
    if kind == 'motion':
        return network.rollout_loss(data, args.warmup, args.input_noise, generator,
                                    args.huber_delta)
    if kind == 'generator':
        return network.completion_loss(data, args.max_missing, args.input_noise, generator,
                                       args.huber_delta)
    conf, mask, target = data
    return network.loss(conf, mask, target)


def evaluate(kind, network, args, data=None):
    """Evaluate a network on the validation groups (or synthetic held-out maps)."""
    network.eval()
    if kind == 'subtraction':
        return evaluate_subtraction(network, num_crops=2000, seed=args.seed + 1)
    data = data or _Data(kind, args)
    if kind == 'motion':
        windows = forecast_windows(data.val, 25, 10, spacing=25)
        return evaluate_forecast(network, windows, warmup=25, seed=args.seed)
    poses = np.concatenate([s[::25] for s in data.val])
    return evaluate_generator(network, poses, seed=args.seed)


def train(kind, args):
    """Train one model kind; return (network, metrics)."""
    torch.set_num_threads(args.threads)
    os.makedirs(args.out, exist_ok=True)
    name = FILE_NAMES[kind]
    checkpoint_path = os.path.join(args.out, name + '.ckpt')
    torch.manual_seed(args.seed)
    network = _build(kind, args)
    optimiser = _optimiser(kind, network, args)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=args.steps)
    rng = np.random.default_rng(args.seed)
    generator = torch.Generator().manual_seed(args.seed)
    step, history, running = 0, [], None
    if args.resume and os.path.exists(checkpoint_path):
        saved = torch.load(checkpoint_path, weights_only=False)
        if saved['hparams'] != network.hparams or saved['steps'] != args.steps:
            raise ValueError(f'{checkpoint_path} was written with {saved["hparams"]}, '
                             f'{saved["steps"]} steps; this run asks for {network.hparams}, '
                             f'{args.steps} steps')
        network.load_state_dict(saved['state_dict'])
        optimiser.load_state_dict(saved['optimiser'])
        schedule.load_state_dict(saved['schedule'])
        rng.bit_generator.state = saved['numpy_rng']
        generator.set_state(saved['torch_rng'])
        step, history, running = saved['step'], saved['history'], saved['running']
        print(f'resumed {name} from step {step}', file=sys.stderr)
    data = _Data(kind, args)
    network.train()
    started = time.time()
    progress = tqdm(total=args.steps, initial=step, desc=f'train {name}', unit='step',
                    disable=args.quiet)
    running = None
    stop = args.steps if args.stop_after is None else min(args.steps, args.stop_after)
    while step < stop:
        loss = _loss(kind, network, data.batch(rng, generator), args, generator)
        optimiser.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(network.parameters(), 1.0)
        optimiser.step()
        schedule.step()
        step += 1
        running = loss.item() if running is None else 0.98 * running + 0.02 * loss.item()
        if step % 50 == 0:
            history.append((step, running))
            progress.set_postfix(loss=f'{running:.3g}')
        progress.update(1)
        if step % args.checkpoint_every == 0 or step == stop:
            torch.save({'hparams': network.hparams, 'steps': args.steps, 'step': step,
                        'state_dict': network.state_dict(),
                        'optimiser': optimiser.state_dict(), 'schedule': schedule.state_dict(),
                        'numpy_rng': rng.bit_generator.state, 'torch_rng': generator.get_state(),
                        'history': history, 'running': running}, checkpoint_path + '.tmp')
            os.replace(checkpoint_path + '.tmp', checkpoint_path)
    progress.close()
    if step < args.steps:
        print(f'stopped {name} at step {step} of {args.steps}; continue with --resume',
              file=sys.stderr)
        return network, None
    metrics = evaluate(kind, network, args, data)
    training = {'steps': args.steps, 'batch': args.batch, 'lr': args.lr, 'seed': args.seed,
                'huber_delta': args.huber_delta, 'input_noise': args.input_noise,
                'shape_noise': args.shape_noise, 'scale_range': args.scale_range,
                'seconds_this_run': round(time.time() - started, 1),
                'final_loss': running, 'loss_history': history[-20:]}
    if kind != 'subtraction':
        training.update(data=os.path.basename(args.data), train_groups=list(args.train_groups),
                        val_groups=list(args.val_groups))
    save_weights(os.path.join(args.out, name + '.pt'), name, network, metrics, training)
    print(json.dumps({name: {'validation': metrics, 'final_loss': running}}, indent=1))
    return network, metrics


def parser() -> argparse.ArgumentParser:
    """Command-line interface of train_models."""
    top = argparse.ArgumentParser(prog='train_models', description=__doc__.split('\n')[0])
    top.add_argument('model', choices=('motion', 'generator', 'subtraction', 'all'))
    top.add_argument('--steps', type=int, help='optimiser steps (default per model)')
    top.add_argument('--width', type=int, help='GRU units / hidden units of g / base channels')
    top.add_argument('--dropout', type=float, help='MC-dropout probability (motion, generator)')
    top.add_argument('--batch', type=int, help='batch size (default per model)')
    top.add_argument('--lr', type=float, help='Adam learning rate (default per model)')
    top.add_argument('--huber-delta', type=float, help='Huber loss threshold (m)')
    top.add_argument('--seed', type=int, default=0)
    top.add_argument('--out', default='models_out', help='output directory')
    top.add_argument('--resume', action='store_true', help='continue from <out>/<model>.ckpt')
    top.add_argument('--data', default=None,
                     help='positions .npz file (default: $MVBAYES_MOCAP_FILE, else '
                     'data/mocap/h36m_positions_25fps.npz; format: docs/data_formats.md)')
    top.add_argument('--train-groups', nargs='+', default=list(mocap.TRAIN_SUBJECTS))
    top.add_argument('--val-groups', nargs='+', default=list(mocap.VALIDATION_SUBJECTS))
    top.add_argument('--warmup', type=int, default=15, help='motion: teacher-forced frames')
    top.add_argument('--free-steps', type=int, default=10,
                     help='motion: free-running frames after the warm-up')
    top.add_argument('--input-noise', type=float, default=0.01,
                     help='std (m) of noise added to input poses')
    top.add_argument('--shape-noise', type=float, default=0.03,
                     help='std (m) of constant per-joint body-frame offsets per window')
    top.add_argument('--scale-range', type=float, default=0.1,
                     help='random body size: scale in [1 - r, 1 + r] per window')
    top.add_argument('--max-missing', type=int, default=8, help='generator: joints removed')
    top.add_argument('--crop', type=int, default=16, help='subtraction: crop size (cells)')
    top.add_argument('--levels', type=int, default=2, help='subtraction: stride-2 stages')
    top.add_argument('--checkpoint-every', type=int, default=500)
    top.add_argument('--stop-after', type=int,
                     help='stop (with a checkpoint) after this many steps; --resume continues')
    top.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    top.add_argument('--quiet', action='store_true', help='no progress bar')
    return top


def run(argv=None) -> dict:
    """Train the models named on the command line argv; return their evaluation figures."""
    args = parser().parse_args(argv)
    kinds = ('motion', 'generator', 'subtraction') if args.model == 'all' else (args.model,)
    if any(kind != 'subtraction' for kind in kinds):  # subtraction trains on synthetic crops
        args.data = str(mocap_file(args.data))
    given = {k: getattr(args, k) for k in DEFAULTS['motion']}
    results = {}
    for kind in kinds:
        for key, value in DEFAULTS[kind].items():
            setattr(args, key, value if given[key] is None else given[key])
        if args.steps < 1 or args.batch < 1:
            raise SystemExit('--steps and --batch must be positive')
        results[kind] = train(kind, args)[1]
    return results


def main(argv=None) -> int:
    """Entry point of the train_models console script (exit 2: missing or bad data)."""
    try:
        run(argv)
    except (FileNotFoundError, ValueError) as err:
        print(f'train_models: error: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
