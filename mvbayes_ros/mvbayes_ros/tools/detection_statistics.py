# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Measure the statistics of BODY_25 detections per camera (`evaluation.detection_statistics`).

    detection_statistics [DIR] [--json PATH] [--figure PATH] [--studio SEED]
                         [--detections MODEL] [--frames N] [--compare RECORD]

DIR is a recording in the detection layout with ground truth (default: the bundled Shelf, whose
ground truth covers frames 300-450; it only classifies candidates, nothing is tuned to it).
`--studio SEED` measures a synthetic studio scene of `tracking_benchmark` instead, with the
detection model MODEL ('synthetic' or 'shelf_measured'). Prints the pooled figures; `--json`
writes pooled and per-camera figures with the command, `--figure` histograms, `--compare`
checks the key figures against a record within `evaluation.detection_statistics.TOLERANCES`.
"""
import argparse
import json
from pathlib import Path
import sys
from typing import Optional, Sequence

import numpy as np

from ..data.detection_layout import load_detection_recording, tracking_truth_from_gt_layout
from ..data.detection_model import DETECTION_MODELS
from ..data.paths import shelf_root
from ..data.shelf import FIRST_FRAME, load_shelf
from ..evaluation.detection_statistics import compare_statistics, measure_detections, QUANTILES


def measure_folder(root) -> dict:
    """Measure a detection-layout folder, or a Shelf folder (gt_frames_300_450.txt)."""
    root = Path(root)
    if list(root.glob('gt_frames_300_450.txt*')):   # Shelf: frames numbered from 300
        data = load_shelf(root)
        truth = {frame - FIRST_FRAME: value
                 for frame, value in tracking_truth_from_gt_layout(data.ground_truth).items()}
    else:
        data = load_detection_recording(root)
        truth = data.tracking_truth
    if not truth:
        raise ValueError(f'{root}: no ground truth to classify the candidates with')
    return measure_detections(data.rig, data.detections, truth)


def measure_studio(seed: int, detection_model: str, num_frames: int = 100,
                   num_people: int = 3, hide_events: int = 0) -> dict:
    """Measure a synthetic studio scene (tracking_benchmark.make_scene) written to a temp dir.

    Without its one-view spells by default: the cameras that lose a person there would count
    as the detector's misses.
    """
    import tempfile
    from ..data.synthetic import write_detection_layout
    from .tracking_benchmark import make_scene
    scene = make_scene(num_people=num_people, num_frames=num_frames, seed=seed,
                       hide_events=hide_events, detection_model=detection_model)
    with tempfile.TemporaryDirectory() as folder:
        write_detection_layout(scene, folder)
        recording = load_detection_recording(folder)
        return measure_detections(recording.rig, recording.detections,
                                  recording.tracking_truth)


def summary_lines(figures: dict) -> str:
    """Return a few lines of the key figures."""
    off = figures['off_best']
    q = off['nonzero'].get('quantiles', [np.nan] * len(QUANTILES))
    return '\n'.join([
        f'camera-frames {figures["camera_frames"]}, people per image '
        f'{figures["people_per_frame"]:.2f} ({figures["unannotated_people_per_frame"]:.2f} '
        'not annotated)',
        f'miss rate {figures["miss_rate"]:.3f}, false-candidate rate {figures["false_rate"]:.3f}'
        f', hallucination rate {figures["hallucination_rate"]:.3f}',
        f'true scores median {figures["true_scores"]["quantiles"][10]:.2f}, false scores '
        f'median {figures["false_scores"]["quantiles"][10]:.2f}',
        f'limb rows {figures["limb_rows"]}: {100 * figures["rows_without_partner"]:.1f} % '
        f'without partner; scores other than the best partner: '
        f'{100 * off["zero_fraction"]:.1f} % exactly 0, the rest median {q[10]:.2f} '
        f'(quartiles {q[5]:.2f}-{q[15]:.2f})',
        f'true pairs: {100 * figures["missing_limb_rate"]:.2f} % missing limbs; cross-person '
        f'pairs nonzero {100 * (1 - figures["cross_person_pairs"]["zero_fraction"]):.1f} %',
    ])


def _samples(distribution: dict, count: int = 2000) -> np.ndarray:
    """Values spread like a stored distribution (for the histograms)."""
    if not distribution.get('count'):
        return np.zeros(0)
    return np.interp(np.linspace(0, 1, count), QUANTILES, distribution['quantiles'])


def write_figure(figures: dict, path, title: str, compare: Optional[dict] = None):
    """Histograms of the candidate scores, limb scores and per-joint rates."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from ..data.body25 import BODY25_JOINT_NAMES
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    bins = np.linspace(0, 1.1, 23)
    sets = [(figures, '', 1.0)] + ([(compare, ' (synthetic)', 0.45)] if compare else [])
    for data, suffix, alpha in sets:
        axes[0].hist(_samples(data['true_scores']), bins, alpha=alpha, density=True,
                     label='true candidates' + suffix, histtype='step' if suffix else 'bar')
        axes[0].hist(_samples(data['false_scores']), bins, alpha=0.6 * alpha, density=True,
                     label='false candidates' + suffix, histtype='step' if suffix else 'bar')
        axes[1].hist(_samples(data['true_pairs']['nonzero']), bins, alpha=alpha, density=True,
                     label='true pairs' + suffix, histtype='step' if suffix else 'bar')
        axes[1].hist(_samples(data['off_best']['nonzero']), bins, alpha=0.6 * alpha,
                     density=True, histtype='step' if suffix else 'bar',
                     label=f'off-best, nonzero ({100 * data["confusion_rate"]:.1f} %)' + suffix)
    axes[0].set_title('candidate scores')
    axes[1].set_title('limb scores')
    names = [n for n in BODY25_JOINT_NAMES if figures['per_joint'][n]['miss_rate'] is not None]
    x = np.arange(len(names))
    axes[2].bar(x - 0.2, [figures['per_joint'][n]['miss_rate'] for n in names], 0.4,
                label='miss rate')
    axes[2].bar(x + 0.2, [figures['per_joint'][n]['false_per_person'] for n in names], 0.4,
                label='false per person')
    axes[2].set_xticks(x, [n.replace('_', ' ') for n in names], rotation=60, fontsize=7)
    axes[2].set_title('per joint')
    for ax in axes:
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Measure and print; optionally write the JSON record and the figure."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('dataset', nargs='?', help='detection-layout folder (default: Shelf)')
    parser.add_argument('--studio', type=int, metavar='SEED',
                        help='measure a synthetic studio scene with this seed instead')
    parser.add_argument('--detections', choices=DETECTION_MODELS, default='shelf_measured',
                        help='detection model of --studio (default shelf_measured)')
    parser.add_argument('--frames', type=int, default=100, help='frames of --studio')
    parser.add_argument('--json', metavar='PATH')
    parser.add_argument('--figure', metavar='PATH')
    parser.add_argument('--compare', metavar='RECORD',
                        help="check the key figures against a record's (e.g. the Shelf one, "
                             'data/shelf/detection_statistics.json); exit 1 when one is off')
    parser.add_argument('--compare-studio', type=int, metavar='SEED',
                        help='draw a studio scene of --detections beside it in the figure')
    args = parser.parse_args(argv)
    if args.studio is not None:
        record = measure_studio(args.studio, args.detections, args.frames)
        source = f'synthetic studio seed {args.studio}, {args.detections} detections'
    else:
        root = args.dataset or str(shelf_root())
        record = measure_folder(root)
        source = 'bundled Shelf' if args.dataset is None else root
    print(source)
    print(summary_lines(record['pooled']))
    for name, figures in record['per_camera'].items():
        print(f'camera {name}: miss {figures["miss_rate"]:.3f}, false {figures["false_rate"]:.3f}'
              f', off-best nonzero {100 * figures["confusion_rate"]:.1f} %, rows without '
              f'partner {100 * figures["rows_without_partner"]:.1f} %')
    failed = False
    if args.compare:
        with open(args.compare) as handle:
            reference = json.load(handle)['pooled']
        print(f'beside {args.compare}:')
        for name, (mine, ref, ok) in compare_statistics(record['pooled'], reference).items():
            failed |= not ok
            print(f'  {name:40s} {mine if mine is not None else float("nan"):7.3f} '
                  f'{ref:7.3f} {"ok" if ok else "OFF"}')
    if args.json:
        command = 'detection_statistics ' + ' '.join(sys.argv[1:] if argv is None else argv)
        with open(args.json, 'w') as out:
            json.dump(dict(record, source=source, command=command), out, indent=1)
        print(f'wrote {args.json}')
    if args.figure:
        compare = None
        if args.compare_studio is not None:
            compare = measure_studio(args.compare_studio, args.detections, args.frames)['pooled']
        title = source if compare is None else (
            f'{source} (filled) vs synthetic studio seed {args.compare_studio}, '
            f'{args.detections} detections (outlines)')
        write_figure(record['pooled'], args.figure, title, compare)
        print(f'wrote {args.figure}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
