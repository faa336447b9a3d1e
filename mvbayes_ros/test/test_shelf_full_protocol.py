# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""shelf_benchmark with the user's Shelf ground truth: frames 300..600, actors A1..A3.

The ground truth here is synthetic (written in the public actorsGT.mat layout and in the Shelf
text layout): the repository holds ground truth for frames 300..450 only.
"""
import json

from mvbayes_ros.data.paths import data_root
from mvbayes_ros.data.shelf import read_ground_truth
from mvbayes_ros.tools import benchmark_datasets as datasets
from mvbayes_ros.tools import shelf_benchmark as bench
import numpy as np
import pytest
import scipy.io

FAST = ['--param', 'num_samples:=60', '--param', 'refine_samples:=10',
        '--param', 'num_threads:=1']
NUM_CELLS = 306          # frames 0..305, as the public file numbers its cells from frame 0
SCORED = range(300, 304)


def _poses():
    """{frame: {actor: (14, 3)}}: A1, A3 from the bundled truth, A2 = A1 moved by 1 m.

    Frames 299 and 304 hold poses 5 m away, so a reader that shifts the frames by one
    scores them instead.
    """
    bundled = read_ground_truth(data_root() / 'shelf' / 'gt_frames_300_450.txt')
    poses = {}
    for frame in SCORED:
        gt = bundled[frame].joints
        poses[frame] = {0: gt[0][:14], 2: gt[2][:14], 3: gt[0][:14] + [0.0, 2.0, 0.0]}
        if frame >= 302:
            poses[frame][1] = gt[0][:14] + [1.0, 0.0, 0.0]
    for frame in (299, 304):
        poses[frame] = {a: pose + 5.0 for a, pose in poses[300].items()}
    return poses


@pytest.fixture(scope='module')
def truth_files(tmp_path_factory):
    """Write the same synthetic truth as actorsGT.mat and as gt_frames_300_305.txt."""
    root = tmp_path_factory.mktemp('shelf_truth')
    poses = _poses()
    cells = np.empty((1, 4), object)
    for actor in range(4):
        frames = np.empty((NUM_CELLS, 1), object)
        for frame in range(NUM_CELLS):
            pose = poses.get(frame, {}).get(actor)
            frames[frame, 0] = np.zeros((0, 0)) if pose is None else pose
        cells[0, actor] = frames
    mat = root / 'actorsGT.mat'
    scipy.io.savemat(mat, {'actor3D': cells, 'actor2D': cells})
    lines = ['15 6']
    for frame in range(300, 306):
        people = poses.get(frame, {})
        lines.append(str(len(people)))
        for actor, pose in people.items():
            full = np.vstack([pose, 0.5 * (pose[2] + pose[3])])
            lines.append(str(actor))
            lines.extend(' '.join(f'{v:.6f}' for v in row) for row in full.T)
            lines.append(' '.join(['1'] * 15))
    text = root / 'gt_frames_300_305.txt'
    text.write_text('\n'.join(lines) + '\n')
    return mat, text


def test_both_layouts_give_the_same_frames(truth_files):
    mat, text = truth_files
    from_mat = datasets.shelf_ground_truth(mat)
    from_text = datasets.shelf_ground_truth(text)
    assert sorted(from_text) == list(range(300, 306))
    for frame in range(300, 306):
        assert sorted(from_mat[frame].joints) == sorted(from_text[frame].joints)
        for actor, joints in from_text[frame].joints.items():
            np.testing.assert_allclose(from_mat[frame].joints[actor], joints, atol=1e-5)
    renamed = text.with_name('shelf_truth.txt')      # no frame range in the name: from 300
    renamed.write_text(text.read_text())
    assert sorted(datasets.shelf_ground_truth(renamed)) == list(range(300, 306))


def test_frames_and_actors_covered(truth_files):
    mat, _ = truth_files
    dataset = datasets.shelf_dataset(303, mat)
    assert dataset.frames == list(SCORED) and sorted(dataset.pcp_truth) == list(SCORED)
    assert dataset.pcp_actors == (0, 1, 2)
    assert 'frames 300..303 (4 with ground truth), A1 4 frames, A2 2 frames, A3 4 frames' \
        in dataset.title
    assert datasets.shelf_dataset(None, mat).frames[-1] == 600    # the full protocol
    bundled = datasets.shelf_dataset()
    assert bundled.frames[-1] == 450 and 'A1 151 frames, A3 79 frames' in bundled.title
    with pytest.raises(ValueError, match='--ground-truth'):
        datasets.shelf_dataset(451)
    with pytest.raises(ValueError, match='301..600'):
        datasets.shelf_dataset(601, mat)
    unscored = datasets.shelf_dataset(use_ground_truth=False)   # e.g. for the report
    assert unscored.frames == list(range(300, 601)) and not unscored.has_ground_truth


def test_benchmark_scores_every_actor(truth_files, tmp_path, capsys):
    mat, _ = truth_files
    summary = tmp_path / 'summary.json'
    rc = bench.main(['--in-process', '--ground-truth', str(mat), '--last-frame', '303',
                     '--output', str(tmp_path / 'tracks.jsonl'), '--summary', str(summary)]
                    + FAST)
    text = capsys.readouterr().out
    assert rc == 0, text
    assert 'scored: frames 300..303 (4 with ground truth), A1 4 frames, A2 2 frames' in text
    run = json.loads(summary.read_text())['runs'][0]
    assert sorted(run['per_actor']) == ['A1', 'A2', 'A3']
    assert run['frames_per_actor'] == {'A1': 4, 'A2': 2, 'A3': 4}
    # A1 and A3 are the real people of those frames; nobody stands where A2 was put.
    assert run['per_actor']['A1'] >= 90.0 and run['per_actor']['A3'] >= 80.0, run
    assert run['per_actor']['A2'] == 0.0


def test_unscored_shelf_run_with_consistency_report(tmp_path, capsys):
    report = tmp_path / 'report'
    rc = bench.main(['--in-process', '--no-ground-truth', '--last-frame', '302',
                     '--output', str(tmp_path / 'tracks.jsonl'), '--consistency', str(report)]
                    + FAST)
    text = capsys.readouterr().out
    assert rc == 0, text
    assert 'Shelf, frames 300..302, not scored' in text and 'PCP of the first run' not in text
    assert 'consistency report (3 frames' in text and (report / 'joints.csv').is_file()
    assert not (report / 'pcp_comparison.json').exists()
