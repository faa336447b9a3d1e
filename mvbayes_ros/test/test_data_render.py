# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the part-field renderer."""
import time

from mvbayes_ros.core.skeleton import NUM_JOINTS, NUM_LIMBS
from mvbayes_ros.data.render import field_shape, render_confidence, render_paf
import numpy as np
import pytest

SIZE = (1032, 776)  # Shelf image, width x height


def _empty(columns, count):
    return [np.zeros((0, columns)) for _ in range(count)]


def test_field_shape_uses_ceil():
    assert field_shape(SIZE, 8) == (97, 129)
    assert field_shape((360, 288), 8) == (36, 45)
    assert field_shape((17, 9), 4) == (3, 5)


def test_confidence_peak_height_position_and_width():
    cands = _empty(3, NUM_JOINTS)
    cands[2] = np.array([[400.0, 240.0, 0.8]])
    conf = render_confidence(cands, SIZE, stride=8, sigma_px=7.0)
    assert conf.shape == (NUM_JOINTS, 97, 129) and conf.dtype == np.float32
    assert np.unravel_index(conf[2].argmax(), conf[2].shape) == (30, 50)
    assert conf[2, 30, 50] == pytest.approx(0.8, abs=1e-6)
    # One cell (8 px) away the Gaussian of sigma 7 px has fallen to exp(-64 / 98).
    assert conf[2, 30, 51] == pytest.approx(0.8 * np.exp(-64 / 98), rel=1e-4)
    others = np.delete(conf, 2, axis=0)
    assert not others.any()


def test_confidence_sub_cell_position_is_kept():
    cands = _empty(3, NUM_JOINTS)
    cands[0] = np.array([[404.0, 240.0, 1.0]])  # halfway between columns 50 and 51
    conf = render_confidence(cands, SIZE, stride=8, sigma_px=7.0)
    assert conf[0, 30, 50] == pytest.approx(conf[0, 30, 51], rel=1e-5)


def test_confidence_overlapping_peaks_combine_by_max():
    cands = _empty(3, NUM_JOINTS)
    cands[5] = np.array([[400.0, 240.0, 0.6], [400.0, 240.0, 0.9], [408.0, 240.0, 0.9]])
    conf = render_confidence(cands, SIZE)
    assert conf[5].max() == pytest.approx(0.9, abs=1e-6)
    assert conf[5, 30, 50] == pytest.approx(0.9, abs=1e-6)


def test_confidence_candidates_at_and_beyond_the_border():
    cands = _empty(3, NUM_JOINTS)
    cands[1] = np.array([[0.0, 0.0, 1.0], [1031.0, 775.0, 0.5], [-500.0, 100.0, 1.0]])
    conf = render_confidence(cands, SIZE)
    assert conf[1, 0, 0] == pytest.approx(1.0)
    # The nearest cell of (1031, 775) is at pixel (1024, 768): 7 px away in both directions.
    assert conf[1, 96, 128] == pytest.approx(0.5 * np.exp(-98 / 98), rel=1e-4)
    assert conf[1, 12, 0] < 1e-6  # the far-away candidate leaves no trace


def test_paf_horizontal_segment_band():
    segs = _empty(5, NUM_LIMBS)
    segs[3] = np.array([[200.0, 400.0, 400.0, 400.0, 0.7]])
    paf = render_paf(segs, SIZE, stride=8, half_width_px=8.0)
    assert paf.shape == (NUM_LIMBS, 2, 97, 129) and paf.dtype == np.float32
    # Row 50 is the segment's row; rows 49 and 51 are 8 px away (inside), 48 is 16 px (outside).
    np.testing.assert_allclose(paf[3, 0, 50, 25:51], 0.7, rtol=1e-6)
    np.testing.assert_allclose(paf[3, 1], 0.0)
    assert (paf[3, 0, 49, 25:51] > 0).all() and (paf[3, 0, 51, 25:51] > 0).all()
    assert not paf[3, 0, 48].any() and not paf[3, 0, 52].any()
    assert not paf[3, 0, 50, :24].any() and not paf[3, 0, 50, 52:].any()
    assert not np.delete(paf, 3, axis=0).any()


def test_paf_direction_points_from_a_to_b():
    segs = _empty(5, NUM_LIMBS)
    segs[0] = np.array([[300.0, 300.0, 300.0 + 60.0, 300.0 + 80.0, 1.0]])  # direction (0.6, 0.8)
    paf = render_paf(segs, SIZE)
    painted = np.linalg.norm(paf[0], axis=0) > 0
    assert painted.sum() > 10
    np.testing.assert_allclose(paf[0, 0][painted], 0.6, rtol=1e-5)
    np.testing.assert_allclose(paf[0, 1][painted], 0.8, rtol=1e-5)


def test_paf_overlap_sums_and_clips_norm():
    segs = _empty(5, NUM_LIMBS)
    segs[1] = np.array([[200.0, 400.0, 400.0, 400.0, 0.4],
                        [200.0, 400.0, 400.0, 400.0, 0.4],
                        [200.0, 400.0, 400.0, 400.0, 0.9],
                        [300.0, 300.0, 300.0, 500.0, 1.0]])
    paf = render_paf(segs, SIZE)
    norm = np.linalg.norm(paf[1], axis=0)
    assert norm.max() <= 1.0 + 1e-6
    np.testing.assert_allclose(norm[50, 30], 1.0, rtol=1e-6)  # 0.4 + 0.4 + 0.9 clipped
    # Where the crossing segments meet the vectors add, (1.7, 1.0), before clipping.
    np.testing.assert_allclose(paf[1, :, 50, 37], np.array([1.7, 1.0]) / np.hypot(1.7, 1.0),
                               rtol=1e-5)
    # Opposite directions cancel.
    segs = _empty(5, NUM_LIMBS)
    segs[1] = np.array([[200.0, 400.0, 400.0, 400.0, 0.5], [400.0, 400.0, 200.0, 400.0, 0.5]])
    assert np.abs(render_paf(segs, SIZE)).max() < 1e-6


def test_paf_skips_degenerate_and_zero_weight_segments():
    segs = _empty(5, NUM_LIMBS)
    segs[2] = np.array([[100.0, 100.0, 100.2, 100.0, 1.0], [100.0, 100.0, 300.0, 100.0, 0.0]])
    assert not render_paf(segs, SIZE).any()


def test_bad_input_raises_clear_errors():
    with pytest.raises(ValueError, match='expected 14 arrays'):
        render_confidence(_empty(3, 3), SIZE)
    bad = _empty(3, NUM_JOINTS)
    bad[4] = np.array([[1.0, np.nan, 0.5]])
    with pytest.raises(ValueError, match=r'candidates\[4\].*NaN'):
        render_confidence(bad, SIZE)
    bad = _empty(5, NUM_LIMBS)
    bad[0] = np.zeros((2, 4))
    with pytest.raises(ValueError, match=r'segments\[0\].*shape'):
        render_paf(bad, SIZE)
    with pytest.raises(ValueError, match='stride'):
        render_paf(_empty(5, NUM_LIMBS), SIZE, stride=0)
    with pytest.raises(ValueError, match='image_size'):
        render_confidence(_empty(3, NUM_JOINTS), (0, 10))


def test_rendering_a_shelf_frame_is_fast():
    rng = np.random.default_rng(0)
    cands = [np.c_[rng.uniform(0, 1032, (3, 2)), rng.uniform(0.3, 1, 3)] for _ in range(14)]
    starts = np.c_[rng.uniform(0, 1032, (14, 4)), rng.uniform(0, 776, (14, 4))]
    segs = []
    for limb in range(NUM_LIMBS):
        a = np.c_[starts[limb, :4], starts[limb, 4:]]
        b = a + rng.normal(0, 80, (4, 2))
        segs.append(np.c_[a, b, rng.uniform(0.3, 1, 4)])
    render_paf(segs, SIZE)
    begin = time.perf_counter()
    for _ in range(5):  # five cameras
        render_confidence(cands, SIZE)
        render_paf(segs, SIZE)
    assert time.perf_counter() - begin < 0.25  # ~10 ms here; generous for a loaded machine
