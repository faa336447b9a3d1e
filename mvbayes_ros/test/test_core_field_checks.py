# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Part-field checks (core.field_checks): geometry against the calibration, plausibility."""
import math

from mvbayes_ros.core.field_checks import (field_geometry_problem, implausible_cameras,
                                           reject_implausible)
from mvbayes_ros.core.fields import decode_uint8, FrameFields
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.data.synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene
import numpy as np
import pytest

IMAGE = (1032, 776)          # Shelf: at stride 8 a 97 x 129 field
ROWS, COLS = 97, 129


# -- geometry -----------------------------------------------------------------------------------

@pytest.mark.parametrize('stated', [None, (0, 0), IMAGE])
def test_fitting_geometry_passes_with_or_without_a_stated_image_size(stated):
    assert field_geometry_problem(ROWS, COLS, 8.0, IMAGE, stated) is None
    # One cell of rounding either way (a network that pads or crops its grid).
    assert field_geometry_problem(ROWS - 1, COLS + 1, 8.0, IMAGE, stated) is None


@pytest.mark.parametrize('height, width, stride, reason, words', [
    (COLS, ROWS, 8.0, 'wrong_size', 'looks transposed'),
    (ROWS, COLS, 1e-30, 'bad_stride', 'outside'),
    (1, 1, 1e30, 'bad_stride', 'outside'),
    (ROWS, COLS, float('nan'), 'bad_stride', 'not finite'),
    (ROWS, COLS, float('inf'), 'bad_stride', 'not finite'),
    (ROWS, COLS, -8.0, 'bad_stride', 'outside'),
    (1024, 1024, 8.0, 'wrong_size', 'expected 97 x 129'),
    (ROWS * 2, COLS * 2, 8.0, 'wrong_size', 'does not fit'),
    (0, COLS, 8.0, 'wrong_size', 'empty'),
    (10 ** 12, 10 ** 12, 8.0, 'wrong_size', 'does not fit'),
    (ROWS, float('inf'), 8.0, 'bad_geometry', 'not finite'),
])
@pytest.mark.parametrize('stated', [(0, 0), IMAGE])
def test_bad_geometry_is_rejected_whether_or_not_the_image_size_is_stated(
        height, width, stride, reason, words, stated):
    problem = field_geometry_problem(height, width, stride, IMAGE, stated)
    assert problem is not None and problem[0] == reason, problem
    assert words in problem[1]


def test_a_stated_image_size_must_be_the_calibrated_one():
    problem = field_geometry_problem(ROWS, COLS, 8.0, IMAGE, (IMAGE[0] + 2, IMAGE[1]))
    assert problem[0] == 'image_size_mismatch' and '1034x776' in problem[1]
    assert field_geometry_problem(ROWS, COLS, 8.0, IMAGE, (10 ** 9, 10 ** 9))[0] == \
        'bad_geometry'


def test_other_strides_fit_their_own_field_size():
    for stride in (1.0, 4.0, 7.5, 16.0, 64.0):
        rows, cols = math.ceil(IMAGE[1] / stride), math.ceil(IMAGE[0] / stride)
        assert field_geometry_problem(rows, cols, stride, IMAGE) is None, stride


# -- plausibility -------------------------------------------------------------------------------

def _scene(frames=12, seed=3):
    rig = make_ring_rig(5, image_size=IMAGE)
    return SyntheticScene(rig, SceneConfig(num_people=4, num_frames=frames,
                                           noise=NoiseConfig.realistic()), seed=seed)


def _hostile(kind, shape, rng):
    if kind == 'saturated':
        return decode_uint8(np.full(shape, 255, np.uint8), False)
    if kind == 'constant':
        return np.full(shape, 0.5, np.float32)
    if kind == 'noise':
        return decode_uint8(rng.integers(0, 256, shape, dtype=np.uint8), False)
    raise ValueError(kind)


CHECKS = TrackerConfig()
ARGS = (CHECKS.peak_threshold, CHECKS.field_max_active_fraction, CHECKS.field_max_peaks_per_map)


@pytest.mark.parametrize('kind, reason', [('saturated', 'flat_fields'),
                                          ('constant', 'flat_fields'),
                                          ('noise', 'noise_like_fields')])
def test_saturated_flat_and_noisy_cameras_are_rejected(kind, reason):
    frame = _scene(frames=1).frame(0).fields
    rng = np.random.default_rng(0)
    conf = frame.conf.copy()
    conf[2] = _hostile(kind, conf[2].shape, rng)
    found = implausible_cameras(conf, frame.present, *ARGS)
    assert set(found) == {2} and found[2][0] == reason, found
    # Every camera hostile: every camera rejected.
    for camera in range(len(conf)):
        conf[camera] = _hostile(kind, conf[camera].shape, rng)
    assert set(implausible_cameras(conf, frame.present, *ARGS)) == set(range(len(conf)))


def test_many_cells_above_threshold_are_saturated():
    conf = np.zeros((1, 14, 40, 40), np.float32)
    conf[0, :, :, :20] = np.linspace(0.4, 1.0, 20)      # a smooth ramp: one peak per row
    conf[0, :, :, 20:] = np.linspace(1.0, 0.0, 20)
    found = implausible_cameras(conf, [True], 0.3, 0.2, 1e9)
    assert found[0][0] == 'saturated_fields'
    assert implausible_cameras(conf, [True], 0.3, 1.0, 1e9) == {}   # 1: no check


def test_empty_and_absent_cameras_pass():
    conf = np.zeros((2, 14, 20, 30), np.float32)
    conf[1] = 1.0
    assert implausible_cameras(conf, [True, False], *ARGS) == {}


def test_synthetic_scene_fields_are_all_accepted():
    scene = _scene()
    for t in range(len(scene)):
        frame = scene.frame(t).fields
        assert implausible_cameras(frame.conf, frame.present, *ARGS) == {}, t


def test_real_shelf_fields_are_all_accepted():
    from mvbayes_ros.data import bags
    from mvbayes_ros.data.paths import data_root
    from mvbayes_ros.tools.benchmark_datasets import quantise_uint8
    source = bags.ShelfSource(data_root() / 'shelf')
    # Every 25th frame here; tools/field_statistics checks all 301 (margins in the docs).
    for index in range(0, len(source.frames), 25):
        fields = [quantise_uint8(f) for f in source.part_fields(index)]
        frame = FrameFields.stack(fields)
        assert implausible_cameras(frame.conf, frame.present, *ARGS) == {}, index


def test_rejected_cameras_are_absent_and_empty_and_the_switch_turns_it_off():
    frame = _scene(frames=1).frame(0).fields
    frame.conf[1] = 1.0
    checked, found = reject_implausible(frame, CHECKS)
    assert set(found) == {1}
    assert not checked.present[1] and checked.present[[0, 2, 3, 4]].all()
    assert checked.conf[1].max() == 0 and checked.paf[1].max() == 0
    assert frame.present[1] and frame.conf[1].min() == 1.0      # the input is not changed
    unchecked, none = reject_implausible(frame, TrackerConfig(field_checks=False))
    assert none == {} and unchecked is frame
