# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The skeleton message's scalar clipping equals numpy's clip of nan_to_num, bit for bit."""
import math
import struct

from mvbayes_ros.ros.conversions import _clip_scalar, FLOAT32_MAX, FLOAT32_MIN
import numpy as np
import pytest

VALUES = [0.0, -0.0, 0.5, 1.0, -1.0, 2.0, math.inf, -math.inf, math.nan, 1e300, -1e300,
          3.5e38, -3.5e38, 5e-324, np.float64(0.3), np.float32(-7.5)]


@pytest.mark.parametrize('low, high, nan', [(FLOAT32_MIN, FLOAT32_MAX, FLOAT32_MIN),
                                            (0.0, 1.0, 0.0), (-1.0, 1.0, 0.25)])
def test_clip_scalar_is_numpys_clip_of_nan_to_num(low, high, nan):
    for value in VALUES:
        expected = float(np.clip(np.nan_to_num(value, nan=nan), low, high))
        got = _clip_scalar(value, low, high, nan=nan)
        assert type(got) is float
        assert struct.pack('<d', got) == struct.pack('<d', expected), value
