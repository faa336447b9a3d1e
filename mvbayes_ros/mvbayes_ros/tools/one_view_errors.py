# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Where the joints one view sees are off: along that view's line of sight, or sideways.

    python -m mvbayes_ros.tools.one_view_errors --family NAME --seed S [--frames N]
                                                [--param name:=value ...]

One tracker run through one family scene. Every ground-truth joint that exactly one view can
detect (in its image, not hidden by a spell) and whose person has a reported track (torso
within 0.3 m, not 'lost') gives one row: its error split into the part along the seeing
view's line of sight (depth; negative: towards the camera) and the part across it, whether
its parent joint (the skeleton's tree, proposals.PARENT) is more than 10 cm off, and where
the ray x limb-sphere rule would put it: on the seeing view's ray through the estimate, at
the true limb length from the estimated parent, the nearer of the two points (and the other
one). The table per joint says whether one-view joints are off in depth or sideways, and
whether a limb-sphere proposal could help (it cannot where the parent is off too).
"""
import argparse
import sys
from typing import Optional, Sequence

import numpy as np

from .cli_params import add_param_argument, parse_params
from .scene_runs import tracker_rig
from .speed_benchmark import make_tracker
from .studio_benchmark import build_scene
from ..core.proposals import PARENT
from ..core.skeleton import JOINT_INDEX
from ..data.families import family_names, load_family
from ..data.head_map import HEAD_MAPS
from ..evaluation.mot import JOINT_THRESHOLD_M

JOINTS = ('nose', 'neck', 'left_shoulder', 'right_shoulder', 'left_elbow', 'right_elbow',
          'left_wrist', 'right_wrist', 'left_ankle', 'right_ankle')
TORSO = [JOINT_INDEX[n] for n in ('left_shoulder', 'right_shoulder', 'left_hip', 'right_hip')]
TORSO_GATE_M = 0.3


def split_error(estimate: np.ndarray, truth: np.ndarray, eye: np.ndarray):
    """Return the error's part along the line of sight eye -> truth, and its size across it."""
    sight = (truth - eye) / np.linalg.norm(truth - eye)
    error = estimate - truth
    along = float(error @ sight)
    return along, float(np.linalg.norm(error - along * sight))


def sphere_points(eye: np.ndarray, through: np.ndarray, centre: np.ndarray, radius: float):
    """Return the ray eye -> through's two points at `radius` from `centre`, nearer one first.

    Where the ray passes farther than `radius` from `centre`, both are its point nearest it.
    """
    d = (through - eye) / np.linalg.norm(through - eye)
    foot = eye + ((centre - eye) @ d) * d
    half = np.sqrt(max(radius ** 2 - float(np.sum((centre - foot) ** 2)), 0.0))
    ahead, behind = foot + half * d, foot - half * d
    if np.linalg.norm(ahead - through) <= np.linalg.norm(behind - through):
        return ahead, behind
    return behind, ahead


def record_rows(scene, params: dict, joints: Sequence[str] = JOINTS):
    """Run the tracker through `scene`; one row (dict) per one-view ground-truth joint."""
    tracker = make_tracker(tracker_rig(scene), params)
    wanted = [(name, JOINT_INDEX[name]) for name in joints]
    rows = []
    for t in range(len(scene)):
        frame = scene.frame(t)
        estimates = tracker.step(frame.fields)
        hidden = scene.hidden_mask(t) if hasattr(scene, 'hidden_mask') else False
        visible = frame.in_view & ~hidden                            # (C, P, J)
        reported = [e for e in estimates if e.state != 'lost']
        if not reported:
            continue
        poses = np.array([e.joints for e in reported])
        for p in range(len(frame.person_ids)):
            truth = frame.joints[p]
            gap = np.linalg.norm(poses[:, TORSO].mean(1) - truth[TORSO].mean(0), axis=-1)
            k = int(gap.argmin())
            if gap[k] > TORSO_GATE_M:
                continue
            for name, j in wanted:
                views = np.flatnonzero(visible[:, p, j])
                if len(views) != 1:
                    continue
                eye = scene.rig.cameras[views[0]].center
                along, across = split_error(poses[k, j], truth[j], eye)
                row = {'joint': name, 'error': float(np.linalg.norm(poses[k, j] - truth[j])),
                       'along': along, 'across': across}
                parent = PARENT[j]
                if parent >= 0:
                    length = float(np.linalg.norm(truth[j] - truth[parent]))
                    near, far = sphere_points(eye, poses[k, j], poses[k, parent], length)
                    row.update(parent_error=float(np.linalg.norm(poses[k, parent] -
                                                                 truth[parent])),
                               sphere_near=float(np.linalg.norm(near - truth[j])),
                               sphere_far=float(np.linalg.norm(far - truth[j])))
                rows.append(row)
    return rows


def table(rows, threshold: float = JOINT_THRESHOLD_M) -> str:
    """Text: per joint, how many rows are off, and how (medians over the off rows)."""
    lines = [f'{"joint":15s}{"n":>5s}{"off %":>7s}{"along":>8s}{"|along|":>9s}{"across":>8s}'
             f'{"parent off %":>14s}{"sphere ok %":>13s}{"other ok %":>12s}{"est ok %":>10s}'
             f'{"sphere ok % (all)":>19s}']
    for name in JOINTS:
        mine = [r for r in rows if r['joint'] == name]
        if not mine:
            continue
        off = [r for r in mine if r['error'] > threshold]

        def median(key, rs=off):
            values = [r[key] for r in rs if key in r]
            return float(np.median(values)) if values else float('nan')

        def share(test, rs):
            rs = [r for r in rs if 'sphere_near' in r]
            return 100.0 * np.mean([test(r) for r in rs]) if rs else float('nan')

        size = float(np.median([abs(r['along']) for r in off])) if off else float('nan')
        lines.append(
            f'{name:15s}{len(mine):5d}{100.0 * len(off) / len(mine):7.1f}'
            f'{median("along"):+8.3f}{size:9.3f}'
            f'{median("across"):8.3f}'
            f'{share(lambda r: r["parent_error"] > threshold, off):14.1f}'
            f'{share(lambda r: r["sphere_near"] <= threshold, off):13.1f}'
            f'{share(lambda r: r["sphere_far"] <= threshold, off):12.1f}'
            f'{100.0 * (1 - len(off) / len(mine)):10.1f}'
            f'{share(lambda r: r["sphere_near"] <= threshold, mine):19.1f}')
    return '\n'.join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run one scene and print where its one-view joints are off."""
    parser = argparse.ArgumentParser(prog='one_view_errors', description=__doc__.split('\n')[0])
    parser.add_argument('--family', choices=family_names(), required=True)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--frames', type=int, default=None)
    parser.add_argument('--head-map', choices=HEAD_MAPS, default='nose_first')
    add_param_argument(parser)
    args = parser.parse_args(argv)
    scene = build_scene(load_family(args.family), args.seed, args.frames, 'shelf_measured',
                        True, args.head_map)
    print(table(record_rows(scene, parse_params(args.param))))
    return 0


if __name__ == '__main__':
    sys.exit(main())
