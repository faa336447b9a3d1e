# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The head (nose) map rendered from BODY_25 nose, eyes and ears (data.head_map)."""
from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMB_JOINT_NAMES
from mvbayes_ros.data.body25 import (
    B25, BODY25_LIMBS, Body25Detections, joint_candidates, limb_segments, NUM_BODY25_JOINTS,
    to_part_fields)
from mvbayes_ros.data.head_map import DEFAULT_HEAD_MAP, HEAD_MAPS
import numpy as np
import pytest
from scipy import ndimage

NOSE = JOINT_INDEX['nose']
NECK_NOSE = LIMB_JOINT_NAMES.index(('neck', 'nose'))
SIZE = (320, 240)


def detections(people):
    """Build detections of people given as {BODY_25 joint name: (x, y, score)}.

    Every BODY_25 limb between two joints of the same person gets affinity 0.8; limbs across
    people 0.
    """
    joints, owner = [], []
    for j in range(NUM_BODY25_JOINTS):
        rows = [(p[name], k) for k, p in enumerate(people) for name in p if B25[name] == j]
        joints.append(np.array([r[0] for r in rows], float).reshape(-1, 3))
        owner.append([r[1] for r in rows])
    pafs = [0.8 * np.equal.outer(owner[a], owner[b]).astype(float).reshape(
        len(owner[a]), len(owner[b])) for a, b in BODY25_LIMBS]
    return Body25Detections(joints, pafs)


FRONT = {'neck': (100, 150, 0.9), 'nose': (100, 100, 0.9), 'right_eye': (92, 94, 0.8),
         'left_eye': (108, 94, 0.8), 'right_ear': (80, 100, 0.7), 'left_ear': (120, 100, 0.7),
         'right_shoulder': (70, 150, 0.9), 'left_shoulder': (130, 150, 0.9)}
BACK = {'neck': (220, 150, 0.9), 'right_ear': (240, 100, 0.6), 'left_ear': (200, 100, 0.8),
        'right_shoulder': (250, 150, 0.9), 'left_shoulder': (190, 150, 0.9)}


def peaks(conf, floor=0.3):
    """Return the local maxima of a map above floor, one (row, col) per plateau."""
    local_max = (conf == ndimage.maximum_filter(conf, size=3)) & (conf > floor)
    labels, count = ndimage.label(local_max)
    return np.array(ndimage.center_of_mass(local_max, labels, range(1, count + 1))).reshape(-1, 2)


def test_nose_first_has_one_peak_per_head_at_the_nose():
    """Ears among the detections must not add peaks beside the nose (the tracker lands on them)."""
    fields = to_part_fields(detections([FRONT]), SIZE, stride=4, sigma_px=4,
                            head_map='nose_first')
    found = peaks(fields.conf[NOSE])
    assert len(found) == 1, f'nose_first: head map peaks at cells {found.tolist()}'
    assert np.allclose(found[0] * 4, (100, 100), atol=6)


def test_max_of_five_keeps_the_authors_channel():
    """Every nose, eye and ear candidate is a peak of its own."""
    cands = joint_candidates(detections([FRONT]), 'max_of_five')[NOSE]
    assert len(cands) == 5
    fields = to_part_fields(detections([FRONT]), SIZE, stride=4, sigma_px=4,
                            head_map='max_of_five')
    assert len(peaks(fields.conf[NOSE])) == 5


@pytest.mark.parametrize('head_map', ['nose_first', 'head_mean'])
def test_one_candidate_per_head(head_map):
    cands = joint_candidates(detections([FRONT, BACK]), head_map)[NOSE]
    assert len(cands) == 2
    front, back = sorted(cands.tolist())
    if head_map == 'nose_first':
        assert front == pytest.approx([100, 100, 0.9])
    else:  # score-weighted mean of nose and eyes, ears left out
        assert front[0] == pytest.approx(100) and 94 < front[1] < 100
    # Seen from behind: the ears' score-weighted mean, at the best score.
    assert back == pytest.approx([(240 * 0.6 + 200 * 0.8) / 1.4, 100, 0.8])


def test_neck_nose_limb_ends_at_the_head_candidates():
    dets = detections([FRONT, BACK])
    segments = limb_segments(dets, head_map='nose_first')[NECK_NOSE]
    heads = joint_candidates(dets, 'nose_first')[NOSE]
    assert len(segments) == 2  # each neck to its own head, no cross-person pair
    for xa, ya, xb, yb, aff in segments:
        assert aff == pytest.approx(0.8)
        assert np.min(np.abs(heads[:, :2] - (xb, yb)).sum(axis=1)) < 1e-9
        assert abs(xb - xa) < 25  # its own person's head


def test_unlinked_candidates_stay_heads_of_their_own():
    """An ear linked to nothing (its eye and neck missed) is still a head candidate."""
    lone = {'left_ear': (300, 40, 0.5)}
    cands = joint_candidates(detections([FRONT, lone]), 'nose_first')[NOSE]
    assert sorted(cands[:, 0].tolist()) == [100, 300]


def test_unknown_head_map_is_refused():
    with pytest.raises(ValueError, match='head_map'):
        to_part_fields(detections([FRONT]), SIZE, head_map='maximum')
    assert DEFAULT_HEAD_MAP in HEAD_MAPS


def test_a_bag_records_its_head_map():
    """A bag rendered with another head map must not be reused (ensure_bag compares this)."""
    from mvbayes_ros.data.bags import DetectionSource

    class Recording:
        rig, frame_rate, frames = None, 25.0, [0]

    assert DetectionSource(Recording()).metadata['head_map'] == DEFAULT_HEAD_MAP
    assert DetectionSource(Recording(), head_map='max_of_five').options['head_map'] == \
        'max_of_five'


@pytest.mark.parametrize('recorded, rebuilt', [(DEFAULT_HEAD_MAP, False), ('max_of_five', True),
                                               (None, True)])
def test_a_bag_of_another_or_no_head_map_is_rebuilt(tmp_path, monkeypatch, recorded, rebuilt):
    """Bags of earlier releases (max_of_five, or no head_map key at all) are not reused."""
    from types import SimpleNamespace

    from mvbayes_ros.data import bags
    from mvbayes_ros.tools.benchmark_datasets import ensure_bag
    import yaml
    custom = {'mvbayes.first_frame': '300', 'mvbayes.num_frames': '5'}
    if recorded:
        custom['mvbayes.head_map'] = recorded
    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(
        {'rosbag2_bagfile_information': {'custom_data': custom}}))
    written = []
    monkeypatch.setattr(bags, 'write_bag', lambda *a, **k: written.append(a) or SimpleNamespace(
        frames=5, size_bytes=0))
    dataset = SimpleNamespace(bag_metadata={'head_map': DEFAULT_HEAD_MAP, 'first_frame': '300'},
                              frames=list(range(300, 305)), frame_index=lambda f: f - 300,
                              source=None)
    assert ensure_bag(dataset, bag, log=lambda *a: None) == bag
    assert bool(written) == rebuilt
