"""Tests for the commanded waypoint paths."""

import numpy as np
import pytest

from solar_gp.robots.trajectories import (
    TRAJECTORIES,
    circle,
    helix,
    make_trajectory,
    pentagon,
    rectangle,
    setpoints,
    spiral,
    star,
    tour,
    triangle,
)

CLOSED_SHAPES = {
    "circle": lambda center, num_points, **kw: circle(0.3, center, num_points, **kw),
    "pentagon": lambda center, num_points, **kw: pentagon(0.3, center, num_points, **kw),
    "triangle": lambda center, num_points, **kw: triangle(0.3, center, num_points, **kw),
    "star": lambda center, num_points, **kw: star(0.3, center, num_points, **kw),
    "rectangle": lambda center, num_points, **kw: rectangle(0.4, 0.2, center, num_points, **kw),
}
PLANAR_SHAPES = {
    **CLOSED_SHAPES,
    "spiral": lambda center, num_points, **kw: spiral(0.3, center, num_points, **kw),
}


def steps(points):
    return np.linalg.norm(np.diff(points, axis=0), axis=1)


def pairwise_distances(points):
    return np.linalg.norm(points[:, np.newaxis] - points[np.newaxis], axis=-1)


def rotate(points, angle):
    cos, sin = np.cos(angle), np.sin(angle)
    return points @ np.array([[cos, -sin], [sin, cos]]).T


@pytest.mark.parametrize("shape", CLOSED_SHAPES.values(), ids=CLOSED_SHAPES.keys())
@pytest.mark.parametrize("center", [(0.1, 0.2), (0.1, 0.2, 0.3)])
def test_closed_shapes_end_where_they_start(shape, center):
    points = shape(center, 61)
    assert points.shape == (61, len(center))
    np.testing.assert_allclose(points[-1], points[0], atol=1e-12)
    assert np.all(steps(points) > 1e-3)


@pytest.mark.parametrize("shape", CLOSED_SHAPES.values(), ids=CLOSED_SHAPES.keys())
def test_without_endpoint_the_path_is_periodic(shape):
    points = shape((0.0, 0.0), 60, endpoint=False)
    looped_steps = steps(np.vstack([points, points[:1]]))
    assert points.shape == (60, 2)
    np.testing.assert_allclose(looped_steps, looped_steps[0], rtol=1e-9)
    np.testing.assert_allclose(points, shape((0.0, 0.0), 61)[:-1], atol=1e-12)


@pytest.mark.parametrize(
    ("shape", "num_points"),
    [("circle", 37), ("pentagon", 41), ("triangle", 31), ("star", 41), ("rectangle", 13)],
)
def test_steps_are_equal_when_corners_are_waypoints(shape, num_points):
    spacing = steps(CLOSED_SHAPES[shape]((0.0, 0.0), num_points))
    np.testing.assert_allclose(spacing, spacing[0], rtol=1e-9)


def test_polygon_spacing_is_by_arc_length_around_corners():
    points = triangle(1.0, (0.0, 0.0), 8)  # 7 steps over a perimeter of 3 sqrt(3): corners fall between
    vertices = triangle(1.0, (0.0, 0.0), 4)
    arc_step = 3 * np.sqrt(3.0) / 7
    np.testing.assert_allclose(steps(points[:3]), arc_step)
    around_corner = np.linalg.norm(vertices[1] - points[2]) + np.linalg.norm(points[3] - vertices[1])
    np.testing.assert_allclose(around_corner, arc_step)


def test_circle_has_the_asked_radius_and_start():
    points = circle(0.25, (1.0, -1.0), 50, rotation=np.pi / 2)
    np.testing.assert_allclose(np.linalg.norm(points - [1.0, -1.0], axis=1), 0.25)
    np.testing.assert_allclose(points[0], [1.0, -0.75], atol=1e-12)


@pytest.mark.parametrize(("shape", "num_sides"), [(pentagon, 5), (triangle, 3)])
def test_regular_polygons_have_the_asked_circumradius(shape, num_sides):
    radius, per_side = 0.4, 4
    points = shape(radius, (0.0, 0.0), num_sides * per_side + 1)
    vertices = points[::per_side]
    distances = np.linalg.norm(points, axis=1)
    np.testing.assert_allclose(np.linalg.norm(vertices, axis=1), radius)
    np.testing.assert_allclose(steps(vertices), 2 * radius * np.sin(np.pi / num_sides))
    np.testing.assert_allclose(distances.max(), radius)
    np.testing.assert_allclose(distances.min(), radius * np.cos(np.pi / num_sides))


@pytest.mark.parametrize(
    ("inner_radius", "expected_inner"), [(None, 0.5 * np.cos(0.4 * np.pi) / np.cos(0.2 * np.pi)), (0.2, 0.2)]
)
def test_star_alternates_tips_and_inner_corners(inner_radius, expected_inner):
    points = star(0.5, (0.0, 0.0), 10 * 3 + 1, inner_radius=inner_radius)
    corner_distances = np.linalg.norm(points[::3], axis=1)
    np.testing.assert_allclose(corner_distances[0::2], 0.5)
    np.testing.assert_allclose(corner_distances[1::2], expected_inner)
    np.testing.assert_allclose(
        np.degrees(np.diff(np.unwrap(np.arctan2(points[::3, 1], points[::3, 0])))), 36.0
    )


def test_default_star_is_a_regular_pentagram_outline():
    tips = star(1.0, (0.0, 0.0), 11)[0::2]
    inner = star(1.0, (0.0, 0.0), 11)[1]
    # the inner corner lies on the chord joining tip 0 to tip 2 of the pentagram
    direction = tips[2] - tips[0]
    offset = inner - tips[0]
    assert abs(direction[0] * offset[1] - direction[1] * offset[0]) < 1e-12


def test_rectangle_has_the_asked_width_and_height():
    points = rectangle(0.6, 0.2, (0.5, 0.5), 33)
    np.testing.assert_allclose(points.min(axis=0), [0.2, 0.4])
    np.testing.assert_allclose(points.max(axis=0), [0.8, 0.6])
    np.testing.assert_allclose(points[0], [0.2, 0.4])


def test_spiral_grows_over_the_asked_turns():
    points = spiral(0.5, (0.0, 0.0), 400, turns=3.0, start_radius=0.1)
    radii = np.linalg.norm(points, axis=1)
    np.testing.assert_allclose([radii[0], radii[-1]], [0.1, 0.5])
    assert np.all(np.diff(radii) > 0)
    sweep = np.unwrap(np.arctan2(points[:, 1], points[:, 0]))
    np.testing.assert_allclose(sweep[-1] - sweep[0], 3.0 * 2 * np.pi, atol=1e-9)


def test_spiral_is_evenly_spaced_by_arc_length():
    fine = spiral(0.5, (0.0, 0.0), 3001, turns=2.0, start_radius=0.05)  # chords ~ arcs at this density
    np.testing.assert_allclose(steps(fine), steps(fine).mean(), rtol=1e-4)
    np.testing.assert_allclose(
        spiral(0.5, (0.0, 0.0), 31, turns=2.0, start_radius=0.05), fine[::100], atol=1e-5
    )


def test_helix_has_the_asked_radius_height_and_turns():
    center, axis = np.array([0.2, 0.1, 0.5]), np.array([0.0, 0.6, 0.8])
    points = helix(0.15, 0.4, center, 201, turns=2.5, normal=axis)
    along = (points - center) @ axis
    radial = points - center - np.outer(along, axis)
    np.testing.assert_allclose(np.linalg.norm(radial, axis=1), 0.15)
    np.testing.assert_allclose([along[0], along[-1]], [-0.2, 0.2])
    np.testing.assert_allclose(steps(points), steps(points)[0], rtol=1e-9)
    u = radial[0] / 0.15
    v = np.cross(axis, u)
    sweep = np.unwrap(np.arctan2(radial @ v, radial @ u))
    np.testing.assert_allclose(sweep[-1], 2.5 * 2 * np.pi, atol=1e-9)


@pytest.mark.parametrize("shape", PLANAR_SHAPES.values(), ids=PLANAR_SHAPES.keys())
@pytest.mark.parametrize("normal", [(0.3, -0.5, 0.8), (1.0, 1.0, 0.0), (0.0, 0.0, -2.0)])
def test_shapes_embed_isometrically_in_the_plane_of_normal(shape, normal):
    center = np.array([0.4, -0.1, 0.6])
    flat, embedded = shape((0.0, 0.0), 40), shape(center, 40, normal=normal)
    unit_normal = np.asarray(normal) / np.linalg.norm(normal)
    np.testing.assert_allclose((embedded - center) @ unit_normal, 0.0, atol=1e-12)
    np.testing.assert_allclose(pairwise_distances(embedded), pairwise_distances(flat), atol=1e-12)


@pytest.mark.parametrize("shape", PLANAR_SHAPES.values(), ids=PLANAR_SHAPES.keys())
def test_default_plane_lifts_the_planar_shape(shape):
    lifted = shape((0.1, 0.2, 0.7), 30)
    np.testing.assert_allclose(lifted[:, :2], shape((0.1, 0.2), 30), atol=1e-12)
    np.testing.assert_allclose(lifted[:, 2], 0.7)


@pytest.mark.parametrize("shape", CLOSED_SHAPES.values(), ids=CLOSED_SHAPES.keys())
@pytest.mark.parametrize("normal", [(0.0, 0.0, 1.0), (0.3, -0.5, 0.8), (0.0, 0.0, -1.0)])
def test_closed_shapes_run_counterclockwise_about_the_normal(shape, normal):
    center = np.array([0.1, 0.0, 0.2])
    points = shape(center, 50, normal=normal) - center
    area_vector = 0.5 * np.cross(points[:-1], points[1:]).sum(axis=0)
    assert area_vector @ np.asarray(normal) > 0


@pytest.mark.parametrize("shape", PLANAR_SHAPES.values(), ids=PLANAR_SHAPES.keys())
def test_rotation_turns_the_shape_about_its_center(shape):
    center = np.array([0.3, -0.2])
    turned = shape(center, 25, rotation=0.7)
    np.testing.assert_allclose(turned - center, rotate(shape(center, 25) - center, 0.7), atol=1e-12)


def test_setpoints_hold_each_goal():
    goals = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.5]])
    points = setpoints(goals, 3)
    np.testing.assert_array_equal(points, [goals[0]] * 3 + [goals[1]] * 3)


def test_interpolated_setpoints_move_in_equal_steps_onto_each_goal():
    goals = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    points = setpoints(goals, 4, interpolate=True)
    assert points.shape == (1 + 2 * 4, 2)
    np.testing.assert_allclose(points[::4], goals)
    np.testing.assert_allclose(steps(points), [0.25] * 4 + [0.5] * 4)


def test_registry_covers_every_shape_and_dispatches_by_name():
    assert set(TRAJECTORIES) == {
        "pentagon",
        "star",
        "triangle",
        "rectangle",
        "circle",
        "spiral",
        "helix",
        "setpoints",
        "tour",
    }
    np.testing.assert_array_equal(
        make_trajectory("spiral", radius=0.3, center=(0.0, 0.0), num_points=20, turns=1.5),
        spiral(0.3, (0.0, 0.0), 20, turns=1.5),
    )


def test_make_trajectory_lists_valid_names():
    with pytest.raises(ValueError, match="unknown trajectory 'hexagon'; valid names: circle, helix"):
        make_trajectory("hexagon", radius=1.0, center=(0.0, 0.0))


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: circle(0.3, (0.0, 0.0), 1), "num_points must be an integer >= 2"),
        (lambda: pentagon(0.3, (0.0, 0.0), 10.0), "num_points must be an integer >= 2"),
        (lambda: circle(0.3, (0.0, 0.0), True), "num_points must be an integer >= 2"),
        (lambda: circle(0.0, (0.0, 0.0)), "radius must be positive"),
        (lambda: triangle(-1.0, (0.0, 0.0)), "radius must be positive"),
        (lambda: star(np.nan, (0.0, 0.0)), "radius must be finite"),
        (lambda: rectangle(0.2, 0.0, (0.0, 0.0)), "height must be positive"),
        (lambda: circle(0.3, (0.0,)), "center must have 2 or 3 entries"),
        (lambda: circle(0.3, (0.0, 0.0, 0.0, 0.0)), "center must have 2 or 3 entries"),
        (lambda: circle(0.3, (0.0, np.nan)), "center contains NaN"),
        (lambda: circle(0.3, (0.0, 0.0), normal=(0.0, 0.0, 1.0)), "normal applies only to a 3-D center"),
        (lambda: circle(0.3, (0.0, 0.0, 0.0), normal=(0.0, 0.0, 0.0)), "normal must be a finite, non-zero"),
        (lambda: circle(0.3, (0.0, 0.0), rotation=np.inf), "rotation must be finite"),
        (lambda: star(0.3, (0.0, 0.0), inner_radius=0.3), r"inner_radius must lie in \(0, radius"),
        (lambda: spiral(0.3, (0.0, 0.0), start_radius=0.4), r"start_radius must lie in \[0, radius"),
        (lambda: spiral(0.3, (0.0, 0.0), turns=0.0), "turns must be positive"),
        (lambda: helix(0.3, 0.2, (0.0, 0.0)), "helix needs a 3-D center"),
        (lambda: helix(0.3, -0.2, (0.0, 0.0, 0.0)), "height must be positive"),
        (lambda: setpoints(np.zeros(3)), r"goals must have shape \(K, dim\)"),
        (lambda: setpoints([[0.0, np.nan]]), "goals contains NaN"),
        (lambda: setpoints([[0.0, 0.0]], 0), "steps_per_goal must be an integer >= 1"),
        (lambda: setpoints([[0.0, 0.0]], 2, interpolate=True), "needs at least 2 goals"),
    ],
)
def test_rejects_bad_arguments(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_tour_visits_each_region_in_turn_joined_by_evenly_spaced_transits():
    offsets = [[0.0, 0.0], [0.5, 0.0], [0.5, 0.4]]
    waypoints = tour((0.1, 0.2), 12, offsets=offsets, radius=0.05)
    loops = [circle(0.05, np.add((0.1, 0.2), offset), 12) for offset in offsets]
    np.testing.assert_array_equal(waypoints[:12], loops[0])
    starts = [int(np.flatnonzero(np.all(waypoints == loop[0], axis=1))[0]) for loop in loops]
    assert starts[0] == 0 and starts[1] > 12 and starts[2] > starts[1] + 12
    for start, loop in zip(starts, loops):
        np.testing.assert_array_equal(waypoints[start : start + 12], loop)
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    loop_step = np.linalg.norm(np.diff(loops[0], axis=0), axis=1).mean()
    assert steps.max() <= loop_step * (1 + 1e-9), "transits are no coarser than the loops"
    # closed: the last transit ends one step before the first waypoint, on the straight line
    closing = np.linalg.norm(waypoints[-1] - waypoints[0])
    assert 0 < closing <= loop_step * (1 + 1e-9)
    assert make_trajectory("tour", center=(0.1, 0.2), num_points=12, offsets=offsets, radius=0.05).shape == (
        waypoints.shape
    )


def test_open_tour_ends_in_its_last_region_and_3d_tours_follow_the_shape_plane():
    offsets = [[0.0, 0.0, 0.0], [0.0, 0.3, 0.2]]
    waypoints = tour((0.5, 0.0, 0.2), 10, offsets=offsets, closed=False, radius=0.04, normal=(1.0, 0.0, 0.0))
    last = circle(0.04, (0.5, 0.3, 0.4), 10, normal=(1.0, 0.0, 0.0))
    np.testing.assert_array_equal(waypoints[-10:], last)
    np.testing.assert_allclose(waypoints[:, 0], 0.5)  # loops and transits lie in the plane x = 0.5
    single = tour((0.0, 0.0), 8, offsets=[[0.0, 0.0]], radius=0.1)
    np.testing.assert_array_equal(single, circle(0.1, (0.0, 0.0), 8))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"offsets": [[0.0, 0.0, 0.0]]}, r"offsets must have shape \(K, 2\)"),
        ({"offsets": np.zeros((0, 2))}, "offsets must have shape"),
        ({"offsets": [[0.0, np.nan]]}, "offsets contains NaN"),
        ({"offsets": [[0.0, 0.0]], "shape": "tour"}, "shape must be one of circle"),
        ({"offsets": [[0.0, 0.0]], "shape": "setpoints"}, "shape must be one of"),
        ({"offsets": [[0.0, 0.0]], "shape": "hexagon"}, "shape must be one of"),
        ({"offsets": [[0.0, 0.0]], "radius": -1.0}, "radius must be positive"),
    ],
)
def test_tour_rejects_bad_regions(kwargs, message):
    with pytest.raises(ValueError, match=message):
        tour((0.0, 0.0), 10, **{"radius": 0.1, **kwargs})
