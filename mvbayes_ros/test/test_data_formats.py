# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the readers for the public dataset layouts, on the shipped format samples."""
from pathlib import Path
import pickle

from mvbayes_ros.core.cameras import load_calibration
from mvbayes_ros.core.skeleton import JOINT_INDEX
from mvbayes_ros.data.dataset_formats import (
    coco_to_joints, coco_to_part_fields, list_camera_images, read_actors_gt, read_actors_gt_2d,
    read_voxelpose_predictions)
from mvbayes_ros.evaluation.pcp import evaluate_pcp
import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[2] / 'data'
SAMPLES = DATA / 'format_samples'


def test_actors_gt_3d_and_2d_agree_with_both_calibrations():
    gt = read_actors_gt(SAMPLES / 'shelf' / 'actorsGT.mat')
    assert sorted(gt) == [0, 1, 2]
    assert all(sorted(frame.joints) == [0, 2] for frame in gt.values())
    joints = gt[0].joints[0]
    assert joints.shape == (15, 3)
    np.testing.assert_allclose(joints[0], [-0.14304384, -0.09228449, -0.04118636], rtol=1e-6)
    np.testing.assert_allclose(joints[14], 0.5 * (joints[2] + joints[3]))
    gt2d = read_actors_gt_2d(SAMPLES / 'shelf' / 'actorsGT.mat')
    assert sorted(gt2d[1][2]) == [0, 1, 2, 3, 4]
    voxelpose = load_calibration(SAMPLES / 'shelf' / 'calibration_shelf.json',
                                 image_size=(1032, 776))
    shelf = load_calibration(DATA / 'shelf' / 'calibration.json')
    for rig in (voxelpose, shelf):
        for frame in gt:
            uv, _ = rig.project(gt[frame].joints[2][:14])
            for camera in range(5):
                assert np.abs(uv[camera] - gt2d[frame][2][camera]).max() < 0.5


def test_actors_gt_campus_sample_and_pcp_of_itself():
    gt = read_actors_gt(SAMPLES / 'campus' / 'actorsGT.mat', first_frame=350)
    assert sorted(gt) == [350, 351, 352]
    assert sorted(gt[350].joints) == [0]
    # Scoring the ground truth against itself, with a nose that reproduces its head bottom.
    preds = {}
    for frame, people in gt.items():
        j = people.joints[0]
        pose = np.zeros((14, 3))
        for gt_index, name in enumerate(['right_ankle', 'right_knee', 'right_hip', 'left_hip',
                                         'left_knee', 'left_ankle', 'right_wrist', 'right_elbow',
                                         'right_shoulder', 'left_shoulder', 'left_elbow',
                                         'left_wrist']):
            pose[JOINT_INDEX[name]] = j[gt_index]
        centre = 0.5 * (j[8] + j[9])
        pose[JOINT_INDEX['nose']] = centre + 2 * (j[12] - centre)
        preds[frame] = pose[None]
    result = evaluate_pcp(preds, gt)
    assert result.per_actor_part[0][:8].min() == 100.0  # limbs exact; the head is derived


def test_actors_gt_errors(tmp_path):
    import scipy.io
    path = tmp_path / 'other.mat'
    scipy.io.savemat(path, {'something': np.zeros(3)})
    with pytest.raises(ValueError, match=r"other\.mat: no variable 'actor3D'"):
        read_actors_gt(path)
    with pytest.raises(ValueError, match='cannot read MATLAB file'):
        (tmp_path / 'junk.mat').write_bytes(b'not a mat file')
        read_actors_gt(tmp_path / 'junk.mat')


def test_voxelpose_prediction_pickle():
    preds = read_voxelpose_predictions(SAMPLES / 'shelf' / 'pred_shelf_maskrcnn_hrnet_coco.pkl')
    assert len(preds) == 15
    assert sorted({camera for camera, _ in preds}) == [0, 1, 2, 3, 4]
    assert preds[(0, 1)].shape == (5, 17, 3)
    joints = coco_to_joints(preds[(0, 0)])
    coco = preds[(0, 0)]
    np.testing.assert_allclose(joints[:, JOINT_INDEX['left_wrist']], coco[:, 9])
    np.testing.assert_allclose(joints[:, JOINT_INDEX['neck'], :2],
                               0.5 * (coco[:, 5, :2] + coco[:, 6, :2]))
    fields = coco_to_part_fields(coco, (1032, 776), stride=8)
    assert fields.conf.shape == (14, 97, 129)
    wrist = coco[np.argmax(coco[:, 9, 2]), 9]
    cell = fields.conf[JOINT_INDEX['left_wrist'], int(round(wrist[1] / 8)),
                       int(round(wrist[0] / 8))]
    assert cell > 0.5 * wrist[2]


def test_voxelpose_prediction_errors(tmp_path):
    path = tmp_path / 'pred.pkl'
    path.write_bytes(pickle.dumps({'0_1': [{'pred': np.zeros((16, 3))}]}))
    with pytest.raises(ValueError, match=r"pred\.pkl: key '0_1' person 0"):
        read_voxelpose_predictions(path)
    path.write_bytes(pickle.dumps({'frame0': []}))
    with pytest.raises(ValueError, match='not "<camera>_<frame>"'):
        read_voxelpose_predictions(path)


def test_camera_image_folders(tmp_path):
    for camera in (10, 2, 0):  # numeric, not lexical, order
        folder = tmp_path / f'Camera{camera}'
        folder.mkdir()
        for frame in (300, 301, 9, 302):
            (folder / f'img_{frame:06d}.png').write_bytes(b'')
        (folder / 'notes.txt').write_text('ignored')
    (tmp_path / 'Camera2' / 'img_000302.png').unlink()
    names, frames = list_camera_images(tmp_path)
    assert names == ['Camera0', 'Camera2', 'Camera10']
    assert list(frames) == [9, 300, 301]
    assert [p.parent.name for p in frames[300]] == names
    (tmp_path / 'Camera0' / 'img_300.png').write_bytes(b'')
    with pytest.raises(ValueError, match='two images for frame 300'):
        list_camera_images(tmp_path)
    with pytest.raises(ValueError, match='does not exist'):
        list_camera_images(tmp_path, cameras=['Camera7'])
