"""The recursive Bayesian multi-person pose tracker (Kwon, Tanke and Gall, ACCV 2020).

Every person is a set of 3D pose samples with its own filter. One `step` per synchronised
frame runs, batched over all people at once so that cost grows linearly with them:
predict (Sec. 3.1) -> importance weights per camera pair + stochastic universal resampling +
joint refinement (Sec. 3.2) -> estimates (Sec. 3.4) -> track management -> initialisation of
new people in the maps with the tracked people removed (Sec. 3.3).
"""
from dataclasses import dataclass, field, fields
import functools
import math
import time
from typing import List, Optional, Tuple

import numpy as np
import torch

from .body_prior import exclusion_log_prior, LimbLengthPrior, OwnLimbLengths
from .cameras import CameraRig
from .field_checks import reject_implausible
from .fields import FrameFields
from .initialisation import find_peaks, PoseInitialiser
from .observation import FrameObservation, TorchRig
from .proposals import assign_points, assign_rays, insert_proposals, peak_rays
from .resampling import split_evenly, stochastic_universal_sampling
from .skeleton import JOINT_INDEX, NUM_JOINTS


MAX_BODY_STEP = 0.2
"""Metres a torso moves at most in one frame (5 m/s at 25 Hz); longer is a jump."""
MAX_REACQUIRE_DISTANCE = 1.5
"""Metres a track drifts in depth at most in a one-view spell and is still re-found."""
ANKLES = [JOINT_INDEX['left_ankle'], JOINT_INDEX['right_ankle']]
FLOOR_FRAMES = 5
"""Frames with both ankles seen twice before a track trusts its floor height."""
MIN_RAY_DESCENT = 0.15
"""Floor depth needs a line of sight descending at least this (z of the unit ray): a
flatter ray turns a centimetre of foot height into many of depth."""
MAX_FLOOR_SHIFT = 0.3
"""Metres the floor moves a track along the line of sight in one frame at most."""
TORSO = [JOINT_INDEX[name] for name in ('left_hip', 'right_hip', 'left_shoulder',
                                        'right_shoulder', 'neck')]


@dataclass
class TrackerConfig:
    """Every hyper-parameter of the filter, with the paper's or the authors' default."""

    num_samples: int = 300
    """3D pose samples per person (paper's timing setting; the authors' script uses 600)."""
    paf_samples: int = 10
    """Points sampled along a projected limb for the PAF line integral of Eq. 8."""
    eps: float = 0.1
    """The epsilon of Eq. 7 (authors: 0.1); also the floor added to confidences in refinement."""
    resampling: bool = True
    """Importance resampling per camera pair (off: each pair keeps a fixed share, ablation)."""
    refinement: bool = True
    """Joint refinement by random search (off: ablation)."""
    refine_samples: int = 50
    """Gaussian candidates per joint and sample in refinement (paper timing: 50; authors 100)."""
    joint_std: float = 0.03
    """Standard deviation in metres of the refinement candidates (authors: 0.03)."""
    joint_std_wide: float = 0.10
    """Std in metres of the wide refinement candidates that catch fast limbs (e.g. a swing foot
    moves 10-15 cm per frame at 25 Hz, beyond the reach of joint_std)."""
    refine_wide_fraction: float = 0.2
    """Fraction of the refinement candidates drawn with joint_std_wide (0: the paper's search)."""
    seen_confidence: float = 0.3
    """Part confidence at an output joint from which a view counts as seeing it. The body
    velocity uses the torso joints two views saw; with none, the last velocity holds."""
    refine_prior_std: float = 0.2
    """Std in metres of a Gaussian prior on a refinement move (0: none, the paper's search).
    Where evidence along a line of sight is flat (one view sees a joint), candidates tie and
    the search random-walks in depth; the prior keeps a joint where prediction put it."""
    exclusion_radius: float = 0.25
    """Refinement penalises moving a joint closer than this (m) to the same joint of another
    track (0: off): in a crowd, joints hop onto a neighbour whose peaks support them."""
    limb_length_tolerance: float = 0.02
    """Std in metres of a soft penalty on refinement candidates whose limbs leave
    skeleton.LIMB_LENGTH_RANGE (0: none, the paper's search); keeps weakly seen joints on
    their body."""
    own_limb_margin: float = 0.03
    """Refinement holds each limb of a track within this (m) of the track's own length,
    learnt from frames in which two views saw both ends (0: the anatomical range only).
    Where one view sees a joint this fixes its depth along the line of sight."""
    proposal_fraction: float = 0.2
    """Fraction of every track's samples whose joints are put at the nearest 3D point
    triangulated from the detections (0: off, the paper's filter): re-finds joints the local
    search lost. The weights keep them only where the views support them."""
    proposal_radius: float = 0.5
    """A triangulated point proposes a joint of the track whose same joint is nearest, if
    closer than this (m) or a limb's length from its parent joint."""
    proposal_min_pairs: int = 2
    """Camera pairs that must triangulate a proposed point (three views give three; capped at
    the pairs present): one pair's point is too often a chance match along the epipolar line
    (false peaks, another person's joint), and in a crowd a wrong proposal steals joints."""
    ray_proposal_radius: float = 0.3
    """A joint that gets no triangulated proposal takes the nearest point on the line of
    sight of a same-joint peak in any view whose ray passes closer than this (m) (0: off):
    in a one-view spell the body otherwise drifts off the one view's peaks."""
    floor_depth_gain: float = 0.3
    """Where no two views see a track's torso, move the whole track this fraction of the way
    along the line of sight of its lower ankle to where that ray meets the track's own floor
    height (learnt while two views saw its ankles) (0: off). People stand on the floor: in
    a one-view spell the standing foot's height is the only measure of depth."""
    claim_radius: float = 0.1
    """A track's joint counts for its score (the kill test) in a view only where no track
    that scores higher has its same joint within this (m, at the joint's depth) in that
    view (0: off). Where rays of different people's parts meet, a 'ghost' pose borrows
    their peaks in two views and lives on; the people's own tracks claim those peaks."""
    tracking: bool = True
    """Off: forget all tracks every frame, i.e. only pose initialisation (ablation)."""
    peak_threshold: float = 0.3
    """Minimum confidence of a part-map peak used for initialisation (authors: 0.3)."""
    epipolar_threshold_px: float = 15.0
    """Maximum distance in pixels of a peak to the epipolar line of its partner."""
    reprojection_threshold_px: float = 15.0
    """Maximum reprojection error in pixels of a triangulated joint in both views."""
    cluster_distance: float = 0.05
    """eps_j: distance threshold in metres of the clustering of 3D joints (authors: 0.05)."""
    cluster_linkage: str = 'ward'
    """Linkage of the agglomerative clustering: 'ward' (the authors'), 'average', 'complete',
    'single' or 'centroid' (scipy.cluster.hierarchy.linkage methods)."""
    paf_threshold: float = 0.5
    """Minimum PAF support (mean of the two best views' line integrals) to connect a limb."""
    min_joints: int = 5
    """Minimum number of joints of a new pose candidate (authors: 5)."""
    pose_distance_threshold: float = 0.3
    """A candidate closer than this (mean joint distance, m) to a track is not a new person."""
    reseed_margin: float = 1.0
    """A candidate near a track restarts that track (same ID) when it scores this much more."""
    reacquire_ray_distance: float = 0.08
    """A candidate near no track restarts (same ID) a track that no two views see when its
    torso is within this (m) of the line of sight from the view that still sees the track
    (0: off). Such a track drifts in depth only, and the person coming out of the spell is
    otherwise a new track."""
    trigger_threshold: float = 2.0
    """Minimum track score (log10 of Eq. 7 over the no-support floor) to start a track."""
    kill_threshold: float = 0.5
    """Track score below which a frame counts as unobserved."""
    frames_kept: int = 10
    """Frames an unobserved track is kept before it ends (authors: 10)."""
    frames_kept_one_view: int = 20
    """Frames an unobserved track is kept while one view still sees its body (min_joints
    joints at seen_confidence in the best view; 0: as frames_kept, the paper's rule). A
    person seen by one camera cannot score as observed, and a track ended during such a
    spell comes back under a new ID."""
    confirm_frames: int = 2
    """Observed frames after which a track is confirmed."""
    one_view_confirmed_frames: int = 10
    """Unobserved frames a confirmed track stays 'confirmed' (not 'lost') while one view
    still sees its body (min_joints joints at seen_confidence) (0: 'lost' from the first
    unobserved frame, the paper's rule)."""
    merge_distance: float = 0.15
    """Tracks whose mean poses are closer than this (m) are duplicates; the younger ends."""
    max_new_tracks: int = 10
    """Upper bound on the tracks started in one frame."""
    world_bounds: Optional[Tuple[float, float, float, float, float, float]] = None
    """Optional (xmin, ymin, zmin, xmax, ymax, zmax) volume for triangulated joints, metres."""
    estimate_weights: str = 'joint'
    """Output pose weights: 'joint' (per joint, confidences in all views, as the authors' code)
    or 'pose' (Eq. 6 over all cameras, as the paper's text)."""
    subtraction_radius_px: float = 12.0
    """Radius of the analytic confidence subtraction (used when no network is loaded)."""
    track_velocity: float = 0.2
    """Gain of the track's body velocity (its torso's, from the last two output poses) added
    to every sample's forecast (0: none). It carries the joints no view sees along with a
    walking person, on top of the GRU's own forecast; a track's velocity is far less noisy
    than one from refined samples."""
    max_peaks_per_map: int = 32
    """Most part-map peaks kept per camera and joint, the strongest (0: all). Bounds the work
    per frame whatever the input: a saturated or noisy map is all peaks."""
    max_points_per_joint: int = 512
    """Most triangulated 3D points per joint kept for clustering, the heaviest (0: all)."""
    max_clusters_per_joint: int = 64
    """Most clustered 3D joints per joint type kept for limb assembly, the heaviest (0: all);
    with it the pose candidates of a frame are bounded too."""
    max_tracks: int = 50
    """Most live tracks: no new track starts beyond this (re-seeding a track still works)."""
    field_checks: bool = True
    """Treat a camera as absent for a frame whose confidence maps no person makes: flat, or
    too many peaks or cells above peak_threshold (core.field_checks; off: no check). The
    reasons are in Tracker.rejected_cameras after each step."""
    field_max_active_fraction: float = 0.2
    """Largest share of a camera's map cells above peak_threshold (real maps: at most 0.002 on
    Shelf, 0.01 on synthetic Campus; noise 0.7, saturated 1); above it the camera is rejected
    for the frame (1: no check)."""
    field_max_peaks_per_map: float = 24.0
    """Largest mean number of peaks per joint map of a camera (real maps: at most 4.7 on Shelf,
    5.7 on the synthetic studio; uniform noise: ~1400); above it the camera is rejected for
    the frame (0: no check)."""

    def __post_init__(self):
        for name in ('num_samples', 'paf_samples', 'refine_samples', 'min_joints',
                     'frames_kept', 'max_new_tracks', 'proposal_min_pairs'):
            if getattr(self, name) < 1:
                raise ValueError(f'TrackerConfig.{name} must be >= 1')
        for name in ('eps', 'joint_std', 'cluster_distance', 'epipolar_threshold_px',
                     'reprojection_threshold_px'):
            if not getattr(self, name) > 0:
                raise ValueError(f'TrackerConfig.{name} must be > 0')
        for name in ('refine_prior_std', 'exclusion_radius', 'limb_length_tolerance',
                     'track_velocity', 'proposal_radius', 'frames_kept_one_view',
                     'reacquire_ray_distance', 'own_limb_margin', 'ray_proposal_radius',
                     'claim_radius', 'floor_depth_gain', 'one_view_confirmed_frames'):
            if getattr(self, name) < 0:
                raise ValueError(f'TrackerConfig.{name} must be >= 0 (0: off)')
        if not 0.0 <= self.proposal_fraction <= 1.0:
            raise ValueError('TrackerConfig.proposal_fraction must be in [0, 1]')
        if self.cluster_linkage not in ('ward', 'average', 'complete', 'single', 'centroid'):
            raise ValueError(f'TrackerConfig.cluster_linkage: unknown {self.cluster_linkage!r}')
        if self.estimate_weights not in ('joint', 'pose'):
            raise ValueError("TrackerConfig.estimate_weights must be 'joint' or 'pose'")
        if self.min_joints > NUM_JOINTS:
            raise ValueError(f'TrackerConfig.min_joints must be <= {NUM_JOINTS}')
        for name in ('max_peaks_per_map', 'max_points_per_joint', 'max_clusters_per_joint',
                     'field_max_peaks_per_map'):
            if getattr(self, name) < 0:
                raise ValueError(f'TrackerConfig.{name} must be >= 0 (0: no cap)')
        if self.max_tracks < 1:
            raise ValueError('TrackerConfig.max_tracks must be >= 1')
        if not 0.0 < self.field_max_active_fraction <= 1.0:
            raise ValueError('TrackerConfig.field_max_active_fraction must be in (0, 1]')

    @classmethod
    def field_docs(cls):
        """Name -> (default, one-line description), parsed from the field docstrings."""
        import ast
        import inspect
        tree = ast.parse(inspect.getsource(cls))
        docs = {}
        body = tree.body[0].body
        for node, nxt in zip(body, body[1:]):
            if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr):
                docs[node.target.id] = nxt.value.value
        return {f.name: (f.default, docs.get(f.name, '')) for f in fields(cls)}


@dataclass
class TrackEstimate:
    """What the tracker reports for one person and frame."""

    track_id: int
    joints: np.ndarray        # (J, 3) weighted mean of the samples, metres
    std: np.ndarray           # (J,) weighted spread of the samples, metres
    confidence: np.ndarray    # (J,) part confidence of the mean joint in its best views
    age: int                  # frames since the track started
    frames_unobserved: int    # consecutive frames below the kill threshold
    state: str                # 'tentative' | 'confirmed' | 'lost'
    score: float              # log10 track score over the no-support floor


@dataclass
class _Track:
    track_id: int
    samples: torch.Tensor                # (N, J, 3)
    state: Optional[torch.Tensor]        # (N, H) motion-model state or None
    age: int = 0
    observed_frames: int = 0
    frames_unobserved: int = 0
    score: float = 0.0
    reseeds: int = 0
    velocity: np.ndarray = field(default=None)   # (3,) body velocity, m per frame
    mean: np.ndarray = field(default=None)
    spread: np.ndarray = field(default=None)
    confidence: np.ndarray = field(default=None)
    seen_twice: np.ndarray = field(default=None)  # (J,) bool: two views saw the joint
    one_view_sees: bool = False   # the best view sees min_joints joints
    frames_unseen: int = 0        # consecutive frames no view saw the body
    best_view: int = 0            # the camera that sees the torso best
    kill_score: float = 0.0       # score without the peaks stronger tracks claim
    floor_sum: float = 0.0        # sum of the lower ankle's heights, frames two views saw both
    floor_frames: int = 0         # frames counted in floor_sum
    seeing_views: np.ndarray = field(default=None)  # (C,) bool: views seeing min_joints joints
    limbs: OwnLimbLengths = field(default_factory=OwnLimbLengths)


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
        self.limb_prior = LimbLengthPrior(config.limb_length_tolerance, self.device) \
            if config.limb_length_tolerance > 0 else None
        self.rng = torch.Generator(device=self.device)
        self.reseed(seed)
        self.tracks: List[_Track] = []
        self.ended_track_ids: List[int] = []
        self.rejected_cameras = {}   # camera index -> (reason, message), last step
        self.last_stage_ms = {}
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

    # ---------------------------------------------------------------- the filter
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
        frame, self.rejected_cameras = reject_implausible(frame, cfg)
        obs = FrameObservation(frame, self.torch_rig, self.device, cfg.paf_samples, cfg.eps)
        timer.lap('observe')
        if self.tracks and frame.present.any():
            samples, state = self._predict()
            timer.lap('predict')
            samples, state, group_of_sample = self._resample(obs, samples, state)
            timer.lap('resample')
            limb_bounds = self._limb_bounds()
            if cfg.refinement:
                samples = self._refine(obs, samples, group_of_sample, limb_bounds)
            timer.lap('refine')
            if cfg.proposal_fraction > 0:
                samples = self._propose(obs, samples, limb_bounds)
                timer.lap('propose')
            if cfg.floor_depth_gain > 0:
                samples = self._floor_depth(obs, samples)
            self._store(samples, state)
            self._estimate(obs)
            self._manage_tracks()
            timer.lap('estimate')
        if frame.present.any():
            self._initialise(obs)
        timer.lap('initialise')
        self.frame_count += 1
        self.last_stage_ms = timer.stages
        return [self._report(t) for t in self.tracks]

    def _predict(self):
        samples = torch.cat([t.samples for t in self.tracks])
        states = [t.state for t in self.tracks]
        state = None if any(s is None for s in states) else torch.cat(states)
        samples, state = self.motion.predict(samples, state)
        if self.config.track_velocity > 0:
            velocity = np.stack([t.velocity if t.velocity is not None
                                 else np.zeros(3, np.float32) for t in self.tracks])
            velocity = torch.as_tensor(velocity, dtype=samples.dtype, device=self.device)
            n = self.config.num_samples
            samples = samples + self.config.track_velocity * \
                velocity.repeat_interleave(n, dim=0)[:, None, :]
        return samples, state

    def _store(self, samples, state):
        n = self.config.num_samples
        for k, track in enumerate(self.tracks):
            track.samples = samples[k * n:(k + 1) * n]
            track.state = None if state is None else state[k * n:(k + 1) * n]

    def _resample(self, obs: FrameObservation, samples, state):
        """Eq. 6-7 per camera pair and SUS of each pair's share, for all tracks at once."""
        n, t = self.config.num_samples, len(self.tracks)
        groups = len(obs.groups)
        counts = split_evenly(n, groups)
        group_of_sample = torch.repeat_interleave(torch.arange(groups), counts)
        group_of_sample = group_of_sample.repeat(t).to(self.device)
        if not self.config.resampling:
            return samples, state, group_of_sample
        phi = _chunked(obs.points_limb_scores, samples, n, 1)       # (C, T*N, L)
        log_w = obs.group_log_scores(phi).reshape(groups, t, n)     # (G, T, N)
        log_w = log_w.permute(1, 0, 2).reshape(t * groups, n)
        index = stochastic_universal_sampling(log_w, counts.repeat(t), self.rng)
        offset = torch.repeat_interleave(torch.arange(t, device=self.device) * n, n)
        index = index + offset
        return samples[index], (None if state is None else state[index]), group_of_sample

    def _limb_bounds(self) -> Optional[np.ndarray]:
        """(T, L, 2) limb length bounds per track (own lengths where known), or None (off)."""
        margin = self.config.own_limb_margin
        if margin <= 0:
            return None
        return np.stack([track.limbs.bounds(margin) for track in self.tracks])

    def _refine(self, obs: FrameObservation, samples, group_of_sample, limb_bounds=None):
        """Joint refinement by random search (Sec. 3.2).

        Every joint of every sample tries M Gaussian offsets (std joint_std) and keeps the one
        with the highest product of (confidence + eps) over the sample's camera pair, or stays
        where it is. The offsets are common random numbers: one set per joint and frame, shared
        by all samples, which makes every candidate's projection an addition of two
        precomputed projections instead of a full camera transform. `limb_bounds` (T, L, 2)
        gives track k // num_samples's own limb lengths to the limb prior.
        """
        cfg = self.config
        if limb_bounds is not None:
            limb_bounds = torch.as_tensor(limb_bounds, device=self.device)
        s = samples.shape[0]
        offsets = torch.randn((cfg.refine_samples + 1, NUM_JOINTS, 3), generator=self.rng,
                              device=self.device)
        wide = int(round(cfg.refine_wide_fraction * cfg.refine_samples))
        scale = torch.full((cfg.refine_samples + 1, 1, 1), cfg.joint_std, device=self.device)
        scale[len(scale) - wide:] = cfg.joint_std_wide
        offsets = offsets * scale
        offsets[0] = 0.0                                            # candidate 0: no move
        pairs = obs.groups[group_of_sample]
        n = cfg.num_samples
        joint = torch.arange(NUM_JOINTS, device=self.device)[None]
        # Log prior of each move, (J, M): shared by all samples (common random numbers).
        move_prior = -0.5 * offsets.square().sum(-1).T / cfg.refine_prior_std ** 2 \
            if cfg.refine_prior_std > 0 else None
        # Chunk k // n holds one track's samples; the exclusion prior needs where every
        # track's joints are before refinement (callers may also refine bare samples).
        centres = samples.reshape(-1, n, NUM_JOINTS, 3).mean(1) \
            if cfg.exclusion_radius > 0 and s > n else None

        def chunk_best(k):
            score = self._pair_log_confidence(obs, samples[k:k + n], offsets, pairs[k:k + n])
            if self.limb_prior is not None:
                bounds = None if limb_bounds is None else limb_bounds[k // n]
                score = score + self.limb_prior.log_prior(samples[k:k + n], offsets, bounds)
            if centres is not None:
                others = torch.cat([centres[:k // n], centres[k // n + 1:]])
                score = score + exclusion_log_prior(samples[k:k + n], offsets, others,
                                                    cfg.exclusion_radius)
            if move_prior is not None:
                score = score + move_prior
            return offsets[score.argmax(2), joint]                 # (n, J, 3)

        return samples + torch.cat([chunk_best(k) for k in range(0, s, n)])

    def _pair_log_confidence(self, obs: FrameObservation, samples, offsets, pairs):
        """Sum over each sample's camera pair of log(confidence + eps) at samples + offsets.

        samples (S, J, 3), offsets (M, J, 3), pairs (S, 2) -> (S, J, M). Samples are regrouped
        per camera so that one grid_sample call over the (camera x joint) planes serves every
        lookup; each camera sees the samples of the pairs it belongs to. Coordinates are kept
        planar (x, y, z as separate contiguous tensors), which the CPU handles much faster
        than a trailing axis of 3.
        """
        s, j, _ = samples.shape
        m = offsets.shape[0]
        c = obs.num_cameras
        if obs.rig.has_distortion:
            return self._pair_log_confidence_distorted(obs, samples, offsets, pairs)
        slots, used = _slots_per_camera(pairs, c)                  # (C, L) each
        longest = slots.shape[1]
        # Homogeneous grid coordinates: G K [R | t] applied to sample and offset separately.
        to_grid = obs.grid_projection()                             # (C, 3, 4)
        base = torch.matmul(samples.reshape(1, s * j, 3), to_grid[:, :, :3].transpose(1, 2))
        base = (base + to_grid[:, None, :, 3]).reshape(c, s, j, 3)
        base = torch.gather(base, 1, slots[:, :, None, None].expand(-1, -1, j, 3))  # (C,L,J,3)
        base = base.permute(3, 0, 2, 1)[..., None]                  # (3, C, J, L, 1)
        step = torch.matmul(offsets.reshape(1, m * j, 3), to_grid[:, :, :3].transpose(1, 2))
        step = step.reshape(c, m, j, 3).permute(3, 0, 2, 1)[:, :, :, None]  # (3, C, J, 1, M)
        inv_z = torch.reciprocal(base[2] + step[2])                 # (C, J, L, M)
        grid = torch.stack([(base[0] + step[0]) * inv_z, (base[1] + step[1]) * inv_z], -1)
        values = torch.nn.functional.grid_sample(
            obs.log_conf().reshape(c * j, 1, obs.height, obs.width),
            grid.reshape(c * j, 1, longest * m, 2), mode='bilinear', padding_mode='border',
            align_corners=True).reshape(c, j, longest, m)
        # Padding slots and joints behind a camera add nothing.
        valid = (base[2, ..., 0] > 1e-6) & used[:, None, :]         # (C, J, L)
        values = torch.where(valid[..., None], values, torch.zeros((), device=self.device))
        score = torch.zeros((s, j, m), device=self.device)
        for camera in range(c):
            score.index_add_(0, slots[camera], values[camera].transpose(0, 1))
        return score

    def _pair_log_confidence_distorted(self, obs, samples, offsets, pairs):
        """Compute what _pair_log_confidence does, for cameras with lens distortion.

        Distortion is not linear, so every candidate is projected in full (to every camera,
        then the pair's two are picked): slower, for rigs that need it.
        """
        s, j, _ = samples.shape
        m = offsets.shape[0]
        points = (samples[:, None] + offsets[None]).reshape(s * m, j, 3)
        log_conf = torch.log(obs.points_joint_confidence(points) + self.config.eps)
        log_conf = log_conf.reshape(obs.num_cameras, s, m, j)
        rows = torch.arange(s, device=self.device)
        score = log_conf[pairs[:, 0], rows]
        second = log_conf[pairs[:, 1], rows] * (pairs[:, 1] != pairs[:, 0])[:, None, None]
        return (score + second).transpose(1, 2)                     # (S, J, M)

    def _floor_depth(self, obs: FrameObservation, samples):
        """Move tracks no two views see along their lower ankle's ray to their floor height.

        The standing foot is on the floor. The ankle follows the one view that sees it
        (refinement, ray proposals), so it lies on that view's line of sight, and its height
        along a descending ray is its depth. (The hips' height, tried as a second measure,
        made it worse: people bend and crouch.)
        """
        coasting = [k for k, track in enumerate(self.tracks)
                    if track.seen_twice is not None and not track.seen_twice[TORSO].any()
                    and track.floor_frames >= FLOOR_FRAMES and obs.present[track.best_view]]
        if not coasting:
            return samples
        n = self.config.num_samples
        by_track = samples.reshape(len(self.tracks), n, NUM_JOINTS, 3)
        shifts = torch.zeros((len(self.tracks), 3), device=self.device)
        centres = by_track.mean(1)                                    # (T, J, 3)
        conf = obs.points_joint_confidence(centres)                   # (C, T, J)
        for k in coasting:
            track = self.tracks[k]
            view = track.best_view
            lower = ANKLES[int(centres[k, ANKLES, 2].argmin())]
            if conf[view, k, lower] < self.config.seen_confidence:
                continue
            eye = torch.as_tensor(self.rig.cameras[view].center, dtype=samples.dtype,
                                  device=self.device)
            sight = centres[k, lower] - eye
            distance = sight.norm()
            sight = sight / distance
            if sight[2] > -MIN_RAY_DESCENT:
                continue
            floor = track.floor_sum / track.floor_frames
            step = ((floor - eye[2]) / sight[2] - distance).clamp(-MAX_FLOOR_SHIFT,
                                                                  MAX_FLOOR_SHIFT)
            shifts[k] = self.config.floor_depth_gain * step * sight
        return (by_track + shifts[:, None, None]).reshape(samples.shape)

    def _propose(self, obs: FrameObservation, samples, limb_bounds=None):
        """Give a fraction of every track's samples the detected joints near it (proposals.py).

        Only joints that two views do not see at the filter's position get proposals: a joint
        the views support needs none, and a rival point can only pull it off. The detections
        are the full maps' peaks, triangulated per camera pair and clustered as for
        initialisation; a point counts the pairs that triangulated it. `limb_bounds` (T, L, 2):
        the tracks' limb lengths for the rays' parent reach (None: the anatomical ranges).
        """
        cfg = self.config
        n, t = cfg.num_samples, len(self.tracks)
        chosen_count = int(round(cfg.proposal_fraction * n))
        if chosen_count == 0:
            return samples
        by_track = samples.reshape(t, n, NUM_JOINTS, 3)
        centres = by_track.mean(1)
        wanted = ~self._seen_twice(obs, centres).cpu().numpy()         # (T, J)
        if not wanted.any():
            return samples
        present = int(obs.present.sum())
        min_pairs = min(cfg.proposal_min_pairs, present * (present - 1) // 2)
        peaks = find_peaks(obs.conf, obs.stride, cfg.peak_threshold, cfg.max_peaks_per_map)
        # Only the joint types some track wants: most frames need a few, or none.
        peaks = peaks[np.isin(peaks[:, 1].astype(int), np.flatnonzero(wanted.any(0)))]
        points = []
        for triangulated in self.initialiser.triangulate(peaks, obs.present):
            counted = np.hstack([triangulated[:, :3], np.ones((len(triangulated), 1))])
            clusters = self.initialiser.cluster(counted)      # weight column: pair count
            points.append(clusters[clusters[:, 3] >= min_pairs])
        centres = centres.cpu().numpy()
        targets, found = assign_points(centres, points, cfg.proposal_radius)
        found &= wanted
        if cfg.ray_proposal_radius > 0 and (wanted & ~found).any():
            peaks = peaks[obs.present[peaks[:, 0].astype(int)]]
            origins, directions = peak_rays(self.rig, peaks)
            # A view's rays serve only the tracks that view sees: where no view sees a
            # joint, one view's foreign or false peak would outweigh the filter's samples.
            views = np.stack([tr.seeing_views if tr.seeing_views is not None
                              else np.zeros(len(self.rig), bool) for tr in self.tracks])
            on_ray, by_ray = assign_rays(centres, peaks[:, 1].astype(int), origins,
                                         directions, cfg.ray_proposal_radius,
                                         views[:, peaks[:, 0].astype(int)], limb_bounds)
            by_ray &= wanted & ~found
            targets[by_ray] = on_ray[by_ray]
            found |= by_ray
        if not found.any():
            return samples
        chosen = torch.randperm(n, generator=self.rng, device=self.device)[:chosen_count]
        noise = cfg.joint_std * torch.randn((chosen_count, NUM_JOINTS, 3), generator=self.rng,
                                            device=self.device)
        proposed = insert_proposals(by_track, torch.as_tensor(targets, device=self.device),
                                    torch.as_tensor(found, device=self.device), chosen, noise)
        return proposed.reshape(t * n, NUM_JOINTS, 3)

    def _seen_twice(self, obs: FrameObservation, joints):
        """(T, J) bool: joints (T, J, 3) where two views have seen_confidence or more."""
        best = obs.best_two_views(obs.points_joint_confidence(joints))      # (<= 2, T, J)
        return best[-1] >= self.config.seen_confidence

    # ---------------------------------------------------------------- estimates
    def _estimate(self, obs: FrameObservation):
        """Weighted mean and spread of every track's samples (Sec. 3.4).

        Weights per joint (the authors' implementation) or per pose (Eq. 6 with all cameras),
        by `estimate_weights`. On a noisy synthetic scene (3 people, 5 cameras) per-joint
        weights gave 1.3 cm mean joint error where per-pose weights gave 5.5 cm: one sample's
        bad limb no longer discounts its good joints.
        """
        n, t = self.config.num_samples, len(self.tracks)
        samples = torch.stack([tr.samples for tr in self.tracks])  # (T, N, J, 3)
        flat = samples.reshape(t * n, NUM_JOINTS, 3)
        if self.config.estimate_weights == 'pose':
            def pose_scores(chunk):
                return obs.all_camera_log_scores(obs.points_limb_scores(chunk))
            log_w = _chunked(pose_scores, flat, n, 0).reshape(t, n, 1)
        else:
            # Per joint: product over the present cameras of (confidence + eps), so one bad
            # limb of a sample does not discount its good joints.
            joint_conf = _chunked(obs.points_joint_confidence, flat, n, 1)  # (C, T*N, J)
            log_w = (torch.log(joint_conf + self.config.eps) * obs.present_t[:, None, None])
            log_w = log_w.sum(0).reshape(t, n, NUM_JOINTS)
        weights = torch.softmax(log_w, dim=1).expand(t, n, NUM_JOINTS)   # (T, N, J)
        mean = (weights[..., None] * samples).sum(1)                 # (T, J, 3)
        spread = ((samples - mean[:, None]).square().sum(-1) * weights).sum(1).sqrt()
        phi, conf = obs.points_limb_scores(mean, with_confidence=True)  # (C, T, L), (C, T, J)
        score = (obs.all_camera_log_scores(phi) - obs.log_score_floor()) / math.log(10.0)
        kill_score = score
        if self.config.claim_radius > 0 and t > 1:
            phi = phi * ~self._claimed_limbs(obs, mean, conf, score)
            kill_score = (obs.all_camera_log_scores(phi) - obs.log_score_floor()) / \
                math.log(10.0)
        best = obs.best_two_views(conf)                              # (<= 2, T, J)
        best_conf = best.mean(0)
        # Two views see a joint where the second best has a detection's confidence there.
        seen_twice = (best[-1] >= self.config.seen_confidence).cpu().numpy()
        seen_once = (best[0] >= self.config.seen_confidence).cpu().numpy()
        torso_view = (conf[:, :, TORSO].sum(-1) * obs.present_t[:, None]).argmax(0)
        torso_view = torso_view.cpu().numpy()                        # (T,)
        seeing_views = (conf >= self.config.seen_confidence).sum(-1) >= self.config.min_joints
        seeing_views = (seeing_views & obs.present_t[:, None]).T.cpu().numpy()   # (T, C)
        for i, track in enumerate(self.tracks):
            new_mean = mean[i].cpu().numpy()
            track.velocity = self._body_velocity(track, new_mean, seen_twice[i])
            track.mean = new_mean
            track.spread = spread[i].cpu().numpy()
            track.confidence = best_conf[i].cpu().numpy()
            track.seen_twice = seen_twice[i]
            track.limbs.update(new_mean, seen_twice[i])
            if seen_twice[i][ANKLES].all():
                track.floor_sum += float(new_mean[ANKLES, 2].min())
                track.floor_frames += 1
            track.best_view = int(torso_view[i])
            track.seeing_views = seeing_views[i]
            track.one_view_sees = bool(seen_once[i].sum() >= self.config.min_joints)
            track.score = float(score[i])
            track.kill_score = float(kill_score[i])

    def _claimed_limbs(self, obs: FrameObservation, mean, conf, score):
        """(C, T, L) bool: limbs with an end another, higher-scoring track claims in a view.

        Track k' claims track k's joint j in camera c when it scores higher, sees its own
        joint j there (seen_confidence) and projects it within claim_radius (at k's depth).
        """
        uv, depth = obs.project(mean)                                # (C, T, J, 2), (C, T, J)
        focal = self.torch_rig.K[:, 0, 0][:, None, None]
        radius_px = focal * self.config.claim_radius / depth.clamp(min=1e-3)      # (C, T, J)
        gap = (uv[:, :, None] - uv[:, None]).norm(dim=-1)            # (C, T, T', J)
        gap = torch.nan_to_num(gap, nan=float('inf'))
        stronger = score[None, :] > score[:, None]                   # (T, T'): T' beats T
        sees = conf >= self.config.seen_confidence                   # (C, T', J)
        claimed = (gap < radius_px[:, :, None]) & stronger[None, :, :, None] & sees[:, None]
        claimed = claimed.any(2)                                     # (C, T, J)
        return claimed[..., obs.limb_from] | claimed[..., obs.limb_to]

    def _body_velocity(self, track: '_Track', new_mean: np.ndarray, seen_twice: np.ndarray):
        """Return the body's velocity (3,) between the last two outputs.

        It is the mean step of the torso joints that two views saw in both frames, and the
        forecast gives it to every joint: limbs swing about the torso, which is the motion
        model's job. Steps longer than a body moves in a frame (a re-found joint, a re-seeded
        track) do not count. With no torso joint left (one view or none sees the body: its
        depth is free and its estimate lags), the last velocity holds, so that the track
        coasts along with a walker until two views see them again.
        """
        if track.mean is None or track.seen_twice is None:
            return None
        step = (new_mean - track.mean)[TORSO]
        usable = seen_twice[TORSO] & track.seen_twice[TORSO] & \
            (np.linalg.norm(step, axis=-1) <= MAX_BODY_STEP)
        if not usable.any():
            return track.velocity
        return step[usable].mean(0).astype(np.float32)

    def _manage_tracks(self):
        cfg = self.config
        alive = []
        for track in self.tracks:
            track.age += 1
            if track.kill_score >= cfg.kill_threshold:
                track.frames_unobserved = 0
                track.observed_frames += 1
            else:
                track.frames_unobserved += 1
            track.frames_unseen = 0 if track.one_view_sees else track.frames_unseen + 1
            if track.frames_unseen > cfg.frames_kept or track.frames_unobserved > \
                    max(cfg.frames_kept, cfg.frames_kept_one_view):
                self.ended_track_ids.append(track.track_id)
            else:
                alive.append(track)
        # Duplicates: two filters locked onto one person; the older track keeps it.
        alive.sort(key=lambda tr: tr.track_id)
        kept = []
        for track in alive:
            if any(_mean_joint_distance(track.mean, other.mean) < cfg.merge_distance
                   for other in kept):
                self.ended_track_ids.append(track.track_id)
            else:
                kept.append(track)
        self.tracks = kept

    def _report(self, track: _Track) -> TrackEstimate:
        # A confirmed person whom one view still sees is followed, not lost: no second view
        # means no score (Eq. 7 needs pairs), but the pose is there with its spread.
        followed = track.one_view_sees and track.observed_frames >= self.config.confirm_frames \
            and track.frames_unobserved <= self.config.one_view_confirmed_frames
        if track.frames_unobserved > 0 and not followed:
            state = 'lost'
        elif track.observed_frames >= self.config.confirm_frames:
            state = 'confirmed'
        else:
            state = 'tentative'
        return TrackEstimate(track.track_id, track.mean.copy(), track.spread.copy(),
                             track.confidence.copy(), track.age, track.frames_unobserved,
                             state, track.score)

    # ---------------------------------------------------------------- new people
    def _initialise(self, obs: FrameObservation):
        cfg = self.config
        removed = [t.samples for t in self.tracks]   # people already explained
        peaks_only = hasattr(self.subtractor, 'suppress_peaks')
        conf = obs.conf
        if removed and not peaks_only:
            conf = self._subtract(obs, conf, removed)
        for _ in range(cfg.max_new_tracks):
            peak_filter = None
            if peaks_only and removed:
                uvs = [obs.project(samples)[0] for samples in removed]
                peak_filter = functools.partial(self.subtractor.suppress_peaks,
                                                joints_uv_list=uvs, stride=obs.stride)
            candidates = [c for c in self.initialiser.candidates(obs, conf, peak_filter)
                          if c.score >= cfg.trigger_threshold]
            track = None
            for candidate in candidates:
                near = self._nearest_track(candidate)
                if near is None:
                    if len(self.tracks) >= cfg.max_tracks:
                        continue
                    track = self._start_track(obs, candidate,
                                              reuse=self._coasting_track(candidate))
                    break
                if candidate.score > near.score + cfg.reseed_margin:
                    # The filter has drifted off a person whose peaks are still here: restart
                    # it from the candidate, keeping its identity.
                    track = self._start_track(obs, candidate, reuse=near)
                    break
            if track is None:
                return
            removed.append(track.samples)
            if not peaks_only:
                conf = self._subtract(obs, conf, [track.samples])

    def _subtract(self, obs, conf, samples_per_person):
        """Remove people from the maps; one call when the subtractor can take them all."""
        uvs = [obs.project(samples)[0] for samples in samples_per_person]
        if hasattr(self.subtractor, 'subtract_many'):
            return self.subtractor.subtract_many(conf, uvs, obs.stride)
        for uv in uvs:
            conf = self.subtractor.subtract(conf, uv, obs.stride)
        return conf

    def _nearest_track(self, candidate) -> Optional[_Track]:
        """Return the track closer than pose_distance_threshold to a candidate, if any."""
        best, best_distance = None, self.config.pose_distance_threshold
        for track in self.tracks:
            distance = _mean_joint_distance(candidate.joints, track.mean, candidate.visible)
            if distance < best_distance:
                best, best_distance = track, distance
        return best

    def _coasting_track(self, candidate) -> Optional[_Track]:
        """Return the track a candidate near no track re-finds after a one-view spell, if any.

        A track that no two views see drifts in depth only: along the line of sight of the
        view that still sees it. A candidate whose torso lies within reacquire_ray_distance
        of that line (and within MAX_REACQUIRE_DISTANCE) is that person coming back.
        """
        limit = self.config.reacquire_ray_distance
        torso = [j for j in TORSO if candidate.visible[j]]
        if limit <= 0 or not torso:
            return None
        centre = candidate.joints[torso].mean(0)
        best, best_distance = None, limit
        for track in self.tracks:
            if track.seen_twice is None or track.seen_twice[TORSO].any():
                continue
            mine = track.mean[torso].mean(0)
            if np.linalg.norm(mine - centre) > MAX_REACQUIRE_DISTANCE:
                continue
            eye = self.rig.cameras[track.best_view].center
            ray = (mine - eye) / max(np.linalg.norm(mine - eye), 1e-9)
            off = centre - eye
            distance = float(np.linalg.norm(off - (off @ ray) * ray))
            if distance < best_distance:
                best, best_distance = track, distance
        return best

    def _start_track(self, obs: FrameObservation, candidate, reuse: _Track = None) -> _Track:
        pose = torch.as_tensor(candidate.joints, dtype=torch.float32, device=self.device)
        visible = torch.as_tensor(candidate.visible, device=self.device)
        samples = self.generator.sample(pose, visible, self.config.num_samples)
        if reuse is not None:
            track = reuse
            track.samples, track.state = samples, self.motion.initial_state(samples)
            track.frames_unobserved = track.frames_unseen = 0
            self._estimate_single(obs, track)
            track.velocity = None      # the old samples' motion is not the new ones'
            track.reseeds += 1
            return track
        track = _Track(self._next_id, samples, self.motion.initial_state(samples))
        self._next_id += 1
        self.tracks.append(track)
        # Estimates for the frame it starts in: its samples, scored like any track.
        self._estimate_single(obs, track)
        return track

    def _estimate_single(self, obs, track):
        tracks, self.tracks = self.tracks, [track]
        try:
            self._estimate(obs)
        finally:
            self.tracks = tracks
        track.observed_frames += 1


def _chunked(function, samples, size: int, dim: int):
    """Apply function to consecutive chunks of `size` samples and concatenate along dim.

    One person's samples at a time keep the intermediate tensors of the lookups in the CPU
    caches; the whole batch at once was measured 2-3x slower per sample at 4 people.
    """
    return torch.cat([function(samples[k:k + size]) for k in range(0, len(samples), size)], dim)


def _slots_per_camera(pairs: torch.Tensor, num_cameras: int):
    """Lay out which samples each camera serves: (C, L) sample indices and a (C, L) used mask.

    Camera c serves every sample whose pair contains it; rows are padded with sample 0.
    """
    s = pairs.shape[0]
    sample_ids = torch.arange(s, device=pairs.device).repeat(2)
    cameras = torch.cat([pairs[:, 0], pairs[:, 1]])
    distinct = torch.cat([torch.ones(s, dtype=torch.bool, device=pairs.device),
                          pairs[:, 1] != pairs[:, 0]])   # a singleton group counts once
    sample_ids, cameras = sample_ids[distinct], cameras[distinct]
    order = torch.argsort(cameras, stable=True)
    sample_ids, cameras = sample_ids[order], cameras[order]
    per_camera = torch.bincount(cameras, minlength=num_cameras)
    rank = torch.arange(len(cameras), device=pairs.device) - \
        (torch.cumsum(per_camera, 0) - per_camera)[cameras]
    longest = int(per_camera.max())
    slots = torch.zeros((num_cameras, longest), dtype=torch.long, device=pairs.device)
    used = torch.zeros((num_cameras, longest), dtype=torch.bool, device=pairs.device)
    slots[cameras, rank] = sample_ids
    used[cameras, rank] = True
    return slots, used


def _mean_joint_distance(a: np.ndarray, b: np.ndarray, visible: np.ndarray = None) -> float:
    d = np.linalg.norm(a - b, axis=-1)
    return float(d[visible].mean() if visible is not None else d.mean())


class _StageTimer:
    def __init__(self):
        self.stages = {}
        self._last = time.perf_counter()

    def lap(self, name):
        now = time.perf_counter()
        self.stages[name] = self.stages.get(name, 0.0) + 1000.0 * (now - self._last)
        self._last = now
