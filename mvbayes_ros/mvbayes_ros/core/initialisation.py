# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Pose initialisation (paper Sec. 3.3): peaks -> pairwise triangulation -> clusters -> poses.

Given confidence maps from which the tracked people have been removed, finds the part-map
peaks, triangulates same-joint peaks of every camera pair that lie near each other's epipolar
lines, merges redundant 3D points by agglomerative clustering, assembles poses greedily along
the part affinity fields (dropping limbs of implausible length) and scores each candidate
with Eq. 7 over all views.
"""
from dataclasses import dataclass
import functools
import math

import numpy as np
import torch

from .cameras import CameraRig
from .caps import strongest_rows
from .clustering import flat_clusters
from .fragment_joining import join_fragments
from .generation import complete_with_template
from .limb_graph import could_hold_person
from .local_maxima import local_maxima_key, max_3x3, strongest_local_maxima  # noqa: F401
from .multiview_joints import consolidate_joint
from .observation import FrameObservation
from .pair_matches import match_peaks
from .skeleton import LIMB_LENGTH_RANGE, LIMBS, NUM_JOINTS


@dataclass
class PoseCandidate:
    """A 3D pose assembled from triangulated joints."""

    joints: np.ndarray    # (J, 3); rows of missing joints are filled from the template
    visible: np.ndarray   # (J,) bool: joints that were triangulated
    score: float          # log10 of Eq. 7 over all cameras, above the no-support floor


def find_peaks(conf: torch.Tensor, stride: torch.Tensor, threshold: float,
               max_per_map: int = 0, maxima=None) -> np.ndarray:
    """Local maxima above threshold of (C, J, H, W) maps -> rows [camera, joint, u, v, score].

    A 3x3 non-maximum suppression on the field grid, refined to sub-cell precision with the
    confidence-weighted centroid of the 3x3 neighbourhood; u, v in image pixels. At most
    `max_per_map` peaks per camera and joint (the strongest; 0: all): a saturated or noisy
    map is all peaks, and everything downstream grows with their number. `maxima`: the
    `local_maxima(conf, threshold)` found already (`frame_peaks`).
    """
    cam, joint, row, col = strongest_local_maxima(conf, threshold, max_per_map, maxima)
    if len(cam) == 0:
        return np.zeros((0, 5))
    score = conf[cam, joint, row, col]
    offsets = torch.tensor([-1, 0, 1], device=conf.device)
    rows = row[:, None, None] + offsets[None, :, None]
    cols = col[:, None, None] + offsets[None, None, :]
    # Cells outside the map count as zero (as a zero-padded copy of the maps would, without
    # copying them).
    h, w = conf.shape[2:]
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    patch = conf[cam[:, None, None], joint[:, None, None], rows.clamp(0, h - 1),
                 cols.clamp(0, w - 1)]
    patch = torch.where(inside, patch, torch.zeros((), dtype=conf.dtype))   # (P, 3, 3)
    total = patch.sum((1, 2)).clamp(min=1e-9)
    d_row = (patch.sum(2) * offsets).sum(1) / total
    d_col = (patch.sum(1) * offsets).sum(1) / total
    s = stride[cam]
    u = (col.float() + d_col) * s
    v = (row.float() + d_row) * s
    return torch.stack([cam.float(), joint.float(), u, v, score], 1).cpu().numpy()


def frame_peaks(obs: FrameObservation, conf: torch.Tensor, threshold: float,
                max_per_map: int = 0) -> np.ndarray:
    """`find_peaks` of `conf`; of the frame's own maps (`obs.conf`) only once per frame.

    Proposals and every initialisation round look for the peaks of the same maps (the
    analytic subtractor works on peaks). The rows are shared: callers must not change them
    in place (they select or copy).
    """
    if conf is not obs.conf:
        return find_peaks(conf, obs.stride, threshold, max_per_map)
    key = ('peaks', float(threshold), int(max_per_map))
    if key not in obs.derived:
        peaks = find_peaks(conf, obs.stride, threshold, max_per_map,
                           obs.derived.get(local_maxima_key(threshold)))
        obs.derived[key] = peaks
    return obs.derived[key]


class PoseInitialiser:
    """Finds new people in confidence maps (Sec. 3.3)."""

    def __init__(self, rig: CameraRig, config):
        self.rig = rig
        self.config = config
        self.fundamentals = {(a, b): rig.fundamental(a, b)
                             for a in range(len(rig)) for b in range(len(rig)) if a < b}
        self.limb_range = np.array(LIMB_LENGTH_RANGE)
        self._fundamentals = np.zeros((len(rig), len(rig), 3, 3))
        for (a, b), fundamental in self.fundamentals.items():
            self._fundamentals[a, b] = fundamental

    def candidates(self, obs: FrameObservation, conf: torch.Tensor, peak_filter=None,
                   peak_mask=None):
        """All pose candidates in the (already subtracted) maps, best first.

        `peak_filter(peaks) -> peaks` removes peaks of tracked people when the subtraction
        works on peaks rather than maps; `peak_mask(peaks) -> (P,) bool` does the same by
        naming the peaks to keep, which lets the frame's own peaks reuse the frame's pair
        matches (`frame_pair_points`).
        """
        peaks = frame_peaks(obs, conf, self.config.peak_threshold,
                            self.config.max_peaks_per_map)
        pairs = None
        if peak_mask is not None:
            keep = peak_mask(peaks)
            if conf is obs.conf:
                pairs = self.frame_pair_points(obs, keep)
            peaks = peaks[keep]
        if peak_filter is not None:
            peaks = peak_filter(peaks)
            pairs = None
        if pairs is None:
            pairs = self.pair_points(peaks, obs.present)
        if not could_hold_person(pairs[1], self.config.min_joints):
            return []
        joints = self.joint_points(peaks, obs.present, pairs)
        people = self.assemble(obs, joints)
        return self.score(obs, people)

    def triangulate(self, peaks: np.ndarray, present: np.ndarray):
        """Per joint, the (M, 4) triangulated points [x, y, z, weight] of all camera pairs.

        At most max_points_per_joint points per joint (the heaviest): clustering is quadratic.
        """
        return [points for points, _ in self.pair_points(peaks, present)[1]]

    def pair_points(self, peaks: np.ndarray, present: np.ndarray):
        """Undistorted peak pixels (P, 2), and per joint (points (M, 4), generators (M, 2)).

        generators: the rows of `peaks` whose pair triangulated each point.
        """
        if len(peaks) == 0:
            return np.zeros((0, 2)), [(np.zeros((0, 4)), np.zeros((0, 2), int))
                                      for _ in range(NUM_JOINTS)]
        matches = match_peaks(peaks, present, self.rig, self._fundamentals, self.config)
        return matches.per_joint(None, self.config.max_points_per_joint)

    def frame_pair_points(self, obs: FrameObservation, keep: np.ndarray = None):
        """`pair_points` of the frame's own peaks (`frame_peaks`) where `keep` (P,) is set.

        The matches of all the frame's peaks are computed once per frame (the proposals and
        every initialisation round use subsets of them, `pair_matches`).
        """
        cfg = self.config
        key = ('pair_matches', float(cfg.peak_threshold), int(cfg.max_peaks_per_map))
        if key not in obs.derived:
            peaks = frame_peaks(obs, obs.conf, cfg.peak_threshold, cfg.max_peaks_per_map)
            obs.derived[key] = None if len(peaks) == 0 else \
                match_peaks(peaks, obs.present, self.rig, self._fundamentals, cfg)
        matches = obs.derived[key]
        if matches is None:
            return self.pair_points(np.zeros((0, 5)), obs.present)
        return matches.per_joint(keep, cfg.max_points_per_joint)

    def joint_points(self, peaks: np.ndarray, present: np.ndarray, pairs=None):
        """Per joint, the (K, 4) 3D joints [x, y, z, weight] that limb assembly starts from.

        Pairwise points, merged by the peaks they share (`multiview_joints`, when
        `multiview_joints` is on), then clustered with eps_j. `pairs`: `pair_points(peaks,
        present)` when the caller has it.
        """
        undistorted, per_joint = self.pair_points(peaks, present) if pairs is None else pairs
        if not self.config.multiview_joints:
            return [self.cluster(p) for p, _ in per_joint]
        joint_of_peak = peaks[:, 1].astype(int) if len(peaks) else np.zeros(0, int)
        projections = self.rig.projection_matrices
        merged = []
        for jt, (points, generators) in enumerate(per_joint):
            if len(points) > 1:
                rows = np.flatnonzero(joint_of_peak == jt)
                local = np.full(len(peaks), -1)
                local[rows] = np.arange(len(rows))
                points = consolidate_joint(
                    points, local[generators], undistorted[rows], peaks[rows, 0].astype(int),
                    projections, np.asarray(present, bool), self.config.reprojection_threshold_px,
                    self.config.exclusive_peaks)
            merged.append(self.cluster(points))
        return merged

    def cluster(self, points: np.ndarray) -> np.ndarray:
        """Merge redundant 3D points (Ward clustering, threshold eps_j) -> (K, 4) means.

        At most max_clusters_per_joint clusters (the heaviest): limb assembly is quadratic.
        """
        if len(points) <= 1:
            return points
        labels = flat_clusters(points[:, :3], self.config.cluster_linkage,
                               self.config.cluster_distance)
        order = np.argsort(labels)
        labels = labels[order]
        pts = points[order]
        starts = np.flatnonzero(np.r_[True, labels[1:] != labels[:-1]])
        weight_sum = np.add.reduceat(pts[:, 3], starts)
        centre = np.add.reduceat(pts[:, :3] * pts[:, 3:], starts) / weight_sum[:, None]
        kept = strongest_rows(weight_sum, self.config.max_clusters_per_joint)
        return np.hstack([centre, weight_sum[:, None]])[kept]

    def assemble(self, obs: FrameObservation, joints):
        """Greedy PAF-based limb assembly -> list of (J,) arrays of point indices (-1 = none)."""
        cfg = self.config
        people = []                              # each: (J,) int array of point indices
        owner = [{} for _ in range(NUM_JOINTS)]  # point index -> person index
        for limb, (ja, jb) in enumerate(LIMBS):
            pa, pb = joints[ja], joints[jb]
            if len(pa) == 0 or len(pb) == 0:
                continue
            score, support = self._limb_scores(obs, limb, pa[:, :3], pb[:, :3])
            support[score < cfg.paf_threshold] = -1.0
            order = np.argsort(-(support if cfg.limbs_by_all_views else score), axis=None)
            used_a, used_b = set(), set()
            for flat in order:
                ia, ib = divmod(int(flat), len(pb))
                if score[ia, ib] < cfg.paf_threshold:
                    break
                if ia in used_a or ib in used_b:
                    continue
                used_a.add(ia)
                used_b.add(ib)
                self._connect(people, owner, joints, ja, ia, jb, ib)
        if cfg.join_fragments:
            people = join_fragments(people, joints, functools.partial(self._connects, obs),
                                    cfg.min_joints, cfg.fragment_join_distance)
        return [p for p in people if (p >= 0).sum() >= cfg.min_joints], joints

    def _limb_scores(self, obs: FrameObservation, limb: int, pa: np.ndarray, pb: np.ndarray):
        """PAF score and support of every segment pa (A, 3) x pb (B, 3), as limb_paf_score.

        The score is -1 where the segment's length is implausible for the limb.
        """
        length = np.linalg.norm(pa[:, None] - pb[None], axis=-1)
        lo, hi = self.limb_range[limb]
        score, support = self.limb_paf_score(obs, limb, pa, pb)
        score[(length < lo) | (length > hi)] = -1.0
        return score, support

    def _connects(self, obs: FrameObservation, limb: int, a: np.ndarray, b: np.ndarray):
        """Assembly's connection test for one segment: its PAF support, or None if it fails."""
        score = float(self._limb_scores(obs, limb, a[None], b[None])[0][0, 0])
        return score if score >= self.config.paf_threshold else None

    def _connect(self, people, owner, joints, ja, ia, jb, ib):
        """Add limb (ja: ia)-(jb: ib) to the people found so far (OpenPose-style greedy).

        Clustering can leave two points for one joint of one person a few centimetres apart;
        such a near-duplicate counts as the point the person already has, so that limbs that
        picked different duplicates still join into one person instead of two fragments.
        """
        person_a, person_b = owner[ja].get(ia), owner[jb].get(ib)
        if person_a is None and person_b is None:
            person = np.full(NUM_JOINTS, -1)
            person[ja], person[jb] = ia, ib
            people.append(person)
            owner[ja][ia] = owner[jb][ib] = len(people) - 1
        elif person_b is None:
            self._attach(people[person_a], person_a, owner, joints, jb, ib)
        elif person_a is None:
            self._attach(people[person_b], person_b, owner, joints, ja, ia)
        elif person_a != person_b:
            a, b = people[person_a], people[person_b]
            both = np.flatnonzero((a >= 0) & (b >= 0))
            if all(self._duplicates(joints, jt, a[jt], b[jt]) for jt in both):
                for jt in np.flatnonzero(b >= 0):
                    if a[jt] < 0:
                        a[jt] = b[jt]
                    owner[jt][int(b[jt])] = person_a
                b[:] = -1

    def _attach(self, person, index, owner, joints, joint, point):
        if person[joint] < 0:
            person[joint] = point
            owner[joint][point] = index
        elif self._duplicates(joints, joint, person[joint], point):
            owner[joint][point] = index     # an alias of the point the person has

    def _duplicates(self, joints, joint, first, second) -> bool:
        distance = np.linalg.norm(joints[joint][int(first), :3] - joints[joint][int(second), :3])
        return distance <= 2.0 * self.config.cluster_distance

    def limb_paf_score(self, obs: FrameObservation, limb: int, pa: np.ndarray, pb: np.ndarray):
        """PAF support of every 3D segment pa[i]-pb[k]: (na, nb) twice.

        The mean of the best two cameras' integrals (the connection test), and the limb's
        term of Eq. 7 over all present cameras, sqrt(sum of squared integrals) (the greedy
        order with `limbs_by_all_views`): a segment between chance matches of two views
        fits those two views' fields as well as a person's limb, and only the others tell.
        """
        device = obs.device
        a = torch.as_tensor(pa, dtype=torch.float32, device=device)
        b = torch.as_tensor(pb, dtype=torch.float32, device=device)
        uv_a, _ = obs.project(a)                     # (C, na, 2)
        uv_b, _ = obs.project(b)                     # (C, nb, 2)
        na, nb = len(pa), len(pb)
        ua = uv_a[:, :, None].expand(-1, na, nb, 2).reshape(obs.num_cameras, -1, 1, 2)
        ub = uv_b[:, None, :].expand(-1, na, nb, 2).reshape(obs.num_cameras, -1, 1, 2)
        integral = obs.paf_integral(ua, ub, limbs=[limb])[..., 0]   # (C, na*nb)
        best = obs.best_two_views(integral).mean(0)
        all_views = (integral.square() * obs.present_t[:, None]).sum(0).sqrt()
        return best.reshape(na, nb).cpu().numpy(), all_views.reshape(na, nb).cpu().numpy()

    def score(self, obs: FrameObservation, assembled):
        """Eq. 7 over all cameras for every candidate; limbs with a missing joint score 0."""
        people, joints = assembled
        if not people:
            return []
        poses = np.zeros((len(people), NUM_JOINTS, 3))
        visible = np.zeros((len(people), NUM_JOINTS), bool)
        for k, person in enumerate(people):
            for jt in np.flatnonzero(person >= 0):
                poses[k, jt] = joints[jt][person[jt], :3]
                visible[k, jt] = True
            poses[k] = complete_with_template(torch.as_tensor(poses[k]),
                                              torch.as_tensor(visible[k])).numpy()
        pose_t = torch.as_tensor(poses, dtype=torch.float32, device=obs.device)
        uv, _ = obs.project(pose_t)
        phi = obs.limb_scores(uv)
        limb_from, limb_to = [a for a, _ in LIMBS], [b for _, b in LIMBS]
        limb_ok = torch.as_tensor(visible[:, limb_from] & visible[:, limb_to], device=obs.device)
        phi = phi * limb_ok[None]
        log_score = obs.all_camera_log_scores(phi) - obs.log_score_floor()
        scores = (log_score / math.log(10.0)).cpu().numpy()
        result = [PoseCandidate(poses[k], visible[k], float(scores[k]))
                  for k in range(len(people))]
        return sorted(result, key=lambda cand: -cand.score)
