# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the Shelf benchmark tool: parameters, track files, in-process and node runs."""
import json

from mvbayes_ros.core.skeleton import JOINT_NAMES
from mvbayes_ros.tools import shelf_benchmark as bench
import numpy as np
import pytest

# Small filter settings so a run over a few frames stays within seconds on a shared CPU.
FAST = ['--param', 'num_samples:=60', '--param', 'refine_samples:=10']
NON_LEARNED = ['--param', 'motion_model:=gaussian', '--param', 'pose_generator:=gaussian']


def test_parse_param_uses_yaml_values():
    assert bench.parse_param('eps:=0.2') == ('eps', 0.2)
    assert bench.parse_param('refinement:=false') == ('refinement', False)
    assert bench.parse_param('motion_model:=zero_velocity') == ('motion_model', 'zero_velocity')
    assert bench.parse_param('world_bounds:=[0, 1]') == ('world_bounds', [0, 1])
    with pytest.raises(ValueError, match='name:=value'):
        bench.parse_param('eps')
    with pytest.raises(ValueError, match='no name'):
        bench.parse_param(':=3')


def test_node_arguments_prefix_tracker_fields():
    args = bench.node_parameter_args({'eps': 0.2, 'refinement': False, 'torch_threads': 2,
                                      'world_bounds': [0, 1]})
    assert args == ['-p', 'tracker.eps:=0.2', '-p', 'tracker.refinement:=false',
                    '-p', 'torch_threads:=2', '-p', 'tracker.world_bounds:=[0, 1]']


def test_read_tracks_and_errors(tmp_path):
    path = tmp_path / 'tracks.jsonl'
    record = {'frame': 300, 'stamp': 12.0, 'tracks': [
        {'id': 3, 'joints': {'neck': [1, 2, 3], 'nose': [1, 2, 3.2]},
         'std': {'neck': 0.01, 'nose': 0.02}}]}
    lines = [json.dumps(record), json.dumps({'frame': None, 'stamp': 1.0, 'tracks': []}), '']
    path.write_text('\n'.join(lines))
    tracks = bench.read_tracks(path)
    assert list(tracks) == [300]
    ids, joints = tracks[300]
    assert ids.tolist() == [3] and joints.shape == (1, 14, 3)
    assert joints[0, JOINT_NAMES.index('neck')].tolist() == [1, 2, 3]
    assert np.isnan(joints[0, 0]).all()
    path.write_text(json.dumps(record) + '\n{"frame": 301, "tracks": [{"id": 1}]}\n')
    with pytest.raises(ValueError, match=r'tracks\.jsonl:2'):
        bench.read_tracks(path)


def test_quantisation_matches_the_bag_encoding():
    from mvbayes_ros.core.fields import PartFields
    rng = np.random.default_rng(1)
    fields = PartFields(rng.uniform(0, 1, (14, 4, 5)).astype(np.float32),
                        rng.uniform(-1, 1, (14, 2, 4, 5)).astype(np.float32), 8.0)
    q = bench.quantise_uint8(fields)
    assert np.abs(q.conf - fields.conf).max() <= 0.5 / 255 + 1e-6
    assert np.abs(q.paf - fields.paf).max() <= 0.5 / 127 + 1e-6


def test_in_process_run_writes_tracks_summary_and_figure(tmp_path, capsys):
    out = tmp_path / 'tracks.jsonl'
    rc = bench.main(['--in-process', '--last-frame', '303', '--output', str(out),
                     '--summary', str(tmp_path / 'summary.json'),
                     '--figure', str(tmp_path / 'figure.png')] + FAST + NON_LEARNED)
    text = capsys.readouterr().out
    assert rc == 0, text
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r['frame'] for r in records] == [300, 301, 302, 303]
    assert records[-1]['tracks'], 'people are tracked on Shelf'
    assert set(records[-1]['tracks'][0]['joints']) <= set(JOINT_NAMES)
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['frames'] == [300, 303]
    assert set(summary['mean']) == {'A1', 'A3', 'aAvg', 'gAvg'}
    assert 50.0 < summary['mean']['A1']['mean'] <= 100.0
    assert (tmp_path / 'figure.png').stat().st_size > 10_000
    assert 'aAvg' in text and 'A3' in text


def test_bad_arguments(tmp_path, capsys):
    assert bench.main(['--in-process', '--output', str(tmp_path / 'x.jsonl'),
                       '--last-frame', '500']) == 2
    assert '301..450' in capsys.readouterr().err  # frames after 450 are never scored
    assert bench.main(['--in-process', '--output', str(tmp_path / 'x.jsonl'),
                       '--param', 'nonsense']) == 2
    assert bench.main(['--in-process', '--output', str(tmp_path / 'x.jsonl'),
                       '--last-frame', '301', '--param', 'no_such_parameter:=1']) == 1
    assert 'unknown tracker parameters' in capsys.readouterr().err


def test_temporal_smoothing_per_track_without_bridging_gaps():
    pose = np.zeros((14, 3))
    tracks = {}
    for frame in range(300, 311):
        if frame == 306:
            continue  # a gap: frames 307.. are a new run of the same track
        bump = 1.0 if frame == 303 else 0.0
        tracks[frame] = (np.array([5, 8]), np.stack([pose + bump, pose + 10.0]))
    tracks[304][1][0, 2] = np.nan  # a missing joint stays missing
    smoothed = bench.smooth_tracks(tracks, sigma=1.0)
    assert bench.smooth_tracks(tracks, 0.0) is tracks
    assert 0.2 < smoothed[303][1][0, 0, 0] < 0.6       # the spike is spread out
    assert smoothed[302][1][0, 0, 0] > 0.1
    assert smoothed[307][1][0, 0, 0] == pytest.approx(0.0, abs=1e-12)  # not across the gap
    assert np.isnan(smoothed[304][1][0, 2]).all()
    np.testing.assert_allclose(smoothed[305][1][1], 10.0)  # the other track is unchanged
    assert tracks[303][1][0, 0, 0] == 1.0  # input untouched


def test_ablation_table_lists_every_configuration():
    from mvbayes_ros.evaluation.pcp import PCPResult

    def run(a1, a3):
        pcp = PCPResult({0: a1, 2: a3}, {}, {0: 10, 2: 5}, {0: 0, 2: 0}, (a1 + a3) / 2,
                        (2 * a1 + a3) / 3)
        return bench.RunResult(0, None, pcp, np.zeros(0), 10, 1.0)
    rows = [(name, [run(99.0, 96.0), run(98.0, 97.0)], paper)
            for name, _, paper in bench.ABLATIONS[:2]]
    rows.append(('pose prediction w/o dropout', 'not available (no parameter x)', (1.0, 2.0)))
    table = bench.ablation_table(rows)
    assert ' 98.50+- 0.50' in table and '99.49 / 97.83' in table
    assert 'not available' in table and len(table.splitlines()) == 4


def test_node_run_over_dds(tmp_path, capsys):
    """Replay -> tracker node -> record as separate processes on the first Shelf frames."""
    pytest.importorskip('mvbayes_msgs.msg', reason='needs the colcon-built mvbayes_msgs')
    from mvbayes_ros.core.build import build_tracker
    from mvbayes_ros.core.cameras import load_calibration
    from mvbayes_ros.data.paths import shelf_root
    try:
        build_tracker(load_calibration(shelf_root() / 'calibration.json'), {})
    except FileNotFoundError as err:
        pytest.skip(f'the node needs the shipped model weights: {err}')
    out = tmp_path / 'tracks.jsonl'
    rc = bench.main(['--output', str(out), '--last-frame', '303', '--bag',
                     str(tmp_path / 'bag'), '--timeout', '240', '--summary',
                     str(tmp_path / 'summary.json')] + FAST)
    text = capsys.readouterr()
    assert rc == 0, text.out + text.err
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r['frame'] for r in records] == [300, 301, 302, 303]
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['mode'] == 'node' and summary['runs'][0]['latency_ms_median'] > 0
