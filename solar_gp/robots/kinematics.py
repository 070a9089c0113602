"""Forward kinematics of serial arms: the simulated robots that generate experience.

The learner never sees these models (docs/experiments.md, "The learning problem"): an arm only turns joint
angles ``q`` (``N x num_joints``) into end-effector positions ``x`` (``N x workspace_dim``), clips
commands to its joint limits and jitters its joints around a start pose to seed the first model
(paper, Sec. III, "1) Model Initialization").

Chains use standard Denavit-Hartenberg parameters: link ``i`` contributes
``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` with ``theta_i = q_i + theta_offset_i``.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..validation import as_count

__all__ = ["Arm", "DHRow", "LockedJointArm", "PlanarArm", "SerialArm", "spatial_arm"]


class DHRow(NamedTuple):
    """One link of a standard Denavit-Hartenberg table (lengths in metres, angles in radians)."""

    a: float
    d: float
    alpha: float
    theta_offset: float = 0.0


def _finite_array(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """A float copy of ``value``, so frozen state never aliases the caller's array."""
    array = np.array(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return array


def _default_limits(num_joints: int) -> NDArray[np.float64]:
    return np.tile([-np.pi, np.pi], (num_joints, 1))


class Arm(abc.ABC):
    """A robot arm seen from the learner's side: joint angles in, end-effector position out.

    :param limits: joint limits ``[low, high]`` per joint [rad], ``num_joints x 2``.
    :param name: a label for logs and plots.
    :param joint_names: one name per joint; defaults to ``q1 .. qn``.
    """

    def __init__(self, limits: ArrayLike, *, name: str, joint_names: Sequence[str] | None = None) -> None:
        limits = _finite_array(limits, "limits")
        if limits.ndim != 2 or limits.shape[1] != 2 or limits.shape[0] == 0:
            raise ValueError(f"limits must have shape (num_joints, 2), got {limits.shape}")
        bad = np.flatnonzero(limits[:, 0] >= limits[:, 1])
        if bad.size:
            raise ValueError(f"limits need low < high; violated for joint(s) {bad.tolist()}")
        if joint_names is None:
            joint_names = [f"q{i + 1}" for i in range(limits.shape[0])]
        if len(joint_names) != limits.shape[0] or len(set(joint_names)) != len(joint_names):
            raise ValueError(f"joint_names must be {limits.shape[0]} distinct names, got {list(joint_names)}")
        self._limits = limits
        self._limits.setflags(write=False)
        self.name = name
        self.joint_names = tuple(joint_names)

    @property
    def num_joints(self) -> int:
        """Number of joints the learner controls."""
        return self._limits.shape[0]

    @property
    def joint_limits(self) -> NDArray[np.float64]:
        """Joint limits ``[low, high]`` [rad], ``num_joints x 2`` (read-only)."""
        return self._limits

    @property
    @abc.abstractmethod
    def workspace_dim(self) -> int:
        """Dimension of the end-effector position (2 for planar arms, 3 otherwise)."""

    @property
    @abc.abstractmethod
    def reach(self) -> float:
        """Upper bound on the distance from the base origin to the end effector [m]."""

    @property
    def base_origin(self) -> NDArray[np.float64]:
        """Position of the base origin, the center of the reachable ball, ``[workspace_dim]`` [m]."""
        return np.zeros(self.workspace_dim)

    def beyond_reach(self, positions: ArrayLike) -> NDArray[np.bool_]:
        """Which positions lie farther than :attr:`reach` from the base origin: no pose reaches them.

        :param positions: end-effector positions, ``N x workspace_dim``.
        :returns: ``[N]`` booleans.
        """
        positions = _finite_array(positions, "positions")
        if positions.ndim != 2 or positions.shape[1] != self.workspace_dim:
            raise ValueError(f"positions must be N x {self.workspace_dim}, got shape {positions.shape}")
        return np.linalg.norm(positions - self.base_origin, axis=1) > self.reach

    @abc.abstractmethod
    def _positions(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-effector positions ``N x workspace_dim`` of validated configurations ``N x num_joints``."""

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """Forward kinematics.

        :param q: joint angles [rad], ``N x num_joints``, or one configuration of length ``num_joints``.
        :returns: end-effector positions, ``N x workspace_dim`` (``1 x workspace_dim`` for a 1-D ``q``).
        """
        return self._positions(self._as_configurations(q, "q"))

    def clip(self, q: ArrayLike) -> NDArray[np.float64]:
        """Clip joint angles to the joint limits, keeping the shape of ``q`` (``N x num_joints`` or 1-D)."""
        q = _finite_array(q, "q")
        if q.ndim not in (1, 2) or q.shape[-1] != self.num_joints:
            raise ValueError(f"q must have {self.num_joints} columns, got shape {q.shape}")
        return np.clip(q, self._limits[:, 0], self._limits[:, 1])

    def jitter(
        self, q0: ArrayLike, n: int, degrees: float = 3.0, rng: np.random.Generator | int | None = None
    ) -> NDArray[np.float64]:
        """Configurations drawn uniformly within ``+/- degrees`` of ``q0``, clipped to the joint limits.

        This is the paper's model initialisation (Sec. III, "1) Model Initialization"); the authors
        use 25 points at +/- 3 degrees for Baxter (docs/experiments.md, "Fig. 5").

        :param q0: start pose [rad], length ``num_joints``.
        :param n: number of configurations.
        :param degrees: half-width of the uniform jitter per joint [deg].
        :param rng: a numpy Generator, or a seed for one.
        :returns: ``n x num_joints`` joint angles [rad].
        """
        q0 = _finite_array(q0, "q0")
        if q0.shape != (self.num_joints,):
            raise ValueError(f"q0 must have shape ({self.num_joints},), got {q0.shape}")
        n = as_count(n, "n", 1)
        if not np.isfinite(degrees) or degrees < 0:
            raise ValueError(f"degrees must be finite and non-negative, got {degrees!r}")
        half_width = np.deg2rad(degrees)
        offsets = np.random.default_rng(rng).uniform(-half_width, half_width, size=(n, self.num_joints))
        return self.clip(q0 + offsets)

    def _as_configurations(self, q: ArrayLike, name: str) -> NDArray[np.float64]:
        q = _finite_array(q, name)
        if q.ndim == 1:
            q = q[np.newaxis, :]
        if q.ndim != 2 or q.shape[1] != self.num_joints:
            raise ValueError(
                f"{name} must have shape (N, {self.num_joints}) or ({self.num_joints},), got {q.shape}"
            )
        return q

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, num_joints={self.num_joints})"


class SerialArm(Arm):
    """A spatial serial chain of revolute joints given by a standard DH table.

    :param dh_rows: one :class:`DHRow` (or ``(a, d, alpha, theta_offset)`` tuple) per joint, base first.
    :param limits: joint limits [rad], ``num_joints x 2``; defaults to ``+/- pi`` for every joint.
    :param base: homogeneous transform ``4 x 4`` from the world frame to the first joint's frame;
        identity by default.
    :param name: a label for logs and plots.
    :param joint_names: one name per joint; defaults to ``q1 .. qn``.
    """

    def __init__(
        self,
        dh_rows: Sequence[DHRow | Sequence[float]],
        limits: ArrayLike | None = None,
        *,
        base: ArrayLike | None = None,
        name: str = "serial_arm",
        joint_names: Sequence[str] | None = None,
    ) -> None:
        table = _finite_array(dh_rows, "dh_rows")
        if table.ndim != 2 or table.shape[0] == 0 or table.shape[1] not in (3, 4):
            raise ValueError(
                f"dh_rows must be rows of (a, d, alpha[, theta_offset]), got shape {table.shape}"
            )
        super().__init__(
            _default_limits(table.shape[0]) if limits is None else limits, name=name, joint_names=joint_names
        )
        if self.num_joints != table.shape[0]:
            raise ValueError(f"limits has {self.num_joints} rows but dh_rows has {table.shape[0]}")
        self.dh_rows = tuple(DHRow(*map(float, row)) for row in table)
        self.base = np.eye(4) if base is None else _check_transform(base)
        self.base.setflags(write=False)

    @property
    def workspace_dim(self) -> int:
        return 3

    @property
    def reach(self) -> float:
        """Upper bound on the distance from the base origin to the end effector: sum of ``hypot(a, d)``."""
        return float(sum(np.hypot(row.a, row.d) for row in self.dh_rows))

    @property
    def base_origin(self) -> NDArray[np.float64]:
        """Position of the first joint's frame, the translation of :attr:`base` [m]."""
        return self.base[:3, 3].copy()

    def _positions(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        transform = np.broadcast_to(self.base, (q.shape[0], 4, 4))
        for row, angle in zip(self.dh_rows, q.T):
            transform = transform @ _dh_transforms(row, angle)
        return transform[:, :3, 3]


def _check_transform(base: ArrayLike) -> NDArray[np.float64]:
    base = _finite_array(base, "base")
    if base.shape != (4, 4):
        raise ValueError(f"base must be a 4 x 4 homogeneous transform, got shape {base.shape}")
    rotation = base[:3, :3]
    if not (np.allclose(base[3], [0.0, 0.0, 0.0, 1.0]) and np.allclose(rotation.T @ rotation, np.eye(3))):
        raise ValueError(
            "base must be a rigid transform: orthonormal rotation block and last row [0, 0, 0, 1]"
        )
    return base


def _dh_transforms(row: DHRow, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha)`` for each of the ``N`` angles, ``N x 4 x 4``."""
    theta = q + row.theta_offset
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    cos_a, sin_a = np.cos(row.alpha), np.sin(row.alpha)
    transforms = np.zeros((q.shape[0], 4, 4))
    transforms[:, 0] = np.stack([cos_t, -sin_t * cos_a, sin_t * sin_a, row.a * cos_t], axis=-1)
    transforms[:, 1] = np.stack([sin_t, cos_t * cos_a, -cos_t * sin_a, row.a * sin_t], axis=-1)
    transforms[:, 2] = [0.0, sin_a, cos_a, row.d]
    transforms[:, 3, 3] = 1.0
    return transforms


class PlanarArm(Arm):
    """A planar chain of revolute joints with parallel axes; the end effector moves in the (x, y) plane.

    ``x = sum_i l_i cos(q_1 + ... + q_i)``, ``y = sum_i l_i sin(q_1 + ... + q_i)``, base at the origin.

    :param link_lengths: positive link lengths [m], base first.
    :param limits: joint limits [rad], ``num_joints x 2``; defaults to ``+/- pi`` for every joint.
    :param name: a label for logs and plots.
    """

    def __init__(
        self, link_lengths: Sequence[float], limits: ArrayLike | None = None, *, name: str = "planar_arm"
    ) -> None:
        lengths = _finite_array(link_lengths, "link_lengths")
        if lengths.ndim != 1 or lengths.size == 0:
            raise ValueError(f"link_lengths must be a non-empty sequence, got shape {lengths.shape}")
        if np.any(lengths <= 0):
            raise ValueError(f"link_lengths must all be positive, got {lengths.tolist()}")
        super().__init__(_default_limits(lengths.size) if limits is None else limits, name=name)
        if self.num_joints != lengths.size:
            raise ValueError(f"limits has {self.num_joints} rows but there are {lengths.size} links")
        self.link_lengths = lengths
        self.link_lengths.setflags(write=False)

    @property
    def workspace_dim(self) -> int:
        return 2

    @property
    def reach(self) -> float:
        """Sum of the link lengths [m]."""
        return float(self.link_lengths.sum())

    def _positions(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        absolute_angles = np.cumsum(q, axis=1)
        return np.stack(
            [np.cos(absolute_angles) @ self.link_lengths, np.sin(absolute_angles) @ self.link_lengths], axis=1
        )


class LockedJointArm(Arm):
    """An arm with only some joints free; the others stay locked at the values of a full pose.

    Used for Baxter, whose authors learn 4 of the 7 joints (docs/experiments.md, "Fig. 5").

    :param arm: the full arm.
    :param active_joints: names of the free joints; the columns of ``q`` follow this order.
    :param pose: a full configuration of ``arm`` [rad], length ``arm.num_joints``, holding the values of
        the locked joints (its entries at active joints serve as the start pose, :attr:`active_pose`).
    """

    def __init__(self, arm: Arm, active_joints: Sequence[str], pose: ArrayLike) -> None:
        unknown = [joint for joint in active_joints if joint not in arm.joint_names]
        if unknown or not active_joints or len(set(active_joints)) != len(active_joints):
            raise ValueError(
                f"active_joints must be distinct names from {arm.joint_names}, got {tuple(active_joints)}"
            )
        indices = np.array([arm.joint_names.index(joint) for joint in active_joints])
        pose = _finite_array(pose, "pose")
        if pose.shape != (arm.num_joints,):
            raise ValueError(f"pose must have shape ({arm.num_joints},), got {pose.shape}")
        outside = np.flatnonzero((pose < arm.joint_limits[:, 0]) | (pose > arm.joint_limits[:, 1]))
        if outside.size:
            raise ValueError(f"pose lies outside the joint limits of {[arm.joint_names[i] for i in outside]}")
        super().__init__(arm.joint_limits[indices], name=arm.name, joint_names=active_joints)
        self.arm = arm
        self.active_indices = indices
        self.pose = pose
        self.pose.setflags(write=False)

    @property
    def workspace_dim(self) -> int:
        return self.arm.workspace_dim

    @property
    def reach(self) -> float:
        return self.arm.reach

    @property
    def base_origin(self) -> NDArray[np.float64]:
        return self.arm.base_origin

    @property
    def active_pose(self) -> NDArray[np.float64]:
        """The pose's values at the active joints [rad], length ``num_joints``: a natural start pose."""
        return self.pose[self.active_indices]

    def expand(self, q: ArrayLike) -> NDArray[np.float64]:
        """Full configurations: ``q`` (``N x num_joints`` or 1-D) at the active joints, the pose elsewhere.

        :returns: ``N x arm.num_joints`` joint angles [rad].
        """
        q = self._as_configurations(q, "q")
        full = np.tile(self.pose, (q.shape[0], 1))
        full[:, self.active_indices] = q
        return full

    def _positions(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.arm.fk(self.expand(q))


def spatial_arm(
    num_links: int,
    reach: float = 1.0,
    *,
    limits: ArrayLike | None = None,
    name: str | None = None,
) -> SerialArm:
    """The 3-D n-link arms of Table I: a base yaw joint followed by a chain of parallel pitch joints.

    The paper gives no link parameters, so we take the articulated ("elbow") arm of the first author's
    robot-model example (github.com/bpwilcox/robolinks) and generalise it to n links: joint 1 turns
    about the vertical axis with a zero-length link (``a=0, d=0, alpha=pi/2``), and joints 2..n pitch in
    the vertical plane it selects, each with a link of length ``reach / (num_links - 1)``
    (``a=l, d=0, alpha=0``). At ``q = 0`` the arm points straight along +x, and the workspace is the
    ball of radius ``reach`` about the base.

    :param num_links: number of joints, at least 2 (3 and 6 in Table I).
    :param reach: total length of the links [m].
    :param limits: joint limits [rad], ``num_links x 2``; defaults to ``+/- pi``.
    :param name: a label; defaults to ``"spatial_<n>_link"``.
    """
    num_links = as_count(num_links, "num_links", 2)
    if not np.isfinite(reach) or reach <= 0:
        raise ValueError(f"reach must be positive, got {reach!r}")
    link_length = reach / (num_links - 1)
    rows = [DHRow(a=0.0, d=0.0, alpha=np.pi / 2)] + [DHRow(a=link_length, d=0.0, alpha=0.0)] * (num_links - 1)
    return SerialArm(rows, limits, name=name or f"spatial_{num_links}_link")
