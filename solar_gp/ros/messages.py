"""Conversions between ROS 2 messages and numpy arrays, and the checks that keep bad messages out.

Every ``*_from_message`` function either returns clean arrays or raises :class:`MessageError`, whose
text is the reason the message was dropped (the nodes log it and count it, see docs/ros.md). Nothing
that fails a check reaches a model.
"""

from __future__ import annotations

import io

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import MultiArrayDimension, UInt8MultiArray

from ..local.snapshot import PredictorSnapshot

__all__ = [
    "MessageError",
    "check_age",
    "joint_state_message",
    "joints_from_message",
    "point_from_message",
    "point_message",
    "snapshot_from_message",
    "snapshot_message",
    "stamp_message",
    "stamp_nanoseconds",
]

SNAPSHOT_LABEL = "solar_gp.PredictorSnapshot"
"""The label of the one dimension of a snapshot message: the bytes of the saved snapshot."""


class MessageError(ValueError):
    """A message that cannot be used; the text says why (it is logged when the message is dropped)."""


def stamp_nanoseconds(stamp: Time) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def stamp_message(nanoseconds: int) -> Time:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    seconds, nanosec = divmod(int(nanoseconds), 1_000_000_000)
    return Time(sec=seconds, nanosec=nanosec)


def check_age(stamp: Time, now_ns: int, max_age: float) -> float:
    """The age of a message [s]; :class:`MessageError` if it is unset, older than ``max_age`` or as far
    in the future.

    :param stamp: the message's header stamp.
    :param now_ns: the receiving node's clock [ns].
    :param max_age: the largest accepted age [s].
    """
    stamp_ns = stamp_nanoseconds(stamp)
    if stamp_ns == 0:
        raise MessageError("header stamp is unset (0)")
    age = (now_ns - stamp_ns) * 1e-9
    if age > max_age:
        raise MessageError(f"stale: stamped {age:.3f} s ago (max_message_age {max_age:g} s)")
    if age < -max_age:
        raise MessageError(f"stamped {-age:.3f} s in the future (max_message_age {max_age:g} s)")
    return age


def point_message(x, stamp_ns: int, frame_id: str) -> PointStamped:
    """A ``geometry_msgs/PointStamped`` of a 2-D (z = 0) or 3-D position ``x`` [m]."""
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size not in (2, 3):
        raise ValueError(f"x must hold 2 or 3 coordinates, got {x.size}")
    message = PointStamped()
    message.header.stamp = stamp_message(stamp_ns)
    message.header.frame_id = frame_id
    message.point.x, message.point.y = float(x[0]), float(x[1])
    message.point.z = float(x[2]) if x.size == 3 else 0.0
    return message


def point_from_message(message: PointStamped, workspace_dim: int) -> np.ndarray:
    """The position ``[workspace_dim]`` [m] of a ``PointStamped`` (x, y for a planar arm; z ignored).

    :raises MessageError: if a coordinate in use is not finite.
    """
    point = message.point
    x = np.array([point.x, point.y, point.z][:workspace_dim])
    if not np.all(np.isfinite(x)):
        raise MessageError(f"position {x.tolist()} is not finite")
    return x


def joint_state_message(names, q, stamp_ns: int) -> JointState:
    """A ``sensor_msgs/JointState`` with the positions ``q`` [rad] of the joints ``names``."""
    message = JointState()
    message.header.stamp = stamp_message(stamp_ns)
    message.name = list(names)
    message.position = [float(value) for value in q]
    return message


def joints_from_message(message: JointState, names) -> np.ndarray:
    """The positions [n] [rad] of the joints ``names``, in that order, from a ``JointState``.

    A message that names its joints may carry others too (a whole robot's joint states); one without
    names must carry exactly ``len(names)`` positions, in order.

    :raises MessageError: if a joint is missing, the count is wrong or a position is not finite.
    """
    names = list(names)
    positions = np.asarray(message.position, dtype=float)
    if message.name:
        if len(message.name) != positions.size:
            raise MessageError(f"{len(message.name)} joint names but {positions.size} positions")
        index = {name: i for i, name in enumerate(message.name)}
        missing = [name for name in names if name not in index]
        if missing:
            raise MessageError(f"joint(s) {missing} missing (message names {list(message.name)})")
        positions = positions[[index[name] for name in names]]
    elif positions.size != len(names):
        raise MessageError(f"{positions.size} unnamed joint positions, expected {len(names)}")
    if not np.all(np.isfinite(positions)):
        raise MessageError(f"joint positions {positions.tolist()} are not finite")
    return positions


def snapshot_message(snapshot: PredictorSnapshot) -> UInt8MultiArray:
    """A ``std_msgs/UInt8MultiArray`` carrying ``snapshot`` in the package's saved format (no pickle)."""
    buffer = io.BytesIO()
    snapshot.save(buffer)
    data = buffer.getvalue()
    message = UInt8MultiArray()
    message.layout.dim = [MultiArrayDimension(label=SNAPSHOT_LABEL, size=len(data), stride=len(data))]
    message.data = data
    return message


def snapshot_from_message(message: UInt8MultiArray) -> PredictorSnapshot:
    """The :class:`~solar_gp.local.snapshot.PredictorSnapshot` carried by a snapshot message.

    :raises MessageError: if the message is not a snapshot or its bytes do not load.
    """
    dims = message.layout.dim
    if len(dims) != 1 or dims[0].label != SNAPSHOT_LABEL or dims[0].size != len(message.data):
        raise MessageError(f"not a snapshot message (layout {[(d.label, d.size) for d in dims]})")
    try:
        return PredictorSnapshot.load(io.BytesIO(message.data.tobytes()))
    except ValueError as err:
        raise MessageError(f"snapshot bytes do not load: {err}") from None
