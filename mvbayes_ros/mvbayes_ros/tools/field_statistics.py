# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""How far real part fields are from the plausibility limits and the caps (issue 19).

    python -m mvbayes_ros.tools.field_statistics [--dataset shelf|studio|campus] [--frames N]

For every frame and camera of a dataset (uint8-quantised as in a bag) it computes what
core.field_checks looks at (share of cells above peak_threshold, mean peaks per joint map,
flatness) and what the caps bound (peaks per camera and joint, triangulated points and
clusters per joint), and prints the largest of each beside the default limit, with the
margin (limit / largest), and how many cameras the check rejects (it must be none).
"""
import argparse
import sys

import numpy as np
import torch


def _sources(name: str, frames: int):
    from ..data import bags
    from ..data.paths import data_root
    if name == 'shelf':
        return bags.ShelfSource(data_root() / 'shelf')
    from ..data.synthetic import make_campus_scene
    if name == 'campus':
        return bags.SyntheticSource(make_campus_scene(3, frames or 200, 0))
    from .tracking_benchmark import make_scene
    return bags.SyntheticSource(make_scene(num_frames=frames or 300, seed=0))


def measure(source, frames: int = 0) -> dict:
    """Largest statistics over the source's frames, and the cameras the check rejects."""
    from ..core.field_checks import implausible_cameras, map_statistics
    from ..core.fields import FrameFields
    from ..core.initialisation import find_peaks, PoseInitialiser
    from ..core.tracker import TrackerConfig
    from .benchmark_datasets import quantise_uint8
    config = TrackerConfig()
    # Counted without caps: how many there are, not how many are kept.
    initialiser = PoseInitialiser(source.rig, TrackerConfig(
        max_points_per_joint=0, max_clusters_per_joint=0))
    count = len(source.frames) if not frames else min(frames, len(source.frames))
    largest = {'active_fraction': 0.0, 'mean_peaks_per_map': 0.0, 'peaks_per_map': 0,
               'points_per_joint': 0, 'clusters_per_joint': 0}
    flat_cameras, rejected, cameras = 0, [], 0
    for index in range(count):
        fields = [None if f is None else quantise_uint8(f) for f in source.part_fields(index)]
        frame = FrameFields.stack(fields, stamp=index / 25.0)
        conf = torch.as_tensor(frame.conf)
        active, peaks, spread, high = map_statistics(conf, config.peak_threshold)
        present = frame.present
        cameras += int(present.sum())
        largest['active_fraction'] = max(largest['active_fraction'],
                                         float(active[present].max()))
        largest['mean_peaks_per_map'] = max(largest['mean_peaks_per_map'],
                                            float(peaks[present].max()))
        flat_cameras += int(((spread < 2 / 255) & (high >= 2 / 255))[present].sum())
        for camera, (reason, _) in implausible_cameras(
                conf, present, config.peak_threshold, config.field_max_active_fraction,
                config.field_max_peaks_per_map).items():
            rejected.append((index, camera, reason))
        found = find_peaks(conf, torch.as_tensor(frame.stride), config.peak_threshold)
        if len(found):
            _, per_map = np.unique(found[:, 0] * 100 + found[:, 1], return_counts=True)
            largest['peaks_per_map'] = max(largest['peaks_per_map'], int(per_map.max()))
        points = initialiser.triangulate(found, present)
        largest['points_per_joint'] = max(largest['points_per_joint'],
                                          max(len(p) for p in points))
        largest['clusters_per_joint'] = max(largest['clusters_per_joint'],
                                            max(len(initialiser.cluster(p)) for p in points))
    limits = {'active_fraction': config.field_max_active_fraction,
              'mean_peaks_per_map': config.field_max_peaks_per_map,
              'peaks_per_map': config.max_peaks_per_map,
              'points_per_joint': config.max_points_per_joint,
              'clusters_per_joint': config.max_clusters_per_joint}
    return {'frames': count, 'cameras': cameras, 'largest': largest, 'limits': limits,
            'flat_cameras': flat_cameras, 'rejected': rejected}


def main(argv=None):
    """Print the statistics of one dataset."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--dataset', choices=('shelf', 'studio', 'campus'), default='shelf')
    parser.add_argument('--frames', type=int, default=0, help='0: all')
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    result = measure(_sources(args.dataset, args.frames), args.frames)
    print(f'{args.dataset}: {result["frames"]} frames, {result["cameras"]} camera frames; '
          f'rejected {len(result["rejected"])}, flat {result["flat_cameras"]}')
    for name, value in result['largest'].items():
        limit = result['limits'][name]
        margin = limit / value if value else float('inf')
        print(f'  {name:20s} largest {value:10.4f}   limit {limit:10.4f}   margin x{margin:.1f}')
    for index, camera, reason in result['rejected'][:10]:
        print(f'  REJECTED frame {index} camera {camera}: {reason}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
