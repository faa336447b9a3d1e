# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Evaluate the shipped learned models: ``evaluate_models [--json PATH]``.

- Motion GRU on the test subject (S11): mean per-joint error after 25 observed frames at
  40 / 200 / 400 ms (1 / 5 / 10 frames at 25 fps) against the zero-velocity baseline; the same
  on the Shelf actors' ground-truth motion (frames 300-450) where the Shelf data are present.
- Pose generator g on S11 poses (every 25th frame): completion error with 0 / 3 / 6 random
  joints missing and the spread of its samples.
- Subtraction network on held-out synthetic crops, and, where the Shelf data are present, on
  confidence maps rendered from the real Shelf OpenPose detections, removing one ground-truth
  actor at a time (sample clouds: ground truth plus 3 cm noise); the analytic fallback of
  core/subtraction.py is measured the same way for comparison.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import torch

from ..core.skeleton import JOINT_INDEX, NUM_JOINTS
from ..core.subtraction import AnalyticSubtractor
from ..data.paths import mocap_file, shelf_root
from ..models import mocap
from ..models.loading import DEFAULT_WEIGHTS, load_network
from ..models.motion_gru import evaluate_forecast, forecast_windows, GRUMotionModel, MotionGRU
from ..models.pose_generator import evaluate_generator
from ..models.subtraction_net import evaluate_subtraction, LearnedSubtractor

# Shelf ground-truth joint order (docs/data_formats.md): 0 R ankle, 1 R knee, 2 R hip, 3 L hip,
# 4 L knee, 5 L ankle, 6 R wrist, 7 R elbow, 8 R shoulder, 9 L shoulder, 10 L elbow, 11 L wrist.
_SHELF_GT_TO_MODEL = {'left_hip': 3, 'left_knee': 4, 'left_ankle': 5, 'right_hip': 2,
                      'right_knee': 1, 'right_ankle': 0, 'left_shoulder': 9, 'left_elbow': 10,
                      'left_wrist': 11, 'right_shoulder': 8, 'right_elbow': 7, 'right_wrist': 6}
PEAK_THRESHOLD = 0.3  # the official implementation's part-map peak threshold


def shelf_model_joints(gt_joints: np.ndarray, with_nose: bool = False) -> np.ndarray:
    """Shelf ground truth (15, 3) -> model joints (14, 3).

    The nose is not annotated: NaN, or with_nose, m + 2 (bottom of head - m) with m the
    shoulder centre (the inverse of the shared head convention bottom = m + 0.5 (nose - m)).
    """
    out = np.full((NUM_JOINTS, 3), np.nan)
    for name, index in _SHELF_GT_TO_MODEL.items():
        out[JOINT_INDEX[name]] = gt_joints[index]
    centre = 0.5 * (gt_joints[8] + gt_joints[9])
    out[JOINT_INDEX['neck']] = centre  # as in models/mocap.py
    if with_nose:
        out[JOINT_INDEX['nose']] = centre + 2 * (gt_joints[12] - centre)
    return out


def shelf_motion_sequences(root, min_frames=35):
    """Ground-truth tracks of the Shelf actors (frames 300-450) as (frames, 14, 3) runs."""
    from ..data.shelf import load_shelf
    truth = load_shelf(root).ground_truth
    frames = sorted(truth)
    actors = sorted({a for f in frames for a in truth[f].joints})
    runs = []
    for actor in actors:
        current = []
        for frame in frames + [None]:
            gt = truth.get(frame)
            if gt is not None and actor in gt.joints and gt.valid[actor].all():
                current.append(shelf_model_joints(gt.joints[actor], with_nose=True))
                continue
            if len(current) >= min_frames:
                runs.append(np.stack(current).astype(np.float32))
            current = []
    return runs


def evaluate_on_shelf(subtractors, root, frame_step=10, num_samples=100,
                      noise_m=0.03, match_px=20.0, seed=0):
    """Measure removed / kept peaks of each subtractor on maps rendered from Shelf detections.

    For every scored frame and camera the detections are rendered (data/render.py); each
    annotated actor in turn is removed using a sample cloud around its ground truth. A
    detection candidate (score >= PEAK_THRESHOLD) within match_px of the actor's projected joint
    is a target peak, any other candidate a neighbour. removed_fraction / kept_fraction: the
    share of confidence removed at target peaks / kept at neighbour peaks; target_peak_gone /
    neighbour_peak_kept: whether a local maximum >= PEAK_THRESHOLD is left within 1.5 cells.
    """
    from ..data.body25 import joint_candidates, to_part_fields
    from ..data.shelf import load_shelf
    dataset = load_shelf(root)
    rig = dataset.rig
    rng = np.random.default_rng(seed)
    totals = {name: np.zeros(4) for name in subtractors}
    counts = np.zeros(2)
    timing = {name: 0.0 for name in subtractors}
    calls = 0
    for index, frame in enumerate(dataset.frames):
        if frame not in dataset.ground_truth or index % frame_step:
            continue
        dets = dataset.frame_detections(index)
        fields = [to_part_fields(d, (cam.width, cam.height)) for d, cam in
                  zip(dets, rig.cameras)]
        conf = torch.from_numpy(np.stack([f.conf for f in fields]))
        stride = torch.tensor([f.stride for f in fields], dtype=torch.float32)
        candidates = [joint_candidates(d) for d in dets]   # [camera][joint] (n, 3) px
        gt = dataset.ground_truth[frame]
        for actor, joints in gt.joints.items():
            if not gt.valid[actor][:12].all():
                continue
            pose = shelf_model_joints(joints)
            samples = pose + rng.normal(scale=noise_m, size=(num_samples, NUM_JOINTS, 3))
            uv, _ = rig.project(samples)                          # (C, N, 14, 2), NaN nose
            centre_uv, _ = rig.project(pose)                      # (C, 14, 2)
            uv_t = torch.from_numpy(uv.astype(np.float32))
            outputs = {}
            for name, subtractor in subtractors.items():
                started = time.perf_counter()
                outputs[name] = subtractor.subtract(conf, uv_t, stride)
                timing[name] += time.perf_counter() - started
            calls += 1
            for cam in range(conf.shape[0]):
                for joint in range(NUM_JOINTS):
                    found = candidates[cam][joint]
                    if joint == JOINT_INDEX['nose'] or not len(found):
                        continue
                    found = found[found[:, 2] >= PEAK_THRESHOLD]
                    if not len(found):
                        continue
                    near = np.linalg.norm(found[:, :2] - centre_uv[cam, joint], axis=1) \
                        <= match_px
                    cells = np.round(found[:, :2] / float(stride[cam])).astype(int)
                    for name, out in outputs.items():
                        _score(totals[name], conf[cam, joint], out[cam, joint], cells, near)
                    counts += (near.sum(), (~near).sum())
    subtractor_metrics = {}
    for name in subtractors:
        removed, gone, kept, survived = totals[name]
        subtractor_metrics[name] = {
            'removed_fraction': removed / max(counts[0], 1),
            'target_peak_gone': gone / max(counts[0], 1),
            'kept_fraction': kept / max(counts[1], 1),
            'neighbour_peak_kept': survived / max(counts[1], 1),
            'ms_per_person': 1000 * timing[name] / max(calls, 1)}
    return {'target_peaks': int(counts[0]) // len(subtractors),
            'neighbour_peaks': int(counts[1]) // len(subtractors),
            'removals': calls, **subtractor_metrics}


def _score(total, before, after, cells, is_target):
    """Accumulate [removed, gone, kept, survived] for candidate peaks at (x, y) cells."""
    rows, cols = before.shape
    x = np.clip(cells[:, 0], 0, cols - 1)
    y = np.clip(cells[:, 1], 0, rows - 1)
    ratio = (after[y, x] / before[y, x].clamp_min(1e-6)).clamp(0, 1).numpy()
    pooled = torch.nn.functional.max_pool2d(after[None, None], 3, 1, 1)[0, 0]
    peaks = ((after >= pooled) & (after >= PEAK_THRESHOLD)).numpy()
    padded = np.pad(peaks, 1)
    # A peak survives when a local maximum is left within one cell (1.5-cell neighbourhood).
    alive = np.zeros(len(x), bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            alive |= padded[y + 1 + dy, x + 1 + dx]
    total[0] += (1 - ratio[is_target]).sum()
    total[1] += (~alive[is_target]).sum()
    total[2] += ratio[~is_target].sum()
    total[3] += alive[~is_target].sum()


def time_motion_step(widths=(64, 128, 256, 512), samples=(300, 1200), repeats=30):
    """Median milliseconds of one GRUMotionModel.predict step per (width, number of samples)."""
    timings = {}
    for width in widths:
        model = GRUMotionModel(MotionGRU(width), generator=torch.Generator().manual_seed(0))
        for count in samples:
            poses = torch.randn(count, NUM_JOINTS, 3)
            state = model.initial_state(poses)
            model.predict(poses, state)  # warm-up
            runs = []
            for _ in range(repeats):
                started = time.perf_counter()
                model.predict(poses, state)
                runs.append(time.perf_counter() - started)
            timings[f'{width}x{count}'] = 1000 * float(np.median(runs))
    return timings


def parser():
    """Command-line interface of evaluate_models."""
    top = argparse.ArgumentParser(prog='evaluate_models', description=__doc__.split('\n')[0])
    top.add_argument('--motion', default=DEFAULT_WEIGHTS['motion_gru'])
    top.add_argument('--generator', default=DEFAULT_WEIGHTS['pose_generator'])
    top.add_argument('--subtraction', default=DEFAULT_WEIGHTS['subtraction'])
    top.add_argument('--data', default=None,
                     help='positions .npz file (default: $MVBAYES_MOCAP_FILE, else '
                     'data/mocap/h36m_positions_25fps.npz; format: docs/data_formats.md)')
    top.add_argument('--test-groups', nargs='+', default=list(mocap.TEST_SUBJECTS))
    top.add_argument('--shelf', default=None,
                     help='Shelf folder (default: the bundled data/shelf; "" to skip)')
    top.add_argument('--seed', type=int, default=0)
    top.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    top.add_argument('--timing', action='store_true',
                     help='also time one GRU step for several widths (motion_step_ms)')
    top.add_argument('--json', help='write the figures to this JSON file')
    return top


def run(argv=None) -> dict:
    """Evaluate the models named on the command line argv; return the figures."""
    args = parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    args.data = str(mocap_file(args.data))
    if args.shelf is None:
        try:
            args.shelf = str(shelf_root())
        except ValueError:  # an installed copy without the bundled data: Shelf is skipped
            args.shelf = ''
    sequences = mocap.select(mocap.load_positions(args.data, args.test_groups),
                             args.test_groups)
    motion = load_network(args.motion, 'motion_gru')
    generator = load_network(args.generator, 'pose_generator')
    subtraction = load_network(args.subtraction, 'subtraction')
    result = {'test_groups': args.test_groups, 'data': os.path.basename(args.data)}
    windows = forecast_windows(sequences, warmup=25, horizon=10, spacing=25)
    result['motion'] = {'hparams': motion.hparams, 'windows': len(windows)}
    result.update(evaluate_forecast(motion, windows, warmup=25, seed=args.seed))
    if args.shelf and os.path.isdir(args.shelf):
        runs = shelf_motion_sequences(args.shelf)
        shelf_windows = forecast_windows(runs, warmup=25, horizon=10, spacing=5)
        result['shelf_motion'] = {'windows': len(shelf_windows), **evaluate_forecast(
            motion, shelf_windows, warmup=25, seed=args.seed)}
    if args.timing:
        result['motion_step_ms'] = time_motion_step()
    poses = np.concatenate([s[::25] for s in sequences])
    result['generator'] = {'hparams': generator.hparams, 'poses': len(poses)}
    result.update(evaluate_generator(generator, poses, seed=args.seed))
    result['subtraction'] = {'hparams': subtraction.hparams,
                             'synthetic': evaluate_subtraction(subtraction, 4000,
                                                               seed=args.seed + 1000)}
    if args.shelf and os.path.isdir(args.shelf):
        result['subtraction']['shelf'] = evaluate_on_shelf(
            {'learned': LearnedSubtractor(subtraction), 'analytic': AnalyticSubtractor()},
            args.shelf, seed=args.seed)
    else:
        result['subtraction']['shelf'] = f'not evaluated: no Shelf folder at {args.shelf!r}'
    # Headline figures of the issue at the top level of the subtraction entry.
    for key in ('removed_fraction', 'kept_fraction'):
        result['subtraction'][key] = result['subtraction']['synthetic'][key]
    text = json.dumps(result, indent=1)
    print(text)
    if args.json:
        with open(args.json, 'w') as handle:
            handle.write(text + '\n')
    return result


def main(argv=None) -> int:
    """Entry point of the evaluate_models console script (exit 2: missing or bad data)."""
    try:
        run(argv)
    except (FileNotFoundError, ValueError) as err:
        print(f'evaluate_models: error: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
