# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Peak finding reuses the field checks' local maxima, only where they are of the same maps."""
from mvbayes_ros.core.field_checks import reject_implausible
from mvbayes_ros.core.initialisation import find_peaks, frame_peaks
from mvbayes_ros.core.local_maxima import local_maxima, local_maxima_key
from mvbayes_ros.core.observation import FrameObservation, TorchRig
from mvbayes_ros.core.tracker import TrackerConfig
import numpy as np
from test_core_field_checks import _scene
import torch

CONFIG = TrackerConfig()
KEY = local_maxima_key(CONFIG.peak_threshold)
CPU = torch.device('cpu')


def test_checks_keep_the_maxima_of_the_frame_they_return():
    scene = _scene(frames=1)
    frame = scene.frame(0).fields
    keep = {}
    checked, found = reject_implausible(frame, CONFIG, keep)
    assert found == {} and checked is frame
    expected = local_maxima(torch.as_tensor(frame.conf), CONFIG.peak_threshold)
    assert set(keep) == {KEY}
    assert all(torch.equal(a, b) for a, b in zip(keep[KEY], expected))
    obs = FrameObservation(frame, TorchRig(scene.rig, CPU), CPU)
    obs.derived.update(keep)
    shared = frame_peaks(obs, obs.conf, CONFIG.peak_threshold, CONFIG.max_peaks_per_map)
    own = find_peaks(obs.conf, obs.stride, CONFIG.peak_threshold, CONFIG.max_peaks_per_map)
    assert len(own) > 0 and shared.tobytes() == own.tobytes()


def test_a_rejected_camera_or_float64_maps_keep_nothing():
    frame = _scene(frames=1).frame(0).fields
    frame.conf[1] = 1.0                   # rejected: the returned frame has other maps
    keep = {}
    checked, found = reject_implausible(frame, CONFIG, keep)
    assert set(found) == {1} and checked is not frame and keep == {}
    frame = _scene(frames=1).frame(0).fields
    frame.conf = frame.conf.astype(np.float64)   # the observation compares in float32
    keep = {}
    assert reject_implausible(frame, CONFIG, keep)[1] == {} and keep == {}


def test_frame_peaks_take_the_kept_maxima():
    scene = _scene(frames=1)
    frame = scene.frame(0).fields
    obs = FrameObservation(frame, TorchRig(scene.rig, CPU), CPU)
    all_maxima = local_maxima(obs.conf, CONFIG.peak_threshold)
    obs.derived[KEY] = tuple(v[:3] for v in all_maxima)   # a marked subset: must be used
    peaks = frame_peaks(obs, obs.conf, CONFIG.peak_threshold, 0)
    assert len(peaks) == 3
    # Other maps (a subtracted copy) never take them.
    assert len(frame_peaks(obs, obs.conf.clone(), CONFIG.peak_threshold, 0)) > 3
