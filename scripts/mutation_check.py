#!/usr/bin/env python3
"""Mutation check of the tracker: switch each mechanism off or break it, run the focused tests.

    python scripts/mutation_check.py [--only NAME ...] [--list] [--tests FILE ...]

For every mutation below, the focused core tests run in a fresh pytest process with the
mutation applied (this file is also the pytest plugin that applies it, selected by the
environment variable MVBAYES_MUTATION). A mutation is either a setting forced off in every
`TrackerConfig` (as a user would switch the mechanism off) or a monkeypatch that breaks the
code while leaving the setting on. The table lists the tests that failed; a row without a
failing test means nothing guards that mechanism, and the script exits 1. The first row runs
without a mutation: every test must pass there.

Run it after `source scripts/env.sh` from the repository root; it takes a few minutes.
"""
import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# The focused tests: every test of test_core_mechanisms.py, and those of the older test files
# that guard one mechanism each (the longer end-to-end ones stay out: they cost minutes here).
TESTS = ['test_core_mechanisms.py',
         'test_core_tracker.py::test_a_track_one_view_sees_is_kept_longer_than_an_unseen_one',
         'test_core_tracker.py::test_a_confirmed_track_one_view_sees_stays_confirmed_for_a_while',
         'test_core_tracker.py::test_a_coasting_track_is_refound_along_its_line_of_sight_only',
         'test_core_tracker.py::test_a_ghost_on_a_persons_line_of_sight_cannot_claim_their_peaks',
         'test_core_tracker.py::test_the_floor_gives_depth_when_one_view_sees_a_person',
         'test_core_tracker.py::test_refinement_moves_a_perturbed_joint_back',
         'test_core_proposals.py::test_the_tracker_refinds_a_lost_foot_with_proposals_only',
         'test_core_proposals.py::test_rays_keep_a_track_on_the_one_view_that_sees_a_walker',
         'test_core_observation.py', 'test_core_body_prior.py', 'test_core_resampling.py',
         'test_core_coverage.py']
ENV = 'MVBAYES_MUTATION'


# ---------------------------------------------------------------- the mutations
def _force(**values):
    """Force TrackerConfig fields in every config built after this (the setting off)."""
    def apply():
        from mvbayes_ros.core.tracker_config import TrackerConfig
        original = TrackerConfig.__post_init__

        def forced(self):
            original(self)
            for name, value in values.items():
                setattr(self, name, value)
        TrackerConfig.__post_init__ = forced
    return apply


def _fast_path_without_paf():
    """PAF term set to 1 in the fast scoring path (phi = confidence x confidence)."""
    from mvbayes_ros.core.observation import FrameObservation
    original = FrameObservation.points_limb_scores

    def broken(self, points, with_confidence=False):
        _, conf = original(self, points, with_confidence=True)     # (C, N, J)
        phi = conf[..., self.limb_from] * conf[..., self.limb_to]
        return (phi, conf) if with_confidence else phi
    FrameObservation.points_limb_scores = broken


def _resampling_does_nothing():
    from mvbayes_ros.core import resampling

    def identity(log_weights, counts, generator=None):
        n = log_weights.shape[1]
        import torch
        return torch.cat([torch.arange(int(c)) % n for c in counts]).to(log_weights.device)
    resampling.stochastic_universal_sampling = identity


def _gru_forecast_ignored():
    from mvbayes_ros.models.motion_gru import GRUMotionModel
    original = GRUMotionModel.predict

    def standing(self, poses, state):
        _, state = original(self, poses, state)
        return poses.clone(), state
    GRUMotionModel.predict = standing


def _refinement_dropped():
    from mvbayes_ros.core.refinement import JointRefinement
    JointRefinement.refine = lambda self, obs, samples, *args, **kwargs: samples


def _claims_never_applied():
    from mvbayes_ros.core import scoring
    original = scoring.claimed_limbs

    def none(*args, **kwargs):
        return original(*args, **kwargs) & False
    scoring.claimed_limbs = none


def _own_limbs_never_learnt():
    from mvbayes_ros.core.body_prior import OwnLimbLengths
    OwnLimbLengths.update = lambda self, joints, seen: None


def _no_reseeding():
    from mvbayes_ros.core import births
    births.reseeds = lambda candidate, track, config: False


def _no_duplicate_merge():
    from mvbayes_ros.core import track, tracker

    def keep_all(tracks, distance):
        return sorted(tracks, key=lambda tr: tr.track_id), []
    track.merge_duplicates = tracker.merge_duplicates = keep_all


def _no_body_velocity():
    from mvbayes_ros.core import track
    track.body_velocity = lambda *args, **kwargs: None


def _no_subtraction():
    from mvbayes_ros.core.subtraction import AnalyticSubtractor
    AnalyticSubtractor.suppress_peaks = lambda self, peaks, joints_uv_list, stride: peaks
    AnalyticSubtractor.subtract_many = lambda self, conf, joints_uv_list, stride: conf


def _proposals_dropped():
    from mvbayes_ros.core import tracker
    tracker.propose_joints = lambda obs, samples, *args, **kwargs: samples


def _floor_depth_dropped():
    from mvbayes_ros.core import tracker
    tracker.floor_depth = lambda obs, samples, *args, **kwargs: samples


def _no_reacquire():
    from mvbayes_ros.core import births, one_view
    births.reacquirable_track = one_view.reacquirable_track = lambda *args, **kwargs: None


def _coverage_never_applied():
    from mvbayes_ros.core import tracker
    tracker.covering_groups = lambda *args, **kwargs: None


MUTATIONS = {
    # name: (what is switched off or broken, how)
    'fast PAF path: PAF term = 1': (_fast_path_without_paf, 'patch'),
    'resampling: off': (_force(resampling=False), 'setting'),
    'resampling: SUS does nothing': (_resampling_does_nothing, 'patch'),
    'coverage pairs: off': (_force(coverage_pairs=False), 'setting'),
    'coverage pairs: never applied': (_coverage_never_applied, 'patch'),
    'GRU forecast ignored': (_gru_forecast_ignored, 'patch'),
    'refinement: off': (_force(refinement=False), 'setting'),
    'refinement: dropped': (_refinement_dropped, 'patch'),
    'wide candidates: off': (_force(refine_wide_fraction=0.0), 'setting'),
    'move prior: off': (_force(refine_prior_std=0.0), 'setting'),
    'exclusion prior: off': (_force(exclusion_radius=0.0), 'setting'),
    'limb-length prior: off': (_force(limb_length_tolerance=0.0), 'setting'),
    'own limb lengths: off': (_force(own_limb_margin=0.0), 'setting'),
    'own limb lengths: never learnt': (_own_limbs_never_learnt, 'patch'),
    'proposals: off': (_force(proposal_fraction=0.0), 'setting'),
    'proposals: dropped': (_proposals_dropped, 'patch'),
    'ray proposals: off': (_force(ray_proposal_radius=0.0), 'setting'),
    'floor depth: off': (_force(floor_depth_gain=0.0), 'setting'),
    'floor depth: dropped': (_floor_depth_dropped, 'patch'),
    'claimed peaks: off': (_force(claim_radius=0.0), 'setting'),
    'claimed peaks: never applied': (_claims_never_applied, 'patch'),
    'one-view keeping: off': (_force(frames_kept_one_view=0), 'setting'),
    'one-view confirmed: off': (_force(one_view_confirmed_frames=0), 'setting'),
    're-seeding: off': (_force(reseed_margin=1e9), 'setting'),
    're-seeding: never': (_no_reseeding, 'patch'),
    're-acquire: off': (_force(reacquire_ray_distance=0.0), 'setting'),
    're-acquire: never': (_no_reacquire, 'patch'),
    'duplicate merge: off': (_force(merge_distance=0.0), 'setting'),
    'duplicate merge: never': (_no_duplicate_merge, 'patch'),
    'body velocity: off': (_force(track_velocity=0.0), 'setting'),
    'body velocity: never measured': (_no_body_velocity, 'patch'),
    'subtraction: none': (_no_subtraction, 'patch'),
}


# ---------------------------------------------------------------- pytest plugin side
def pytest_configure(config):
    """Apply the mutation named in the environment before the tests are collected."""
    name = os.environ.get(ENV)
    if name:
        MUTATIONS[name][0]()


# ---------------------------------------------------------------- driver side
def run(name, tests):
    """Run the focused tests under one mutation (None: none); return the failed test names."""
    env = dict(os.environ)
    env.pop(ENV, None)
    if name is not None:
        env[ENV] = name
    env['PYTHONPATH'] = os.pathsep.join([str(Path(__file__).parent),
                                         env.get('PYTHONPATH', '')])
    paths = [str(ROOT / 'mvbayes_ros' / 'test' / t) for t in tests]
    result = subprocess.run([sys.executable, '-m', 'pytest', '-p', 'mutation_check', '-q',
                             '-rf', '-p', 'no:cacheprovider', *paths],
                            cwd=ROOT, env=env, capture_output=True, text=True)
    failed = re.findall(r'^FAILED \S+::(\S+)', result.stdout, re.M)
    if result.returncode not in (0, 1):
        failed.append(f'(pytest exit {result.returncode})')
    return failed


def main(argv=None):
    """Run every mutation (or --only those), print the table, exit 1 if one went unnoticed."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--only', nargs='+', metavar='NAME', help='mutations to run')
    parser.add_argument('--list', action='store_true', help='list the mutations and exit')
    parser.add_argument('--tests', nargs='+', default=TESTS, metavar='FILE',
                        help='test files (or file::test) under mvbayes_ros/test (default: '
                             'the focused core tests)')
    args = parser.parse_args(argv)
    if args.list:
        for name, (_, kind) in MUTATIONS.items():
            print(f'{kind:8s} {name}')
        return 0
    names = args.only or list(MUTATIONS)
    unknown = set(names) - set(MUTATIONS)
    if unknown:
        parser.error(f'unknown mutations: {sorted(unknown)} (see --list)')
    print('| mechanism | how | tests failed |\n|---|---|---|', flush=True)
    baseline = run(None, args.tests)
    print(f'| (none) | - | {len(baseline)}: {", ".join(baseline) or "-"} |', flush=True)
    unguarded = []
    for name in names:
        failed = run(name, args.tests)
        print(f'| {name} | {MUTATIONS[name][1]} | {len(failed)}: {", ".join(failed) or "-"} |',
              flush=True)
        if not failed:
            unguarded.append(name)
    if baseline:
        print('the tests fail without a mutation: fix them first')
    if unguarded:
        print(f'not guarded by any test: {", ".join(unguarded)}')
    return 1 if baseline or unguarded else 0


if __name__ == '__main__':
    sys.exit(main())
