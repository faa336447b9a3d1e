# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Synthetic people before the real Campus cameras, through the node and scored with PCP.

Synthetic (held-out motion capture, rendered detections): it checks the Campus path (three
360 x 288 views, VoxelPose calibration, config/campus.yaml), not a Campus result.
"""
import json

from mvbayes_ros.data import bags, synthetic
from mvbayes_ros.tools import convert_dataset
from mvbayes_ros.tools import shelf_benchmark as bench
import numpy as np
import pytest

# Measured on this scene (scene seed 0, 30 frames, tracker seeds 0-2, with the motion clips
# played forward): PCP 63.4 / 96.8 / 93.2, aAvg 84.5 (id0 is missed in 9 of its frames).
# Only pose initialisation gives aAvg 56.1 and no joint refinement 74.6, so these bounds
# fail when tracking breaks and leave room for changes of the filter.
MIN_AAVG = 80.0
MIN_ACTOR = 55.0


def test_campus_scene_stays_in_view_of_all_three_cameras():
    scene = synthetic.make_campus_scene(num_people=3, num_frames=20, seed=0)
    assert [c.name for c in scene.rig.cameras] == ['0', '1', '2']
    assert {(c.width, c.height) for c in scene.rig.cameras} == {(360, 288)}
    in_view = np.mean([scene.frame(t).in_view.mean() for t in range(0, 20, 5)])
    assert in_view > 0.95
    assert scene.config.noise.occlusion and scene.config.noise.jitter_px > 0


def test_convert_campus_synthetic(tmp_path, capsys):
    out = tmp_path / 'bag'
    assert convert_dataset.main(['--dataset', 'campus_synthetic', '--num-frames', '3',
                                 '--output', str(out)]) == 0
    capsys.readouterr()
    meta = bags.read_bag_metadata(out)
    assert meta['mvbayes.dataset'] == 'campus_synthetic' and meta['mvbayes.num_frames'] == '3'
    assert meta['mvbayes.cameras'] == 'cam0,cam1,cam2'


def test_campus_synthetic_through_the_node(tmp_path, capsys):
    """Scene -> detection layout -> bag -> replay -> tracker node (campus.yaml) -> PCP."""
    pytest.importorskip('mvbayes_msgs.msg', reason='needs the colcon-built mvbayes_msgs')
    out = tmp_path / 'tracks.jsonl'
    rc = bench.main(['--dataset', 'campus_synthetic', '--num-frames', '30', '--scene-seed', '0',
                     '--scene-dir', str(tmp_path / 'scene'), '--output', str(out),
                     '--summary', str(tmp_path / 'summary.json'), '--timeout', '240',
                     '--param', 'num_threads:=1'])
    captured = capsys.readouterr()
    assert rc == 0, captured.out + captured.err
    assert 'SYNTHETIC' in captured.out
    assert (tmp_path / 'scene' / 'detections' / '2.txt').is_file()
    dataset_params = (tmp_path / 'tracks.dataset.yaml').read_text()
    assert "- '2'" in dataset_params and 'calibration.json' in dataset_params
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r['frame'] for r in records] == list(range(30))
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['dataset'] == 'campus_synthetic' and summary['mode'] == 'node'
    pcp = summary['runs'][0]['per_actor']
    assert set(pcp) == {'id0', 'id1', 'id2'}
    assert summary['runs'][0]['aAvg'] >= MIN_AAVG, pcp
    assert min(pcp.values()) >= MIN_ACTOR, pcp
