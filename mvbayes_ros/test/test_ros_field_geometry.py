# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Part-field messages checked against the calibrated image size (issue 19)."""
import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402, I100
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.core.skeleton import NUM_JOINTS, NUM_LIMBS  # noqa: E402
from mvbayes_ros.ros import conversions as conv  # noqa: E402

IMAGE = (72, 44)            # at stride 8: 6 x 9 cells
H, W = 6, 9


def _msg(stated=(0, 0), encoding=PartFieldsMsg.ENCODING_UINT8, conf_value=0.5, paf_value=0.0):
    fields = PartFields(np.full((NUM_JOINTS, H, W), conf_value, np.float32),
                        np.full((NUM_LIMBS, 2, H, W), paf_value, np.float32), 8.0)
    msg = conv.part_fields_to_msg(fields, IMAGE, encoding=encoding)
    msg.image_width, msg.image_height = stated
    return msg


@pytest.fixture
def no_decoding(monkeypatch):
    """Fail a test that decodes (allocates) a message's payload."""
    def refuse(*args, **kwargs):
        raise AssertionError('payload decoded before the geometry was checked')
    monkeypatch.setattr(conv, '_decode', refuse)


@pytest.mark.parametrize('stated', [(0, 0), IMAGE])
def test_fitting_fields_pass(stated):
    fields = conv.part_fields_from_msg(_msg(stated), IMAGE)
    assert fields.conf.shape == (NUM_JOINTS, H, W)


@pytest.mark.parametrize('changes, reason, words', [
    ({'height': W, 'width': H}, 'wrong_size', 'transposed'),
    ({'stride': 1e-30}, 'bad_stride', 'outside'),
    ({'stride': 1e30, 'height': 1, 'width': 1}, 'bad_stride', 'outside'),
    ({'stride': float('nan')}, 'bad_stride', 'not finite'),
    ({'stride': float('inf')}, 'bad_stride', 'not finite'),
    ({'height': 1024, 'width': 1024}, 'wrong_size', 'does not fit'),
    ({'height': 2 ** 31 - 1, 'width': 2 ** 31 - 1}, 'wrong_size', 'does not fit'),
    ({'stride': 4.0}, 'wrong_size', 'expected 11 x 18'),
])
@pytest.mark.parametrize('stated', [(0, 0), IMAGE])
def test_bad_geometry_is_rejected_before_decoding(no_decoding, changes, reason, words, stated):
    msg = _msg(stated)
    for name, value in changes.items():
        setattr(msg, name, value)
    with pytest.raises(conv.InvalidMessage, match=words) as error:
        conv.part_fields_from_msg(msg, IMAGE)
    assert error.value.reason == reason


def test_a_stated_image_size_other_than_the_calibrated_one_is_rejected():
    with pytest.raises(conv.InvalidMessage, match='calibration is 72x44') as error:
        conv.part_fields_from_msg(_msg((IMAGE[0] + 2, IMAGE[1])), IMAGE)
    assert error.value.reason == 'image_size_mismatch'


@pytest.mark.parametrize('conf_value, paf_value', [(1e30, 0.0), (-5.0, 0.0), (0.5, 1e30),
                                                   (0.5, -3.0)])
def test_float_values_far_out_of_range_are_rejected(conf_value, paf_value):
    msg = _msg(encoding=PartFieldsMsg.ENCODING_FLOAT32, conf_value=conf_value,
               paf_value=paf_value)
    with pytest.raises(conv.InvalidMessage, match='outside') as error:
        conv.part_fields_from_msg(msg, IMAGE)
    assert error.value.reason == 'out_of_range'


def test_a_small_overshoot_is_accepted_and_clipped():
    msg = _msg(encoding=PartFieldsMsg.ENCODING_FLOAT32, conf_value=1.05, paf_value=1.1)
    fields = conv.part_fields_from_msg(msg, IMAGE)
    assert fields.conf.max() == 1.0
