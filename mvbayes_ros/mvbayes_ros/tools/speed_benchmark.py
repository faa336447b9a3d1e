# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Per-frame cost of the tracker versus the number of people and cameras.

For every (people, cameras) setting a synthetic studio scene (ring of cameras, 1032 x 776 images,
part fields at stride 8, occlusion between people) is rendered frame by frame, outside the timed
window, with the real Shelf detection statistics (`--detections shelf_measured`, the default:
misses, false peaks, cross-person limb scores) and a shelf-like occluder that hides each
person's lower body from `--hidden-views` cameras (default 3), so that, as on Shelf, some joint
of some person is seen by fewer than two views in almost every frame and the detection-driven
stages (proposals, initialisation on unexplained peaks) run as on real data
(`--detections synthetic --hidden-views 0`: the scenes of earlier records). The tracker built
at its default settings steps through it; the first frames, in
which everybody is initialised, are a warm-up and not timed. Printed: the median per-frame time
of predict + update + initialise, split by stage (`tracker.last_stage_ms`), the number of tracks
alive, an arithmetic floor (motion-model FLOPs and bilinear lookups at this machine's measured
rates), the machine's core count and, per camera count, the least-squares per-additional-person
slope and how linear it stays.

    speed_benchmark [--quick] [--json PATH] [--people 1 2 4] [--cameras 5] [--param name:=value]
                    [--detections shelf_measured|synthetic] [--hidden-views 2]
"""
import argparse
import json
import os
import platform
import statistics
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np
import torch

from .cli_params import add_param_argument, parse_params
from ..core.build import build_tracker
from ..core.fields import FrameFields
from ..core.skeleton import JOINT_INDEX, NUM_JOINTS, NUM_LIMBS
from ..data.synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene

PEOPLE = (1, 2, 4, 8, 16)
CAMERAS = (3, 5, 8)
QUICK_PEOPLE = (1, 4)
QUICK_CAMERAS = (5,)
IMAGE_SIZE = (1032, 776)  # Shelf
STRIDE = 8
DETECTIONS = ('shelf_measured', 'synthetic')


def make_tracker(rig, params: Optional[dict] = None):
    """Build the tracker the node uses, from a parameter dict (defaults when empty)."""
    return build_tracker(rig, dict(params or {}))


def studio_layout(num_people: int):
    """Return (floor half-side m, camera ring radius m) with room for `num_people`."""
    half_side = max(1.8, 0.65 * np.sqrt(num_people))  # about 1.7 m^2 of floor per person
    return half_side, half_side + 2.7


def make_scene(num_people: int, num_cameras: int, num_frames: int, seed: int = 0,
               detections: str = DETECTIONS[0]):
    """Render the benchmark scene: people present throughout, `detections` as the model."""
    half_side, radius = studio_layout(num_people)
    rig = make_ring_rig(num_cameras, radius=radius, image_size=IMAGE_SIZE)
    config = SceneConfig(num_people=num_people, num_frames=num_frames, stride=STRIDE,
                         volume=((-half_side, half_side), (-half_side, half_side)),
                         noise=NoiseConfig.realistic(), detection_model=detections)
    return rig, SyntheticScene(rig, config, seed=seed)


# Joints a shelf-like occluder hides (the lower body, as Shelf's shelf does from some views).
LOWER_BODY = tuple(JOINT_INDEX[name] for name in (
    'left_hip', 'right_hip', 'left_knee', 'right_knee', 'left_ankle', 'right_ankle'))


class ShelfOcclusion:
    """Hide every person's lower body from `hidden_views` cameras, as a shelf would.

    On Shelf, the shelf and the other people hide part of a body from some of the five
    cameras for long spells: its lower joints are seen by two or three views, so that with
    the detector's misses some joint of some person is seen by fewer than two views in
    almost every frame. Each person gets a fixed random set of cameras; in those, the
    confidence maps of the lower-body joints are cleared around the person's projections
    (the limb scores, which multiply both ends' confidences, go with them).
    """

    def __init__(self, rig, num_people: int, hidden_views: int, seed: int = 0,
                 radius_cells: int = 3):
        """Draw each person's hidden cameras (at most all but two of the rig)."""
        hidden_views = max(0, min(hidden_views, len(rig) - 2))
        rng = np.random.default_rng(seed)
        self.rig = rig
        self.hidden = [rng.choice(len(rig), hidden_views, replace=False)
                       for _ in range(num_people)]
        self.radius = radius_cells

    def apply(self, frame):
        """Return the frame's fields with the hidden joints cleared (a copy)."""
        fields = frame.fields
        conf = fields.conf.copy()
        height, width = conf.shape[-2:]
        uv, depth = self.rig.project(frame.joints.reshape(-1, 3))
        uv = uv.reshape(len(self.rig), len(frame.person_ids), NUM_JOINTS, 2)
        r = self.radius
        for person, pid in enumerate(frame.person_ids):
            for camera in self.hidden[int(pid) % len(self.hidden)]:
                for joint in LOWER_BODY:
                    x, y = np.round(uv[camera, person, joint] / fields.stride[camera])
                    if not (np.isfinite(x) and np.isfinite(y)):
                        continue
                    x, y = int(x), int(y)
                    conf[camera, joint, max(0, y - r):min(height, y + r + 1),
                         max(0, x - r):min(width, x + r + 1)] = 0.0
        return FrameFields(conf, fields.paf, fields.stride, fields.present, fields.stamp)


def run_setting(num_people: int, num_cameras: int, frames: int = 30, warmup: int = 5,
                params: Optional[dict] = None, seed: int = 0,
                throughput: Optional[dict] = None, detections: str = DETECTIONS[0],
                hidden_views: int = 0) -> dict:
    """Time `frames` tracker steps after `warmup` untimed ones; return the JSON record."""
    rig, scene = make_scene(num_people, num_cameras, warmup + frames, seed, detections)
    occlusion = ShelfOcclusion(rig, num_people, hidden_views, seed) if hidden_views else None
    tracker = make_tracker(rig, params)
    totals: List[float] = []
    stages: Dict[str, List[float]] = {}
    tracks: List[int] = []
    for index in range(len(scene)):
        frame = scene.frame(index)    # rendered outside the timed window
        fields = frame.fields if occlusion is None else occlusion.apply(frame)
        start = time.perf_counter()
        estimates = tracker.step(fields)
        elapsed = 1000.0 * (time.perf_counter() - start)
        if index < warmup:
            continue
        totals.append(elapsed)
        tracks.append(len(estimates))
        for name, value in (getattr(tracker, 'last_stage_ms', None) or {}).items():
            stages.setdefault(name, []).append(float(value))
    record = {'people': num_people, 'cameras': num_cameras, 'detections': detections,
              'hidden_views': hidden_views,
              'samples': int(tracker.config.num_samples),
              'median_ms': statistics.median(totals),
              'stage_ms': {name: statistics.median(values) for name, values in stages.items()},
              'p90_ms': float(np.percentile(totals, 90)), 'frames': len(totals),
              'median_tracks': statistics.median(tracks)}
    if throughput is not None:
        record['floor'] = arithmetic_floor(tracker, num_people, num_cameras, throughput)
    return record


def module_parameters(model) -> int:
    """Count the weights of the torch modules a model is or wraps (0 for non-learned ones)."""
    if isinstance(model, torch.nn.Module):
        return sum(p.numel() for p in model.parameters())
    members = vars(model).values() if hasattr(model, '__dict__') else ()
    return sum(module_parameters(m) for m in members if isinstance(m, torch.nn.Module))


def measure_throughput(repeats: int = 5) -> dict:
    """Measure this machine's dense GEMM rate and bilinear lookup cost (single process)."""
    weights = torch.randn(256, 1024)
    batch = torch.randn(2048, 256)
    planes = torch.rand(5 * 14, 1, 97, 129)
    grid = torch.rand(5 * 14, 1, 16384, 2) * 2 - 1  # about a million lookups, as per person

    def best_time(work):
        work()  # first call allocates
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            work()
            times.append(time.perf_counter() - start)
        return min(times)

    with torch.no_grad():
        gemm = best_time(lambda: batch @ weights)
        lookup = best_time(lambda: torch.nn.functional.grid_sample(
            planes, grid, mode='bilinear', align_corners=True))
    return {'gflops': 2 * batch.shape[0] * weights.numel() / gemm / 1e9,
            'ns_per_lookup': 1e9 * lookup / grid[..., 0].numel()}


def arithmetic_floor(tracker, num_people: int, num_cameras: int, throughput: dict) -> dict:
    """Lower bound on the per-frame time from the work the filter must do at least.

    Motion: 2 FLOPs per model weight and sample (dense layers and GRU cells). Lookups: per
    sample and camera, the 14 joint confidences and the PAF line integrals (2 channels at
    `paf_samples` points per limb); refinement adds the joint confidences of every candidate.
    Initialisation and Python overhead are not counted.
    """
    cfg = tracker.config
    samples = num_people * cfg.num_samples
    motion_flops = 2.0 * module_parameters(tracker.motion) * samples
    update = samples * num_cameras * (NUM_JOINTS + 2 * NUM_LIMBS * cfg.paf_samples)
    refine = samples * num_cameras * NUM_JOINTS * cfg.refine_samples if cfg.refinement else 0
    motion_ms = motion_flops / (throughput['gflops'] * 1e9) * 1e3
    lookup_ms = (update + refine) * throughput['ns_per_lookup'] * 1e-6
    return {'motion_gflop': motion_flops / 1e9, 'lookups': int(update + refine),
            'motion_ms': motion_ms, 'lookup_ms': lookup_ms, 'floor_ms': motion_ms + lookup_ms}


def person_slope(records: Sequence[dict], num_cameras: int) -> Optional[dict]:
    """Least-squares fit median_ms = a + b * people for one camera count.

    Also reports the slopes of the lower and upper halves of the people range: a linear cost
    has them close to each other.
    """
    rows = sorted((r['people'], r['median_ms']) for r in records if r['cameras'] == num_cameras)
    if len(rows) < 2:
        return None
    people, ms = np.array(rows, float).T
    slope, intercept = np.polyfit(people, ms, 1)
    fitted = intercept + slope * people
    spread = ((ms - ms.mean()) ** 2).sum()
    r2 = 1.0 - ((ms - fitted) ** 2).sum() / spread if spread > 0 else 1.0
    out = {'cameras': num_cameras, 'slope_ms_per_person': float(slope),
           'intercept_ms': float(intercept), 'r2': float(r2)}
    if len(rows) >= 4:
        half = len(rows) // 2
        out['slope_low'] = float(np.polyfit(people[:half + 1], ms[:half + 1], 1)[0])
        out['slope_high'] = float(np.polyfit(people[half:], ms[half:], 1)[0])
    return out


def machine() -> dict:
    """Describe the CPU budget the numbers were measured with."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        usable = os.cpu_count()
    return {'cpu_count': os.cpu_count(), 'usable_cores': usable,
            'torch_threads': torch.get_num_threads(), 'torch': torch.__version__,
            'python': platform.python_version(), 'processor': platform.processor()}


def format_table(records: Sequence[dict]) -> str:
    """Return one line per setting: total and per-stage medians."""
    stage_names = []
    for record in records:
        stage_names += [s for s in record['stage_ms'] if s not in stage_names]
    head = f'{"people":>6}{"cams":>5}{"samples":>8}{"median":>9}{"p90":>8}{"floor":>8}' \
        f'{"tracks":>7}  ' + ''.join(f'{name:>11}' for name in stage_names)
    lines = [head + '   (ms)']
    for r in records:
        stages = ''.join(f'{r["stage_ms"].get(name, float("nan")):>11.1f}'
                         for name in stage_names)
        floor = r.get('floor', {}).get('floor_ms', float('nan'))
        lines.append(f'{r["people"]:>6}{r["cameras"]:>5}{r["samples"]:>8}{r["median_ms"]:>9.1f}'
                     f'{r["p90_ms"]:>8.1f}{floor:>8.1f}{r["median_tracks"]:>7.1f}  {stages}')
    return '\n'.join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the benchmark grid and print (and optionally write) the results."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true',
                        help=f'people {QUICK_PEOPLE}, cameras {QUICK_CAMERAS}, 10 frames')
    parser.add_argument('--people', type=int, nargs='+', help=f'default {PEOPLE}')
    parser.add_argument('--cameras', type=int, nargs='+', help=f'default {CAMERAS}')
    parser.add_argument('--frames', type=int, help='timed frames per setting (default 30)')
    parser.add_argument('--warmup', type=int, default=5, help='untimed first frames')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--threads', type=int, help='torch intra-op threads')
    parser.add_argument('--detections', choices=DETECTIONS, default=DETECTIONS[0],
                        help='detection model of the scenes (default %(default)s: the real '
                        "Shelf statistics; 'synthetic': the plain noise of earlier records)")
    add_param_argument(parser)
    parser.add_argument('--hidden-views', type=int, default=3,
                        help="cameras a shelf-like occluder hides each person's lower body "
                        'from (default %(default)s; 0: none; at most all but two)')
    parser.add_argument('--json', metavar='PATH', help='write the records as a JSON list')
    args = parser.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    people = args.people or (QUICK_PEOPLE if args.quick else PEOPLE)
    cameras = args.cameras or (QUICK_CAMERAS if args.quick else CAMERAS)
    frames = args.frames or (10 if args.quick else 30)
    try:
        params = parse_params(args.param)
    except ValueError as err:
        parser.error(str(err))

    info = machine()
    print(f'machine: {info["cpu_count"]} cores ({info["usable_cores"]} usable), torch '
          f'{info["torch"]} with {info["torch_threads"]} threads, python {info["python"]}')
    print(f'images {IMAGE_SIZE[0]}x{IMAGE_SIZE[1]}, stride {STRIDE}, {frames} timed frames '
          f'after {args.warmup} warm-up frames per setting, {args.detections} detections, '
          f'lower body hidden from {args.hidden_views} cameras')
    throughput = measure_throughput()
    print(f'arithmetic floor from measured rates: {throughput["gflops"]:.1f} GFLOP/s dense, '
          f'{throughput["ns_per_lookup"]:.2f} ns per bilinear lookup')
    records = []
    for num_cameras in cameras:
        for num_people in people:
            record = run_setting(num_people, num_cameras, frames, args.warmup, params,
                                 args.seed, throughput, args.detections, args.hidden_views)
            records.append(record)
            floor = record['floor']
            print(f'  {num_people:>2} people, {num_cameras} cameras: '
                  f'{record["median_ms"]:.1f} ms (floor {floor["floor_ms"]:.1f} ms: motion '
                  f'{floor["motion_gflop"]:.2f} GFLOP, {floor["lookups"] / 1e6:.1f} M lookups)',
                  flush=True)
    print(format_table(records))
    slopes = [s for s in (person_slope(records, c) for c in cameras) if s is not None]
    for s in slopes:
        halves = ''
        if 'slope_low' in s:
            halves = f'; lower half {s["slope_low"]:.2f}, upper half {s["slope_high"]:.2f}'
        print(f'{s["cameras"]} cameras: {s["slope_ms_per_person"]:.2f} ms per additional person '
              f'(intercept {s["intercept_ms"]:.1f} ms, r^2 {s["r2"]:.3f}{halves})')
    if args.json:
        with open(args.json, 'w') as out:
            json.dump(records, out, indent=1)
        print(f'wrote {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
