# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the Shelf readers and the BODY_25 -> 14-joint part-field mapping."""
import gzip
from pathlib import Path

from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMB_NAMES, NUM_JOINTS
from mvbayes_ros.data.body25 import (
    B25, BODY25_LIMBS, Body25Detections, chain_affinity, compose_affinity, joint_candidates,
    limb_segments, NUM_BODY25_JOINTS, to_part_fields)
from mvbayes_ros.data.shelf import load_shelf, read_detections, read_ground_truth
import numpy as np
import pytest

SHELF_DIR = Path(__file__).resolve().parents[2] / 'data' / 'shelf'


@pytest.fixture(scope='module')
def shelf():
    """Load the Shelf data shipped in the repository once per module."""
    return load_shelf(SHELF_DIR)


def _detections(candidates):
    """Build detections from {body25 joint: [[x, y, s], ...]}, all affinities zero."""
    joints = [np.asarray(candidates.get(j, np.zeros((0, 3))), float).reshape(-1, 3)
              for j in range(NUM_BODY25_JOINTS)]
    pafs = [np.zeros((len(joints[a]), len(joints[b]))) for a, b in BODY25_LIMBS]
    return Body25Detections(joints, pafs)


def _set_paf(dets, a, b, matrix):
    dets.pafs[BODY25_LIMBS.index((a, b))] = np.asarray(matrix, float)


def test_shipped_shelf_data_loads(shelf):
    assert len(shelf.rig) == 5 and shelf.rig.names == ['0', '1', '2', '3', '4']
    assert shelf.frames[0] == 300 and shelf.frames[-1] == 600
    assert all(len(per_camera) == 301 for per_camera in shelf.detections)
    assert sorted(shelf.ground_truth) == list(range(300, 451))
    people = set().union(*(gt.joints for gt in shelf.ground_truth.values()))
    assert people == {0, 2}  # actors A1 and A3 of the protocol
    first = shelf.frame_detections(0)[0]
    assert [len(c) for c in first.joints][:3] == [1, 2, 2]
    assert first.joints[0][0] == pytest.approx([0.638639 * 1031, 0.209176 * 775, 0.912332])


def test_ground_truth_projects_onto_the_detections(shelf):
    """Checks calibration, pixel scaling and joint order of GT and detections together."""
    gt_to_body25 = [11, 10, 9, 12, 13, 14, 4, 3, 2, 5, 6, 7, 1]  # GT joints 0..12
    errors = []
    for frame in (300, 380, 450):
        dets = shelf.frame_detections(shelf.frames.index(frame))
        for joints in shelf.ground_truth[frame].joints.values():
            uv, _ = shelf.rig.project(joints[:13])
            for cam in range(5):
                for k, b in enumerate(gt_to_body25):
                    cand = dets[cam].joints[b]
                    if len(cand):
                        errors.append(np.linalg.norm(cand[:, :2] - uv[cam, k], axis=1).min())
    assert np.median(errors) < 25.0


def test_detection_errors_name_file_and_line(tmp_path):
    good = (SHELF_DIR / 'detections' / '0.txt.gz')
    with gzip.open(good, 'rt') as handle:
        lines = handle.read().splitlines()
    truncated = tmp_path / 'truncated.txt'
    truncated.write_text('\n'.join(lines[:500]) + '\n')
    with pytest.raises(ValueError, match=r'truncated\.txt.*file ends'):
        read_detections(truncated, (1032, 776))
    broken = list(lines[:2000])
    broken[7] = '0.27 abc'
    bad = tmp_path / 'bad.txt'
    bad.write_text('\n'.join(broken) + '\n')
    with pytest.raises(ValueError, match=r'bad\.txt:8: frame 0 joint 1 .*abc'):
        read_detections(bad, (1032, 776))
    with pytest.raises(ValueError, match='not found'):
        read_detections(tmp_path / 'missing.txt', (1032, 776))


def test_ground_truth_errors(tmp_path):
    path = tmp_path / 'gt.txt'
    path.write_text('14 1\n')
    with pytest.raises(ValueError, match=r'gt\.txt:1: expected 15 joints'):
        read_ground_truth(path)
    block = '\n'.join([' '.join(['0.5'] * 15)] * 3 + [' '.join(['1'] * 15)])
    path.write_text(f'15 1\n2\n0\n{block}\n0\n{block}\n')
    with pytest.raises(ValueError, match='appears twice'):
        read_ground_truth(path)
    path.write_text(f'15 1\n1\n3\n{block}\n')
    frames = read_ground_truth(path)
    assert frames[300].joints[3].shape == (15, 3) and frames[300].valid[3].all()


def test_compose_affinity_is_max_min():
    first = np.array([[0.9, 0.2], [0.1, 0.8]])
    second = np.array([[0.5, 0.0, 0.3], [0.7, 0.6, 0.0]])
    expected = np.array([[0.5, 0.2, 0.3], [0.7, 0.6, 0.1]])
    np.testing.assert_allclose(compose_affinity(first, second), expected)
    assert compose_affinity(np.zeros((2, 0)), np.zeros((0, 3))).shape == (2, 3)


def test_head_map_gets_nose_eye_and_ear_candidates():
    dets = _detections({B25['nose']: [[100, 100, 0.9]], B25['right_ear']: [[90, 100, 0.5]],
                        B25['left_eye']: [[105, 95, 0.7]], B25['neck']: [[100, 140, 0.8]]})
    cands = joint_candidates(dets, 'max_of_five')  # the authors' head channel
    assert len(cands[JOINT_INDEX['nose']]) == 3
    assert len(cands[JOINT_INDEX['neck']]) == 1
    assert sum(len(c) for c in cands) == 4


def test_neck_hip_affinity_composes_through_mid_hip():
    dets = _detections({B25['neck']: [[100, 100, 1.0], [300, 100, 1.0]],
                        B25['mid_hip']: [[100, 200, 1.0], [300, 200, 1.0]],
                        B25['right_hip']: [[90, 200, 1.0], [290, 200, 1.0]],
                        B25['left_hip']: [[110, 200, 1.0]]})
    _set_paf(dets, 1, 8, [[0.9, 0.0], [0.1, 0.8]])
    _set_paf(dets, 8, 9, [[0.7, 0.0], [0.0, 0.95]])
    _set_paf(dets, 8, 12, [[0.6], [0.0]])
    neck_rhip = chain_affinity(dets, (B25['neck'], B25['mid_hip'], B25['right_hip']))
    np.testing.assert_allclose(neck_rhip, [[0.7, 0.0], [0.1, 0.8]])
    segments = limb_segments(dets)
    rhip = segments[LIMB_NAMES.index('neck-right_hip')]
    assert len(rhip) == 3  # the zero-affinity pair is not painted
    np.testing.assert_allclose(sorted(rhip[:, 4]), [0.1, 0.7, 0.8])
    # hip-hip: from the left hip through MidHip (reversed limb 8->12) to the right hip.
    hips = segments[LIMB_NAMES.index('left_hip-right_hip')]
    np.testing.assert_allclose(hips, [[110, 200, 90, 200, 0.6]])
    powered = limb_segments(dets, paf_power=0.2)[LIMB_NAMES.index('left_hip-right_hip')]
    assert powered[0, 4] == pytest.approx(0.6 ** 0.2)


def test_direct_limbs_and_reversed_orientation():
    dets = _detections({B25['right_shoulder']: [[200, 100, 1.0]],
                        B25['right_elbow']: [[200, 180, 1.0]]})
    _set_paf(dets, 2, 3, [[0.9]])
    seg = limb_segments(dets)[LIMB_NAMES.index('right_shoulder-right_elbow')]
    np.testing.assert_allclose(seg, [[200, 100, 200, 180, 0.9]])
    fields = to_part_fields(dets, (1032, 776))
    paf = fields.paf[LIMB_NAMES.index('right_shoulder-right_elbow')]
    assert paf[1, 17, 25] == pytest.approx(0.9, rel=1e-6) and paf[0, 17, 25] == 0.0


def test_to_part_fields_on_a_shelf_frame(shelf):
    dets = shelf.frame_detections(0)[0]
    fields = to_part_fields(dets, (1032, 776), stride=8)
    assert fields.conf.shape == (NUM_JOINTS, 97, 129)
    assert fields.paf.shape == (14, 2, 97, 129)
    assert fields.stride == 8.0
    assert 0.5 < fields.conf.max() <= 1.0
    norms = np.linalg.norm(fields.paf, axis=1)
    assert norms.max() <= 1.0 + 1e-6
    assert (norms.reshape(14, -1).max(axis=1) > 0.3).sum() >= 12  # most limbs are painted
    broken = Body25Detections(list(dets.joints), [np.zeros((5, 5))] + list(dets.pafs[1:]))
    with pytest.raises(ValueError, match='limb 0'):
        to_part_fields(broken, (1032, 776))
