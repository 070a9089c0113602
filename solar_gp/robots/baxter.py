"""Baxter's left arm (Rethink Robotics), the 7-DOF robot of the paper's Sec. IV-C and Fig. 5.

Standard DH table and base transform of docs/experiments.md (link values from Rethink's published URDF),
expressed in the torso frame. Joints are named as Baxter names them: ``s0 s1 e0 e1 w0 w1 w2``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from solar_gp.robots.kinematics import DHRow, LockedJointArm, SerialArm

__all__ = ["BAXTER_JOINT_LIMITS", "BAXTER_JOINT_NAMES", "BAXTER_NEUTRAL", "baxter_left_arm"]


def _read_only(array: ArrayLike) -> NDArray[np.float64]:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


BAXTER_JOINT_NAMES = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
"""Joint names in chain order (shoulder, elbow, wrist)."""

BAXTER_NEUTRAL = _read_only([0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0])
"""Baxter's neutral pose [rad], in :data:`BAXTER_JOINT_NAMES` order; the authors' trainer starts here."""

BAXTER_JOINT_LIMITS = _read_only(
    [
        [-1.70168, 1.70168],
        [-2.147, 1.047],
        [-3.05418, 3.05418],
        [-0.05, 2.618],
        [-3.059, 3.059],
        [-1.5708, 2.094],
        [-3.059, 3.059],
    ]
)
"""Joint limits ``[low, high]`` [rad], ``7 x 2``, in :data:`BAXTER_JOINT_NAMES` order."""

_HAND_OFFSET = 0.229525
_GRIPPER_OFFSET = 0.279525
_BASE_TRANSLATION = (0.064027, 0.259027, 0.129626)
_BASE_YAW = np.pi / 4


def _dh_rows(last_offset: float) -> list[DHRow]:
    half_pi = np.pi / 2
    return [
        DHRow(a=0.069, d=0.27035, alpha=-half_pi),
        DHRow(a=0.0, d=0.0, alpha=half_pi, theta_offset=half_pi),
        DHRow(a=0.069, d=0.36435, alpha=-half_pi),
        DHRow(a=0.0, d=0.0, alpha=half_pi),
        DHRow(a=0.010, d=0.37429, alpha=-half_pi),
        DHRow(a=0.0, d=0.0, alpha=half_pi),
        DHRow(a=0.0, d=last_offset, alpha=0.0),
    ]


def _base_transform() -> NDArray[np.float64]:
    """Torso to ``s0`` frame: translate, then rotate by pi/4 about z."""
    cos_yaw, sin_yaw = np.cos(_BASE_YAW), np.sin(_BASE_YAW)
    base = np.eye(4)
    base[:2, :2] = [[cos_yaw, -sin_yaw], [sin_yaw, cos_yaw]]
    base[:3, 3] = _BASE_TRANSLATION
    return base


def _locked_pose(active_joints: Sequence[str], fixed: Mapping[str, float] | ArrayLike | None) -> NDArray:
    if fixed is None:
        return BAXTER_NEUTRAL.copy()
    if not isinstance(fixed, Mapping):
        return np.asarray(fixed, dtype=float)
    misnamed = [joint for joint in fixed if joint not in BAXTER_JOINT_NAMES or joint in active_joints]
    if misnamed:
        raise ValueError(f"fixed may only name locked joints (not {tuple(active_joints)}), got {misnamed}")
    pose = BAXTER_NEUTRAL.copy()
    for joint, angle in fixed.items():
        pose[BAXTER_JOINT_NAMES.index(joint)] = angle
    return pose


def baxter_left_arm(
    active_joints: Sequence[str] = ("s0", "s1", "e1", "w1"),
    *,
    fixed: Mapping[str, float] | ArrayLike | None = None,
    gripper: bool = False,
) -> LockedJointArm:
    """Baxter's left arm with only ``active_joints`` free, positions in the torso frame [m].

    The default learns ``[s0, s1, e1, w1]`` and holds the others at the neutral pose, as the authors do
    (docs/experiments.md, "Fig. 5"). The result has the :class:`~solar_gp.robots.kinematics.Arm`
    interface over the active joints; its ``active_pose`` is the neutral pose at those joints.

    :param active_joints: names from :data:`BAXTER_JOINT_NAMES`; the columns of ``q`` follow this order.
    :param fixed: values of the locked joints [rad]: a mapping from joint name to angle (unnamed joints
        stay neutral), or a full 7-joint pose; defaults to :data:`BAXTER_NEUTRAL`.
    :param gripper: measure the ``left_gripper`` frame (5 cm past ``left_hand``) instead of ``left_hand``.
    """
    arm = SerialArm(
        _dh_rows(_GRIPPER_OFFSET if gripper else _HAND_OFFSET),
        BAXTER_JOINT_LIMITS,
        base=_base_transform(),
        name="baxter_left",
        joint_names=BAXTER_JOINT_NAMES,
    )
    return LockedJointArm(arm, tuple(active_joints), _locked_pose(active_joints, fixed))
