# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""sensor_msgs/Image decoding for the 2D network: encodings, padding, bad input."""
from mvbayes_ros.vision.images import decode_image, decode_raw, encode_raw, ImageError
import numpy as np
import pytest
from sensor_msgs.msg import Image


def sample_image():
    rng = np.random.default_rng(3)
    # Smooth colours so that 4:2:2 chroma subsampling loses little.
    y, x = np.mgrid[0:24, 0:32]
    image = np.stack([x * 7, y * 9, 255 - x * 4 - y * 3], axis=2).clip(0, 255)
    return (image + rng.integers(0, 3, image.shape)).clip(0, 255).astype(np.uint8)


def message(image, encoding, channel_order='bgr', pad=0):
    width, height, step, data = encode_raw(image, encoding, channel_order)
    if pad:
        rows = np.frombuffer(data, np.uint8).reshape(height, step)
        data = np.pad(rows, ((0, 0), (0, pad)), constant_values=77).tobytes()
        step += pad
    return Image(width=width, height=height, step=step, encoding=encoding, data=data)


@pytest.mark.parametrize('encoding', ['rgb8', 'bgr8', 'rgba8', 'bgra8'])
@pytest.mark.parametrize('order', ['bgr', 'rgb'])
def test_colour_encodings_decode_exactly(encoding, order):
    bgr = sample_image()
    msg = message(bgr, encoding, pad=5)
    out = decode_image(msg, channel_order=order)
    expected = bgr if order == 'bgr' else bgr[:, :, ::-1]
    assert out.shape == (24, 32, 3) and out.dtype == np.uint8
    np.testing.assert_array_equal(out, expected)


def test_mono8_replicates_the_grey_value():
    grey = np.arange(24 * 32, dtype=np.uint32).reshape(24, 32) % 256
    msg = Image(width=32, height=24, step=32, encoding='mono8',
                data=grey.astype(np.uint8).tobytes())
    out = decode_image(msg)
    assert out.shape == (24, 32, 3)
    for c in range(3):
        np.testing.assert_array_equal(out[:, :, c], grey)


def test_mono16_keeps_the_high_byte_in_either_byte_order():
    values = (np.arange(6 * 8).reshape(6, 8) * 1000).astype(np.uint16)
    for big in (False, True):
        data = values.astype('>u2' if big else '<u2').tobytes()
        out = decode_raw('mono16', 8, 6, 16, data, is_bigendian=big)
        np.testing.assert_array_equal(out[:, :, 1], values >> 8)


@pytest.mark.parametrize('encoding', ['yuv422', 'yuv422_yuy2'])
def test_yuv422_decodes_close_to_the_original(encoding):
    bgr = sample_image()
    out = decode_image(message(bgr, encoding))
    assert np.abs(out.astype(int) - bgr).mean() < 6
    # UYVY and YUYV differ in byte order: decoding one as the other must be visibly wrong.
    other = 'yuv422_yuy2' if encoding == 'yuv422' else 'yuv422'
    msg = message(bgr, encoding)
    msg.encoding = other
    assert np.abs(decode_image(msg).astype(int) - bgr).mean() > 20


@pytest.mark.parametrize('change, reason, text', [
    ({'encoding': '16UC1'}, 'bad_encoding', "unsupported image encoding '16uc1'"),
    ({'encoding': 'jpeg'}, 'bad_encoding', 'supported: bgr8'),
    ({'width': 0}, 'empty_image', 'empty image'),
    ({'data': b''}, 'empty_image', 'no data'),
    ({'step': 10}, 'wrong_size', 'step 10 < width 32'),
    ({'height': 30}, 'wrong_size', 'needs 2880 bytes, got 2304'),
])
def test_bad_images_raise_clear_errors(change, reason, text):
    msg = message(sample_image(), 'bgr8')
    for key, value in change.items():
        setattr(msg, key, value)
    with pytest.raises(ImageError, match=text) as info:
        decode_image(msg)
    assert info.value.reason == reason


def test_odd_width_yuv_is_refused():
    with pytest.raises(ImageError, match='even width'):
        decode_raw('yuv422', 5, 2, 10, bytes(20))


def test_size_mismatch_with_the_calibration():
    msg = message(sample_image(), 'rgb8')
    with pytest.raises(ImageError, match='image is 32x24, but the calibration is 640x480') as info:
        decode_image(msg, expected_size=(640, 480))
    assert info.value.reason == 'image_size_mismatch'
    assert decode_image(msg, expected_size=(32, 24)).shape == (24, 32, 3)
