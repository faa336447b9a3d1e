# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A ground-truth-free consistency report: where the tracks disagree with the detections.

For every frame, track and joint, the report compares the track's estimate with the evidence
the tracker itself saw, the part fields of every camera (docs/consistency.md):

- joints: in each view where the joint projects into the image, the distance from the
  projection to the nearest peak of that joint's confidence map (the detected candidates,
  `core.initialisation.find_peaks`), in pixels and, scaled by the joint's depth over the focal
  length, in metres across the line of sight;
- limbs: the PAF support, the mean of the two best views' line integrals of the projected
  limb (`FrameObservation.paf_integral` and `best_two_views`, as the initialisation scores
  limbs).

Each joint and limb gets a state: AGREES, UNSEEN (too little evidence to judge) or OFF (the
evidence is there and disagrees: a flag).

- A view *has evidence near* a joint when a same-joint peak lies within `near_radius` (0.30 m,
  about a limb's length: further away the peak belongs to another limb or person), and
  *agrees* when it lies within `agree_radius` (0.10 m: PCP lets the mean endpoint error of the
  shortest scored parts, forearm and head, reach 0.10-0.13 m, and a detector's peak is a few
  centimetres off at most at these resolutions).
- A joint AGREES when at least two views agree (two views fix a 3D point); it is OFF when at
  least two views have evidence near it but fewer than two agree; else it is UNSEEN.
- A limb is judged when both of its joints have evidence (neither is UNSEEN); it is OFF when
  its PAF support is below `paf_threshold` (0.2). A limb lying on its fields in its two best
  views scores about the detector's affinity (0.5-1); one that slid off them by more than a
  PAF band's half width (a field cell) scores 0, and partly off in proportion to the length
  still covered: 0.2 means that the two best views cover well under half of it.

None of these numbers was fitted to ground truth. `compare_with_pcp` then measures, where
ground truth exists, how the flags coincide with the parts PCP scores wrong.
"""
from dataclasses import asdict, dataclass
from typing import Dict, Iterable, List, Mapping, Optional, Tuple

import numpy as np
import torch

from ..core.cameras import CameraRig
from ..core.fields import FrameFields
from ..core.initialisation import find_peaks
from ..core.observation import FrameObservation, TorchRig
from ..core.skeleton import JOINT_INDEX, JOINT_NAMES, LIMB_NAMES, LIMBS, NUM_JOINTS

ABSENT, AGREES, UNSEEN, OFF = -1, 0, 1, 2
STATE_NAMES = {ABSENT: 'absent', AGREES: 'agrees', UNSEEN: 'unseen', OFF: 'off'}


@dataclass
class ConsistencyConfig:
    """The flag rule's constants (module docstring: why these values)."""

    agree_radius: float = 0.10    # m across the line of sight: the view agrees with the joint
    near_radius: float = 0.30     # m: the view has evidence near the joint
    min_views: int = 2            # views that fix a 3D point
    paf_threshold: float = 0.2    # limb PAF support (mean of the two best views) below: OFF
    peak_threshold: float = 0.3   # confidence of a detected candidate (TrackerConfig's)


@dataclass
class ConsistencyReport:
    """Per frame, track and joint/limb: the evidence and the resulting state.

    Arrays are dense over (frames F, tracks T); a track absent in a frame (or a joint without
    an estimate) has state ABSENT and NaN numbers.
    """

    frames: List[int]
    track_ids: List[int]
    camera_names: List[str]
    joint_state: np.ndarray       # (F, T, J) int8
    joint_distance_px: np.ndarray  # (F, T, C, J): to the nearest same-joint peak; NaN: none
    joint_distance_m: np.ndarray  # (F, T, C, J): the same across the line of sight, metres
    joint_near: np.ndarray        # (F, T, J) views with evidence near the joint
    joint_agree: np.ndarray       # (F, T, J) views that agree
    limb_state: np.ndarray        # (F, T, L) int8
    limb_support: np.ndarray      # (F, T, L) mean PAF integral of the two best views
    config: ConsistencyConfig

    def flags(self, track: int) -> Tuple[np.ndarray, np.ndarray]:
        """(F, J) and (F, L) bool: OFF joints and limbs of the track with this id."""
        t = self.track_ids.index(track)
        return self.joint_state[:, t] == OFF, self.limb_state[:, t] == OFF

    def summary(self) -> dict:
        """Per track: frames present, OFF counts per joint and limb, judged counts."""
        out = {}
        for t, track in enumerate(self.track_ids):
            joints, limbs = self.joint_state[:, t], self.limb_state[:, t]
            present = (joints != ABSENT).any(axis=1)
            out[str(track)] = {
                'frames': int(present.sum()),
                'joints_off': {n: int((joints[:, j] == OFF).sum())
                               for j, n in enumerate(JOINT_NAMES)},
                'limbs_off': {n: int((limbs[:, k] == OFF).sum())
                              for k, n in enumerate(LIMB_NAMES)},
                'joints_judged': int(np.isin(joints, (AGREES, OFF)).sum()),
                'limbs_judged': int(np.isin(limbs, (AGREES, OFF)).sum()),
            }
        return {'config': asdict(self.config), 'frames': [self.frames[0], self.frames[-1]],
                'tracks': out}


def frame_evidence(rig: CameraRig, torch_rig: TorchRig, fields: FrameFields,
                   joints: np.ndarray, config: ConsistencyConfig):
    """Compare the poses (T, J, 3) of one frame with its part fields.

    Returns (distance_px (C, T, J), distance_m (C, T, J), limb support (T, L)); distances are
    NaN where the joint is out of a view's image or the view has no peak of that joint.
    """
    num_cams, num_tracks = len(rig), len(joints)
    obs = FrameObservation(fields, torch_rig, 'cpu')
    peaks = find_peaks(obs.conf, obs.stride, config.peak_threshold)   # [cam, joint, u, v, s]
    uv, depth = rig.project(joints)                                    # (C, T, J, 2), (C, T, J)
    visible = rig.in_image(uv) & (depth > 0) & fields.present[:, None, None]
    distance = np.full((num_cams, num_tracks, NUM_JOINTS), np.nan)
    for cam in np.flatnonzero(fields.present):
        mine = peaks[peaks[:, 0] == cam]
        if not len(mine):
            continue
        same = mine[None, None, :, 1] == np.arange(NUM_JOINTS)[None, :, None]   # (1, J, n)
        gap = np.linalg.norm(uv[cam][:, :, None] - mine[None, None, :, 2:4], axis=-1)
        nearest = np.where(same, gap, np.inf).min(axis=-1)                   # (T, J)
        distance[cam] = np.where(np.isfinite(nearest), nearest, np.nan)
    distance[~visible] = np.nan
    focal = 0.5 * (rig.K[:, 0, 0] + rig.K[:, 1, 1])
    metres = distance * depth / focal[:, None, None]
    support = np.full((num_tracks, len(LIMBS)), np.nan)
    if num_tracks:
        uv_t = torch.as_tensor(np.nan_to_num(uv, nan=-1e6), dtype=torch.float32)
        ends_a = uv_t[:, :, [a for a, _ in LIMBS]]
        ends_b = uv_t[:, :, [b for _, b in LIMBS]]
        integral = obs.paf_integral(ends_a, ends_b)                          # (C, T, L)
        support = obs.best_two_views(integral).mean(0).numpy().astype(float)
    return distance, metres, support


def judge(distance_m: np.ndarray, support: np.ndarray, config: ConsistencyConfig):
    """Apply the flag rule: distances (C, ..., J), support (..., L) -> joint, limb states."""
    with np.errstate(invalid='ignore'):
        near = (distance_m <= config.near_radius).sum(0)
        agree = (distance_m <= config.agree_radius).sum(0)
    joint_state = np.where(agree >= config.min_views, AGREES,
                           np.where(near >= config.min_views, OFF, UNSEEN)).astype(np.int8)
    ends = np.array(LIMBS)
    judged = (joint_state[..., ends[:, 0]] != UNSEEN) & (joint_state[..., ends[:, 1]] != UNSEEN)
    limb_state = np.where(~judged, UNSEEN,
                          np.where(support < config.paf_threshold, OFF, AGREES)).astype(np.int8)
    return joint_state, limb_state, near, agree


def consistency_report(rig: CameraRig, frames: Iterable[Tuple[int, FrameFields]],
                       tracks: Mapping[int, Tuple[np.ndarray, np.ndarray]],
                       config: Optional[ConsistencyConfig] = None) -> ConsistencyReport:
    """Build the report of `tracks` {frame: (ids (P,), joints (P, J, 3))} on `frames`.

    `frames` yields (frame number, FrameFields) (e.g. `tools.benchmark_datasets.frame_inputs`
    without its stamps); only frames with tracks are judged.
    """
    config = config or ConsistencyConfig()
    torch_rig = TorchRig(rig, 'cpu')
    track_ids = sorted({int(i) for ids, _ in tracks.values() for i in ids})
    column = {track: t for t, track in enumerate(track_ids)}
    rows = []
    for frame, fields in frames:
        if frame not in tracks:
            continue
        ids, joints = tracks[frame]
        joints = np.asarray(joints, float).reshape(-1, NUM_JOINTS, 3)
        rows.append((frame, [column[int(i)] for i in ids],
                     *frame_evidence(rig, torch_rig, fields, joints, config)))
    if not rows:
        raise ValueError('no frame of the recording has tracks: nothing to report')
    num_f, num_t, num_c = len(rows), len(track_ids), len(rig)
    dist_px = np.full((num_f, num_t, num_c, NUM_JOINTS), np.nan)
    dist_m = np.full_like(dist_px, np.nan)
    support = np.full((num_f, num_t, len(LIMBS)), np.nan)
    present = np.zeros((num_f, num_t, NUM_JOINTS), bool)
    for f, (_, cols, px, metres, limb) in enumerate(rows):
        dist_px[f, cols] = px.transpose(1, 0, 2)
        dist_m[f, cols] = metres.transpose(1, 0, 2)
        support[f, cols] = limb
        joints = np.asarray(tracks[rows[f][0]][1], float).reshape(-1, NUM_JOINTS, 3)
        present[f, cols] = np.isfinite(joints).all(axis=-1)
    joint_state, limb_state, near, agree = judge(dist_m.transpose(2, 0, 1, 3), support, config)
    ends = np.array(LIMBS)
    joint_state[~present] = ABSENT
    limb_state[~(present[..., ends[:, 0]] & present[..., ends[:, 1]])] = ABSENT
    return ConsistencyReport([r[0] for r in rows], track_ids, list(rig.names), joint_state,
                             dist_px, dist_m, near, agree, limb_state, support, config)


# -- against PCP, where ground truth exists ------------------------------------------------------

# PCP part -> (our joints its endpoints come from, our limbs along it). The head and torso
# endpoints are derived from the nose, shoulders and hips (evaluation.pcp.to_gt_layout).
PART_EVIDENCE = {
    'right_lower_leg': (('right_ankle', 'right_knee'), ('right_knee-right_ankle',)),
    'right_upper_leg': (('right_knee', 'right_hip'), ('right_hip-right_knee',)),
    'left_upper_leg': (('left_hip', 'left_knee'), ('left_hip-left_knee',)),
    'left_lower_leg': (('left_knee', 'left_ankle'), ('left_knee-left_ankle',)),
    'right_lower_arm': (('right_wrist', 'right_elbow'), ('right_elbow-right_wrist',)),
    'right_upper_arm': (('right_elbow', 'right_shoulder'), ('right_shoulder-right_elbow',)),
    'left_upper_arm': (('left_shoulder', 'left_elbow'), ('left_shoulder-left_elbow',)),
    'left_lower_arm': (('left_elbow', 'left_wrist'), ('left_elbow-left_wrist',)),
    'head': (('nose', 'left_shoulder', 'right_shoulder'), ('neck-nose',)),
    'torso': (('left_hip', 'right_hip', 'left_shoulder', 'right_shoulder', 'nose'),
              ('left_hip-right_hip',)),
}


def part_flags(report: ConsistencyReport) -> np.ndarray:
    """(F, T, 10) bool in evaluation.pcp.PART_NAMES order: any of the part's evidence OFF."""
    from .pcp import PART_NAMES
    limb_index = {name: k for k, name in enumerate(LIMB_NAMES)}
    out = np.zeros(report.joint_state.shape[:2] + (len(PART_NAMES),), bool)
    for p, name in enumerate(PART_NAMES):
        joints, limbs = PART_EVIDENCE[name]
        out[..., p] = (report.joint_state[..., [JOINT_INDEX[j] for j in joints]] == OFF).any(-1) \
            | (report.limb_state[..., [limb_index[k] for k in limbs]] == OFF).any(-1)
    return out


def compare_with_pcp(report: ConsistencyReport, tracks, ground_truth: Mapping,
                     actors=(0, 1, 2)) -> dict:
    """Precision and recall of the part flags against the parts PCP scores wrong.

    One unit per (frame, actor, part) that PCP scores, with the prediction PCP matches to the
    actor (`evaluation.pcp.match_prediction`); frames where an actor has no prediction have
    nothing to flag and are counted apart (`unmatched_parts`).
    """
    from .pcp import match_prediction, PART_NAMES, part_correct, to_gt_layout
    flags = part_flags(report)
    row = {frame: f for f, frame in enumerate(report.frames)}
    column = {track: t for t, track in enumerate(report.track_ids)}
    flagged, wrong, unmatched = [], [], 0
    part_of = []
    for frame in sorted(ground_truth):
        gt_frame = ground_truth[frame]
        ids, joints = tracks.get(frame, (np.zeros(0, int), np.zeros((0, NUM_JOINTS, 3))))
        preds = to_gt_layout(np.asarray(joints, float).reshape(-1, NUM_JOINTS, 3))
        for actor in actors:
            if actor not in gt_frame.joints:
                continue
            gt = np.asarray(gt_frame.joints[actor], float)
            valid = gt_frame.valid.get(actor)
            index = match_prediction(preds, gt, valid)
            if index is None or frame not in row:
                unmatched += int(part_correct(np.full((15, 3), np.nan), gt, valid)[1].sum())
                continue
            correct, scored = part_correct(preds[index], gt, valid)
            mine = flags[row[frame], column[int(ids[index])]]
            flagged.append(mine[scored])
            wrong.append(~correct[scored])
            part_of.append(np.flatnonzero(scored))
    flagged = np.concatenate(flagged) if flagged else np.zeros(0, bool)
    wrong = np.concatenate(wrong) if wrong else np.zeros(0, bool)
    part_of = np.concatenate(part_of) if part_of else np.zeros(0, int)

    def counts(mask):
        hit = int((flagged & wrong & mask).sum())
        n_flag, n_wrong = int((flagged & mask).sum()), int((wrong & mask).sum())
        return {'parts': int(mask.sum()), 'wrong': n_wrong, 'flagged': n_flag,
                'flagged_and_wrong': hit,
                'precision': hit / n_flag if n_flag else None,
                'recall': hit / n_wrong if n_wrong else None}
    result = counts(np.ones_like(flagged))
    result['unmatched_parts'] = unmatched
    result['per_part'] = {name: counts(part_of == p) for p, name in enumerate(PART_NAMES)}
    return result


def pcp_comparison_table(result: dict) -> str:
    """Format `compare_with_pcp` as a per-part table."""
    def cell(value):
        return '   -  ' if value is None else f'{100 * value:6.1f}'
    lines = ['part               parts  wrong flagged  both  precision recall']
    for name, c in list(result['per_part'].items()) + [('all parts', result)]:
        lines.append(f'{name:<17} {c["parts"]:6d} {c["wrong"]:6d} {c["flagged"]:7d} '
                     f'{c["flagged_and_wrong"]:5d}     {cell(c["precision"])} '
                     f'{cell(c["recall"])}')
    if result['unmatched_parts']:
        lines.append(f'(+ {result["unmatched_parts"]} scored parts of frames without any '
                     'prediction: wrong, nothing to flag)')
    return '\n'.join(lines)


# -- output ---------------------------------------------------------------------------------------

def write_tables(report: ConsistencyReport, folder) -> Dict[str, str]:
    """Write joints.csv, limbs.csv and summary.json into `folder`; return their paths."""
    import csv
    import json
    from pathlib import Path
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cams = report.camera_names
    joints_path, limbs_path = folder / 'joints.csv', folder / 'limbs.csv'
    with open(joints_path, 'w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['frame', 'track', 'joint', 'state', 'views_near', 'views_agree']
                        + [f'px_{c}' for c in cams] + [f'm_{c}' for c in cams])
        for f, t, j in zip(*np.nonzero(report.joint_state != ABSENT)):
            writer.writerow([report.frames[f], report.track_ids[t], JOINT_NAMES[j],
                             STATE_NAMES[int(report.joint_state[f, t, j])],
                             int(report.joint_near[f, t, j]), int(report.joint_agree[f, t, j])]
                            + [_number(v) for v in report.joint_distance_px[f, t, :, j]]
                            + [_number(v, 3) for v in report.joint_distance_m[f, t, :, j]])
    with open(limbs_path, 'w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['frame', 'track', 'limb', 'state', 'paf_support'])
        for f, t, k in zip(*np.nonzero(report.limb_state != ABSENT)):
            writer.writerow([report.frames[f], report.track_ids[t], LIMB_NAMES[k],
                             STATE_NAMES[int(report.limb_state[f, t, k])],
                             _number(report.limb_support[f, t, k], 3)])
    summary_path = folder / 'summary.json'
    summary_path.write_text(json.dumps(report.summary(), indent=1))
    return {'joints': str(joints_path), 'limbs': str(limbs_path), 'summary': str(summary_path)}


def _number(value, digits: int = 1) -> str:
    return '' if not np.isfinite(value) else f'{value:.{digits}f}'


def plot_report(report: ConsistencyReport, path, max_tracks: int = 6, title: str = ''):
    """Per track (the longest `max_tracks`), a (joints + limbs) x frames map of the states."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.colors import ListedColormap
    import matplotlib.pyplot as plt
    length = (report.joint_state != ABSENT).any(-1).sum(0)
    order = [t for t in np.argsort(-length, kind='stable') if length[t] > 0][:max_tracks]
    colours = ListedColormap(['white', '#9bd39b', '#d0d0d0', '#d62728'])   # absent..off
    labels = list(JOINT_NAMES) + list(LIMB_NAMES)
    fig, axes = plt.subplots(len(order), 1, figsize=(12, 0.2 * len(labels) * len(order) + 1),
                             squeeze=False)
    for ax, t in zip(axes[:, 0], order):
        states = np.concatenate([report.joint_state[:, t], report.limb_state[:, t]], axis=1)
        ax.imshow(states.T + 1, cmap=colours, vmin=0, vmax=3, aspect='auto',
                  interpolation='nearest',
                  extent=(report.frames[0] - 0.5, report.frames[-1] + 0.5, len(labels) - 0.5,
                          -0.5))
        ax.set_yticks(range(len(labels)))
        ax.set_yticklabels(labels, fontsize=5)
        ax.axhline(NUM_JOINTS - 0.5, color='black', linewidth=0.5)
        off_joints = int((report.joint_state[:, t] == OFF).sum())
        off_limbs = int((report.limb_state[:, t] == OFF).sum())
        ax.set_title(f'track {report.track_ids[t]}: {length[t]} frames, {off_joints} joint and '
                     f'{off_limbs} limb flags (red: off, green: agrees, grey: unseen)',
                     fontsize=8)
    axes[-1, 0].set_xlabel('frame')
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.3 / fig.get_size_inches()[1]))
    fig.savefig(path, dpi=110)
    plt.close(fig)
