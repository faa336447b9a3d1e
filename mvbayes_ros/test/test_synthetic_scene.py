# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the synthetic studio: cameras, motion clips, rendering, noise and occlusion."""
from mvbayes_ros.core.cameras import CameraRig
from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMB_LENGTH_RANGE, LIMBS, NUM_JOINTS
from mvbayes_ros.data import synthetic
from mvbayes_ros.data.paths import find_mocap_file
from mvbayes_ros.data.synthetic import NoiseConfig, SceneConfig, SyntheticScene
import numpy as np
import pytest


@pytest.fixture(scope='module')
def rig():
    return synthetic.make_ring_rig(4, image_size=(1032, 776))


def _bilinear(field, uv, stride):
    """Sample a (H, W) field at pixel uv, the convention of core.fields."""
    x, y = uv[0] / stride, uv[1] / stride
    c0, r0 = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - c0, y - r0
    block = field[r0:r0 + 2, c0:c0 + 2]
    return ((1 - fy) * (1 - fx) * block[0, 0] + (1 - fy) * fx * block[0, 1]
            + fy * (1 - fx) * block[1, 0] + fy * fx * block[1, 1])


def test_ring_rig_geometry(rig):
    assert len(rig) == 4
    radius = np.linalg.norm(rig.centers[:, :2], axis=1)
    np.testing.assert_allclose(radius, 4.5)
    np.testing.assert_allclose(rig.centers[:, 2], 2.5)
    uv, depth = rig.project(np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(uv, np.tile([515.5, 387.5], (4, 1)), atol=1e-9)
    assert np.all(depth > 0)
    # Image y points down: a point above the target projects higher in every image.
    uv_up, _ = rig.project(np.array([0.0, 0.0, 1.5]))
    assert np.all(uv_up[:, 1] < uv[:, 1])


def test_campus_like_rig_sees_the_volume():
    rig = synthetic.make_ring_rig(3, radius=6.0, image_size=(360, 288))
    corners = np.array([[x, y, z] for x in (-1.8, 1.8) for y in (-1.8, 1.8) for z in (0, 1.8)])
    uv, depth = rig.project(corners)
    assert rig.in_image(uv).all() and (depth > 0).all()


def test_motion_clips_are_compact_plausible_and_attributed():
    assert synthetic.MOTION_CLIPS_PATH.stat().st_size < 1_000_000
    with np.load(synthetic.MOTION_CLIPS_PATH) as data:
        assert 'Human3.6M' in str(data['notice']) and 'research' in str(data['notice'])
    clips = synthetic.load_motion_clips()
    assert len(clips) >= 8
    for clip in clips:
        assert clip.shape[1:] == (NUM_JOINTS, 3) and len(clip) >= 200
        for (a, b), (low, high) in zip(LIMBS, LIMB_LENGTH_RANGE):
            length = np.linalg.norm(clip[:, a] - clip[:, b], axis=-1)
            # 1 cm slack: a bowed head brings the nose within 7.4 cm of the shoulder centre.
            assert low - 0.01 <= length.min() and length.max() <= high
        j = JOINT_INDEX
        assert np.all(clip[:, j['left_hip'], 2] > clip[:, j['left_ankle'], 2])
    # Mostly upright (some actions crouch or bend down): nose above neck above hips.
    joints = np.concatenate(clips)
    assert np.mean(joints[:, j['nose'], 2] > joints[:, j['neck'], 2]) > 0.9
    assert np.mean(joints[:, j['neck'], 2] > joints[:, j['left_hip'], 2]) > 0.95


def test_clips_follow_the_models_mapping():
    source = find_mocap_file()
    if source is None:
        pytest.skip('no Human3.6M positions file (data.paths.mocap_file: MVBAYES_MOCAP_FILE or '
                    'data/mocap/)')
    from mvbayes_ros.models.mocap import h36m_to_model_joints
    with np.load(synthetic.MOTION_CLIPS_PATH) as data:
        names, lengths = list(data['names']), data['lengths']
    with np.load(source) as h36m:
        expected = h36m_to_model_joints(h36m[f'S11/{names[0]}'][50:50 + lengths[0]])
    np.testing.assert_allclose(synthetic.load_motion_clips()[0], expected, atol=1e-3)


def _body_steps(motion):
    """Per-frame steps (T-1, 14) of the joints relative to the hip midpoint, metres."""
    j = JOINT_INDEX
    root = 0.5 * (motion[:, j['left_hip']] + motion[:, j['right_hip']])
    return np.linalg.norm(np.diff(motion - root[:, None], axis=0), axis=-1)


def test_people_move_as_recorded_forward_never_in_reverse(rig):
    # A scene shorter than the clips plays a window of one clip forward: every frame-to-frame
    # body change is one of that clip's forward steps (reversed playback would walk backward).
    scene = SyntheticScene(rig, SceneConfig(num_people=3, num_frames=120), seed=4)
    clips = synthetic.load_motion_clips()
    for motion in scene.trajectories:
        steps = _body_steps(motion)
        matched = False
        for clip in clips:
            clip_steps = _body_steps(clip.astype(float))
            for start in range(len(clip) - len(motion) + 1):
                if np.allclose(steps[:5], clip_steps[start:start + 5], atol=2e-3):
                    matched = np.allclose(steps, clip_steps[start:start + len(steps)],
                                          atol=2e-3)
                    break
            if matched:
                break
        assert matched


def test_long_scenes_continue_the_clip_from_a_matching_pose():
    clip = synthetic.load_motion_clips()[0].astype(float)
    motion = clip[:len(clip) - 10]
    longer = synthetic.continue_motion(motion, clip, 200)
    assert len(motion) < len(longer) <= len(motion) + 200
    np.testing.assert_array_equal(longer[:len(motion)], motion)
    j = JOINT_INDEX
    root = 0.5 * (longer[:, j['left_hip']] + longer[:, j['right_hip']])
    typical = np.linalg.norm(np.diff(root, axis=0), axis=-1).max()
    join = len(motion)
    # Root and body go on smoothly across the join: no jump back to where the clip began.
    assert np.linalg.norm(root[join] - root[join - 1]) <= typical + 1e-6
    assert _body_steps(longer[join - 1:join + 11]).mean() < 0.03
    # A whole scene longer than every clip is filled.
    rig = synthetic.make_ring_rig(3)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=len(clip) + 300), seed=1)
    assert scene.trajectories.shape[1] == len(clip) + 300
    assert np.isfinite(scene.trajectories).all()


def test_same_seed_same_scene_other_seed_other_scene(rig):
    config = SceneConfig(num_people=3, num_frames=20, noise=NoiseConfig.realistic())
    first = SyntheticScene(rig, config, seed=5).frame(7)
    again = SyntheticScene(rig, config, seed=5).frame(7)
    other = SyntheticScene(rig, config, seed=6).frame(7)
    np.testing.assert_array_equal(first.fields.conf, again.fields.conf)
    np.testing.assert_array_equal(first.fields.paf, again.fields.paf)
    np.testing.assert_array_equal(first.joints, again.joints)
    assert not np.allclose(first.joints, other.joints)


def test_clean_fields_peak_at_projected_joints_and_pafs_follow_limbs(rig):
    config = SceneConfig(num_people=2, num_frames=10)
    scene = SyntheticScene(rig, config, seed=1)
    frame = scene.frame(3)
    assert frame.fields.conf.shape == (4, NUM_JOINTS, 97, 129)
    assert frame.visible.all(), 'clean scene inside the volume: every joint seen everywhere'
    np.testing.assert_allclose(frame.joints, scene.trajectories[:, 3])
    uv, _ = rig.project(frame.joints)
    for cam in range(4):
        for person in range(2):
            for joint in range(NUM_JOINTS):
                value = _bilinear(frame.fields.conf[cam, joint], uv[cam, person, joint], 8)
                assert value > 0.6
            for limb, (a, b) in enumerate(LIMBS):
                direction = uv[cam, person, b] - uv[cam, person, a]
                if np.linalg.norm(direction) < 16:  # foreshortened: no reliable band
                    continue
                mid = 0.5 * (uv[cam, person, a] + uv[cam, person, b])
                vec = np.array([_bilinear(frame.fields.paf[cam, limb, k], mid, 8)
                                for k in range(2)])
                cos = vec @ direction / (np.linalg.norm(vec) * np.linalg.norm(direction))
                assert cos > 0.9
    # Far from everybody, the fields are empty.
    assert frame.fields.conf[:, :, 0, 0].max() == 0


def test_entering_and_leaving(rig):
    config = SceneConfig(num_people=3, num_frames=40, presence=[(0, 40), (10, 25), (30, 40)])
    scene = SyntheticScene(rig, config, seed=2)
    assert list(scene.frame(5).person_ids) == [0]
    assert list(scene.frame(10).person_ids) == [0, 1]
    assert list(scene.frame(25).person_ids) == [0]
    assert list(scene.frame(35).person_ids) == [0, 2]
    truth = scene.ground_truth()
    assert len(truth) == 40 and truth[12][1].shape == (2, NUM_JOINTS, 3)
    random = SyntheticScene(rig, SceneConfig(num_people=6, num_frames=100, enter_exit=True,
                                             min_presence=20), seed=3)
    stays = random.presence[:, 1] - random.presence[:, 0]
    assert np.all(stays >= 20) and np.all(random.presence[:, 1] <= 100)


def test_empty_frames_have_only_false_peaks(rig):
    noise = NoiseConfig.realistic()
    nobody = SyntheticScene(rig, SceneConfig(num_people=0, num_frames=2, noise=noise)).frame(1)
    assert nobody.joints.shape == (0, NUM_JOINTS, 3) and nobody.visible.shape == (4, 0, 14)
    assert nobody.visible.dtype == bool and not nobody.fields.paf.any()
    clean = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=4, presence=[(2, 4)] * 2))
    frame = clean.frame(1)
    assert len(frame.person_ids) == 0 and not frame.fields.conf.any()


def test_people_keep_apart(rig):
    scene = SyntheticScene(rig, SceneConfig(num_people=4, num_frames=60), seed=4)
    j = JOINT_INDEX
    paths = scene.trajectories
    root = 0.5 * (paths[:, :, j['left_hip']] + paths[:, :, j['right_hip']])
    gaps = np.linalg.norm(root[:, None, :, :2] - root[None, :, :, :2], axis=-1)
    gaps[np.eye(4, dtype=bool)] = np.inf
    assert gaps.min() >= 0.7


def test_occlusion_by_depth_order(rig):
    # Two people on the line from camera 0 to the centre: the farther one is behind the nearer.
    pose = synthetic.load_motion_clips()[4][0].astype(float)
    pose[:, :2] -= 0.5 * (pose[JOINT_INDEX['left_hip'], :2] + pose[JOINT_INDEX['right_hip'], :2])
    towards_cam0 = rig.centers[0, :2] / np.linalg.norm(rig.centers[0, :2])
    near, far = pose.copy(), pose.copy()
    near[:, :2] += 1.0 * towards_cam0
    far[:, :2] -= 1.0 * towards_cam0
    scene = SyntheticScene.scripted(rig, np.stack([near, far])[:, None],
                                    SceneConfig(noise=NoiseConfig(occlusion=True)))
    frame = scene.frame(0)
    np.testing.assert_allclose(frame.joints, [near, far])
    assert frame.occluded[0, 1].mean() >= 0.4      # far person hidden in camera 0
    assert not frame.occluded[0, 0].any()          # the nearer person is never hidden by it
    assert frame.occluded[2, 0].mean() >= 0.4      # camera 2 faces camera 0: roles swap
    assert not frame.occluded[2, 1].any()
    assert not frame.occluded[[1, 3]].any()        # side views see both
    assert not frame.visible[0, 1][frame.occluded[0, 1]].any()
    # Hidden joints leave no peak in that camera's maps.
    uv, _ = rig.project(frame.joints)
    hidden = np.nonzero(frame.occluded[0, 1])[0]
    near_uv = uv[0, 0]
    for joint in hidden:
        if np.linalg.norm(near_uv[joint] - uv[0, 1, joint]) > 30:
            assert _bilinear(frame.fields.conf[0, joint], uv[0, 1, joint], 8) < 0.1


def test_noise_misses_false_peaks_jitter_and_dropped_cameras(rig):
    base = {'num_people': 3, 'num_frames': 30}
    missing = SyntheticScene(rig, SceneConfig(noise=NoiseConfig(miss_rate=1.0), **base))
    frame = missing.frame(0)
    assert not frame.visible.any() and frame.fields.conf.max() == 0

    false = SyntheticScene(rig, SceneConfig(noise=NoiseConfig(miss_rate=1.0, false_peaks=2.0),
                                            **base), seed=1)
    counts = [sum(len(c) for c in false.frame(t).candidates[cam])
              for t in range(30) for cam in range(4)]
    assert abs(np.mean(counts) / NUM_JOINTS - 2.0) < 0.3
    assert all((o == -1).all() for cam in false.frame(0).owners for o in cam)

    jitter = SyntheticScene(rig, SceneConfig(noise=NoiseConfig(jitter_px=3.0), **base), seed=2)
    frame = jitter.frame(4)
    uv, _ = rig.project(frame.joints)
    errors = []
    for cam in range(4):
        for joint in range(NUM_JOINTS):
            owner = frame.owners[cam][joint]
            errors.append(frame.candidates[cam][joint][:, :2] - uv[cam, owner, joint])
    errors = np.concatenate(errors)
    assert 2.0 < errors.std() < 4.0 and abs(errors.mean()) < 0.6

    dropped = SyntheticScene(rig, SceneConfig(noise=NoiseConfig(camera_drop_rate=0.5), **base))
    present = np.array([dropped.frame(t).fields.present for t in range(30)])
    assert 0.3 < present.mean() < 0.7 and present.any(axis=1).all()


def test_scripted_hiding(rig):
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=20), seed=3)
    scene.hide(person=1, cameras=[1, 2, 3], frames=range(5, 15))
    frame = scene.frame(10)
    assert not frame.visible[1:, 1].any() and frame.visible[0, 1].all()
    assert frame.visible[:, 0].all()
    assert scene.frame(15).visible.all()


def test_people_walking_out_of_view_are_not_detected():
    # A narrow field of view: the volume's corners fall outside some images.
    rig = synthetic.make_ring_rig(3, radius=4.0, focal=1500.0, image_size=(640, 480))
    scene = SyntheticScene(rig, SceneConfig(num_people=4, num_frames=50), seed=0)
    frames = [scene.frame(t) for t in range(0, 50, 5)]
    in_view = np.concatenate([f.in_view.ravel() for f in frames])
    visible = np.concatenate([f.visible.ravel() for f in frames])
    assert 0.0 < in_view.mean() < 1.0
    np.testing.assert_array_equal(visible, in_view)


def test_shared_floor_box_finds_where_an_off_centre_rig_looks():
    # Three Campus-like cameras around (5, 3), far from the origin.
    centre = np.array([5.0, 3.0])
    cameras = []
    for i, angle in enumerate([0.3, 2.2, 4.1]):
        position = centre + 6.0 * np.array([np.cos(angle), np.sin(angle)])
        cameras.append(synthetic.look_at_camera(str(i), [*position, 2.0], [*centre, 1.0],
                                                (360, 288), focal=300.0))
    rig = CameraRig(cameras)
    (x0, x1), (y0, y1) = synthetic.shared_floor_box(rig)
    assert x0 < 5.0 < x1 and y0 < 3.0 < y1 and x1 - x0 > 2.0
    scene = SyntheticScene(rig, SceneConfig(num_people=3, num_frames=30,
                                            volume=((x0, x1), (y0, y1)), stride=4))
    assert np.mean([scene.frame(t).in_view.mean() for t in range(0, 30, 5)]) > 0.95
