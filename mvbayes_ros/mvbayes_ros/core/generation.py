# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Non-learned pose generator g: Gaussian samples around a pose, template-filled gaps."""
import torch

from .skeleton import JOINT_INDEX, NUM_JOINTS

# A standing person in a body frame: right hip - left hip along +x, facing +y, z up,
# feet on the ground (metres). Used to fill joints the initialisation could not find.
_TEMPLATE = {
    'left_hip': (-0.10, 0.0, 0.95), 'left_knee': (-0.10, 0.02, 0.52),
    'left_ankle': (-0.10, 0.0, 0.10), 'right_hip': (0.10, 0.0, 0.95),
    'right_knee': (0.10, 0.02, 0.52), 'right_ankle': (0.10, 0.0, 0.10),
    'left_shoulder': (-0.19, 0.0, 1.45), 'left_elbow': (-0.22, 0.0, 1.18),
    'left_wrist': (-0.23, 0.05, 0.93), 'right_shoulder': (0.19, 0.0, 1.45),
    'right_elbow': (0.22, 0.0, 1.18), 'right_wrist': (0.23, 0.05, 0.93),
    'neck': (0.0, 0.0, 1.50), 'nose': (0.0, 0.10, 1.65),
}
TEMPLATE_POSE = torch.tensor([_TEMPLATE[name] for name in sorted(_TEMPLATE, key=JOINT_INDEX.get)])


def complete_with_template(pose: torch.Tensor, visible: torch.Tensor) -> torch.Tensor:
    """Fill invisible joints of pose (J, 3) from the template, aligned by yaw + translation.

    The yaw and horizontal offset are a least-squares (2D Kabsch) fit of the template to the
    visible joints; the height keeps the template's (people stand on the ground).
    """
    template = TEMPLATE_POSE.to(pose.device, pose.dtype)
    visible = visible.bool()
    if visible.all():
        return pose.clone()
    if visible.sum() == 0:
        raise ValueError('cannot complete a pose without any visible joint')
    src = template[visible, :2]
    dst = pose[visible, :2]
    src_c, dst_c = src - src.mean(0), dst - dst.mean(0)
    if visible.sum() >= 2:
        cross = (src_c[:, 0] * dst_c[:, 1] - src_c[:, 1] * dst_c[:, 0]).sum()
        dot = (src_c * dst_c).sum()
        angle = torch.atan2(cross, dot)
    else:
        angle = torch.zeros((), dtype=pose.dtype, device=pose.device)
    c, s = torch.cos(angle), torch.sin(angle)
    rot = torch.stack([torch.stack([c, -s]), torch.stack([s, c])])
    filled_xy = (template[:, :2] - src.mean(0)) @ rot.T + dst.mean(0)
    dz = (pose[visible, 2] - template[visible, 2]).mean()
    filled = torch.cat([filled_xy, (template[:, 2] + dz)[:, None]], dim=1)
    return torch.where(visible[:, None], pose, filled)


class GaussianPoseGenerator:
    """Samples = completed pose + N(0, std) per joint; missing joints get `missing_std`."""

    def __init__(self, std: float = 0.03, missing_std: float = 0.10,
                 generator: torch.Generator = None):
        self.std = std
        self.missing_std = missing_std
        self.generator = generator

    def sample(self, pose, visible, num_samples):
        if pose.shape != (NUM_JOINTS, 3):
            raise ValueError(f'pose must be ({NUM_JOINTS}, 3), got {tuple(pose.shape)}')
        full = complete_with_template(pose, visible)
        std = torch.where(visible.bool(), torch.tensor(self.std), torch.tensor(self.missing_std))
        noise = torch.randn((num_samples, NUM_JOINTS, 3), generator=self.generator,
                            dtype=pose.dtype, device=pose.device)
        return full[None] + noise * std.to(pose.device, pose.dtype)[None, :, None]
