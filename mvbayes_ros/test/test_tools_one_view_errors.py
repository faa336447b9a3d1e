# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""one_view_errors: the error split along / across a line of sight, and the ray x sphere points."""
from mvbayes_ros.tools.one_view_errors import sphere_points, split_error, table
import numpy as np


def test_split_error_along_and_across_the_line_of_sight():
    eye = np.zeros(3)
    truth = np.array([0.0, 0.0, 4.0])
    along, across = split_error(truth + np.array([0.03, -0.04, -0.12]), truth, eye)
    assert np.isclose(along, -0.12)            # towards the camera: negative
    assert np.isclose(across, 0.05)


def test_sphere_points_lie_on_the_ray_at_the_radius_nearer_first():
    eye = np.zeros(3)
    centre = np.array([0.3, 0.0, 4.0])
    near, far = sphere_points(eye, np.array([0.0, 0.0, 3.9]), centre, 0.5)
    for point in (near, far):
        assert np.allclose(point[:2], 0.0)
        assert np.isclose(np.linalg.norm(point - centre), 0.5)
    assert np.isclose(near[2], 3.6) and np.isclose(far[2], 4.4)
    near, far = sphere_points(eye, np.array([0.0, 0.0, 4.3]), centre, 0.5)
    assert np.isclose(near[2], 4.4) and np.isclose(far[2], 3.6)
    # A ray that misses the sphere gives its point nearest the centre, twice.
    near, far = sphere_points(eye, np.array([0.0, 0.0, 3.9]), centre, 0.2)
    assert np.allclose(near, [0.0, 0.0, 4.0]) and np.allclose(far, near)


def test_table_counts_off_rows_and_their_medians():
    rows = [{'joint': 'left_wrist', 'error': 0.2, 'along': -0.19, 'across': 0.02,
             'parent_error': 0.15, 'sphere_near': 0.05, 'sphere_far': 0.4},
            {'joint': 'left_wrist', 'error': 0.05, 'along': 0.01, 'across': 0.04,
             'parent_error': 0.01, 'sphere_near': 0.02, 'sphere_far': 0.3}]
    line = [x for x in table(rows).splitlines() if x.startswith('left_wrist')][0].split()
    assert line[1:] == ['2', '50.0', '-0.190', '0.190', '0.020', '100.0', '100.0', '0.0',
                        '50.0', '100.0']
