# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Every tunable number of the tracker, documented where it is defined.

The node declares each field as the ROS parameter `tracker.<name>` with its docstring as
description (`ros.parameters`), and `config/default.yaml` lists them all. A mechanism beyond
the paper is off at 0 (or False) wherever that makes sense: the paper's filter is one setting
away.
"""
from dataclasses import dataclass, fields
from typing import Optional, Tuple

from .skeleton import NUM_JOINTS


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
    coverage_pairs: bool = True
    """Share a track's samples only among the camera pairs whose both cameras have it in their
    image (core.coverage), when two present cameras do (off: every pair, Eq. 6). A camera the
    person has left says nothing about it; its pairs held their samples by one view or none,
    and at the edge of coverage the estimate slid outward with the forecast."""
    coverage_margin_px: float = 10.0
    """Pixels from the image border within which a projected joint counts as outside."""
    coverage_min_fraction: float = 0.5
    """Share of a track's joints that must project inside an image for the camera to cover
    it."""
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
    refine_samples_settled: int = 0
    """Refinement candidates per joint for a settled track, one whose every joint two views saw
    in the last frame (0: off, every track gets refine_samples): a subset of the frame's
    candidates in the same narrow/wide proportion; work where the pose is uncertain."""
    num_samples_settled: int = 0
    """Samples a settled track (two views saw its every joint in the last frame) draws in
    resampling instead of num_samples; its other rows repeat them and the costly stages
    skip the repeats (0: off; core/sample_count.py, docs/speed.md)."""
    settled_max_step: float = 0.0
    """With num_samples_settled: a track counts as settled only while its body velocity is
    under this (m per frame): a walker's limbs need the forecast's full spread (0: any)."""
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
    exclusion_tolerance: float = 0.03
    """Std in metres of the exclusion penalty inside exclusion_radius."""
    exclusion_reach: float = 0.5
    """The exclusion prior looks at another track's joint only within exclusion_radius plus
    this (m) of a track's own mean joint: its samples cannot get further in one search."""
    limb_length_tolerance: float = 0.02
    """Std in metres of a soft penalty on refinement candidates whose limbs leave
    skeleton.LIMB_LENGTH_RANGE (0: none, the paper's search); keeps weakly seen joints on
    their body."""
    own_limb_margin: float = 0.03
    """Refinement holds each limb of a track within this (m) of the track's own length,
    learnt from frames in which two views saw both ends (0: the anatomical range only).
    Where one view sees a joint this fixes its depth along the line of sight."""
    own_limb_frames: int = 3
    """Frames with both ends seen by two views before a track trusts its own limb length."""
    own_limb_outlier: float = 0.1
    """Once known, a limb length further than this (m) from the track's mean is not learnt:
    a wrong joint (a neighbour's, a false peak) must not teach a wrong length."""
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
    limb_proposal_fraction: float = 0.0
    """Fraction of every track's samples whose weakly supported joints (their limb's PAF in
    its second-best view under limb_proposal_paf) move, with their descendants, to a point
    triangulated from two views that the limb's PAF from the track's own parent joint leads to
    (core.limb_proposals; 0: off). Detection proposals need three views; an arm two views see
    otherwise follows one view along its line of sight."""
    limb_proposal_paf: float = 0.3
    """PAF support (line integral in the limb's second-best view) below which a track's limb is
    weak, and which a limb proposal's limb must reach."""
    limb_proposal_margin: float = 0.15
    """A limb proposal's limb must have this much more support (second-best view) than the
    track's current limb."""
    limb_proposal_unseen_only: bool = False
    """Limb proposals only for joints that two views do not see (seen_confidence at the
    joint), as the detection proposals (off: every joint on a weak limb)."""
    floor_depth_gain: float = 0.3
    """Where no two views see a track's torso, move the whole track this fraction of the way
    along the line of sight of its lower ankle to where that ray meets the track's own floor
    height (learnt while two views saw its ankles) (0: off). People stand on the floor: in
    a one-view spell the standing foot's height is the only measure of depth."""
    one_view_forecast_depth: float = 1.0
    """Where one view alone sees a body, scale the motion forecast's step along that view's
    line of sight by this (1: off; 0: no forecast in depth). One view cannot check depth, so
    a forecast that walks in depth slides the body unchecked (`forecast_depth`)."""
    one_view_forecast_scope: str = 'track'
    """Which joints `one_view_forecast_depth` damps: 'track' every joint of a track no two
    views see at the torso, 'joints' every joint two views did not see, 'no_floor' as 'track'
    but only tracks without `floor_frames` frames of floor height (floor depth holds those)."""
    floor_frames: int = 5
    """Frames with both ankles seen by two views before a track trusts its floor height."""
    min_ray_descent: float = 0.15
    """Floor depth needs a line of sight descending at least this much (z of the unit ray):
    along a flatter ray a centimetre of foot height is many centimetres of depth."""
    max_floor_shift: float = 0.3
    """Metres the floor moves a track along the line of sight in one frame at most."""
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
    multiview_joints: bool = False
    """Initialisation merges the pairwise 3D points of a joint that share detected peaks in
    two views into one point triangulated from all its views, before eps_j clustering (off:
    Ward clustering alone, the paper's). Redundant points 5-20 cm apart otherwise split a
    person into fragments that limb assembly cannot join. Init only on Shelf: A1 85.96 ->
    97.95; off by default: with tracking it costs Shelf A3 and synthetic Campus a little
    (docs/initialisation.md)."""
    exclusive_peaks: bool = False
    """With multiview_joints: a two-view 3D joint that uses a peak of a joint three or more
    views agree on is dropped (a detection is one person's joint; such a point is a chance
    match along an epipolar line, core.multiview_joints.dominated_groups). Off: it stays, and
    can take the person's limb (Shelf A1's nose in frames 434-437, init only)."""
    limbs_by_all_views: bool = False
    """Greedy limb assembly takes the limbs in the order of their Eq. 7 term over all views
    (off: of the mean of the best two views' PAF integrals, which then still decides
    whether a limb connects at all). A limb to a chance match of two views' peaks fits those
    two views as well as the person's own limb. Init only on Shelf, with multiview_joints:
    A1 97.95 -> 99.74; off by default (docs/initialisation.md)."""
    join_fragments: bool = False
    """Greedy limb assembly's fragments below min_joints (an arm whose shoulder took a second
    3D point of the same joint) join the person they continue when the connecting limb
    passes the PAF test and their shared joints lie within fragment_join_distance
    (core.fragment_joining; off: they are dropped and g completes the limb)."""
    fragment_join_distance: float = 0.2
    """Metres within which a fragment's joint and the same joint of a person it joins lie."""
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
    max_reacquire_distance: float = 1.5
    """Metres a track drifts in depth at most in a one-view spell and is still re-found."""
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
    max_body_step: float = 0.2
    """Metres a torso joint moves at most in one frame (5 m/s at 25 Hz): a longer step (a
    re-found joint, a re-seeded track) does not count for the body velocity."""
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
                     'frames_kept', 'max_new_tracks', 'proposal_min_pairs', 'own_limb_frames',
                     'floor_frames'):
            if getattr(self, name) < 1:
                raise ValueError(f'TrackerConfig.{name} must be >= 1')
        for name in ('eps', 'joint_std', 'cluster_distance', 'epipolar_threshold_px',
                     'reprojection_threshold_px', 'exclusion_tolerance', 'max_body_step',
                     'max_reacquire_distance', 'max_floor_shift', 'own_limb_outlier'):
            if not getattr(self, name) > 0:
                raise ValueError(f'TrackerConfig.{name} must be > 0')
        for name in ('refine_prior_std', 'exclusion_radius', 'limb_length_tolerance',
                     'track_velocity', 'proposal_radius',
                     'frames_kept_one_view',
                     'reacquire_ray_distance', 'own_limb_margin', 'ray_proposal_radius',
                     'claim_radius', 'floor_depth_gain', 'one_view_confirmed_frames',
                     'settled_max_step'):
            if getattr(self, name) < 0:
                raise ValueError(f'TrackerConfig.{name} must be >= 0 (0: off)')
        if self.coverage_margin_px < 0:
            raise ValueError('TrackerConfig.coverage_margin_px must be >= 0')
        if not 0 <= self.num_samples_settled <= self.num_samples:
            raise ValueError('TrackerConfig.num_samples_settled must be in [0, num_samples] '
                             '(0: off)')
        if self.refine_samples_settled < 0:
            raise ValueError('TrackerConfig.refine_samples_settled must be >= 0 (0: off)')
        if self.exclusion_reach < 0:
            raise ValueError('TrackerConfig.exclusion_reach must be >= 0')
        if not 0.0 <= self.one_view_forecast_depth <= 1.0:
            raise ValueError('TrackerConfig.one_view_forecast_depth must be in [0, 1] (1: off)')
        if self.one_view_forecast_scope not in ('track', 'joints', 'no_floor'):
            raise ValueError('TrackerConfig.one_view_forecast_scope must be track, joints or '
                             'no_floor')
        if not 0.0 <= self.min_ray_descent < 1.0:
            raise ValueError('TrackerConfig.min_ray_descent must be in [0, 1)')
        if not 0.0 <= self.coverage_min_fraction <= 1.0:
            raise ValueError('TrackerConfig.coverage_min_fraction must be in [0, 1]')
        for name in ('proposal_fraction', 'limb_proposal_fraction', 'limb_proposal_paf'):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f'TrackerConfig.{name} must be in [0, 1]')
        if self.limb_proposal_margin < 0:
            raise ValueError('TrackerConfig.limb_proposal_margin must be >= 0')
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
