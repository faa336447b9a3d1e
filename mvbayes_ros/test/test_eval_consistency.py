# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The ground-truth-free consistency report flags the joints that disagree with the detections."""
import csv
import json

from mvbayes_ros.core.skeleton import JOINT_INDEX, JOINT_NAMES, LIMB_NAMES
from mvbayes_ros.data import synthetic
from mvbayes_ros.evaluation import consistency as cons
from mvbayes_ros.evaluation.pcp import ground_truth_from_joints, PART_NAMES
from mvbayes_ros.tools import shelf_benchmark as bench
import numpy as np
import pytest

NUM_FRAMES = 6
ARM = ('right_elbow', 'right_wrist')
SHIFT = np.array([0.21, 0.21, 0.0])  # metres, level and diagonal: across every view of the ring


@pytest.fixture(scope='module')
def scene():
    rig = synthetic.make_ring_rig(4)  # Shelf-sized images, 1032 x 776
    config = synthetic.SceneConfig(num_people=2, num_frames=NUM_FRAMES, min_separation=1.0)
    return synthetic.SyntheticScene(rig, config, seed=3)


def _tracks(scene, displaced=True):
    """Return the true poses as tracks 10, 11; track 10's right elbow and wrist moved by SHIFT."""
    tracks = {}
    for t, (ids, joints) in enumerate(scene.ground_truth()):
        joints = joints.copy()
        if displaced:
            joints[0, [JOINT_INDEX[j] for j in ARM]] += SHIFT
        tracks[t] = (ids + 10, joints)
    return tracks


def _report(scene, tracks, **config):
    frames = ((t, scene.frame(t).fields) for t in range(NUM_FRAMES))
    return cons.consistency_report(scene.rig, frames, tracks, cons.ConsistencyConfig(**config))


def test_displaced_arm_is_flagged_and_nothing_else(scene):
    report = _report(scene, _tracks(scene))
    assert report.track_ids == [10, 11] and report.frames == list(range(NUM_FRAMES))
    joints_off, limbs_off = report.flags(10)
    arm = [JOINT_INDEX[j] for j in ARM]
    assert joints_off[:, arm].all()
    assert not np.delete(joints_off, arm, axis=1).any(), \
        [JOINT_NAMES[j] for j in np.flatnonzero(joints_off.any(0))]
    forearm = LIMB_NAMES.index('right_elbow-right_wrist')
    assert limbs_off[:, forearm].all()
    arm_limbs = [LIMB_NAMES.index('right_shoulder-right_elbow'), forearm]
    assert not np.delete(limbs_off, arm_limbs, axis=1).any()
    other_joints, other_limbs = report.flags(11)
    assert not other_joints.any() and not other_limbs.any()
    # The untouched joints agree (they are not merely unjudged).
    assert (report.joint_state[:, 1] == cons.AGREES).mean() > 0.9
    # Flags in PCP terms: the right arm's two parts of track 10, nothing else.
    parts = cons.part_flags(report)
    upper, lower = PART_NAMES.index('right_upper_arm'), PART_NAMES.index('right_lower_arm')
    assert parts[:, 0, [upper, lower]].all()
    assert not np.delete(parts[:, 0], [upper, lower], axis=1).any() and not parts[:, 1].any()


def test_true_poses_raise_no_flag(scene):
    report = _report(scene, _tracks(scene, displaced=False))
    assert not (report.joint_state == cons.OFF).any()
    assert not (report.limb_state == cons.OFF).any()
    assert (report.limb_support[report.limb_state == cons.AGREES] > 0.5).all()


def test_flags_against_pcp(scene):
    tracks = _tracks(scene)
    report = _report(scene, tracks)
    truth = ground_truth_from_joints(dict(enumerate(scene.ground_truth())))
    result = cons.compare_with_pcp(report, tracks, truth, actors=(0, 1))
    # Moving the elbow and wrist 0.3 m makes the forearm wrong (mean endpoint error 0.3 m);
    # both arm parts are flagged (the elbow is off), every wrong part among them.
    assert result['per_part']['right_lower_arm']['wrong'] == NUM_FRAMES
    assert result['flagged'] == 2 * NUM_FRAMES and result['unmatched_parts'] == 0
    assert result['recall'] == 1.0
    assert result['precision'] == result['wrong'] / result['flagged']
    assert 'right_lower_arm' in cons.pcp_comparison_table(result)


def test_tables_and_picture(scene, tmp_path):
    report = _report(scene, _tracks(scene))
    paths = cons.write_tables(report, tmp_path)
    rows = list(csv.DictReader(open(paths['joints'])))
    assert len(rows) == NUM_FRAMES * 2 * len(JOINT_NAMES)
    off = {(r['track'], r['joint']) for r in rows if r['state'] == 'off'}
    assert off == {('10', j) for j in ARM}
    summary = json.loads(open(paths['summary']).read())
    assert summary['tracks']['10']['joints_off']['right_wrist'] == NUM_FRAMES
    cons.plot_report(report, tmp_path / 'report.png')
    assert (tmp_path / 'report.png').stat().st_size > 10000


def test_benchmark_writes_the_report(scene, tmp_path, capsys):
    root = tmp_path / 'recording'
    synthetic.write_detection_layout(scene, root)
    out = tmp_path / 'report'
    rc = bench.main(['--dataset', str(root), '--in-process', '--output',
                     str(tmp_path / 'tracks.jsonl'), '--consistency', str(out),
                     '--param', 'num_samples:=60', '--param', 'refine_samples:=10',
                     '--param', 'num_threads:=1'])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert 'flags against the parts PCP scores wrong' in text
    for name in ('joints.csv', 'limbs.csv', 'summary.json', 'consistency.png',
                 'pcp_comparison.json'):
        assert (out / name).is_file(), name
