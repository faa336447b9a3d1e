# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The benchmark picture: detections with tracked skeletons per camera, tracks over time."""
from pathlib import Path
from typing import Dict

import numpy as np

from ..core.skeleton import JOINT_INDEX, LIMBS, NUM_JOINTS


def make_figure(path: Path, dataset, tracks, frames=None):
    """Per camera the detections with the tracked skeletons on top, plus 3D tracks over time.

    `dataset`: a `benchmark_datasets.BenchmarkDataset` (its rendered part fields and PCP
    ground truth); `tracks`: `shelf_benchmark.read_tracks` of a run.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    rig = dataset.rig
    ground_truth = dataset.pcp_truth
    frames = frames or [f for f in dataset.figure_frames if f in tracks] or sorted(tracks)[:3]
    colours = plt.get_cmap('tab10')
    cams = len(rig)
    fig = plt.figure(figsize=(3.2 * cams, 2.5 * len(frames) + 4.2))
    grid = fig.add_gridspec(len(frames) + 1, cams, height_ratios=[1] * len(frames) + [1.7])
    for row, frame in enumerate(frames):
        per_camera = dataset.source.part_fields(dataset.frame_index(frame))
        ids, joints = tracks.get(frame, (np.zeros(0, int), np.zeros((0, NUM_JOINTS, 3))))
        uv, _ = rig.project(joints) if len(ids) else (None, None)
        for cam, camera in enumerate(rig.cameras):
            ax = fig.add_subplot(grid[row, cam])
            fields = per_camera[cam]
            if fields is not None:
                # sqrt: makes the weaker detections visible beside the strong ones
                ax.imshow(np.sqrt(fields.conf.max(axis=0)), cmap='gray', vmin=0, vmax=1,
                          extent=(-fields.stride / 2, fields.conf.shape[2] * fields.stride
                                  - fields.stride / 2, fields.conf.shape[1] * fields.stride
                                  - fields.stride / 2, -fields.stride / 2))
            for p, track_id in enumerate(ids):
                colour = colours(int(track_id) % 10)
                for a, b in LIMBS:
                    ax.plot(uv[cam, p, [a, b], 0], uv[cam, p, [a, b], 1], '-', color=colour,
                            lw=1.6)
                ax.plot(uv[cam, p, :, 0], uv[cam, p, :, 1], 'o', color=colour, ms=2)
            ax.set_xlim(0, camera.width)
            ax.set_ylim(camera.height, 0)
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f'camera {camera.name}', fontsize=9)
            if cam == 0:
                ax.set_ylabel(f'frame {frame}', fontsize=9)
    half = max(1, cams // 2)
    ax3 = fig.add_subplot(grid[-1, :half], projection='3d')
    by_track: Dict[int, list] = {}
    for frame in sorted(tracks):
        for track_id, pose in zip(*tracks[frame]):
            hips = 0.5 * (pose[JOINT_INDEX['left_hip']] + pose[JOINT_INDEX['right_hip']])
            by_track.setdefault(int(track_id), []).append((frame, hips))
    for track_id, points in by_track.items():
        t = np.array([f for f, _ in points])
        xyz = np.array([h for _, h in points])
        ax3.plot(xyz[:, 0], xyz[:, 1], t, '-', color=colours(track_id % 10), lw=1.5,
                 label=f'track {track_id}')
    for frame, gt in sorted(ground_truth.items()):
        for actor, joints in gt.joints.items():
            ax3.scatter(joints[14, 0], joints[14, 1], frame, s=1, color='k', alpha=0.3)
    ax3.set_xlabel('x (m)')
    ax3.set_ylabel('y (m)')
    ax3.set_zlabel('frame')
    ax3.set_title('hip centre of every track over time (black: ground truth)', fontsize=9)
    if by_track:
        ax3.legend(fontsize=7, loc='upper left')
    ax_pose = fig.add_subplot(grid[-1, half:], projection='3d')
    for frame in frames:
        for track_id, pose in zip(*tracks.get(frame, ([], []))):
            for a, b in LIMBS:
                ax_pose.plot(pose[[a, b], 0], pose[[a, b], 1], pose[[a, b], 2], '-',
                             color=colours(int(track_id) % 10), lw=1.5)
        actors = ground_truth[frame].joints.values() if frame in ground_truth else []
        for joints in actors:
            for a, b in ((0, 1), (1, 2), (3, 4), (4, 5), (6, 7), (7, 8), (9, 10), (10, 11),
                         (12, 13), (2, 3), (8, 9), (14, 12)):
                ax_pose.plot(joints[[a, b], 0], joints[[a, b], 1], joints[[a, b], 2], ':',
                             color='k', lw=0.8)
    ax_pose.set_xlabel('x (m)')
    ax_pose.set_ylabel('y (m)')
    ax_pose.set_zlabel('z (m)')
    ax_pose.set_title(f'3D skeletons at frames {", ".join(map(str, frames))} '
                      '(dotted: ground truth)', fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
