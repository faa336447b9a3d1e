# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Run the 4D Association peer (Zhang et al., CVPR 2020) on a synthetic scene and read its tracks.

The peer is not part of this project. Its batch driver is built from a checkout of
github.com/zhangyux15/4d_association with scripts/peer/ (see docs/benchmarks/peer.md); its
path is given on the command line (`studio_benchmark --peer PATH`), never assumed.

The scene goes to the peer the way a user's recording would: in the Shelf detection layout
(`data.synthetic.write_detection_layout`: calibration.json, detections/<camera>.txt, OpenPose
BODY_25 candidates and limb scores), with the calibration the tracker would get
(`scene_runs.tracker_rig`). The driver runs `LAYOUT OUT SETTINGS` and writes the peer's own
skeleton serialisation (SKEL19: "19 <frames>", per frame the number of people, per person its
id and a 4 x 19 block: x, y, z in metres and a confidence) and OUT.timing (milliseconds per
frame).
A joint with confidence 0 was not triangulated (the peer's value there is no estimate) and
is not predicted.
"""
import os
from pathlib import Path
import subprocess
import tempfile
from typing import List, Optional, Tuple

import numpy as np

from .scene_runs import tracker_rig
from ..core.skeleton import JOINT_NAMES, NUM_JOINTS
from ..data.synthetic import SyntheticScene, write_detection_layout
from ..evaluation.mot import Frame

PEER_NAME = '4D Association (Zhang et al., CVPR 2020)'
PEER_JOINTS = 19
# SKEL19 joint of each of our joints, read off the peer's BODY25 -> SKEL19 mapping (skel.h):
# 0 MidHip, 1 neck, 2/3 R/L hip, 4 nose, 5/6 R/L shoulder, 7/8 R/L knee, 9/10 R/L ear,
# 11/12 R/L elbow, 13/14 R/L ankle, 15/16 R/L wrist, 17/18 L/R big toe.
SKEL19_OF_JOINT = {
    'left_hip': 3, 'left_knee': 8, 'left_ankle': 14,
    'right_hip': 2, 'right_knee': 7, 'right_ankle': 13,
    'left_shoulder': 6, 'left_elbow': 12, 'left_wrist': 16,
    'right_shoulder': 5, 'right_elbow': 11, 'right_wrist': 15,
    'neck': 1, 'nose': 4,
}
SKEL19_COLUMNS = np.array([SKEL19_OF_JOINT[name] for name in JOINT_NAMES])
TIMEOUT_S = 1800


class PeerError(RuntimeError):
    """The peer binary failed or wrote something this reader does not understand."""


def read_peer_skeletons(path) -> List[Frame]:
    """Read the peer's SKEL19 serialisation as per-frame (ids (P,), joints (P, 14, 3))."""
    try:
        values = Path(path).read_text().split()
    except OSError as err:
        raise PeerError(f'cannot read the peer output {path}: {err}') from err
    position = 0

    def take(count: int) -> List[str]:
        nonlocal position
        if position + count > len(values):
            raise PeerError(f'{path}: ends early (at value {position})')
        chunk = values[position:position + count]
        position += count
        return chunk

    joints, frames = (int(v) for v in take(2))
    if joints != PEER_JOINTS:
        raise PeerError(f'{path}: {joints} joints per skeleton, expected SKEL19 ({PEER_JOINTS})')
    out = []
    for _ in range(frames):
        people = int(take(1)[0])
        ids, poses = [], []
        for _ in range(people):
            ids.append(int(take(1)[0]))
            block = np.array(take(4 * joints), float).reshape(4, joints)
            pose = block[:3].T[SKEL19_COLUMNS].copy()
            pose[block[3, SKEL19_COLUMNS] <= 0.0] = np.nan
            poses.append(pose)
        out.append((np.array(ids, int), np.array(poses, float).reshape(-1, NUM_JOINTS, 3)))
    if position != len(values):
        raise PeerError(f'{path}: {len(values) - position} values after the last frame')
    return out


def read_peer_timing(path) -> Optional[float]:
    """Median milliseconds per frame from the driver's OUT.timing (None if absent)."""
    try:
        times = np.loadtxt(path, ndmin=1)
    except (OSError, ValueError):
        return None
    return float(np.median(times)) if len(times) else None


def check_peer_binary(binary) -> Path:
    """Return the peer binary's path; ValueError when it is not an executable file."""
    path = Path(binary)
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise ValueError(f'peer binary {binary} is not an executable file (build it as '
                         'docs/benchmarks/peer.md says)')
    return path


def run_peer(binary, scene: SyntheticScene, settings: str = 'shelf', work_dir=None,
             threads: int = 1) -> Tuple[List[Frame], Optional[float]]:
    """Write the scene's detection layout, run the peer on it, return its frames and ms/frame.

    `settings`: the driver's 'shelf' (the peer's Shelf evaluation) or 'demo' (its own demo).
    `threads`: OpenMP threads of the peer (1 by default, as our tracker's num_threads:=1 on a
    shared machine; OpenMP's spinning threads are many times slower when cores are busy).
    """
    binary = check_peer_binary(binary)
    with tempfile.TemporaryDirectory(prefix='peer_', dir=work_dir) as scratch:
        layout = Path(scratch) / 'layout'
        # ground_truth.json too, as `tracking_benchmark --write-dataset` writes it: the peer
        # never reads it; a test's stand-in for the peer does.
        write_detection_layout(scene, layout, calibration_rig=tracker_rig(scene))
        out = Path(scratch) / 'skeletons.txt'
        env = dict(os.environ, OMP_NUM_THREADS=str(threads))
        try:
            done = subprocess.run([str(binary), str(layout), str(out), settings], env=env,
                                  capture_output=True, text=True, timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired as err:
            raise PeerError(f'peer {binary} ran past {TIMEOUT_S} s') from err
        if done.returncode != 0:
            tail = '\n'.join((done.stdout + done.stderr).splitlines()[-10:])
            raise PeerError(f'peer {binary} exited with status {done.returncode}:\n{tail}')
        frames = read_peer_skeletons(out)
        if len(frames) != len(scene):
            raise PeerError(f'peer wrote {len(frames)} frames for a {len(scene)}-frame scene')
        return frames, read_peer_timing(Path(f'{out}.timing'))
