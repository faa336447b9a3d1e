# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Frame time and memory of the core tracker under hostile part fields (issue 19).

    python -m mvbayes_ros.tools.hostile_input_benchmark [--frames 3] [--warmup 10]
        [--variants clean,saturated_one,...] [--param name=value ...] [--timeout 300]

On the bundled Shelf session (5 cameras, 1032 x 776, stride 8, uint8-quantised as in a bag),
the tracker first runs `--warmup` real frames (it then tracks the people), then `--frames`
frames in which some cameras send hostile maps instead of their own:

- saturated_*: every confidence and PAF byte 255 (as a stuck encoder would send),
- noise_*: uniform random bytes,
- constant_*: every confidence 0.5 and PAFs 0,
- scattered_*: the worst input the plausibility check lets through: per joint map 23 random
  Gaussian blobs of height 1 (the check allows a mean of 24), every PAF byte 255,
- `*_one`: camera 0 only (the others keep their real fields); `*_all`: every camera.

Each variant runs in its own process, so that the peak resident memory (ru_maxrss) is its own;
it prints one line per variant: the slowest hostile step (ms), the resident memory before and
at the peak of the hostile steps (MB), the tracks reported after the last step and the cameras
the tracker rejected. A variant that exceeds `--timeout` s, or fails, says so.
"""
import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

from .cli_params import add_param_argument, parse_params

VARIANTS = ('clean', 'saturated_one', 'noise_one', 'constant_one', 'scattered_one',
            'saturated_all', 'noise_all', 'constant_all', 'scattered_all')
SCATTERED_BLOBS = 23


def hostile_fields(kind: str, like, rng):
    """One camera's hostile PartFields shaped like `like` (decoded as from uint8)."""
    from ..core.fields import decode_uint8, PartFields
    if kind == 'saturated':
        conf_q = np.full(like.conf.shape, 255, np.uint8)
        paf_q = np.full(like.paf.shape, 255, np.uint8)
    elif kind == 'noise':
        conf_q = rng.integers(0, 256, like.conf.shape, dtype=np.uint8)
        paf_q = rng.integers(0, 256, like.paf.shape, dtype=np.uint8)
    elif kind == 'constant':
        conf_q = np.full(like.conf.shape, 128, np.uint8)
        paf_q = np.full(like.paf.shape, 128, np.uint8)
    elif kind == 'scattered':
        from ..core.fields import encode_uint8
        from ..data.render import render_confidence
        h, w = like.conf.shape[1:]
        size = (int(w * like.stride), int(h * like.stride))
        blobs = [np.column_stack([rng.uniform(0, size[0], SCATTERED_BLOBS),
                                  rng.uniform(0, size[1], SCATTERED_BLOBS),
                                  np.ones(SCATTERED_BLOBS)]) for _ in range(len(like.conf))]
        conf = render_confidence(blobs, size, like.stride)[:, :h, :w]
        conf_q, _ = encode_uint8(PartFields(conf, like.paf, like.stride))
        paf_q = np.full(like.paf.shape, 255, np.uint8)
    else:
        raise ValueError(f'unknown hostile kind {kind!r}')
    return PartFields(decode_uint8(conf_q, False), decode_uint8(paf_q, True), like.stride)


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_variant(variant: str, frames: int, warmup: int, params: dict) -> dict:
    """Run one variant in this process; return its measurements."""
    from ..core.build import build_tracker
    from ..core.fields import FrameFields
    from ..data import bags
    from ..data.paths import data_root
    from .benchmark_datasets import quantise_uint8
    source = bags.ShelfSource(data_root() / 'shelf')
    tracker = build_tracker(source.rig, dict(params))
    rng = np.random.default_rng(0)

    def real(index):
        return [quantise_uint8(f) for f in source.part_fields(index)]

    for index in range(warmup):
        tracker.step(FrameFields.stack(real(index), stamp=index / 25.0))
    before = _rss_mb()
    kind, _, which = variant.partition('_')
    slowest, rejected = 0.0, {}
    estimates = []
    for index in range(warmup, warmup + frames):
        fields = real(index)
        if variant != 'clean':
            hostile = range(len(fields)) if which == 'all' else [0]
            for c in hostile:
                fields[c] = hostile_fields(kind, fields[c], rng)
        began = time.perf_counter()
        estimates = tracker.step(FrameFields.stack(fields, stamp=index / 25.0))
        slowest = max(slowest, time.perf_counter() - began)
        rejected.update(getattr(tracker, 'rejected_cameras', {}) or {})
    return {'variant': variant, 'slowest_ms': 1000.0 * slowest, 'rss_before_mb': before,
            'rss_peak_mb': _rss_mb(), 'tracks': len(estimates),
            'confirmed': sum(e.state == 'confirmed' for e in estimates),
            'rejected': {str(k): v[0] for k, v in rejected.items()}}


def main(argv=None):
    """Run every variant in a child process and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--frames', type=int, default=3, help='hostile frames per variant')
    parser.add_argument('--warmup', type=int, default=10, help='real frames first')
    parser.add_argument('--variants', default=','.join(VARIANTS))
    add_param_argument(parser)
    parser.add_argument('--timeout', type=float, default=300.0, help='s per variant')
    parser.add_argument('--child', default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    params = parse_params(args.param)
    if args.child:
        print(json.dumps(run_variant(args.child, args.frames, args.warmup, params)))
        return 0
    for variant in args.variants.split(','):
        command = [sys.executable, '-m', 'mvbayes_ros.tools.hostile_input_benchmark',
                   '--child', variant, '--frames', str(args.frames), '--warmup',
                   str(args.warmup)] + [f'--param={p}' for p in args.param]
        began = time.perf_counter()
        try:
            done = subprocess.run(command, capture_output=True, text=True,
                                  timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f'{variant:14s} TIMEOUT after {args.timeout:.0f} s', flush=True)
            continue
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ['?'])[-1]
            print(f'{variant:14s} FAILED after {time.perf_counter() - began:.1f} s: {tail}',
                  flush=True)
            continue
        result = json.loads(done.stdout.strip().splitlines()[-1])
        print(f'{variant:14s} slowest step {result["slowest_ms"]:9.1f} ms   RSS '
              f'{result["rss_before_mb"]:7.1f} -> {result["rss_peak_mb"]:7.1f} MB   tracks '
              f'{result["tracks"]} ({result["confirmed"]} confirmed)   rejected '
              f'{result["rejected"] or "-"}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
