# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The studio benchmark scores a perfect tracker perfectly and broken ones as broken.

Scoring is checked on the ground truth of a real family scene (no rendering); the peer's path
with a stand-in peer binary that writes the ground truth in the peer's own SKEL19
serialisation, mapped from BODY_25 with the peer's table (independently of ours); the tool
end to end on a three-frame scene.
"""
import json
from pathlib import Path
import stat
import sys

from mvbayes_ros.core.cameras import load_calibration
from mvbayes_ros.core.skeleton import JOINT_INDEX, NUM_JOINTS
from mvbayes_ros.data import synthetic
from mvbayes_ros.data.body25 import BODY25_LIMBS
from mvbayes_ros.data.families import load_family
from mvbayes_ros.data.synthetic import SceneConfig, SyntheticScene
from mvbayes_ros.evaluation.family_score import combine_scenes, score_scene
from mvbayes_ros.tools import peer_4d_association, scene_runs, studio_benchmark
import numpy as np
import pytest

# The peer's BODY25 -> SKEL19 joint table (its skel.h), and our joints' BODY_25 indices.
PEER_BODY25_TO_SKEL19 = (4, 1, 5, 11, 15, 6, 12, 16, 0, 2, 7, 13, 3, 8, 14, -1, -1, 9, 10, 17,
                         -1, -1, 18, -1, -1)
STAND_IN_PEER = '''#!{python}
"""Stand-in for the peer: writes the layout's ground truth as SKEL19 skeletons."""
import json, sys
import numpy as np
layout, out = sys.argv[1], sys.argv[2]
assert sys.argv[3] in ('shelf', 'demo')
truth = json.load(open(layout + '/ground_truth.json'))
skel19_of_ours = {skel19}
with open(out, 'w') as f:
    f.write('19\\t%d\\n' % len(truth))
    for frame in truth:
        f.write('%d\\n' % len(frame['ids']))
        for pid, joints in zip(frame['ids'], frame['joints']):
            block = np.zeros((4, 19))
            for ours, column in enumerate(skel19_of_ours):
                block[:3, column] = joints[ours]
                block[3, column] = 1.0
            f.write('%d\\n' % (pid + 100))
            f.write('\\n'.join(' '.join('%.6f' % v for v in row) for row in block) + '\\n')
open(out + '.timing', 'w').write('\\n'.join(['3.5'] * len(truth)) + '\\n')
'''


@pytest.fixture(scope='module')
def truth():
    scene = load_family('studio').make_scene(5, num_frames=120)
    return scene.ground_truth()


def test_perfect_tracker_scores_perfectly(truth):
    score = score_scene(truth, truth, 12.0)
    assert score['mota'] == 1.0 and score['person_id_switches'] == 0
    assert score['mpjpe_m'] == 0.0 and score['joint_errors'] > 0
    conv = score['convergence']
    assert conv['entering_people'] > 0
    assert conv['converged'] == 1.0 and conv['median_frames'] == 0.0
    assert score['ms_per_frame'] == 12.0


def test_broken_trackers_score_as_broken(truth):
    # New track ids every 10 frames: switches at the person level.
    renamed = [(ids + 1000 * (t // 10), poses) for t, (ids, poses) in enumerate(truth)]
    score = score_scene(truth, renamed)
    assert score['person_id_switches'] > 10 and score['mota'] < 1.0
    assert score['switches_per_300_frames'] == pytest.approx(
        300 * score['person_id_switches'] / len(truth))
    # Everyone 15 cm off: never within 10 cm, so every joint is a miss and a false positive.
    shifted = [(ids, poses + [0.15, 0.0, 0.0]) for ids, poses in truth]
    score = score_scene(truth, shifted)
    assert score['mota'] < -0.9
    assert score['mpjpe_m'] == pytest.approx(0.15)
    assert score['convergence']['converged'] == 0.0
    # Nothing tracked.
    empty = [(np.zeros(0, int), np.zeros((0, NUM_JOINTS, 3))) for _ in truth]
    score = score_scene(truth, empty)
    assert score['mota'] == 0.0 and np.isnan(score['mpjpe_m'])


def test_combining_scenes_is_scoring_them_as_one_sequence(truth):
    first, second = truth[:60], [(ids + 50, poses) for ids, poses in truth[60:]]
    rng = np.random.default_rng(1)

    def noisy(frames):
        out = []
        for t, (ids, poses) in enumerate(frames):
            keep = rng.random(len(ids)) > 0.1
            out.append((ids[keep] + 1000 * (t // 25), poses[keep] + rng.normal(
                0.0, 0.05, poses[keep].shape)))
        return out

    pred_first, pred_second = noisy(first), noisy(second)
    combined = combine_scenes([score_scene(first, pred_first, 1.0),
                               score_scene(second, pred_second, 3.0)])
    whole = score_scene(first + second, pred_first + pred_second)
    assert combined['frames'] == len(truth)
    assert combined['mota'] == pytest.approx(whole['mota'])
    assert combined['person_id_switches'] == whole['person_id_switches']
    assert combined['mpjpe_m'] == pytest.approx(whole['mpjpe_m'])
    assert combined['ms_per_frame'] == 2.0


def _stand_in_peer(path: Path) -> Path:
    ours_b25 = {ours: b25 for b25, ours in synthetic.BODY25_FROM_JOINTS14.items()}
    skel19 = [PEER_BODY25_TO_SKEL19[ours_b25[j]] for j in range(NUM_JOINTS)]
    path.write_text(STAND_IN_PEER.format(python=sys.executable, skel19=skel19))
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


def _tiny_scene(frames=3):
    rig = synthetic.make_ring_rig(3, image_size=(640, 480))
    config = SceneConfig(num_people=2, num_frames=frames, detection_model='shelf_measured',
                         ears_and_toes=True)
    return SyntheticScene(rig, config, seed=4)


def test_peer_output_is_mapped_onto_our_joints(tmp_path):
    scene = _tiny_scene()
    frames, ms = peer_4d_association.run_peer(_stand_in_peer(tmp_path / 'peer'), scene,
                                              work_dir=tmp_path)
    truth = scene.ground_truth()
    assert ms == 3.5 and len(frames) == len(truth)
    for (ids, poses), (peer_ids, peer_poses) in zip(truth, frames):
        np.testing.assert_array_equal(peer_ids, ids + 100)
        np.testing.assert_allclose(peer_poses, poses, atol=1e-5)
    assert score_scene(truth, frames)['mota'] == 1.0


def test_peer_reader_drops_untriangulated_joints_and_refuses_other_layouts(tmp_path):
    block = np.arange(4 * 19, dtype=float).reshape(4, 19)
    block[3] = 1.0
    block[3, peer_4d_association.SKEL19_OF_JOINT['left_wrist']] = 0.0
    text = '19\t1\n1\n7\n' + '\n'.join(' '.join(str(v) for v in row) for row in block) + '\n'
    (tmp_path / 'skels.txt').write_text(text)
    [(ids, poses)] = peer_4d_association.read_peer_skeletons(tmp_path / 'skels.txt')
    assert list(ids) == [7]
    assert np.isnan(poses[0, JOINT_INDEX['left_wrist']]).all()
    assert np.isfinite(np.delete(poses[0], JOINT_INDEX['left_wrist'], axis=0)).all()
    (tmp_path / 'bad.txt').write_text(text.replace('19\t1', '15\t1', 1))
    with pytest.raises(peer_4d_association.PeerError, match='SKEL19'):
        peer_4d_association.read_peer_skeletons(tmp_path / 'bad.txt')
    (tmp_path / 'short.txt').write_text(text[:-40])
    with pytest.raises(peer_4d_association.PeerError, match='ends early'):
        peer_4d_association.read_peer_skeletons(tmp_path / 'short.txt')
    with pytest.raises(ValueError, match='not an executable'):
        peer_4d_association.check_peer_binary(tmp_path / 'skels.txt')


def test_ears_and_big_toes_are_detected_only_when_asked():
    scene = _tiny_scene(frames=1)
    ears = synthetic.BODY25_EARS_AND_TOES
    with_extra = scene.frame(0).body25
    scene.config.ears_and_toes = False
    without = scene.frame(0).body25
    for cam, (a, b) in enumerate(zip(with_extra, without)):
        assert all(len(b.joints[j]) == 0 for j in ears)
        assert all(len(a.joints[j]) > 0 for j in ears)
        limbs = [k for k, limb in enumerate(BODY25_LIMBS) if limb in ((2, 17), (14, 19))]
        assert all(a.pafs[k].max() > 0 for k in limbs)    # joined to shoulders and ankles
    # Ears beside the head, big toes ahead of the ankles, on the floor side.
    poses = scene.ground_truth()[0][1]
    extra = synthetic.ears_and_big_toes(poses)
    nose, ankles = poses[:, JOINT_INDEX['nose']], poses[:, [JOINT_INDEX['left_ankle'],
                                                            JOINT_INDEX['right_ankle']]]
    assert np.all(np.linalg.norm(extra[:, :2] - nose[:, None], axis=-1) < 0.2)
    assert np.all(np.linalg.norm(extra[:, 2:] - ankles, axis=-1) < 0.2)
    assert np.all(extra[:, 2:, 2] < ankles[..., 2])


def test_tracker_gets_the_scenes_tracker_rig(monkeypatch):
    scene = _tiny_scene(frames=1)
    scene.tracker_rig = synthetic.make_ring_rig(3, image_size=(640, 480), radius=5.0)
    given = []

    class Idle:
        def step(self, fields):
            return []

    monkeypatch.setattr(scene_runs, 'make_tracker', lambda rig, params: given.append(rig)
                        or Idle())
    scene_runs.run_tracker(scene, {})
    assert given == [scene.tracker_rig]


def test_tool_end_to_end_with_and_without_the_peer(tmp_path, capsys):
    peer = _stand_in_peer(tmp_path / 'peer')
    out = tmp_path / 'record.json'
    argv = ['--families', 'studio', '--seeds', '5', '--frames', '3', '--param',
            'num_threads:=1', '--json', str(out)]
    assert studio_benchmark.main(argv + ['--peer', str(peer)]) == 0
    record = json.loads(out.read_text())
    studio = record['families']['studio']
    assert studio['seeds'] == [5] and studio['frames'] == 3
    assert set(studio['summary']) == {'mvbayes_ros', 'peer'}
    assert studio['summary']['peer']['ms_per_frame'] == 3.5
    scene = studio['scenes']['5']
    truth_frames = scene['difficulty']['person_frames']
    assert scene['trackers']['peer']['person']['objects'] == truth_frames
    assert scene['trackers']['peer']['person']['matches'] == truth_frames
    assert '| studio | peer |' in capsys.readouterr().out
    assert studio_benchmark.main(argv) == 0
    assert 'peer: not run' in capsys.readouterr().out
    assert set(json.loads(out.read_text())['families']['studio']['summary']) == {'mvbayes_ros'}
    with pytest.raises(SystemExit):
        studio_benchmark.main(argv + ['--seeds', 'five'])
    with pytest.raises(SystemExit):
        studio_benchmark.main(argv + ['--peer', str(tmp_path / 'absent')])


def test_peer_gets_the_calibration_the_tracker_gets(tmp_path, monkeypatch):
    scene = _tiny_scene(frames=1)
    scene.tracker_rig = synthetic.make_ring_rig(3, image_size=(640, 480), radius=5.0)
    written = []

    def write(scene, out_dir, **options):
        synthetic.write_detection_layout(scene, out_dir, **options)
        written.append(load_calibration(Path(out_dir) / 'calibration.json'))
    monkeypatch.setattr(peer_4d_association, 'write_detection_layout', write)
    peer_4d_association.run_peer(_stand_in_peer(tmp_path / 'peer'), scene, work_dir=tmp_path)
    points = np.random.default_rng(0).uniform(-1, 1, (10, 3)) + [0, 0, 1]
    np.testing.assert_allclose(written[0].project(points)[0],
                               scene.tracker_rig.project(points)[0], atol=1e-6)


def test_scenes_get_ears_and_toes_unless_told_or_without_a_detection_model():
    studio = load_family('studio')
    scene = studio_benchmark.build_scene(studio, 5, 4, 'shelf_measured', True)
    assert scene.config.ears_and_toes and len(scene) == 4
    assert not studio_benchmark.build_scene(studio, 5, 4, 'shelf_measured', False) \
        .config.ears_and_toes
    assert not studio_benchmark.build_scene(studio, 5, 4, 'synthetic', True).config.ears_and_toes
    assert len(studio_benchmark.build_scene(studio, 5, None, 'shelf_measured', True)) == \
        studio.DEFAULT_FRAMES
