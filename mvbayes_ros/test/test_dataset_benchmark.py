# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""shelf_benchmark --dataset DIR: a recording in the detection layout, in-process and node mode."""
import json

from mvbayes_ros.data import synthetic
from mvbayes_ros.data.paths import data_root
from mvbayes_ros.tools import convert_dataset
from mvbayes_ros.tools import shelf_benchmark as bench
import pytest

NUM_FRAMES = 20
# Fewer samples than the defaults and one torch thread (the machine's cores are shared: two
# threads that wait for each other make every step many times slower).
FAST = ['--param', 'num_samples:=60', '--param', 'refine_samples:=10',
        '--param', 'num_threads:=1']


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    """Write 3 cameras of 400 x 300 px, 2 people, 20 frames with noise and occlusion."""
    root = tmp_path_factory.mktemp('recording')
    rig = synthetic.make_ring_rig(3, image_size=(400, 300))
    config = synthetic.SceneConfig(num_people=2, num_frames=NUM_FRAMES,
                                   noise=synthetic.NoiseConfig.realistic())
    synthetic.write_detection_layout(synthetic.SyntheticScene(rig, config, seed=1), root)
    return root


def _records(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def _check_scores(summary):
    run = summary['runs'][0]
    assert set(run['per_actor']) == {'id0', 'id1'}
    assert min(run['per_actor'].values()) > 85.0, run['per_actor']
    assert run['mot']['average']['mota'] > 0.8, run['mot']['average']
    assert run['mot']['person']['id_switches'] == 0


def test_recording_in_process(recording, tmp_path, capsys):
    out = tmp_path / 'tracks.jsonl'
    rc = bench.main(['--dataset', str(recording), '--in-process', '--output', str(out),
                     '--summary', str(tmp_path / 'summary.json')] + FAST)
    text = capsys.readouterr().out
    assert rc == 0, text
    records = _records(out)
    assert [r['frame'] for r in records] == list(range(NUM_FRAMES))
    assert all(len(r['tracks']) == 2 for r in records[5:])
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['dataset'] == 'detections' and summary['frames'] == [0, NUM_FRAMES - 1]
    _check_scores(summary)
    assert 'PCP of the first run' in text and 'CLEAR MOT of the first run' in text
    assert 'person level:' in text and 'id1' in text


def test_recording_without_ground_truth(recording, tmp_path, capsys):
    out = tmp_path / 'tracks.jsonl'
    rc = bench.main(['--dataset', str(recording), '--in-process', '--no-ground-truth',
                     '--last-frame', '3', '--output', str(out)] + FAST)
    text = capsys.readouterr().out
    assert rc == 0, text
    assert [r['frame'] for r in _records(out)] == [0, 1, 2, 3]
    assert 'no ground truth' in text and 'latency per frame' in text
    assert 'PCP' not in text and 'MOTA' not in text


def test_recording_through_the_node(recording, tmp_path, capsys):
    """Convert to a bag, replay -> tracker node -> record over DDS, score the tracks."""
    pytest.importorskip('mvbayes_msgs.msg', reason='needs the colcon-built mvbayes_msgs')
    out = tmp_path / 'tracks.jsonl'
    rc = bench.main(['--dataset', str(recording), '--output', str(out), '--timeout', '50',
                     '--summary', str(tmp_path / 'summary.json')] + FAST)
    captured = capsys.readouterr()
    assert rc == 0, captured.out + captured.err
    records = _records(out)
    assert [r['frame'] for r in records] == list(range(NUM_FRAMES))
    assert records[0]['stamp'] == 0.0
    assert (tmp_path / 'tracks.bag' / 'metadata.yaml').is_file()
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['mode'] == 'node' and summary['runs'][0]['latency_ms_median'] > 0
    _check_scores(summary)


def test_bad_recording_is_one_readable_error(recording, tmp_path, capsys):
    import shutil
    root = tmp_path / 'bad'
    shutil.copytree(recording, root)
    lines = (root / 'detections' / '1.txt').read_text().splitlines()
    (root / 'detections' / '1.txt').write_text('\n'.join(lines[:100]) + '\n')
    assert bench.main(['--dataset', str(root), '--in-process', '--output',
                       str(tmp_path / 'x.jsonl')]) == 2
    err = capsys.readouterr().err
    assert err.startswith('shelf_benchmark: error: ') and len(err.strip().splitlines()) == 1
    assert 'detections/1.txt:100 (end of file): file ends while reading frame' in err
    assert bench.main(['--dataset', str(tmp_path / 'nothing'), '--output',
                       str(tmp_path / 'x.jsonl')]) == 2
    assert 'does not exist' in capsys.readouterr().err
    assert bench.main(['--dataset', str(recording), '--ablations', '--output',
                       str(tmp_path / 'x.jsonl')]) == 2
    assert 'only with --dataset shelf' in capsys.readouterr().err


def test_convert_dataset_detections(recording, tmp_path, capsys):
    from mvbayes_ros.data import bags
    out = tmp_path / 'bag'
    assert convert_dataset.main(['--dataset', 'detections', '--root', str(recording),
                                 '--frames', '2:5', '--output', str(out)]) == 0
    assert 'wrote' in capsys.readouterr().out
    meta = bags.read_bag_metadata(out)
    assert meta['mvbayes.first_frame'] == '2' and meta['mvbayes.num_frames'] == '3'
    assert meta['mvbayes.cameras'] == 'cam0,cam1,cam2'
    assert convert_dataset.main(['--dataset', 'detections', '--output',
                                 str(tmp_path / 'x')]) == 2
    assert '--root DIR' in capsys.readouterr().err


def test_in_process_reads_the_dataset_parameter_files(tmp_path):
    from mvbayes_ros.tools.benchmark_datasets import yaml_tracker_params
    campus = yaml_tracker_params(data_root().parent / 'mvbayes_ros' / 'config' / 'campus.yaml')
    assert campus == {'epipolar_threshold_px': 8.0, 'reprojection_threshold_px': 8.0,
                      'subtraction_radius_px': 6.0, 'own_limb_margin': 0.06}
    path = tmp_path / 'mine.yaml'
    path.write_text('/**:\n  ros__parameters:\n    sync_slop: 0.02\n'
                    '    motion_model: gaussian\n    tracker.num_samples: 50\n')
    assert yaml_tracker_params(path) == {'motion_model': 'gaussian', 'num_samples': 50}
