# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A recording in the Shelf detection layout: reading it, its ground truth, and bad files."""
import json
import shutil

from mvbayes_ros.core.skeleton import JOINT_INDEX
from mvbayes_ros.data import synthetic
from mvbayes_ros.data.detection_layout import (annotated_joints, load_detection_recording,
                                               read_any_ground_truth)
from mvbayes_ros.evaluation.pcp import to_gt_layout
import numpy as np
import pytest

NUM_FRAMES = 6


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    """Write a small synthetic scene (3 cameras, 2 people) in the detection layout."""
    root = tmp_path_factory.mktemp('recording')
    rig = synthetic.make_ring_rig(3, image_size=(400, 300))
    scene = synthetic.SyntheticScene(rig, synthetic.SceneConfig(num_people=2,
                                                                num_frames=NUM_FRAMES), seed=3)
    synthetic.write_detection_layout(scene, root)
    return root, scene


def _copy(recording, tmp_path):
    root = tmp_path / 'copy'
    shutil.copytree(recording[0], root)
    return root


def test_recording_loads_with_frames_from_zero(recording):
    root, scene = recording
    data = load_detection_recording(root)
    assert data.frames == list(range(NUM_FRAMES))
    assert data.rig.names == ['0', '1', '2'] and data.rig.cameras[0].width == 400
    assert data.ground_truth_path == root / 'ground_truth.json'
    ids, joints = data.tracking_truth[4]
    assert ids.tolist() == [0, 1]
    np.testing.assert_allclose(joints, scene.frame(4).joints, atol=1e-5)
    np.testing.assert_allclose(data.ground_truth[4].joints[1], to_gt_layout(joints[1]))
    assert len(data.frame_detections(5)) == 3
    assert not load_detection_recording(root, use_ground_truth=False).ground_truth


def test_shelf_text_and_actors_mat_ground_truth(recording, tmp_path):
    """Shelf's GT text and actorsGT.mat read into the same 15-joint truth; MOT lacks the nose."""
    import scipy.io
    _, scene = recording
    truth = [to_gt_layout(scene.frame(t).joints) for t in range(NUM_FRAMES)]  # (P, 15, 3)
    lines = [f'15 {NUM_FRAMES}']
    for poses in truth:
        lines.append(str(len(poses)))
        for person, pose in enumerate(poses):
            lines.append(str(person))
            lines.extend(' '.join(f'{v:.6f}' for v in row) for row in pose.T)
            lines.append(' '.join(['1'] * 15))
    text = tmp_path / 'ground_truth.txt'
    text.write_text('\n'.join(lines) + '\n')
    cells = np.empty((1, 2), object)
    for person in range(2):
        frames = np.empty((NUM_FRAMES, 1), object)
        for t in range(NUM_FRAMES):
            frames[t, 0] = truth[t][person][:14]
        cells[0, person] = frames
    mat = tmp_path / 'actorsGT.mat'
    scipy.io.savemat(mat, {'actor3D': cells})
    for path in (text, mat):
        pcp_truth, tracking = read_any_ground_truth(path, NUM_FRAMES)
        assert sorted(pcp_truth) == list(range(NUM_FRAMES))
        np.testing.assert_allclose(pcp_truth[2].joints[1], truth[2][1], atol=1e-5)
        ids, joints = tracking[2]
        head = [JOINT_INDEX['neck'], JOINT_INDEX['nose']]  # not in the 15-joint layout
        assert ids.tolist() == [0, 1] and np.isnan(joints[:, head]).all()
        np.testing.assert_allclose(joints[:, :12], scene.frame(2).joints[:, :12], atol=1e-5)
        assert annotated_joints(tracking, ('nose', 'left_wrist')) == ('left_wrist',)
    with pytest.raises(ValueError, match=r'ground_truth\.txt: ground truth for 6 frames, but '
                                         r'the detection files hold 4 frames'):
        read_any_ground_truth(text, 4)


def _calibration(root, change):
    path = root / 'calibration.json'
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data, indent=1))


def _detections(root, camera, change):
    path = root / 'detections' / f'{camera}.txt'
    path.write_text('\n'.join(change(path.read_text().splitlines())) + '\n')


def _non_numeric(lines):
    lines[6] = lines[6].split()[0] + ' 0.4x'
    return lines


def _pixels(lines):
    lines[2] = ' '.join(f'{float(v) * 399:.3f}' for v in lines[2].split())
    return lines


BAD_FILES = [
    ('missing key', lambda r: _calibration(r, lambda c: c['1'].pop('K')),
     r"calibration\.json, camera 1: missing key 'K'"),
    ('matrix size', lambda r: _calibration(r, lambda c: c['2'].update(RT=c['2']['RT'][:9])),
     r"calibration\.json, camera 2: key 'RT': expected 12 numbers, got 9"),
    ('image size', lambda r: _calibration(r, lambda c: c['0'].update(imgSize=[400, 'x'])),
     r"camera 0: key 'imgSize': not a list of numbers"),
    ('not json', lambda r: (r / 'calibration.json').write_text('{"0": {'),
     r'cannot read calibration .*calibration\.json'),
    ('truncated', lambda r: _detections(r, 1, lambda lines: lines[:len(lines) // 2]),
     r'detections/1\.txt:\d+ \(end of file\): file ends while reading frame \d+ joint'),
    ('non-numeric', lambda r: _detections(r, 2, _non_numeric),
     r"detections/2\.txt:7: frame 0 joint \d+ candidates: not a number '0\.4x'"),
    ('pixel coordinates', lambda r: _detections(r, 0, _pixels),
     r'detections/0\.txt:3: frame 0 joint 0 candidate 0: x = [\d.]+ is not a normalised'),
    ('extra frames', lambda r: _detections(r, 0, lambda lines: ['4\t5'] + lines[1:]),
     r'detections/0\.txt:\d+: unexpected data after 5 frames'),
    ('no detection file', lambda r: (r / 'detections' / '2.txt').rename(r / 'cam2.txt'),
     r"camera '2' of the calibration has no detection file .*detections/2\.txt \(found in "
     r'.*: 0\.txt, 1\.txt\)'),
    ('no calibration', lambda r: (r / 'calibration.json').unlink(), r'no calibration\.json'),
    ('ground truth shape', lambda r: (r / 'ground_truth.json').write_text(
        '[{"frame": 0, "ids": [0], "joints": [[1, 2, 3]]}]'),
     r'ground_truth\.json: entry 0 \(frame 0\): joints must be 1 x 14 x 3 for 1 ids'),
    ('ground truth gap', lambda r: (r / 'ground_truth.json').write_text(
        '[{"frame": 0, "ids": [], "joints": []}, {"frame": 2, "ids": [], "joints": []}]'),
     r'ground_truth\.json: entry 1: frame 2 after frame 0: entries must be consecutive'),
    ('ground truth syntax', lambda r: (r / 'ground_truth.json').write_text('[{"frame": 0,\n}'),
     r'ground_truth\.json:2:1: not valid JSON'),
]


@pytest.mark.parametrize('change, message', [case[1:] for case in BAD_FILES],
                         ids=[case[0] for case in BAD_FILES])
def test_bad_files_name_the_file_and_the_place(recording, tmp_path, change, message):
    root = _copy(recording, tmp_path)
    change(root)
    with pytest.raises(ValueError, match=message):
        load_detection_recording(root)


def test_cameras_with_different_frame_counts(recording, tmp_path):
    root = _copy(recording, tmp_path)
    shorter = tmp_path / 'shorter'
    synthetic.write_detection_layout(recording[1], shorter, frames=range(NUM_FRAMES - 1))
    shutil.copy(shorter / 'detections' / '1.txt', root / 'detections' / '1.txt')
    with pytest.raises(ValueError, match=r'different numbers of frames \(0\.txt: 6, 1\.txt: 5, '
                                         r'2\.txt: 6\)'):
        load_detection_recording(root)
