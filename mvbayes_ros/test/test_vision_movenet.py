# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""MoveNet MultiPose: conversion and decoding against TensorFlow.js, fetch, COCO-17 mapping.

Checked against the graph's own outputs, run by TensorFlow.js 4.22 (pure-JS CPU backend) and
stored in vision/reference/movenet_reference.npz (made by vision/reference/
movenet_reference.py): the six heads on a random image, and the final (1, 6, 56) output on
that image, on a photo and on two copies of it side by side. The tests that need the
converted model skip, saying so, when it is not installed (scripts/setup.sh fetches it).
"""
from pathlib import Path

from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMB_NAMES
from mvbayes_ros.vision import coco17_fields, movenet, movenet_store
from mvbayes_ros.vision.model_store import ModelUnavailable
from mvbayes_ros.vision.movenet import COCO17_NAMES, decode, HEAD_NAMES, MoveNetSpec
import numpy as np
import onnxruntime as ort
import pytest

REFERENCE = Path(movenet.__file__).parent / 'reference' / 'movenet_reference.npz'


@pytest.fixture(scope='module')
def model_path():
    try:
        return movenet_store.ensure_movenet_model(download=False)
    except ModelUnavailable as err:
        pytest.skip(f'MoveNet model not installed: {err}')


@pytest.fixture(scope='module')
def reference():
    return np.load(REFERENCE)


@pytest.fixture(scope='module')
def session(model_path):
    # Converted here from the TF.js files setup kept, so that the converter itself is under
    # test; test_conversion_is_idempotent checks that the installed model is the same bytes.
    from mvbayes_ros.vision.tfjs_graph import load_tfjs_graph
    source = model_path.parent / movenet_store.SOURCE_DIR / Path(movenet_store.GRAPH_MEMBER).name
    model = movenet.convert_graph(load_tfjs_graph(source), {})
    return ort.InferenceSession(model.SerializeToString(), providers=['CPUExecutionProvider'])


def spec_of(session):
    meta = session.get_modelmeta().custom_metadata_map
    return MoveNetSpec.from_json(meta[movenet.SPEC_METADATA_KEY])


def test_heads_reproduce_the_tfjs_graph(session, reference):
    image = reference['random_input'].astype(np.float32)
    heads = session.run(list(HEAD_NAMES), {'image': image})
    for name, out in zip(HEAD_NAMES, heads):
        expected = reference[f'random_{name}'].transpose(0, 3, 1, 2)  # TF.js NHWC -> NCHW
        assert out.shape == expected.shape, name
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(out - expected).max() < 2e-5 * scale, name
        assert np.abs(expected).max() > 1e-3, name  # a meaningful output, not all zeros


@pytest.mark.parametrize('case', ['random', 'photo', 'pair'])
def test_decoded_heads_reproduce_the_graph_output(session, reference, case):
    image = reference[f'{case}_input'].astype(np.float32)
    expected = reference[f'{case}_output']
    out = decode(session.run(list(HEAD_NAMES), {'image': image}), spec_of(session))
    assert out.shape == expected.shape == (1, 6, 56)
    assert np.abs(out - expected).max() < 1e-4
    people = {'random': 0, 'photo': 1, 'pair': 2}[case]
    assert (expected[0, :, 55] > 0.3).sum() == people


def test_decoding_alone_reproduces_the_graph_on_its_own_heads(reference):
    """decode() on the TF.js heads themselves: the post-processing, apart from conversion."""
    heads = [reference[f'random_{name}'].transpose(0, 3, 1, 2) for name in HEAD_NAMES]
    out = decode(heads, MoveNetSpec(keypoint_threshold=0.126953125,
                                    sigma_scale=0.300048828125,
                                    peak_tolerance=1.0132789611816406e-06))
    assert np.abs(out - reference['random_output']).max() < 1e-5


def test_decoding_batches_images_independently(session, reference):
    photo = reference['pair_input'].astype(np.float32)
    batch = np.concatenate([photo, photo[:, :, ::-1]])
    out = decode(session.run(list(HEAD_NAMES), {'image': batch}), spec_of(session))
    assert np.abs(out[0] - reference['pair_output'][0]).max() < 1e-4
    # The mirrored image finds the same two people, mirrored.
    found = out[1][out[1][:, 55] > 0.3]
    assert len(found) == 2


def test_model_carries_the_graph_constants(session):
    spec = spec_of(session)
    assert (spec.stride, spec.max_people, spec.size_multiple) == (4, 6, 32)
    assert spec.keypoint_threshold == pytest.approx(0.127, abs=1e-3)
    assert spec.sigma_scale == pytest.approx(0.3, abs=1e-3)
    assert spec.channel_order == 'rgb'


# -- fetch -------------------------------------------------------------------------------------

def test_archive_with_wrong_checksum_is_refused(tmp_path):
    fake = tmp_path / 'fake.tgz'
    fake.write_bytes(b'not the archive')
    with pytest.raises(ModelUnavailable, match='SHA-256'):
        movenet_store.ensure_movenet_model(tmp_path / 'models', archive=fake)


def test_missing_model_without_download_says_what_to_do(tmp_path):
    with pytest.raises(ModelUnavailable, match='--model movenet'):
        movenet_store.ensure_movenet_model(tmp_path, download=False)


def test_missing_npm_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv('PATH', str(tmp_path))  # no npm on it
    with pytest.raises(ModelUnavailable, match='npm is needed'):
        movenet_store.ensure_movenet_model(tmp_path / 'models')


def test_model_store_treats_movenet_as_optional(tmp_path, monkeypatch, capsys):
    from mvbayes_ros.vision import model_store
    monkeypatch.setattr(model_store, 'ensure_default_model', lambda *a, **k: tmp_path / 'op')
    monkeypatch.setenv('PATH', str(tmp_path))
    assert model_store.main(['--model-dir', str(tmp_path / 'models')]) == 0
    captured = capsys.readouterr()
    assert 'warning: movenet (optional) not fetched' in captured.err
    assert 'npm is needed' in captured.err
    assert model_store.main(['--model-dir', str(tmp_path / 'models'),
                             '--model', 'movenet']) == 1


def test_conversion_is_idempotent_from_the_kept_files(model_path, tmp_path):
    source = model_path.parent / movenet_store.SOURCE_DIR
    copy = tmp_path / movenet_store.SOURCE_DIR
    copy.mkdir()
    for member in movenet_store.MEMBERS:
        name = Path(member).name
        (copy / name).write_bytes((source / name).read_bytes())
    first = movenet_store.ensure_movenet_model(tmp_path, download=False)
    stamp = first.stat().st_mtime_ns
    again = movenet_store.ensure_movenet_model(tmp_path, download=False)
    assert again == first and again.stat().st_mtime_ns == stamp
    assert first.read_bytes() == model_path.read_bytes()


# -- COCO-17 -> 14 joints ------------------------------------------------------------------------

def person(points, scores=None):
    """(1, 17, 3) keypoints from name -> (x, y); missing ones at score 0."""
    out = np.zeros((1, 17, 3))
    for name, (x, y) in points.items():
        out[0, COCO17_NAMES.index(name)] = (x, y, 1.0 if scores is None else scores[name])
    return out


def test_neck_is_the_shoulder_midpoint_with_the_lower_score():
    kp = person({'left_shoulder': (100, 50), 'right_shoulder': (60, 54)},
                {'left_shoulder': 0.9, 'right_shoulder': 0.4})
    cands = coco17_fields.joint_candidates(kp, 0.1)
    np.testing.assert_allclose(cands[JOINT_INDEX['neck']], [[80, 52, 0.4]])
    np.testing.assert_allclose(cands[JOINT_INDEX['left_shoulder']], [[100, 50, 0.9]])


HEAD = {'nose': (50, 20), 'left_eye': (55, 15), 'right_eye': (45, 15),
        'left_ear': (60, 18), 'right_ear': (40, 18)}


def test_max_of_five_head_map_takes_nose_eyes_and_ears_and_low_scores_are_dropped():
    kp = person(HEAD, {'nose': 0.9, 'left_eye': 0.8, 'right_eye': 0.7, 'left_ear': 0.05,
                       'right_ear': 0.3})
    head = coco17_fields.joint_candidates(kp, 0.1, 'max_of_five')[JOINT_INDEX['nose']]
    # the left ear (0.05) is below min_score
    assert sorted(map(tuple, head.tolist())) == [(40, 18, 0.3), (45, 15, 0.7), (50, 20, 0.9),
                                                 (55, 15, 0.8)]


def test_nose_first_head_map_is_the_nose_else_the_eyes_else_the_ears():
    scores = {'nose': 0.9, 'left_eye': 0.8, 'right_eye': 0.4, 'left_ear': 0.6, 'right_ear': 0.3}
    nose = JOINT_INDEX['nose']
    # the default: one peak per person, at the nose where it is kept
    head = coco17_fields.joint_candidates(person(HEAD, scores), 0.1)[nose]
    np.testing.assert_allclose(head, [[50, 20, 0.9]])
    # nose dropped: the eyes' score-weighted mean (the ears stay out), the better eye's score
    no_nose = dict(scores, nose=0.05)
    head = coco17_fields.joint_candidates(person(HEAD, no_nose), 0.1, 'nose_first')[nose]
    np.testing.assert_allclose(head, [[(55 * 0.8 + 45 * 0.4) / 1.2, 15, 0.8]])
    # a head seen from behind: the ears' mean
    back = dict(no_nose, left_eye=0.0, right_eye=0.0)
    head = coco17_fields.joint_candidates(person(HEAD, back), 0.1, 'nose_first')[nose]
    np.testing.assert_allclose(head, [[(60 * 0.6 + 40 * 0.3) / 0.9, 18, 0.6]])
    # head_mean: nose and eyes together
    head = coco17_fields.joint_candidates(person(HEAD, scores), 0.1, 'head_mean')[nose]
    np.testing.assert_allclose(head, [[(50 * 0.9 + 55 * 0.8 + 45 * 0.4) / 2.1,
                                       (20 * 0.9 + 15 * 1.2) / 2.1, 0.9]])
    # nothing of the head kept: no peak, and no neck-head limb
    kp = person(dict(HEAD, left_shoulder=(70, 40), right_shoulder=(30, 40)),
                dict(back, left_ear=0.0, right_ear=0.0, left_shoulder=0.9, right_shoulder=0.9))
    assert len(coco17_fields.joint_candidates(kp, 0.1)[nose]) == 0
    assert len(coco17_fields.limb_segments(kp, 0.1)[LIMB_NAMES.index('neck-nose')]) == 0


def test_the_neck_head_limb_goes_to_each_persons_own_head_peak():
    one = person(dict(HEAD, left_shoulder=(70, 40), right_shoulder=(30, 40)))
    other = one.copy()
    other[..., 0] += 200
    kp = np.concatenate([one, other])
    limb = LIMB_NAMES.index('neck-nose')
    np.testing.assert_allclose(coco17_fields.limb_segments(kp, 0.1)[limb],
                               [[50, 40, 50, 20, 1.0], [250, 40, 250, 20, 1.0]])
    assert len(coco17_fields.limb_segments(kp, 0.1, 'max_of_five')[limb]) == 10
    with pytest.raises(ValueError, match='head_map'):
        coco17_fields.to_part_fields(kp, (320, 120), head_map='maximum')


def test_limbs_join_each_persons_own_joints():
    a = person({'left_hip': (10, 100), 'right_hip': (30, 100), 'left_knee': (10, 150),
                'left_ankle': (10, 200)},
               {'left_hip': 0.9, 'right_hip': 0.6, 'left_knee': 0.3, 'left_ankle': 0.05})
    b = person({'left_hip': (210, 100), 'right_hip': (230, 100), 'left_knee': (210, 150)})
    segments = coco17_fields.limb_segments(np.concatenate([a, b]), 0.1)
    hips = segments[LIMB_NAMES.index('left_hip-right_hip')]
    np.testing.assert_allclose(hips, [[10, 100, 30, 100, 1.0], [210, 100, 230, 100, 1.0]])
    thigh = segments[LIMB_NAMES.index('left_hip-left_knee')]
    np.testing.assert_allclose(thigh, [[10, 100, 10, 150, 1.0], [210, 100, 210, 150, 1.0]])
    # a's ankle (0.05) is below min_score and b has none: no shin at all
    assert len(segments[LIMB_NAMES.index('left_knee-left_ankle')]) == 0
    assert len(segments[LIMB_NAMES.index('neck-left_hip')]) == 0  # no shoulders: no neck


def test_rendered_fields_peak_on_the_keypoints_scaled_by_their_score():
    kp = person({'left_wrist': (80, 40), 'left_elbow': (80, 80)},
                {'left_wrist': 0.7, 'left_elbow': 0.9})
    fields = coco17_fields.to_part_fields(kp, (160, 120))
    wrist = fields.conf[JOINT_INDEX['left_wrist']]
    assert fields.stride == 8.0 and wrist.shape == (15, 20)
    assert np.unravel_index(wrist.argmax(), wrist.shape) == (5, 10)
    assert wrist.max() == pytest.approx(0.7, abs=1e-6)
    forearm = fields.paf[LIMB_NAMES.index('left_elbow-left_wrist')]
    # elbow -> wrist points up, at full strength: the network grouped the two keypoints
    assert forearm[1, 7, 10] == pytest.approx(-1.0, abs=1e-6)
    assert forearm[0, 7, 10] == pytest.approx(0.0, abs=1e-6)


# -- node loader --------------------------------------------------------------------------------

def test_node_loader_names_the_front_end_and_the_missing_model(tmp_path):
    from mvbayes_ros.ros.node_common import load_part_network, StartupError
    with pytest.raises(StartupError, match="one of \\('openpose', 'movenet'\\)"):
        load_part_network('', 'cpu', 1, 'the test', front_end='posenet')
    with pytest.raises(StartupError, match='--model movenet'):
        load_part_network(str(tmp_path / 'none.onnx'), 'cpu', 1, 'the test',
                          front_end='movenet')


def test_node_loader_gives_the_movenet_front_end(model_path):
    from mvbayes_ros.ros.node_common import load_part_network
    network = load_part_network(str(model_path), 'cpu', 1, 'the test', 200, 'movenet')
    assert network.input_long_side == 224  # rounded up to a multiple of 32
    assert network.spec.channel_order == 'rgb'
    assert network.input_size([(1032, 776)]) == (224, 192)  # 168 rows needed: 160 is 5% short
    assert network.input_size([(480, 640)]) == (192, 224)  # portrait: long side is the height


# -- speed settings -----------------------------------------------------------------------------

def test_short_side_is_cut_to_the_lower_multiple_only_when_the_images_barely_shrink(model_path):
    from mvbayes_ros.vision.movenet_network import MoveNetNetwork, SHORT_SIDE_SLACK
    network = MoveNetNetwork(model_path, num_threads=1)
    # 4:3 at 256 needs 192.5 rows: 192 shrinks the image by 0.3%, so 256 x 192, not 256 x 224
    assert network.input_size([(1032, 776)]) == (256, 192)
    assert network.input_size([(776, 1032)]) == (192, 256)
    # 16:9 needs 144 rows: 128 would shrink it by 11%
    assert network.input_size([(1920, 1080)]) == (256, 160)
    # at the edge of the slack: 192 rows for a 1000-wide image up to 1000 x 192 / 256 / (1 - s)
    edge = 1000 * 192 / 256 / (1 - SHORT_SIDE_SLACK)
    assert network.input_size([(1000, int(edge * 0.995))]) == (256, 192)
    assert network.input_size([(1000, int(edge * 1.005) + 1)]) == (256, 224)
    batch, scales, canvas = network.prepare([np.zeros((776, 1032, 3), np.uint8)])
    assert batch.shape == (1, 192, 256, 3) and canvas == (256, 192)
    assert scales[0][1] == pytest.approx(192 / 776) and scales[0][0] == pytest.approx(255 / 1032)


def test_onnxruntime_threads_do_not_spin(model_path):
    from mvbayes_ros.vision.onnx_session import open_session, SPINNING_KEY
    options = open_session(model_path, 'cpu', 2, 'the test').get_session_options()
    assert options.intra_op_num_threads == 2
    assert options.get_session_config_entry(SPINNING_KEY) == '0'
