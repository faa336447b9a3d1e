# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A 2D detector model with the statistics measured on the real Shelf detections.

The synthetic scenes' own detections are clean where it matters most: a limb score joins only
the two candidates of one person, every false peak is alone. Real OpenPose output is not so
kind (measured by `evaluation.detection_statistics` on the bundled Shelf detections, record in
data/shelf/detection_statistics.json, made by `detection_statistics --json ...`): about 2 % of
the scores between a candidate and the candidates other than its best partner are high
(cross-person confusions, median 0.56), false candidates sit close to people and join their
limbs, joints are missed at per-joint rates up to 30 %.

`MeasuredDetectionModel` turns the true BODY_25 candidates of a synthetic camera image (with
their owners) into detections with those statistics, drawn from the record's distributions
(inverse CDF over its 5 % quantiles):

- misses: on top of what the scene already hides (occlusion, its own misses), each joint is
  dropped so that the camera's miss rate per joint matches the record's;
- true scores, false candidates per person in view per joint (hallucinations uniform over the
  image, the others beside a person's joint at the recorded distance, as often beside a joint
  just missed as recorded: displaced detections) and their scores;
- limb scores per pair class: the same person's true pair (0 at the missing-limb rate), true
  candidates of two people (cross-person confusions, at the recorded rate for their distance
  over the limb's length in the image: confusions come where people overlap), a false
  candidate with the person it lies beside, two false candidates beside one person, a false
  candidate with anyone else.

Joints the ground truth of Shelf does not annotate (nose, neck) take the annotated joints'
mean rates; eyes, ears and feet stay empty, as in the scenes' plain detections.
"""
from functools import lru_cache
import json
from pathlib import Path
from typing import Sequence, Tuple

import numpy as np

from .body25 import BODY25_JOINT_NAMES, BODY25_LIMBS, Body25Detections, NUM_BODY25_JOINTS

SHELF_RECORD_NAME = 'detection_statistics.json'
DETECTION_MODELS = ('synthetic', 'shelf_measured')


def shelf_record_path() -> Path:
    """Return the committed Shelf detection statistics (data/shelf/detection_statistics.json)."""
    from .paths import shelf_root
    return shelf_root() / SHELF_RECORD_NAME


def _quantiles(distribution: dict, fallback: Sequence[float]) -> np.ndarray:
    return np.asarray(distribution.get('quantiles', fallback), float)


class MeasuredDetectionModel:
    """Detections drawn from measured statistics (the `pooled` figures of a record)."""

    def __init__(self, figures: dict):
        """Take the figures of `evaluation.detection_statistics.measure_detections`."""
        per_joint = figures['per_joint']
        miss = np.array([np.nan if per_joint[n]['miss_rate'] is None else per_joint[n]['miss_rate']
                         for n in BODY25_JOINT_NAMES])
        annotated = np.isfinite(miss)
        false = np.array([per_joint[n]['false_per_person'] for n in BODY25_JOINT_NAMES])
        hallucinated = np.array([per_joint[n]['hallucinations_per_person']
                                 for n in BODY25_JOINT_NAMES])
        # Joints without ground truth (nose, neck): the annotated joints' mean.
        self.miss_rate = np.where(annotated, miss, np.nanmean(miss))
        self.false_per_person = np.where(annotated, false, false[annotated].mean())
        self.hallucinated_per_person = np.where(annotated, hallucinated,
                                                hallucinated[annotated].mean())
        self.true_scores = _quantiles(figures['true_scores'], [1.0, 1.0])
        self.false_scores = _quantiles(figures['false_scores'], [0.5, 0.5])
        self.false_distance = _quantiles(figures['false_distance_m'], [0.2, 0.2])
        self.false_at_miss = float(figures.get('false_at_missed_joint', 0.0))
        self.pairs = {}
        for name in ('true_pairs', 'cross_person_pairs', 'false_own_pairs',
                     'false_both_own_pairs', 'false_other_pairs'):
            entry = figures[name]
            rate = 1.0 - (entry['zero_fraction'] or 0.0)
            binned = entry.get('by_distance')
            if binned:   # the rate per bin of distance / limb length; empty bins: overall rate
                pairs, nonzero = np.asarray(binned['pairs']), np.asarray(binned['nonzero'])
                rate = (np.asarray([np.inf if e is None else e for e in binned['edges']]),
                        np.where(pairs > 0, nonzero / np.maximum(pairs, 1), rate))
            self.pairs[name] = (rate, _quantiles(entry['nonzero'], [0.5, 0.5]))

    @classmethod
    def from_record(cls, path=None) -> 'MeasuredDetectionModel':
        """Load the pooled figures of a record (default: the committed Shelf record)."""
        return _cached_model(str(path or shelf_record_path()))

    @staticmethod
    def _draw(rng, quantiles: np.ndarray, size) -> np.ndarray:
        return np.interp(rng.random(size), np.linspace(0.0, 1.0, len(quantiles)), quantiles)

    def detections(self, rng, candidates: Sequence[np.ndarray], owners: Sequence[np.ndarray],
                   occluded: Sequence[np.ndarray], joints_uv: np.ndarray,
                   joints_px_per_m: np.ndarray, in_view: np.ndarray,
                   image_size: Tuple[int, int]) -> Body25Detections:
        """One camera image's detections.

        candidates / owners / occluded: per BODY_25 joint the pixel positions (n, 2) of every
        in-view joint the detector could report, their person indices and whether a closer
        body covers them. joints_uv (P, 25, 2), joints_px_per_m (P, 25), in_view (P, 25):
        every person's joints as projected (for false candidates beside them).
        """
        width, height = image_size
        people = int(in_view.any(axis=1).sum())
        # Misses at the recorded rate per joint, taken from the occluded joints first: a
        # detector misses covered joints more often, but reports many of them all the same.
        flags = np.concatenate([np.asarray(o, bool) for o in occluded])
        covered = float(flags.mean()) if len(flags) else 0.0
        miss_covered = np.minimum(1.0, self.miss_rate / max(covered, 1e-9))
        miss_open = np.clip((self.miss_rate - covered) / max(1.0 - covered, 1e-9), 0.0, 1.0)
        cands, attached, is_false = [], [], []
        for j in range(NUM_BODY25_JOINTS):
            drop = np.where(occluded[j], miss_covered[j], miss_open[j])
            keep = rng.random(len(owners[j])) >= drop
            xy = np.asarray(candidates[j], float).reshape(-1, 2)[keep]
            true = np.c_[xy, self._draw(rng, self.true_scores, len(xy))]
            owner = np.asarray(owners[j], int)[keep]
            emitted = len(candidates[j]) > 0 or in_view[:, j].any()
            rate = self.false_per_person[j] * people if emitted else 0.0
            count = rng.poisson(rate) if rate > 0 else 0
            hallucination = rng.random(count) < self.hallucinated_per_person[j] / max(
                self.false_per_person[j], 1e-9)
            near = np.flatnonzero(in_view[:, j])
            if not len(near):
                hallucination[:] = True
            person = rng.choice(near, count) if len(near) else -np.ones(count, int)
            # Displaced detections: beside a person whose joint was just missed.
            missed = np.setdiff1d(near, owner)
            if len(missed):
                displaced = rng.random(count) < self.false_at_miss
                person = np.where(displaced, rng.choice(missed, count), person)
            person = np.where(hallucination, -1, person)
            angle = rng.uniform(0.0, 2.0 * np.pi, count)
            radius = self._draw(rng, self.false_distance, count) \
                * joints_px_per_m[np.maximum(person, 0), j]
            centre = joints_uv[np.maximum(person, 0), j]
            xy = centre + radius[:, None] * np.c_[np.cos(angle), np.sin(angle)]
            anywhere = np.c_[rng.uniform(0, width - 1, count), rng.uniform(0, height - 1, count)]
            xy = np.where(hallucination[:, None], anywhere, xy)
            xy = np.clip(xy, 0.0, [width - 1.0, height - 1.0])
            false = np.c_[xy, self._draw(rng, self.false_scores, count)]
            cands.append(np.concatenate([true, false]))
            attached.append(np.concatenate([owner, person]))
            is_false.append(np.r_[np.zeros(len(true), bool), np.ones(count, bool)])
        pafs = []
        for a, b in BODY25_LIMBS:
            lengths = np.linalg.norm(joints_uv[:, a] - joints_uv[:, b], axis=-1)
            lengths = lengths[in_view[:, a] & in_view[:, b] & (lengths > 1.0)]
            distance = np.linalg.norm(cands[a][:, None, :2] - cands[b][None, :, :2], axis=-1)
            ratio = distance / lengths.mean() if len(lengths) else np.full(distance.shape, 9.0)
            pafs.append(self._limb_scores(rng, attached[a], attached[b], is_false[a],
                                          is_false[b], ratio))
        return Body25Detections(cands, pafs)

    def _limb_scores(self, rng, person_a, person_b, false_a, false_b, ratio) -> np.ndarray:
        same = (person_a[:, None] == person_b[None, :]) & (person_a[:, None] >= 0)
        with_false = false_a[:, None] | false_b[None, :]
        both_false = false_a[:, None] & false_b[None, :]
        classes = {'true_pairs': same & ~with_false,
                   'cross_person_pairs': ~same & ~with_false,
                   'false_own_pairs': same & with_false & ~both_false,
                   'false_both_own_pairs': same & both_false,
                   'false_other_pairs': ~same & with_false}
        scores = np.zeros(same.shape)
        for name, mask in classes.items():
            rate, quantiles = self.pairs[name]
            if isinstance(rate, tuple):   # by distance over limb length
                edges, rates = rate
                rate = rates[np.clip(np.searchsorted(edges, ratio, side='right') - 1, 0,
                                     len(rates) - 1)]
            hit = mask & (rng.random(mask.shape) < rate)
            scores[hit] = self._draw(rng, quantiles, int(hit.sum()))
        return scores


@lru_cache(maxsize=4)
def _cached_model(path: str) -> MeasuredDetectionModel:
    try:
        record = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f'cannot read the detection statistics {path}: {err}') from err
    return MeasuredDetectionModel(record['pooled'])


def check_detection_model(name: str) -> str:
    """Return `name` if it is a known detection model, else raise a ValueError naming them."""
    if name not in DETECTION_MODELS:
        raise ValueError(f'unknown detection model {name!r} '
                         f'(known: {", ".join(DETECTION_MODELS)})')
    return name
