# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""One scene's tracking score as the studio benchmark reports it, and its sum over scenes.

Per scene (`score_scene`): CLEAR MOT per joint and its mean (`evaluation.mot`: nose, wrists,
ankles within 10 cm), person-level ID switches (and per 300 frames, the unit of the goals of
issue 21), MPJPE of matched people, time to converge for people who enter after the first
frame (`evaluation.convergence`), and milliseconds per frame. Any tracker's predictions are
scored alike: ours, the peer's, or a test's perfect or broken one.

MPJPE: per frame, ground-truth people are matched to predictions by mean joint distance
(Hungarian, at most `convergence.MATCH_M` = 0.5 m, as for convergence), and the error of every
joint both give is averaged; it says how far off a found person is, while MOTA says whether
they are found at all.

`combine_scenes` sums a family's scenes: counts are summed (so MOTA is over all its
ground-truth objects, switches per 300 frames over all its frames), convergence is pooled
over all entering people, milliseconds are the median of the scenes' medians.
"""
from contextlib import contextmanager
from typing import Dict, List, Optional, Sequence
import warnings

import numpy as np

from .convergence import joint_errors, time_to_converge
from .mot import ClearMot, evaluate_tracking, Frame

SWITCH_WINDOW_FRAMES = 300
"""Issue 21 states its switch goals per 300 frames (150 for crowds: half of this)."""


def mpjpe_m(ground_truth: Sequence[Frame], predictions: Sequence[Frame]) -> Dict[str, float]:
    """Mean per-joint error (m) of matched people, and how many joint errors it averages."""
    with _quiet_empty_means():
        per_person = joint_errors(ground_truth, predictions)
    errors = [error for series in per_person.values() for _, error in series]
    stacked = np.concatenate(errors) if errors else np.zeros(0)
    given = stacked[~np.isnan(stacked)]
    return {'mpjpe_m': float(given.mean()) if len(given) else float('nan'),
            'joint_errors': int(len(given))}


def convergence_figures(ground_truth: Sequence[Frame], predictions: Sequence[Frame]) -> dict:
    """Time to converge of entering people: per (person, joint) pair frames until right.

    `frames` keeps every pair's value (None: never converged while there), so that scenes can
    be pooled; the summary gives the share converged and the median and 90th percentile.
    """
    with _quiet_empty_means():
        result = time_to_converge(ground_truth, predictions, entering_only=True)
    frames = result.frames.ravel()
    return dict(_convergence_summary(frames), entering_people=int(len(result.person_ids)),
                frames=[None if np.isnan(v) else float(v) for v in frames])


@contextmanager
def _quiet_empty_means():
    """Silence numpy's note on a mean over no joints: a pair sharing none is simply no match."""
    with warnings.catch_warnings():
        warnings.filterwarnings('ignore', 'Mean of empty slice', RuntimeWarning)
        yield


def _convergence_summary(frames: np.ndarray) -> dict:
    frames = np.asarray(frames, float)
    done = frames[~np.isnan(frames)]
    return {'converged': float(len(done) / len(frames)) if len(frames) else None,
            'median_frames': float(np.median(done)) if len(done) else None,
            'p90_frames': float(np.percentile(done, 90)) if len(done) else None}


def score_scene(ground_truth: Sequence[Frame], predictions: Sequence[Frame],
                ms_per_frame: Optional[float] = None) -> dict:
    """Score one scene's predictions: the figures of the module docstring, as a JSON dict."""
    report = evaluate_tracking(ground_truth, predictions)
    frames = len(ground_truth)
    switches = report.person.id_switches
    with _quiet_empty_means():     # no predictions at all: precision has no value
        mota = report.average['mota']
    return {'frames': frames,
            'mota': mota,
            'joints': {name: m.as_dict() for name, m in report.joints.items()},
            'person': report.person.as_dict(),
            'person_id_switches': int(switches),
            'switches_per_300_frames': SWITCH_WINDOW_FRAMES * switches / frames
            if frames else float('nan'),
            **mpjpe_m(ground_truth, predictions),
            'convergence': convergence_figures(ground_truth, predictions),
            'ms_per_frame': ms_per_frame}


_COUNTS = ('objects', 'matches', 'misses', 'false_positives', 'id_switches', 'fragmentations',
           'distance_sum')


def _summed_mot(entries: List[dict]) -> ClearMot:
    return ClearMot(**{key: sum(e[key] for e in entries) for key in _COUNTS})


def combine_scenes(scenes: Sequence[dict]) -> dict:
    """Sum `score_scene` results of one family (and one tracker) over its scenes."""
    if not scenes:
        raise ValueError('no scenes to combine')
    frames = sum(s['frames'] for s in scenes)
    joints = {name: _summed_mot([s['joints'][name] for s in scenes]).as_dict()
              for name in scenes[0]['joints']}
    person = _summed_mot([s['person'] for s in scenes])
    switches = int(person.id_switches)
    errors = sum(s['joint_errors'] for s in scenes)
    mpjpe = sum(s['mpjpe_m'] * s['joint_errors'] for s in scenes if s['joint_errors'])
    pooled = [np.nan if v is None else v for s in scenes for v in s['convergence']['frames']]
    ms = [s['ms_per_frame'] for s in scenes if s['ms_per_frame'] is not None]
    return {'scenes': len(scenes), 'frames': frames,
            'mota': float(np.nanmean([j['mota'] for j in joints.values()])),
            'mota_per_scene': [s['mota'] for s in scenes],
            'joints': joints, 'person': person.as_dict(),
            'person_id_switches': switches,
            'switches_per_300_frames': SWITCH_WINDOW_FRAMES * switches / frames,
            'mpjpe_m': mpjpe / errors if errors else float('nan'),
            'convergence': dict(_convergence_summary(pooled), entering_people=sum(
                s['convergence']['entering_people'] for s in scenes)),
            'ms_per_frame': float(np.median(ms)) if ms else None}
