# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Detection statistics: the measurement, and synthetic 'shelf_measured' detections vs Shelf."""
import json

from mvbayes_ros.core.skeleton import JOINT_INDEX
from mvbayes_ros.data.body25 import B25, BODY25_LIMBS, Body25Detections, NUM_BODY25_JOINTS
from mvbayes_ros.data.detection_layout import load_detection_recording
from mvbayes_ros.data.detection_model import shelf_record_path
from mvbayes_ros.data.synthetic import make_ring_rig, write_detection_layout
from mvbayes_ros.evaluation.detection_statistics import compare_statistics, measure_detections
from mvbayes_ros.tools.tracking_benchmark import make_scene
import numpy as np
import pytest


def _one_image(rig, person):
    """Return the detections of one camera: the person's right shoulder and elbow plus extras."""
    uv, _ = rig.project(person)
    shoulder = uv[0, 0, JOINT_INDEX['right_shoulder']]
    elbow = uv[0, 0, JOINT_INDEX['right_elbow']]
    joints = [np.zeros((0, 3)) for _ in range(NUM_BODY25_JOINTS)]
    joints[B25['right_shoulder']] = np.array([[*shoulder, 0.9], [5.0, 5.0, 0.4]])  # + far one
    joints[B25['right_elbow']] = np.array([[*(elbow + 2.0), 0.8]])
    pafs = [np.zeros((len(joints[a]), len(joints[b]))) for a, b in BODY25_LIMBS]
    limb = BODY25_LIMBS.index((2, 3))
    pafs[limb] = np.array([[0.7], [0.5]])   # the true pair and a confusion with the far one
    return Body25Detections(joints, pafs)


def test_measurement_classifies_true_false_missed_and_limb_scores():
    rig = make_ring_rig(1, radius=4.0)
    person = np.zeros((1, 14, 3))
    person[0, :, 2] = np.linspace(1.7, 0.1, 14)   # a vertical stick figure at the origin
    person[0, :, 0] = np.linspace(-0.2, 0.2, 14)
    figures = measure_detections(rig, [[_one_image(rig, person)]], {0: (np.array([0]), person)},
                                 min_group=99)['pooled']
    joint = figures['per_joint']
    assert joint['right_shoulder']['miss_rate'] == 0.0
    assert joint['right_elbow']['miss_rate'] == 0.0
    assert joint['right_wrist']['miss_rate'] == 1.0          # in view, no candidate
    assert joint['right_shoulder']['false_per_person'] == 1.0
    assert joint['right_shoulder']['hallucinations_per_person'] == 1.0   # far from everyone
    assert figures['true_scores']['count'] == 2 and figures['false_scores']['count'] == 1
    assert figures['true_pairs']['count'] == 1 and figures['missing_limb_rate'] == 0.0
    # The far shoulder's score to the elbow is a false candidate's link to another person's
    # (here: no one's) joint; each shoulder row has the elbow as its best partner, the elbow's
    # row to the wrist (no candidate) has none.
    assert figures['false_other_pairs']['nonzero']['count'] == 1
    assert figures['off_best']['count'] == 0
    assert figures['limb_rows'] == 3 and figures['rows_without_partner'] == pytest.approx(1 / 3)


@pytest.fixture(scope='module')
def shelf_record():
    return json.loads(shelf_record_path().read_text())['pooled']


def _measure_studio(tmp_path, model):
    scene = make_scene(num_people=3, num_frames=40, seed=0, hide_events=0,
                       detection_model=model)
    write_detection_layout(scene, tmp_path)
    recording = load_detection_recording(tmp_path)
    return measure_detections(recording.rig, recording.detections,
                              recording.tracking_truth)['pooled']


def test_shelf_record_has_the_real_confusions(shelf_record):
    # The figures for the bundled Shelf detections.
    assert 0.95 < shelf_record['off_best']['zero_fraction'] < 0.99
    assert 0.5 < shelf_record['off_best']['nonzero']['quantiles'][10] < 0.7
    assert 0.09 < shelf_record['all_limbs']['rows_without_partner'] < 0.14


def test_shelf_measured_detections_reproduce_the_shelf_statistics(tmp_path, shelf_record):
    figures = _measure_studio(tmp_path, 'shelf_measured')
    checks = compare_statistics(figures, shelf_record)
    off = {name: check for name, check in checks.items() if not check[2]}
    assert not off, f'off the Shelf record (mine, Shelf, ok): {off}'


def test_plain_synthetic_detections_lack_the_confusions(tmp_path, shelf_record):
    figures = _measure_studio(tmp_path, 'synthetic')
    checks = compare_statistics(figures, shelf_record)
    assert not checks['confusion_rate_at_distance'][2]
    assert not checks['off_best_nonzero'][2]


def test_unknown_detection_model_is_refused():
    with pytest.raises(ValueError, match='unknown detection model'):
        make_scene(num_people=1, num_frames=5, detection_model='openpose')
