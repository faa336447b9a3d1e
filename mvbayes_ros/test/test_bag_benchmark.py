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
        bench.parse_param('eps=0.2')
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
