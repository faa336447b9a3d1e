# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The uint8 fast decode (ros.field_decoding) gives the generic decode's floats exactly."""
import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402, I100
from mvbayes_ros.core.fields import decode_uint8, PartFields  # noqa: E402
from mvbayes_ros.core.skeleton import JOINT_NAMES, LIMB_NAMES, NUM_JOINTS, NUM_LIMBS  # noqa
from mvbayes_ros.ros import conversions as conv  # noqa: E402

H, W, STRIDE = 6, 9, 8.0
IMAGE_SIZE = (72, 44)


def _uint8_message(seed):
    """Build a uint8 message in another joint order, one limb reversed, one extra joint."""
    rng = np.random.default_rng(seed)
    joint_names = list(JOINT_NAMES[::-1]) + ['left_ear']
    first, second = LIMB_NAMES[2].split('-')
    limb_names = list(LIMB_NAMES)
    limb_names[2] = f'{second}-{first}'
    conf_q = rng.integers(0, 256, (len(joint_names), H, W), dtype=np.uint8)
    paf_q = rng.integers(0, 256, (len(limb_names), 2, H, W), dtype=np.uint8)
    conf_q.reshape(-1)[:256] = np.arange(256)           # every byte value occurs
    paf_q.reshape(-1)[:256] = np.arange(256)
    fields = PartFields(np.zeros((NUM_JOINTS, H, W), np.float32),
                        np.zeros((NUM_LIMBS, 2, H, W), np.float32), STRIDE)
    msg = conv.part_fields_to_msg(fields, IMAGE_SIZE, encoding=PartFieldsMsg.ENCODING_UINT8)
    msg.joint_names, msg.limb_names = joint_names, limb_names
    msg.confidence, msg.pafs = conf_q.tobytes(), paf_q.tobytes()
    return msg, conf_q, paf_q


@pytest.mark.parametrize('seed', [0, 1])
def test_uint8_decode_equals_the_generic_decode_of_the_same_values(seed):
    msg, conf_q, paf_q = _uint8_message(seed)
    fast = conv.part_fields_from_msg(msg, IMAGE_SIZE)
    # The same values as float32: decoded by the generic path (reorder, sign, checks).
    msg.encoding = PartFieldsMsg.ENCODING_FLOAT32
    msg.confidence = decode_uint8(conf_q, False).astype('<f4').tobytes()
    msg.pafs = decode_uint8(paf_q, True).astype('<f4').tobytes()
    generic = conv.part_fields_from_msg(msg, IMAGE_SIZE)
    assert fast.conf.dtype == np.float32 and fast.paf.dtype == np.float32
    assert np.array_equal(fast.conf, generic.conf)
    assert np.array_equal(fast.paf, generic.paf)
    assert np.array_equal(np.signbit(fast.paf), np.signbit(generic.paf))   # -0.0 too
    assert fast.conf.flags.writeable and fast.paf.flags.writeable
    assert fast.stride == STRIDE


@pytest.mark.parametrize('field', ['confidence', 'pafs'])
def test_a_uint8_payload_of_the_wrong_size_is_refused(field):
    msg, _, _ = _uint8_message(0)
    setattr(msg, field, bytes(len(getattr(msg, field)) - 1))
    with pytest.raises(conv.InvalidMessage, match='expected'):
        conv.part_fields_from_msg(msg, IMAGE_SIZE)
