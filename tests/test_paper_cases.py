"""The Fig. 5 workspace tour and the Fig. 7 cases: their paths, their reach, small end-to-end runs."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from solar_gp.experiment.config import TeleopConfig, TrajectoryConfig, load_config
from solar_gp.experiment.runner import build_robot, build_waypoints, run_case

CONFIGS = Path(__file__).resolve().parent.parent / "configs"


def case_and_path(name):
    case = load_config(TeleopConfig, CONFIGS / f"{name}.yaml")
    robot = build_robot(case.robot)
    start = robot.fk(np.asarray(case.q0)[np.newaxis, :])[0]
    return case, robot, start, build_waypoints(case.trajectory, start)


def inverse_kinematics_residuals(robot, q0, waypoints):
    """The distance [m] left by a bounded least-squares IK at each waypoint, warm-started along the path."""
    low, high = robot.joint_limits.T
    q, residuals = np.asarray(q0, dtype=float), []
    for x in waypoints:
        fit = least_squares(lambda q, x=x: robot.fk(q[np.newaxis, :])[0] - x, q, bounds=(low, high))
        q = fit.x
        residuals.append(np.linalg.norm(fit.fun))
    return np.array(residuals)


@pytest.mark.parametrize("name", ["fig5_baxter_tour", "fig7_setpoint", "fig7_pickup", "fig7_square"])
def test_every_waypoint_is_reachable_within_the_joint_limits(name):
    case, robot, start, waypoints = case_and_path(name)
    assert not robot.beyond_reach(waypoints).any()
    assert inverse_kinematics_residuals(robot, case.q0, waypoints[::10]).max() < 1e-4


def test_the_fig5_tour_covers_half_a_metre_and_several_regions_from_the_neutral_hand():
    case, _, start, waypoints = case_and_path("fig5_baxter_tour")
    np.testing.assert_allclose(waypoints[0], start)
    np.testing.assert_allclose(waypoints[-1], start)  # closed: the passes join up
    assert np.ptp(waypoints, axis=0).max() >= 0.5
    assert len(case.trajectory.params["goals"]) - 2 >= 4  # regions visited besides the start
    assert case.loop.rate_hz == 50.0 and case.loop.num_train_passes == 3 and case.loop.frozen_pass


def test_setpoint_control_commands_one_goal_and_converges_to_it():
    case, _, start, waypoints = case_and_path("fig7_setpoint")
    goal = start + np.asarray(case.trajectory.params["goals"][0])
    assert np.all(waypoints == goal)
    small = replace(
        case,
        trajectory=replace(case.trajectory, params={**case.trajectory.params, "steps_per_goal": 12}),
        model=replace(case.model, params={**case.model.params, "max_iters": 10}),
    )
    errors = run_case(small, 0).errors
    assert errors.size == 12
    assert errors[-3:].max() < 0.5 * errors[0], errors


def test_the_pickup_pauses_at_every_goal():
    case, _, _, waypoints = case_and_path("fig7_pickup")
    steps = case.trajectory.params["steps_per_goal"]
    still = np.all(np.diff(waypoints, axis=0) == 0, axis=1)
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], still.astype(int), [0]]))))[::2]
    assert runs.size == 6 and np.all(runs == steps)  # six pauses of steps_per_goal steps


def test_the_square_passes_through_its_corners():
    case, _, start, waypoints = case_and_path("fig7_square")
    steps = case.trajectory.params["steps_per_goal"]
    corners = start + np.asarray(case.trajectory.params["goals"])
    np.testing.assert_allclose(waypoints[::steps], corners)
    sides = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    np.testing.assert_allclose(sides, 0.3, atol=1e-4)


def test_setpoint_goals_of_the_wrong_dimension_are_refused():
    config = TrajectoryConfig(
        shape="setpoints", center_offset=(0.0, 0.0), params={"goals": [[0.1, 0.0, 0.0]]}
    )
    with pytest.raises(ValueError, match="list of 2-D offsets"):
        build_waypoints(config, np.zeros(2))
