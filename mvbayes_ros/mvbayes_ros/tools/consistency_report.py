# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""consistency_report: where a recording's tracks disagree with its detections (no ground truth).

    python -m mvbayes_ros.tools.consistency_report --tracks out/x.jsonl --output out/report
        [--dataset shelf|DIR] [--ground-truth FILE] [--last-frame N]
    shelf_benchmark ... --consistency out/report      (the same, on the first run's tracks)

Writes into the output folder `joints.csv` (per frame, track and joint: state, views with
evidence near, views that agree, distance to the nearest same-joint peak per camera in pixels
and metres), `limbs.csv` (PAF support of the two best views, state), `summary.json` (flags per
track and joint/limb) and `consistency.png` (per track a joints x frames map of the states).
The flag rule is `evaluation.consistency` (docs/consistency.md). Where the dataset has PCP
ground truth, it also prints and stores (`pcp_comparison.json`) the precision and recall of the
flags against the parts PCP scores wrong.
"""
import argparse
import json
from pathlib import Path
import sys

from . import benchmark_datasets as datasets
from ..evaluation.consistency import (compare_with_pcp, consistency_report, pcp_comparison_table,
                                      plot_report, write_tables)


def report_dataset(dataset, tracks_path, folder, log=print) -> dict:
    """Judge the tracks of `tracks_path` on `dataset`'s part fields; write the report to folder.

    Returns the PCP comparison (`compare_with_pcp`) or None without ground truth.
    """
    from .shelf_benchmark import read_tracks
    tracks = read_tracks(Path(tracks_path))
    wanted = set(tracks)
    frames = ((frame, fields) for frame, _, fields in datasets.frame_inputs(dataset)
              if frame in wanted)
    report = consistency_report(dataset.rig, frames, tracks)
    folder = Path(folder)
    paths = write_tables(report, folder)
    picture = folder / 'consistency.png'
    plot_report(report, picture, title=f'{dataset.title}: tracks against the detections')
    flags = sum(v for t in report.summary()['tracks'].values()
                for v in list(t['joints_off'].values()) + list(t['limbs_off'].values()))
    log(f'consistency report ({len(report.frames)} frames, {len(report.track_ids)} tracks, '
        f'{flags} flags): {paths["joints"]}, {paths["limbs"]}, {paths["summary"]}, {picture}')
    if not dataset.has_ground_truth:
        return None
    comparison = compare_with_pcp(report, tracks, dataset.pcp_truth, dataset.pcp_actors)
    (folder / 'pcp_comparison.json').write_text(json.dumps(comparison, indent=1))
    log('flags against the parts PCP scores wrong (matched prediction per actor and frame):')
    log(pcp_comparison_table(comparison))
    return comparison


def main(argv=None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(prog='consistency_report', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--tracks', required=True, help='exporter JSON Lines of a run')
    parser.add_argument('--output', required=True, help='folder of the report')
    parser.add_argument('--dataset', default='shelf', metavar='shelf|DIR')
    parser.add_argument('--ground-truth', default=None, metavar='FILE')
    parser.add_argument('--no-ground-truth', action='store_true', help='do not compare with PCP')
    parser.add_argument('--last-frame', type=int, default=None)
    parser.add_argument('--frame-rate', type=float, default=25.0)
    args = parser.parse_args(argv)
    try:
        if args.dataset == 'shelf':
            dataset = datasets.shelf_dataset(args.last_frame, args.ground_truth,
                                             not args.no_ground_truth)
        else:
            dataset = datasets.recording_dataset(args.dataset, args.last_frame, args.ground_truth,
                                                 not args.no_ground_truth, args.frame_rate)
        report_dataset(dataset, args.tracks, args.output)
    except (ValueError, OSError) as err:
        print(f'consistency_report: error: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
