# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The recursive Bayesian multi-person pose tracker (Kwon, Tanke and Gall, ACCV 2020).

Every person is a set of 3D pose samples with its own filter (`track.Track`). One `step` per
synchronised frame runs the paper's loop, batched over all people at once so that cost grows
linearly with them:

    predict (Sec. 3.1)                         motion model + body velocity      here
    weight and resample (Sec. 3.2, Eq. 6-8)    per camera pair, SUS              resampling
    refine (Sec. 3.2)                          random search with priors         refinement
                                               + detection proposals             proposals
                                               + floor depth in one-view spells  one_view
    estimate (Sec. 3.4)                        weighted mean, score, visibility  scoring
    manage                                     kill, duplicates                  track
    initialise (Sec. 3.3)                      subtraction, new/re-seeded/       births
                                               re-acquired tracks

Every tunable number is a `TrackerConfig` field (tracker_config). `Tracker`, `TrackerConfig`
and `TrackEstimate` are importable from here.
"""
import time
from typing import List

import numpy as np
import torch

from .births import initialise
from .cameras import CameraRig
from .coverage import covering_groups
from .field_checks import reject_implausible
from .fields import FrameFields
from .forecast_depth import damp_forecast_depth
from .initialisation import PoseInitialiser
from .limb_proposals import propose_limbs
from .observation import FrameObservation, TorchRig
from .one_view import floor_depth
from .proposals import propose_joints
from .refinement import JointRefinement, limb_bounds
from .resampling import resample_per_pair
from .sample_count import active_rows, drawn_counts, held_counts, retile, seen_whole, tiling
from .scoring import estimate_tracks
from .track import merge_duplicates, Track, TrackEstimate
from .tracker_config import TrackerConfig

__all__ = ['Tracker', 'TrackerConfig', 'TrackEstimate']


class Tracker:
    """Multi-person 3D pose tracker; see the module docstring."""

    def __init__(self, rig: CameraRig, config: TrackerConfig, motion, generator, subtractor,
                 device='cpu', seed: int = 0):
        self.rig = rig
        self.config = config
        self.motion = motion
        self.generator = generator
        self.subtractor = subtractor
        self.device = torch.device(device)
        self.torch_rig = TorchRig(rig, self.device)
        self.initialiser = PoseInitialiser(rig, config)
        self.rng = torch.Generator(device=self.device)
        self.refinement = JointRefinement(config, self.device, self.rng)
        self.reseed(seed)
        self.tracks: List[Track] = []
        self.ended_track_ids: List[int] = []
        self.rejected_cameras = {}   # camera index -> (reason, message), last step
        self.last_stage_ms = {}
        self.last_counts = {}      # last step: initialisation candidates, the maps' peaks
        self.frame_count = 0
        self._next_id = 0

    def reseed(self, seed: int):
        """Make the following steps reproducible (also seeds torch's global RNG for dropout)."""
        self.rng.manual_seed(seed)
        torch.manual_seed(seed)
        for part in (self.motion, self.generator):
            if hasattr(part, 'generator'):
                part.generator = self.rng

    def reset(self):
        """Forget every track (e.g. when a bag loops)."""
        self.ended_track_ids = [t.track_id for t in self.tracks]
        self.tracks = []

    @torch.no_grad()
    def step(self, frame: FrameFields) -> List[TrackEstimate]:
        """Process one synchronised frame and return the estimates of all live tracks."""
        if frame.num_cameras != len(self.rig):
            raise ValueError(f'frame has {frame.num_cameras} cameras, the rig {len(self.rig)}')
        timer = _StageTimer()
        cfg = self.config
        self.ended_track_ids = []
        if not cfg.tracking:
            self.reset()
        checked = {}    # the checks' local maxima, which peak finding then reuses
        frame, self.rejected_cameras = reject_implausible(frame, cfg, checked)
        timer.lap('field_checks')
        obs = FrameObservation(frame, self.torch_rig, self.device, cfg.paf_samples, cfg.eps)
        obs.derived.update(checked)
        timer.lap('observe')
        if self.tracks and frame.present.any():
            samples, state = self._predict()
            timer.lap('predict')
            usable = covering_groups(obs, samples, len(self.tracks), cfg.num_samples,
                                     cfg.coverage_margin_px, cfg.coverage_min_fraction) \
                if cfg.coverage_pairs else None
            # Settled tracks draw fewer samples (sample_count): their other rows repeat them.
            drawn = drawn_counts(self.tracks, cfg)
            samples, state, group_of_sample = resample_per_pair(
                obs, samples, state, len(self.tracks), cfg.num_samples, self.rng,
                cfg.resampling, usable, held_counts(self.tracks, cfg.num_samples), drawn)
            timer.lap('resample')
            samples = retile(self._refine(obs, samples, group_of_sample, timer, drawn),
                             drawn, cfg.num_samples)
            self._store(samples, state, drawn)
            self._estimate(obs, self.tracks)
            self._manage_tracks()
            timer.lap('estimate')
        candidates = 0
        if frame.present.any():
            candidates = initialise(
                obs, self.tracks, cfg, self.initialiser, self.subtractor, self.rig,
                lambda candidate, reuse: self._start_track(obs, candidate, reuse))
        timer.lap('initialise')
        self.frame_count += 1
        self.last_stage_ms = timer.stages
        peaks = [len(v) for k, v in obs.derived.items() if k[0] == 'peaks']
        active = [t.active_samples or cfg.num_samples for t in self.tracks]
        self.last_counts = {'candidates': candidates, 'peaks': peaks[0] if peaks else 0,
                            'samples': round(float(np.mean(active))) if active else 0}
        return [track.report(cfg) for track in self.tracks]

    def _predict(self):
        """Forecast every sample (motion model), plus the track's body velocity."""
        samples = torch.cat([t.samples for t in self.tracks])
        states = [t.state for t in self.tracks]
        state = None if any(s is None for s in states) else torch.cat(states)
        held = held_counts(self.tracks, self.config.num_samples)
        before = samples
        if held is None:
            samples, state = self.motion.predict(samples, state)
        else:   # forecast the active samples only, then repeat them (sample_count)
            rows = active_rows(held, self.config.num_samples, self.device)
            tiles = tiling(held, self.config.num_samples, self.device)
            before = samples[rows][tiles]
            samples, state = self.motion.predict(samples[rows],
                                                 None if state is None else state[rows])
            samples, state = samples[tiles], None if state is None else state[tiles]
        if self.config.track_velocity > 0:
            velocity = np.stack([t.velocity if t.velocity is not None
                                 else np.zeros(3, np.float32) for t in self.tracks])
            velocity = torch.as_tensor(velocity, dtype=samples.dtype, device=self.device)
            n = self.config.num_samples
            samples = samples + self.config.track_velocity * \
                velocity.repeat_interleave(n, dim=0)[:, None, :]
        samples = damp_forecast_depth(before, samples, self.tracks, self.config, self.rig)
        return samples, state

    def _refine(self, obs, samples, group_of_sample, timer=None, active=None):
        """Random search, then detection proposals, then floor depth (each can be off).

        `active` (T,): the samples of each track that refinement moves (None: all).
        """
        cfg = self.config
        bounds = limb_bounds(self.tracks, cfg.own_limb_margin)
        if cfg.refinement:
            # A track whose every joint two views saw last frame is settled: fewer candidates.
            settled = seen_whole(self.tracks) if cfg.refine_samples_settled else None
            samples = self.refinement.refine(obs, samples, group_of_sample, bounds, settled,
                                             active)
        if timer:
            timer.lap('refine')
        if cfg.proposal_fraction > 0:
            samples = propose_joints(obs, samples, self.tracks, cfg, self.initialiser,
                                     self.rig, self.rng, bounds)
            if timer:
                timer.lap('propose')
        if cfg.limb_proposal_fraction > 0:
            samples = propose_limbs(obs, samples, self.tracks, cfg, self.initialiser, self.rng,
                                    bounds)
            if timer:
                timer.lap('propose_limbs')
        if cfg.floor_depth_gain > 0:
            samples = floor_depth(obs, samples, self.tracks, cfg, self.rig)
        return samples

    def _store(self, samples, state, active=None):
        n = self.config.num_samples
        for k, track in enumerate(self.tracks):
            track.samples = samples[k * n:(k + 1) * n]
            track.active_samples = 0 if active is None else int(active[k])
            track.state = None if state is None else state[k * n:(k + 1) * n]

    def _estimate(self, obs: FrameObservation, tracks: List[Track]):
        """Estimate (Sec. 3.4) and remember it in each of `tracks`."""
        frames = estimate_tracks(obs, tracks, self.config, self.torch_rig.K[:, 0, 0])
        for track, estimate in zip(tracks, frames):
            track.remember(estimate, self.config)

    def _manage_tracks(self):
        """Count the frame for every track; end the expired ones and the duplicates."""
        alive = []
        for track in self.tracks:
            track.count_frame(self.config)
            if track.has_ended(self.config):
                self.ended_track_ids.append(track.track_id)
            else:
                alive.append(track)
        self.tracks, duplicates = merge_duplicates(alive, self.config.merge_distance)
        self.ended_track_ids += [track.track_id for track in duplicates]

    def _start_track(self, obs: FrameObservation, candidate, reuse: Track = None) -> Track:
        """Draw samples for a candidate (generator g): a new track, or `reuse` restarted."""
        pose = torch.as_tensor(candidate.joints, dtype=torch.float32, device=self.device)
        visible = torch.as_tensor(candidate.visible, device=self.device)
        samples = self.generator.sample(pose, visible, self.config.num_samples)
        if reuse is not None:
            track = reuse
            track.restart(samples, self.motion.initial_state(samples))
            self._estimate(obs, [track])
            track.observed_frames += 1
            track.velocity = None      # the old samples' motion is not the new ones'
            track.reseeds += 1
            return track
        track = Track.start(self._next_id, samples, self.motion.initial_state(samples),
                            self.config)
        self._next_id += 1
        self.tracks.append(track)
        # Estimates for the frame it starts in: its samples, scored like any track.
        self._estimate(obs, [track])
        track.observed_frames += 1
        return track


class _StageTimer:
    def __init__(self):
        self.stages = {}
        self._last = time.perf_counter()

    def lap(self, name):
        now = time.perf_counter()
        self.stages[name] = self.stages.get(name, 0.0) + 1000.0 * (now - self._last)
        self._last = now
