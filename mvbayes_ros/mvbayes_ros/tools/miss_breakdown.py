# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Where a scene's MOTA is lost: per joint and situation, misses by their cause.

    miss_breakdown --family NAME --seed S [--frames N] [--head-map H] [--param name:=value]
                   [--save PATH.npy] [--load PATH.npy] [--growth M]

One run of the tracker through one family scene keeps every estimate (all states, joints and
spreads). The scored MOTA (`tracking_benchmark`'s rule: 'lost' tracks and joints with spread
over `--max-joint-std` not reported) is then compared with what the same estimates give
without the spread rule and with 'lost' tracks reported, and every ground-truth joint of every
frame is put in one class, by the track whose torso is nearest (within 0.3 m):

    reported   within 10 cm and reported
    spread     within 10 cm, but its spread hid it (the spread rule, not the estimate, missed)
    lost       within 10 cm, but its track is 'lost'
    off        more than 10 cm off and reported (a miss and a false positive)
    off_hidden more than 10 cm off and not reported (spread or 'lost')
    no_track   no track near the person

per joint and per number of views that could detect the joint (in the image and not hidden by
a spell; occluded or not), and per person situation (a one-view spell: at most one view sees
it). The class table says which mechanism would pay: a spread class is the uncertainty's
report, off is the estimate. `--save` keeps the run so that `--load` re-reads it without
tracking again.
"""
import argparse
import sys
from typing import Optional, Sequence

import numpy as np

from .cli_params import add_param_argument, parse_params
from .scene_runs import tracker_rig
from .speed_benchmark import make_tracker
from .studio_benchmark import build_scene
from .tracking_benchmark import MAX_JOINT_STD
from ..core.skeleton import JOINT_INDEX, NUM_JOINTS
from ..data.families import family_names, load_family
from ..data.head_map import HEAD_MAPS
from ..evaluation.mot import DEFAULT_JOINTS, evaluate_tracking, JOINT_THRESHOLD_M

CLASSES = ('reported', 'spread', 'lost', 'off', 'off_hidden', 'no_track')
TORSO_GATE_M = 0.3
TORSO = [JOINT_INDEX[n] for n in ('left_shoulder', 'right_shoulder', 'left_hip', 'right_hip')]


def record_run(scene, params: dict) -> dict:
    """Step a tracker through `scene`; keep every estimate and who sees what, per frame."""
    tracker = make_tracker(tracker_rig(scene), params)
    frames = []
    for t in range(len(scene)):
        frame = scene.frame(t)
        estimates = tracker.step(frame.fields)
        # A view can detect a joint in its image that no spell hides (occluded or not: the
        # measured detection model decides itself what an occluder costs).
        hidden = scene.hidden_mask(t) if hasattr(scene, 'hidden_mask') else False
        views = (frame.in_view & ~hidden).sum(0)                    # (P, J)
        seen = {tr.track_id: tr.seen_twice for tr in tracker.tracks}
        frames.append({
            'gt_ids': frame.person_ids, 'gt': frame.joints, 'views': views,
            'ids': np.array([e.track_id for e in estimates], int),
            'joints': np.array([e.joints for e in estimates], float).reshape(-1, NUM_JOINTS, 3),
            'std': np.array([e.std for e in estimates], float).reshape(-1, NUM_JOINTS),
            'confidence': np.array([e.confidence for e in estimates],
                                   float).reshape(-1, NUM_JOINTS),
            'lost': np.array([e.state == 'lost' for e in estimates], bool),
            'seen_twice': np.array([seen[e.track_id] if seen.get(e.track_id) is not None
                                    else np.zeros(NUM_JOINTS, bool) for e in estimates],
                                   bool).reshape(-1, NUM_JOINTS)})
    return {'frames': frames}


def predictions(run: dict, max_std: Optional[float], include_lost: bool):
    """Per-frame (ids, joints) from the recorded estimates, under one reporting rule."""
    out = []
    for f in run['frames']:
        keep = np.ones(len(f['ids']), bool) if include_lost else ~f['lost']
        poses = f['joints'][keep].copy()
        if max_std is not None:
            poses[f['std'][keep] > max_std] = np.nan
        out.append((f['ids'][keep], poses))
    return out


def with_growth(run: dict, growth: float) -> dict:
    """Return the run as if the reported spreads grew by `growth` (m) per unsupported frame.

    A joint's spread grows, in quadrature with the samples' spread, by `growth` for every
    frame in a row that two views did not see it. A what-if of the report only: the filter
    would run the same, so the recorded spread and which joints two views saw give the
    answer without tracking again. (Tried as a tracker option, docs/tracker.md: in one-view
    spells it hides more good joints than bad ones.)
    """
    counts, frames = {}, []
    for f in run['frames']:
        std = f['std'].copy()
        for i, track_id in enumerate(f['ids']):
            previous = counts.get(track_id, np.zeros(NUM_JOINTS, int))
            counts[track_id] = np.where(f['seen_twice'][i], 0, previous + 1)
            std[i] = np.hypot(std[i], growth * counts[track_id])
        frames.append(dict(f, std=std))
    return {'frames': frames}


def classify(run: dict, max_std: float, min_joints_seen: int = 1):
    """Count classes per joint and views: (J, 5 views [0, 1, 2, 3, 4+], classes), spells too.

    A person is in a one-view spell where at most one view sees `min_joints_seen`+ joints.
    Returns (counts (J, 5, K), spell counts (2, J, K): [not in spell, in spell]).
    """
    counts = np.zeros((NUM_JOINTS, 5, len(CLASSES)), int)
    spell = np.zeros((2, NUM_JOINTS, len(CLASSES)), int)
    for f in run['frames']:
        gt, views = f['gt'], f['views']
        for p in range(len(f['gt_ids'])):
            torso = gt[p, TORSO].mean(0)
            in_spell = int((views[p] > 0).sum() > 0 and (_views_seeing(views[p]) <= 1))
            if len(f['ids']):
                gap = np.linalg.norm(f['joints'][:, TORSO].mean(1) - torso, axis=-1)
                k = int(gap.argmin())
                near = gap[k] <= TORSO_GATE_M
            else:
                near = False
            for j in range(NUM_JOINTS):
                if not near:
                    cls = 'no_track'
                else:
                    close = np.linalg.norm(f['joints'][k, j] - gt[p, j]) <= JOINT_THRESHOLD_M
                    hidden = f['std'][k, j] > max_std
                    if close:
                        cls = 'lost' if f['lost'][k] else 'spread' if hidden else 'reported'
                    else:
                        cls = 'off_hidden' if hidden or f['lost'][k] else 'off'
                c = CLASSES.index(cls)
                counts[j, min(int(views[p, j]), 4), c] += 1
                spell[in_spell, j, c] += 1
    return counts, spell


def _views_seeing(views_of_person: np.ndarray, min_joints: int = 5) -> int:
    """How many views see a person: the joint counts are per joint, so use the max as views."""
    # views_of_person (J,): views per joint; a view that sees most of the body raises all.
    return int(np.sort(views_of_person)[-min_joints])


def report(run: dict, max_std: float) -> str:
    """Text: MOTA under the reporting rules, then the class tables."""
    truth = [(f['gt_ids'], f['gt']) for f in run['frames']]
    lines = []
    for label, std, lost in (('scored (spread rule, no lost)', max_std, False),
                             ('no spread rule', None, False),
                             ('lost tracks reported', max_std, True),
                             ('neither', None, True)):
        rep = evaluate_tracking(truth, predictions(run, std, lost))
        per = ' '.join(f'{n[:7]} {m.mota:.3f} (FN {m.misses} FP {m.false_positives} '
                       f'sw {m.id_switches})' for n, m in rep.joints.items())
        lines.append(f'{label:32s} mean {rep.average["mota"]:.3f} | person switches '
                     f'{rep.person.id_switches} | {per}')
    counts, spell = classify(run, max_std)
    head = f'{"joint":12s}{"views":>6s}' + ''.join(f'{c:>11s}' for c in CLASSES)
    lines += ['', head]
    for name in DEFAULT_JOINTS:
        j = JOINT_INDEX[name]
        for v in range(5):
            if counts[j, v].sum():
                lines.append(f'{name:12s}{v:>6d}' + ''.join(f'{x:>11d}' for x in counts[j, v]))
    lines += ['', f'{"joint":12s}{"spell":>6s}' + ''.join(f'{c:>11s}' for c in CLASSES)]
    for name in DEFAULT_JOINTS:
        j = JOINT_INDEX[name]
        for s in range(2):
            lines.append(f'{name:12s}{s:>6d}' + ''.join(f'{x:>11d}' for x in spell[s, j]))
    return '\n'.join(lines)


def save(run: dict, path: str) -> None:
    """Keep a recorded run (object arrays) for `--load`."""
    np.save(path, np.array(run['frames'], dtype=object), allow_pickle=True)


def load(path: str) -> dict:
    """Read a run `save` wrote."""
    return {'frames': list(np.load(path, allow_pickle=True))}


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run (or load) one scene and print where its MOTA is lost."""
    parser = argparse.ArgumentParser(prog='miss_breakdown', description=__doc__.split('\n')[0])
    parser.add_argument('--family', choices=family_names())
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--frames', type=int, default=None)
    parser.add_argument('--head-map', choices=HEAD_MAPS, default='nose_first')
    parser.add_argument('--max-joint-std', type=float, default=MAX_JOINT_STD)
    parser.add_argument('--save', metavar='PATH')
    parser.add_argument('--load', metavar='PATH')
    parser.add_argument('--growth', type=float, default=None, metavar='M',
                        help='score as if the reported spread grew by M (m) per frame two '
                             'views did not see a joint (with_growth)')
    add_param_argument(parser)
    args = parser.parse_args(argv)
    if args.load:
        run = load(args.load)
    else:
        if not args.family:
            parser.error('--family is needed unless --load')
        scene = build_scene(load_family(args.family), args.seed, args.frames,
                            'shelf_measured', True, args.head_map)
        run = record_run(scene, parse_params(args.param))
        if args.save:
            save(run, args.save)
    if args.growth is not None:
        run = with_growth(run, args.growth)
    print(report(run, args.max_joint_std))
    return 0


if __name__ == '__main__':
    sys.exit(main())
