# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""End-to-end accuracy guards: short, deterministic runs with bounds set from measurement.

Each guard runs the shipped tracker (learned models, one torch thread, seed 0) in-process on
a short piece of a benchmark: Shelf frames 300-375, the synthetic Campus (60 frames) and a
small crowded studio scene (80 frames). The bounds sit between what the tracker measures and
what it measured with a mechanism broken (`scripts/mutation_check.py --tests
test_accuracy_guards.py` reruns them under every break); the figures are in the comments.
"""
import json

from mvbayes_ros.evaluation.mot import evaluate_tracking
from mvbayes_ros.tools import shelf_benchmark, tracking_benchmark
import pytest

ONE_THREAD = ['--param', 'num_threads:=1']


def _benchmark(tmp_path, extra):
    summary = tmp_path / 'summary.json'
    out = tmp_path / 'tracks.jsonl'
    rc = shelf_benchmark.main(['--in-process', '--output', str(out), '--summary', str(summary)]
                              + extra + ONE_THREAD)
    assert rc == 0
    tracks = [json.loads(line)['tracks'] for line in out.read_text().splitlines()]
    run = json.loads(summary.read_text())['runs'][0]
    run['track_ids'] = len({track['id'] for frame in tracks for track in frame})
    run.update(run['per_actor'])
    if 'mot' in run:
        run['mota'] = run['mot']['average']['mota']
    return run


def shelf_figures(tmp_path):
    """PCP per actor and the number of track ids on Shelf frames 300-375."""
    return _benchmark(tmp_path, ['--last-frame', '375'])


def campus_figures(tmp_path):
    """PCP, CLEAR MOT and track ids on 60 frames of the synthetic Campus (scene seed 0)."""
    return _benchmark(tmp_path, ['--dataset', 'campus_synthetic', '--num-frames', '60',
                                 '--scene-dir', str(tmp_path / 'scene')])


def studio_figures(tmp_path):
    """CLEAR MOT of the tracking run on a small studio scene (4 people, 80 frames)."""
    scene = tracking_benchmark.make_scene(num_people=4, num_cameras=4, num_frames=80, seed=0,
                                          hide_events=1)
    truth, _ = tracking_benchmark.scene_statistics(scene)
    predictions, _ = tracking_benchmark.run_tracker(scene, {'num_threads': 1},
                                                    max_std=tracking_benchmark.MAX_JOINT_STD)
    report = evaluate_tracking(truth, predictions)
    return {'mota': report.average['mota'], 'switches_per_1000': report.id_switches_per_1000,
            'person_false_positives': report.person.false_positives,
            'person_misses': report.person.misses}


@pytest.mark.parametrize('scenario', ['shelf', 'campus', 'studio'])
def test_accuracy_guard(tmp_path, scenario):
    figures = globals()[f'{scenario}_figures'](tmp_path)
    for key, (low, high) in BOUNDS[scenario].items():
        assert low <= figures[key] <= high, (key, figures)


# Figures with seed 0 and one torch thread, as shipped and with one break each (the breaks of
# scripts/mutation_check.py; "=" : the same figures as shipped). Shelf with the shipped head
# map, nose_first (with max_of_five, the default before, shipped A3 was 97.11):
#
#   break                          Shelf A1  Shelf A3  Campus aAvg  Campus MOTA  studio MOTA  FP
#   none (shipped)                 100.00    96.97     96.33        0.851        0.905        7
#   claimed peaks never applied      =         =         =            =          0.894       10
#   own limb lengths never learnt    =         =       96.11        0.844        0.876       10
#   fast PAF path: PAF term = 1     99.87      =       96.28        0.853        0.907        7
#   SUS does nothing                 =       96.71     94.94        0.793        0.847        8
#   GRU forecast ignored             =       96.84     85.11        0.473        0.816       20
#   refinement dropped              98.55    96.45     57.44       -0.356        0.869        0
#   no re-seeding, no merge          =         =         =            =            =          =
#
# Shelf has 2 track ids in every row. The Campus and studio scenes have no eyes or ears, so the
# head map does not touch them. Re-seeding and merging have no event in these short runs; the
# focused tests (test_core_mechanisms.py) guard them.
# The bounds are tight on purpose: the runs are deterministic, and a change of the filter
# that moves a figure must re-measure this table and say so.
BOUNDS = {
    'shelf': {'A1': (99.5, 100.0), 'A3': (96.9, 100.0), 'track_ids': (2, 3)},
    'campus': {'aAvg': (96.3, 100.0), 'mota': (0.848, 1.0), 'track_ids': (3, 3)},
    'studio': {'mota': (0.90, 1.0), 'person_false_positives': (0, 8),
               'person_misses': (0, 2), 'switches_per_1000': (0.0, 1.0)},
}


def test_shelf_benchmark_check_exits_3_when_the_goal_is_missed(tmp_path, capsys):
    args = ['--in-process', '--dataset', 'campus_synthetic', '--num-frames', '4',
            '--scene-dir', str(tmp_path / 'scene'), '--output', str(tmp_path / 'out.jsonl'),
            '--check'] + ONE_THREAD
    assert shelf_benchmark.main(args + ['--goal', 'aAvg=101']) == 3
    assert 'aAvg' in capsys.readouterr().out
    assert shelf_benchmark.main(args + ['--goal', 'aAvg=0', '--goal', 'mota=-10']) == 0
    assert shelf_benchmark.main(args + ['--goal', 'A7=1']) == 2          # no such figure
    assert 'A7' in capsys.readouterr().err


def test_tracking_benchmark_check_exits_3_when_the_goal_is_missed(tmp_path, monkeypatch):
    args = ['--frames', '3', '--people', '1', '--cameras', '3', '--hide-events', '0',
            '--scenes', '1', '--no-baseline', '--check']
    monkeypatch.setattr(tracking_benchmark, 'GOAL_MOTA', -10.0)
    assert tracking_benchmark.main(args) == 0
    monkeypatch.setattr(tracking_benchmark, 'GOAL_MOTA', 1.01)
    assert tracking_benchmark.main(args) == 3
