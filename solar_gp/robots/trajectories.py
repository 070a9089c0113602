"""Commanded end-effector paths: the tester's waypoints (paper, Sec. III "5) Tester", Table I, Fig. 7).

Every function returns a ``num_points x dim`` array of waypoints, evenly spaced along the path (by arc
length). Planar shapes live in 2-D when ``center`` has 2 entries; with a 3-D ``center`` they lie in the
plane through ``center`` perpendicular to ``normal`` (default +z). That plane's in-plane axes ``(u, v)``
are the images of ``(x, y)`` under the shortest rotation taking +z to ``normal``, so for ``normal = +z``
the 3-D shape is the 2-D one lifted to height ``center[2]``. ``rotation`` turns a shape about ``center``
within its plane; shapes run counterclockwise about ``normal``.

Closed shapes (circle, pentagon, triangle, star, rectangle) end where they start by default (last point
equals first, ``num_points - 1`` equal steps); with ``endpoint=False`` the last point is left off, so the
path is periodic and looping it repeats no waypoint (``num_points`` equal steps per loop).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..validation import as_count

__all__ = [
    "TRAJECTORIES",
    "circle",
    "helix",
    "make_trajectory",
    "pentagon",
    "rectangle",
    "setpoints",
    "spiral",
    "star",
    "tour",
    "triangle",
]

_SPIRAL_SAMPLES_PER_POINT = 64


def circle(
    radius: float,
    center: ArrayLike,
    num_points: int = 100,
    *,
    normal: ArrayLike | None = None,
    rotation: float = 0.0,
    endpoint: bool = True,
) -> NDArray[np.float64]:
    """A circle of ``radius`` about ``center``, starting at polar angle ``rotation``.

    :returns: ``num_points x len(center)`` waypoints.
    """
    _check_positive(radius, "radius")
    angles = _check_finite(rotation, "rotation") + np.linspace(
        0.0, 2 * np.pi, _check_num_points(num_points), endpoint=endpoint
    )
    return _embed(radius * np.column_stack([np.cos(angles), np.sin(angles)]), center, normal)


def pentagon(
    radius: float,
    center: ArrayLike,
    num_points: int = 100,
    *,
    normal: ArrayLike | None = None,
    rotation: float = 0.0,
    endpoint: bool = True,
) -> NDArray[np.float64]:
    """A regular pentagon of circumradius ``radius``, first vertex at polar angle ``rotation``.

    Vertices are waypoints when ``num_points - 1`` is a multiple of 5 (``endpoint=True``).

    :returns: ``num_points x len(center)`` waypoints.
    """
    return _closed_polyline(_regular_polygon(5, radius, rotation), center, num_points, normal, endpoint)


def triangle(
    radius: float,
    center: ArrayLike,
    num_points: int = 100,
    *,
    normal: ArrayLike | None = None,
    rotation: float = 0.0,
    endpoint: bool = True,
) -> NDArray[np.float64]:
    """An equilateral triangle of circumradius ``radius`` (side ``sqrt(3) radius``).

    :returns: ``num_points x len(center)`` waypoints.
    """
    return _closed_polyline(_regular_polygon(3, radius, rotation), center, num_points, normal, endpoint)


def star(
    radius: float,
    center: ArrayLike,
    num_points: int = 100,
    *,
    inner_radius: float | None = None,
    normal: ArrayLike | None = None,
    rotation: float = 0.0,
    endpoint: bool = True,
) -> NDArray[np.float64]:
    """The outline of a 5-pointed star: tips at ``radius``, inner corners at ``inner_radius``.

    :param inner_radius: distance of the inner corners from ``center``, in ``(0, radius)``; by default
        ``radius * cos(72 deg) / cos(36 deg)``, the outline of a regular pentagram.
    :returns: ``num_points x len(center)`` waypoints, starting at the tip at polar angle ``rotation``.
    """
    _check_positive(radius, "radius")
    if inner_radius is None:
        inner_radius = radius * np.cos(2 * np.pi / 5) / np.cos(np.pi / 5)
    if not 0 < _check_finite(inner_radius, "inner_radius") < radius:
        raise ValueError(f"inner_radius must lie in (0, radius={radius}), got {inner_radius!r}")
    angles = _check_finite(rotation, "rotation") + np.arange(11) * np.pi / 5
    radii = np.where(np.arange(11) % 2 == 0, radius, inner_radius)
    vertices = radii[:, np.newaxis] * np.column_stack([np.cos(angles), np.sin(angles)])
    return _closed_polyline(vertices, center, num_points, normal, endpoint)


def rectangle(
    width: float,
    height: float,
    center: ArrayLike,
    num_points: int = 100,
    *,
    normal: ArrayLike | None = None,
    rotation: float = 0.0,
    endpoint: bool = True,
) -> NDArray[np.float64]:
    """A ``width x height`` rectangle (width along ``u`` before ``rotation``), from its ``(-u, -v)`` corner.

    :returns: ``num_points x len(center)`` waypoints.
    """
    _check_positive(width, "width")
    _check_positive(height, "height")
    corners = 0.5 * np.array([[-width, -height], [width, -height], [width, height], [-width, height]])
    vertices = np.vstack([corners, corners[:1]]) @ _rotation_2d(_check_finite(rotation, "rotation")).T
    return _closed_polyline(vertices, center, num_points, normal, endpoint)


def spiral(
    radius: float,
    center: ArrayLike,
    num_points: int = 100,
    *,
    turns: float = 2.0,
    start_radius: float = 0.0,
    normal: ArrayLike | None = None,
    rotation: float = 0.0,
) -> NDArray[np.float64]:
    """An Archimedean spiral growing from ``start_radius`` to ``radius`` over ``turns`` turns (open path).

    :returns: ``num_points x len(center)`` waypoints, evenly spaced by arc length.
    """
    _check_positive(radius, "radius")
    _check_positive(turns, "turns")
    if not 0 <= _check_finite(start_radius, "start_radius") < radius:
        raise ValueError(f"start_radius must lie in [0, radius={radius}), got {start_radius!r}")
    num_points = _check_num_points(num_points)
    sweep = np.linspace(0.0, 2 * np.pi * turns, _SPIRAL_SAMPLES_PER_POINT * num_points)
    radii = start_radius + (radius - start_radius) * sweep / sweep[-1]
    angles = _check_finite(rotation, "rotation") + sweep
    dense = radii[:, np.newaxis] * np.column_stack([np.cos(angles), np.sin(angles)])
    return _embed(_resample_by_arc_length(dense, num_points, endpoint=True), center, normal)


def helix(
    radius: float,
    height: float,
    center: ArrayLike,
    num_points: int = 100,
    *,
    turns: float = 2.0,
    normal: ArrayLike | None = None,
    rotation: float = 0.0,
) -> NDArray[np.float64]:
    """A circular helix of ``radius`` rising ``height`` along ``normal`` (its axis) over ``turns`` turns.

    The axis passes through the 3-D ``center``, the midpoint of the helix: it runs from
    ``center - height/2 normal`` to ``center + height/2 normal`` (open path).

    :returns: ``num_points x 3`` waypoints.
    """
    _check_positive(radius, "radius")
    _check_positive(height, "height")
    _check_positive(turns, "turns")
    center = _as_center(center)
    if center.size != 3:
        raise ValueError(f"helix needs a 3-D center, got {center.size} entries")
    fraction = np.linspace(0.0, 1.0, _check_num_points(num_points))
    angles = _check_finite(rotation, "rotation") + 2 * np.pi * turns * fraction
    circle_part = _embed(radius * np.column_stack([np.cos(angles), np.sin(angles)]), center, normal)
    return circle_part + np.outer(height * (fraction - 0.5), _plane_basis(normal)[2])


def setpoints(goals: ArrayLike, steps_per_goal: int = 1, *, interpolate: bool = False) -> NDArray[np.float64]:
    """A sequence of goal positions, as in the paper's setpoint and pick-up demos (Fig. 7).

    :param goals: goal positions, ``K x dim``.
    :param steps_per_goal: steps spent on each goal.
    :param interpolate: ``False`` holds each goal for ``steps_per_goal`` steps (``K steps_per_goal``
        waypoints); ``True`` starts at the first goal and moves to each next one along the straight line
        in ``steps_per_goal`` equal steps, arriving exactly on it (``1 + (K - 1) steps_per_goal``
        waypoints; needs ``K >= 2``).
    :returns: waypoints, ``num_points x dim``.
    """
    goals = np.asarray(goals, dtype=float)
    if goals.ndim != 2 or goals.shape[0] == 0 or goals.shape[1] == 0:
        raise ValueError(f"goals must have shape (K, dim) with K >= 1, got {goals.shape}")
    if not np.all(np.isfinite(goals)):
        raise ValueError("goals contains NaN or infinite values")
    steps_per_goal = as_count(steps_per_goal, "steps_per_goal", 1)
    if not interpolate:
        return np.repeat(goals, steps_per_goal, axis=0)
    if goals.shape[0] < 2:
        raise ValueError("interpolate=True needs at least 2 goals")
    fractions = np.arange(1, steps_per_goal + 1)[:, np.newaxis, np.newaxis] / steps_per_goal
    legs = goals[:-1] + fractions * (goals[1:] - goals[:-1])  # [steps, K - 1, dim]
    return np.vstack([goals[:1], legs.transpose(1, 0, 2).reshape(-1, goals.shape[1])])


def tour(
    center: ArrayLike,
    num_points: int = 40,
    *,
    offsets: ArrayLike,
    shape: str = "circle",
    closed: bool = True,
    **shape_params: object,
) -> NDArray[np.float64]:
    """A workspace tour: the sub-path ``shape`` at each region in turn, joined by straight transits.

    Region ``k`` is centered at ``center + offsets[k]``; its sub-path is ``make_trajectory(shape,
    center=..., num_points=num_points, **shape_params)`` (a small loop, say). Consecutive sub-paths are
    joined by a straight segment from the last waypoint of one to the first of the next, with waypoints
    as far apart as the sub-paths' mean step, so the whole tour has about one spacing.

    :param center: [d] the first region's center (d = 2 or 3).
    :param num_points: waypoints of each region's sub-path.
    :param offsets: [K, d] region centers relative to ``center``; the first is usually zero.
    :param shape: a name of :data:`TRAJECTORIES` other than ``"tour"`` and ``"setpoints"``.
    :param closed: add a transit from the last region back to the first, so the tour can be looped.
    :param shape_params: the sub-path's own arguments (``radius``, ``normal``, ``rotation``, ...).
    :returns: ``num_waypoints x d`` waypoints: sub-path 0, transit, sub-path 1, ... (, transit back).
    """
    center = _as_center(center)
    offsets = np.asarray(offsets, dtype=float)
    if offsets.ndim != 2 or offsets.shape[0] == 0 or offsets.shape[1] != center.size:
        raise ValueError(f"offsets must have shape (K, {center.size}) with K >= 1, got {offsets.shape}")
    if not np.all(np.isfinite(offsets)):
        raise ValueError("offsets contains NaN or infinite values")
    if shape in ("tour", "setpoints") or shape not in TRAJECTORIES:
        valid = sorted(set(TRAJECTORIES) - {"tour", "setpoints"})
        raise ValueError(f"shape must be one of {', '.join(valid)}, got {shape!r}")
    regions = [
        TRAJECTORIES[shape](center=center + offset, num_points=num_points, **shape_params)
        for offset in offsets
    ]
    step = np.mean([np.linalg.norm(np.diff(region, axis=0), axis=1).mean() for region in regions])
    pieces = [regions[0]]
    for previous, region in zip(regions, regions[1:]):
        pieces += [_transit(previous[-1], region[0], step), region]
    if closed and len(regions) > 1:
        pieces.append(_transit(regions[-1][-1], regions[0][0], step))
    return np.vstack(pieces)


def _transit(start: NDArray[np.float64], end: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    """Waypoints strictly between ``start`` and ``end`` on the straight line, about ``step`` apart."""
    num_steps = max(int(np.ceil(np.linalg.norm(end - start) / step)), 1)
    fractions = np.arange(1, num_steps)[:, np.newaxis] / num_steps
    return start + fractions * (end - start)


TRAJECTORIES: dict[str, Callable[..., NDArray[np.float64]]] = {
    "circle": circle,
    "helix": helix,
    "pentagon": pentagon,
    "rectangle": rectangle,
    "setpoints": setpoints,
    "spiral": spiral,
    "star": star,
    "tour": tour,
    "triangle": triangle,
}
"""Trajectory functions by name, for configs."""


def make_trajectory(name: str, **kwargs: object) -> NDArray[np.float64]:
    """Build the trajectory ``name`` from :data:`TRAJECTORIES` with keyword arguments ``kwargs``."""
    if name not in TRAJECTORIES:
        raise ValueError(f"unknown trajectory {name!r}; valid names: {', '.join(sorted(TRAJECTORIES))}")
    return TRAJECTORIES[name](**kwargs)


def _check_finite(value: float, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def _check_positive(value: float, name: str) -> None:
    if _check_finite(value, name) <= 0:
        raise ValueError(f"{name} must be positive, got {value!r}")


def _check_num_points(num_points: int) -> int:
    return as_count(num_points, "num_points", 2)


def _as_center(center: ArrayLike) -> NDArray[np.float64]:
    center = np.asarray(center, dtype=float)
    if center.shape not in ((2,), (3,)):
        raise ValueError(f"center must have 2 or 3 entries, got shape {center.shape}")
    if not np.all(np.isfinite(center)):
        raise ValueError("center contains NaN or infinite values")
    return center


def _rotation_2d(angle: float) -> NDArray[np.float64]:
    return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])


def _plane_basis(normal: ArrayLike | None) -> NDArray[np.float64]:
    """Rows ``(u, v, n)``: the shortest rotation taking +z to ``normal`` applied to ``(x, y, z)``."""
    if normal is None:
        return np.eye(3)
    n = np.asarray(normal, dtype=float)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
        raise ValueError(f"normal must be a finite, non-zero 3-vector, got {normal!r}")
    n = n / np.linalg.norm(n)
    if np.isclose(n[2], -1.0):
        return np.diag([1.0, -1.0, -1.0])
    axis = np.cross([0.0, 0.0, 1.0], n)
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    rotation = np.eye(3) + cross + cross @ cross / (1.0 + n[2])
    return rotation.T


def _embed(points: NDArray[np.float64], center: ArrayLike, normal: ArrayLike | None) -> NDArray[np.float64]:
    """Place in-plane points ``N x 2`` about ``center``: as they are in 2-D, on the plane in 3-D."""
    center = _as_center(center)
    if center.size == 2:
        if normal is not None:
            raise ValueError("normal applies only to a 3-D center")
        return center + points
    return center + points @ _plane_basis(normal)[:2]


def _regular_polygon(num_sides: int, radius: float, rotation: float) -> NDArray[np.float64]:
    """Closed vertex list ``(num_sides + 1) x 2`` of a regular polygon, the first vertex repeated last."""
    _check_positive(radius, "radius")
    angles = _check_finite(rotation, "rotation") + 2 * np.pi * np.arange(num_sides + 1) / num_sides
    return radius * np.column_stack([np.cos(angles), np.sin(angles)])


def _closed_polyline(
    vertices: NDArray[np.float64],
    center: ArrayLike,
    num_points: int,
    normal: ArrayLike | None,
    endpoint: bool,
) -> NDArray[np.float64]:
    resampled = _resample_by_arc_length(vertices, _check_num_points(num_points), endpoint=endpoint)
    return _embed(resampled, center, normal)


def _resample_by_arc_length(
    polyline: NDArray[np.float64], num_points: int, *, endpoint: bool
) -> NDArray[np.float64]:
    """``num_points`` points evenly spaced by arc length along a polyline ``V x dim``."""
    arc_length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(polyline, axis=0), axis=1))])
    targets = np.linspace(0.0, arc_length[-1], num_points, endpoint=endpoint)
    return np.column_stack([np.interp(targets, arc_length, column) for column in polyline.T])
