# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Cameras, projection, fundamental matrices and triangulation against exact data."""
import json

from mvbayes_ros.core.cameras import Camera, CameraRig, load_calibration
from mvbayes_ros.core.triangulation import epipolar_distance, reprojection_error, triangulate_dlt
from mvbayes_ros.data.synthetic import make_ring_rig
import numpy as np
import pytest


def _points(n=50, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform([-1.5, -1.5, 0.0], [1.5, 1.5, 2.0], (n, 3))


def test_projection_matches_projection_matrix():
    rig = make_ring_rig(4)
    pts = _points()
    uv, depth = rig.project(pts)
    homog = np.concatenate([pts, np.ones((len(pts), 1))], 1) @ \
        rig.projection_matrices.transpose(0, 2, 1)
    assert np.allclose(uv, homog[..., :2] / homog[..., 2:], atol=1e-9)
    assert np.all(depth > 0)


def test_points_behind_camera_are_nan():
    rig = make_ring_rig(1)
    behind = 2 * rig.centers[0] - np.array([0.0, 0.0, 1.0])  # mirror of the target
    uv, depth = rig.project(behind[None])
    assert depth[0, 0] < 0 and np.isnan(uv[0, 0]).all()


def test_dlt_triangulation_is_exact_to_submillimetre():
    rig = make_ring_rig(5)
    pts = _points(200)
    uv, _ = rig.project(pts)
    for a, b in [(0, 1), (1, 3), (2, 4)]:
        xyz, cond = triangulate_dlt(rig.projection_matrices[a], rig.projection_matrices[b],
                                    uv[a], uv[b])
        assert np.abs(xyz - pts).max() < 1e-4
        assert np.all(reprojection_error(rig.projection_matrices[a], xyz, uv[a]) < 1e-3)


def test_fundamental_matrix_epipolar_constraint():
    rig = make_ring_rig(3)
    pts = _points(30)
    uv, _ = rig.project(pts)
    dist = epipolar_distance(rig.fundamental(0, 2), uv[0], uv[2])
    assert np.abs(np.diag(dist)).max() < 1e-6      # true correspondences lie on the lines
    off = dist[~np.eye(len(pts), dtype=bool)]
    assert np.median(off) > 5.0                     # others mostly do not


def test_distortion_round_trip():
    cam = make_ring_rig(1).cameras[0]
    distorted = Camera('d', cam.K, cam.R, cam.t, cam.width, cam.height,
                       dist=[-0.2, 0.05, 0.001, -0.001, 0.0])
    rig = CameraRig([distorted])
    pts = _points(20)
    uv, _ = rig.project(pts)
    ideal, _ = CameraRig([cam]).project(pts)
    assert np.abs(uv - ideal).max() > 1.0           # distortion has an effect
    assert np.abs(rig.undistort_pixels(0, uv[0]) - ideal[0]).max() < 1e-3


def test_shelf_calibration_layouts_agree(tmp_path):
    shelf = {'0': {'K': [1000, 0, 500, 0, 1000, 400, 0, 0, 1],
                   'RT': [1, 0, 0, 0.1, 0, 0, -1, 1.0, 0, 1, 0, 4.0], 'imgSize': [1032, 776]}}
    path = tmp_path / 'calibration.json'
    path.write_text(json.dumps(shelf))
    rig = load_calibration(path)
    rot = np.array(shelf['0']['RT']).reshape(3, 4)[:, :3]
    centre_mm = (-rot.T @ np.array([0.1, 1.0, 4.0]) * 1000).reshape(3, 1).tolist()
    voxelpose = {'0': {'R': rot.tolist(), 'T': centre_mm, 'fx': 1000, 'fy': 1000, 'cx': 500,
                       'cy': 400, 'k': [[0], [0], [0]], 'p': [[0], [0]]}}
    path2 = tmp_path / 'calibration_voxelpose.json'
    path2.write_text(json.dumps(voxelpose))
    with pytest.raises(ValueError, match='image size'):
        load_calibration(path2)
    rig2 = load_calibration(path2, image_size=(1032, 776))
    assert np.allclose(rig.projection_matrices, rig2.projection_matrices, atol=1e-9)


def test_bad_calibration_is_a_clear_error(tmp_path):
    path = tmp_path / 'bad.json'
    path.write_text(json.dumps({'0': {'K': [0] * 9, 'RT': [0] * 12, 'imgSize': [10, 10]}}))
    with pytest.raises(ValueError, match='camera 0'):
        load_calibration(path)
    path.write_text('{not json')
    with pytest.raises(ValueError, match='cannot read'):
        load_calibration(path)
