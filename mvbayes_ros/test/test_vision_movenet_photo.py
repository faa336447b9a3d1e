# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The MoveNet front end on a real photo: keypoints on the hand-checked joints, fields, people.

The photo and its hand-checked pixels are those of test_vision_photo.py (matplotlib's
grace_hopper.jpg, 512 x 600, public domain). The face points (nose tip, pupils) are sharp;
the body points there are the outer top of the shoulder line and the base of the neck, while
COCO's (and so MoveNet's) shoulders are the joint centres, 15-35 px lower on this photo:
hence the wider body tolerance. Skips when the MoveNet model is not installed.
"""
from pathlib import Path

import cv2
import matplotlib
from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMB_NAMES
from mvbayes_ros.vision import movenet_store
from mvbayes_ros.vision.model_store import ModelUnavailable
from mvbayes_ros.vision.movenet import COCO17_NAMES
from mvbayes_ros.vision.movenet_network import MoveNetNetwork
from mvbayes_ros.vision.part_network import _line_scores, _peaks
import numpy as np
import pytest

PHOTO = Path(matplotlib.get_data_path()) / 'sample_data' / 'grace_hopper.jpg'
FACE = {'nose': (265, 236), 'right_eye': (220, 188), 'left_eye': (304, 186)}
BODY = {'neck': (266, 420), 'right_shoulder': (80, 410), 'left_shoulder': (455, 420)}
FACE_TOLERANCE_PX = 10.0  # 2.3 image pixels per network input pixel at the default 256
BODY_TOLERANCE_PX = 36.0  # see the module docstring


@pytest.fixture(scope='module')
def network():
    try:
        path = movenet_store.ensure_movenet_model(download=False)
    except ModelUnavailable as err:
        pytest.skip(f'MoveNet model not installed: {err}')
    return MoveNetNetwork(path, num_threads=1)


@pytest.fixture(scope='module')
def photo():
    image = cv2.imread(str(PHOTO))
    assert image is not None and image.shape == (600, 512, 3), PHOTO
    return np.ascontiguousarray(image[:, :, ::-1])  # the network's channel order: RGB


def point(keypoints, name):
    if name == 'neck':
        left, right = (keypoints[COCO17_NAMES.index(f'{s}_shoulder')] for s in ('left', 'right'))
        return 0.5 * (left[:2] + right[:2]), min(left[2], right[2])
    row = keypoints[COCO17_NAMES.index(name)]
    return row[:2], row[2]


def test_keypoints_on_the_hand_checked_joints(network, photo):
    assert network.input_size([(512, 600)]) == (224, 256)
    (people,) = network.people([photo])
    assert len(people.scores) == 1 and people.scores[0] > 0.4
    keypoints = people.keypoints[0]
    for points, tolerance in ((FACE, FACE_TOLERANCE_PX), (BODY, BODY_TOLERANCE_PX)):
        for name, expected in points.items():
            found, score = point(keypoints, name)
            assert score > 0.4, name
            assert np.linalg.norm(found - expected) < tolerance, (name, found, expected)
    # Nothing below the chest is in the picture.
    for name in ('left_knee', 'right_knee', 'left_ankle', 'right_ankle'):
        assert point(keypoints, name)[1] < 0.3, name


def test_fields_peak_and_point_along_the_limbs(network, photo):
    (fields,) = network.fields([photo])
    assert fields.stride == 8.0 and fields.conf.shape == (14, 75, 64)
    head = _peaks(fields.conf[JOINT_INDEX['nose']], 0.2, fields.stride)
    # The head map (nose_first): one peak, on the nose
    assert len(head) == 1
    assert np.linalg.norm(head[0] - FACE['nose']) < FACE_TOLERANCE_PX, head
    for name, expected in BODY.items():
        peaks = _peaks(fields.conf[JOINT_INDEX[name]], 0.2, fields.stride)
        assert np.linalg.norm(peaks - expected, axis=1).min() < BODY_TOLERANCE_PX, name
    # Limbs point from their first joint to the second (between the detected joints).
    (people,) = network.people([photo])
    for limb in ('neck-nose', 'neck-right_shoulder', 'neck-left_shoulder'):
        first, second = limb.split('-')
        paf = fields.paf[LIMB_NAMES.index(limb)]
        a, b = (point(people.keypoints[0], n)[0][None] for n in (first, second))
        assert _line_scores(paf, 1.0, a, b, fields.stride)[0, 0] > 0.3, limb
        assert _line_scores(paf, 1.0, b, a, fields.stride)[0, 0] < 0.05, limb
    for name in ('left_ankle', 'right_ankle', 'left_knee', 'right_knee'):
        assert fields.conf[JOINT_INDEX[name]].max() < 0.3, name


def test_two_people_are_two_groups(network, photo):
    """Two half-size copies side by side: two people, each limb inside its own person."""
    half = cv2.resize(photo, (256, 300), interpolation=cv2.INTER_AREA)
    pair = np.zeros((300, 560, 3), np.uint8)
    pair[:, :256], pair[:, 304:] = half, half
    (people,) = network.people([pair])
    assert len(people.scores) == 2
    noses = people.keypoints[:, COCO17_NAMES.index('nose'), :2]
    expected = np.array([[265 / 2, 118], [304 + 265 / 2, 118]])
    order = np.argsort(noses[:, 0])
    assert np.abs(noses[order] - expected).max() < FACE_TOLERANCE_PX / 2 + 2
    (fields,) = network.fields([pair])
    paf = fields.paf[LIMB_NAMES.index('neck-nose')]
    necks = [point(k, 'neck')[0] for k in people.keypoints[order]]
    own = _line_scores(paf, 1.0, np.array(necks), expected, fields.stride)
    assert own[0, 0] > 0.3 and own[1, 1] > 0.3
    assert own[0, 1] < 0.1 and own[1, 0] < 0.1  # no limb across people


def test_cameras_of_different_sizes_share_one_batch(network, photo):
    half = cv2.resize(photo, (256, 300), interpolation=cv2.INTER_AREA)
    full_people, half_people = network.people([photo, half])
    full = full_people.keypoints[0]
    halved = half_people.keypoints[0]
    for name in list(FACE) + ['left_shoulder', 'right_shoulder']:
        a, _ = point(full, name)
        b, _ = point(halved, name)
        assert np.linalg.norm(a - 2 * b) < 4.0, name
    fields = network.fields([photo, half])
    assert [f.conf.shape for f in fields] == [(14, 75, 64), (14, 38, 32)]
