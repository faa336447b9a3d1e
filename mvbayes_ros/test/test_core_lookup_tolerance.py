# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The calibration-tolerant lookup: a joint a few pixels off its peak keeps its support."""
from mvbayes_ros.core.fields import FrameFields, PartFields
from mvbayes_ros.core.observation import FrameObservation, tolerant_fields, TorchRig
from mvbayes_ros.core.skeleton import LIMBS, NUM_JOINTS
from mvbayes_ros.data import render
from mvbayes_ros.data.synthetic import make_ring_rig
import numpy as np
import torch

STRIDE = 8.0
SIZE = (320, 240)
PEAK = (161.0, 117.0)        # pixels, off the field grid on purpose


def _observation(tolerance_px):
    rig = make_ring_rig(1, image_size=SIZE)
    candidates = [np.array([[PEAK[0], PEAK[1], 1.0]])] + \
        [np.zeros((0, 3))] * (NUM_JOINTS - 1)
    a, b = LIMBS[0]
    joint_a, joint_b = PEAK, (PEAK[0] + 60.0, PEAK[1])
    segments = [np.array([[*joint_a, *joint_b, 1.0]])] + [np.zeros((0, 5))] * (len(LIMBS) - 1)
    conf = render.render_confidence(candidates, SIZE, STRIDE)
    paf = render.render_paf(segments, SIZE, STRIDE, STRIDE)
    frame = FrameFields.stack([PartFields(conf, paf, STRIDE)])
    return FrameObservation(frame, TorchRig(rig, 'cpu'), 'cpu', tolerance_px=tolerance_px)


def _confidence(obs, u, v):
    uv = torch.tensor([[[[u, v]] * NUM_JOINTS]], dtype=torch.float32)   # (1, 1, J, 2)
    return float(obs.joint_confidence(uv)[0, 0, 0])


def test_a_joint_three_pixels_off_its_peak_keeps_its_confidence():
    plain, tolerant = _observation(0.0), _observation(3.0)
    at_peak = _confidence(plain, *PEAK)
    off = (PEAK[0] + 3.0, PEAK[1] + 3.0)
    assert _confidence(plain, *off) < at_peak - 0.05
    assert _confidence(tolerant, *off) > _confidence(plain, *off) + 0.05
    # Far from the peak there is still nothing: the tolerance is a few pixels, not a blur.
    assert _confidence(tolerant, PEAK[0] + 40.0, PEAK[1]) < 0.01
    # Peaks and subtraction read the maps as they are.
    assert torch.equal(tolerant.conf, plain.conf)


def test_a_limb_beside_its_paf_keeps_its_support_and_off_means_the_maps_as_they_are():
    plain, tolerant = _observation(0.0), _observation(6.0)
    a = torch.tensor([[PEAK[0], PEAK[1] + 9.0]])
    b = torch.tensor([[PEAK[0] + 60.0, PEAK[1] + 9.0]])
    along = (a[None, :, None].expand(1, 1, 1, 2), b[None, :, None].expand(1, 1, 1, 2))
    plain_score = float(plain.paf_integral(*along, limbs=[0])[0, 0, 0])
    tolerant_score = float(tolerant.paf_integral(*along, limbs=[0])[0, 0, 0])
    assert tolerant_score > plain_score + 0.2
    conf = torch.rand(2, 3, 5, 6)
    paf = torch.rand(2, 4, 2, 5, 6)
    same_conf, same_paf = tolerant_fields(conf, paf, 0.0, STRIDE)
    assert same_conf is conf and same_paf is paf
