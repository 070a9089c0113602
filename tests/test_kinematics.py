"""Tests for DH chains, planar and 3-D n-link arms, and locked-joint arms."""

import numpy as np
import pytest

from solar_gp.robots.kinematics import DHRow, LockedJointArm, PlanarArm, SerialArm, spatial_arm


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def planar_closed_form(link_lengths, q):
    """x = sum_i l_i cos(q_1 + ... + q_i), y likewise with sin, written as an explicit loop."""
    positions = np.zeros((q.shape[0], 2))
    for n, row in enumerate(q):
        angle = 0.0
        for length, joint in zip(link_lengths, row):
            angle += joint
            positions[n] += length * np.array([np.cos(angle), np.sin(angle)])
    return positions


def elbow_closed_form(link_length, q):
    """Base yaw q1, then pitch joints in the vertical plane at azimuth q1."""
    pitch = np.cumsum(q[:, 1:], axis=1)
    radial = link_length * np.cos(pitch).sum(axis=1)
    height = link_length * np.sin(pitch).sum(axis=1)
    return np.column_stack([radial * np.cos(q[:, 0]), radial * np.sin(q[:, 0]), height])


@pytest.mark.parametrize("num_links", [1, 3, 4, 6])
def test_planar_fk_matches_closed_form(rng, num_links):
    lengths = rng.uniform(0.1, 0.5, size=num_links)
    arm = PlanarArm(lengths)
    q = rng.uniform(-np.pi, np.pi, size=(40, num_links))
    np.testing.assert_allclose(arm.fk(q), planar_closed_form(lengths, q), atol=1e-12)
    assert arm.workspace_dim == 2 and arm.num_joints == num_links


@pytest.mark.parametrize(
    ("q", "expected"),
    [([0.0, 0.0], [2.0, 0.0]), ([np.pi / 2, 0.0], [0.0, 2.0]), ([0.0, np.pi / 2], [1.0, 1.0])],
)
def test_planar_two_link_hand_poses(q, expected):
    position = PlanarArm([1.0, 1.0]).fk(q)
    assert position.shape == (1, 2)
    np.testing.assert_allclose(position[0], expected, atol=1e-12)


def test_planar_arm_equals_dh_chain_with_parallel_axes(rng):
    lengths = [0.4, 0.3, 0.2, 0.1]
    q = rng.uniform(-np.pi, np.pi, size=(25, 4))
    spatial = SerialArm([DHRow(a=length, d=0.0, alpha=0.0) for length in lengths]).fk(q)
    np.testing.assert_allclose(spatial[:, :2], PlanarArm(lengths).fk(q), atol=1e-12)
    np.testing.assert_allclose(spatial[:, 2], 0.0, atol=1e-12)


def test_single_dh_row_by_hand():
    arm = SerialArm([DHRow(a=0.3, d=0.2, alpha=0.7, theta_offset=0.1)])
    q = np.array([[0.0], [1.2], [-2.0]])
    expected = np.column_stack([0.3 * np.cos(q[:, 0] + 0.1), 0.3 * np.sin(q[:, 0] + 0.1), np.full(3, 0.2)])
    np.testing.assert_allclose(arm.fk(q), expected, atol=1e-12)


def test_twist_carries_the_next_link_out_of_plane():
    arm = SerialArm([DHRow(a=0.0, d=0.0, alpha=np.pi / 2), DHRow(a=1.0, d=0.0, alpha=0.0)])
    np.testing.assert_allclose(arm.fk([0.0, np.pi / 2]), [[0.0, 0.0, 1.0]], atol=1e-12)


def test_base_transform_moves_and_turns_the_chain(rng):
    yaw = 0.6
    base = np.eye(4)
    base[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    base[:3, 3] = [0.1, -0.2, 0.3]
    rows = [DHRow(0.2, 0.1, np.pi / 2), DHRow(0.3, 0.0, -np.pi / 2, 0.4)]
    q = rng.uniform(-np.pi, np.pi, size=(10, 2))
    expected = SerialArm(rows).fk(q) @ base[:3, :3].T + base[:3, 3]
    np.testing.assert_allclose(SerialArm(rows, base=base).fk(q), expected, atol=1e-12)


@pytest.mark.parametrize("num_links", [3, 6])
def test_spatial_arm_matches_elbow_closed_form(rng, num_links):
    arm = spatial_arm(num_links, reach=1.2)
    q = rng.uniform(-np.pi, np.pi, size=(40, num_links))
    np.testing.assert_allclose(arm.fk(q), elbow_closed_form(1.2 / (num_links - 1), q), atol=1e-12)


@pytest.mark.parametrize("num_links", [3, 6])
def test_spatial_arm_reach_is_a_tight_bound(rng, num_links):
    arm = spatial_arm(num_links)
    q = rng.uniform(-np.pi, np.pi, size=(500, num_links))
    assert arm.workspace_dim == 3 and arm.reach == pytest.approx(1.0)
    assert np.all(np.linalg.norm(arm.fk(q), axis=1) <= arm.reach + 1e-12)
    np.testing.assert_allclose(arm.fk(np.zeros(num_links)), [[1.0, 0.0, 0.0]], atol=1e-12)


def test_clip_keeps_shape_and_respects_limits():
    arm = PlanarArm([1.0, 1.0], limits=[[-1.0, 1.0], [0.0, 2.0]])
    np.testing.assert_allclose(arm.clip([3.0, -1.0]), [1.0, 0.0])
    np.testing.assert_allclose(arm.clip([[0.5, 2.5], [-4.0, 1.0]]), [[0.5, 2.0], [-1.0, 1.0]])


def test_jitter_is_uniform_within_degrees_and_seeded():
    arm = spatial_arm(3)
    q0 = np.array([0.2, -0.4, 1.0])
    samples = arm.jitter(q0, 400, 3.0, np.random.default_rng(0))
    offsets = samples - q0
    half_width = np.deg2rad(3.0)
    assert samples.shape == (400, 3)
    assert np.all(np.abs(offsets) <= half_width)
    assert np.all(offsets.max(axis=0) > 0.95 * half_width) and np.all(
        offsets.min(axis=0) < -0.95 * half_width
    )
    np.testing.assert_array_equal(samples, arm.jitter(q0, 400, 3.0, np.random.default_rng(0)))


def test_jitter_is_clipped_at_the_limits():
    arm = PlanarArm([1.0, 1.0], limits=[[-1.0, 1.0], [-1.0, 1.0]])
    samples = arm.jitter([1.0, 0.0], 200, 10.0, np.random.default_rng(0))
    assert np.all(samples[:, 0] <= 1.0) and np.any(samples[:, 0] == 1.0)
    assert np.all(samples[:, 0] >= 1.0 - np.deg2rad(10.0))


def test_locked_joint_arm_inserts_the_pose(rng):
    full = PlanarArm([0.5, 0.4, 0.3])
    pose = np.array([0.0, 0.7, 0.0])
    arm = LockedJointArm(full, ["q3", "q1"], pose)
    q = rng.uniform(-1.0, 1.0, size=(15, 2))
    expected = full.fk(np.column_stack([q[:, 1], np.full(15, 0.7), q[:, 0]]))
    np.testing.assert_allclose(arm.fk(q), expected, atol=1e-12)
    assert arm.num_joints == 2 and arm.joint_names == ("q3", "q1") and arm.workspace_dim == 2
    np.testing.assert_allclose(arm.active_pose, [0.0, 0.0])


def test_arm_state_is_read_only_and_does_not_alias_the_caller():
    lengths, limits = np.array([1.0, 2.0]), np.array([[-1.0, 1.0], [-2.0, 2.0]])
    arm = PlanarArm(lengths, limits)
    with pytest.raises(ValueError):
        arm.joint_limits[0, 0] = 5.0
    with pytest.raises(ValueError):
        arm.link_lengths[0] = 5.0
    lengths[0], limits[0, 0] = 9.0, -9.0
    assert arm.link_lengths[0] == 1.0 and arm.joint_limits[0, 0] == -1.0


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: PlanarArm([1.0, 0.0]), "link_lengths must all be positive"),
        (lambda: PlanarArm([1.0, -0.5]), "link_lengths must all be positive"),
        (lambda: PlanarArm([1.0, np.nan]), "link_lengths contains NaN"),
        (lambda: PlanarArm([]), "link_lengths must be a non-empty"),
        (lambda: PlanarArm([1.0], limits=[[1.0, 1.0]]), "low < high"),
        (lambda: PlanarArm([1.0], limits=[1.0, 2.0]), r"limits must have shape \(num_joints, 2\)"),
        (lambda: PlanarArm([1.0, 1.0], limits=[[0.0, 1.0]]), "limits has 1 rows but there are 2 links"),
        (lambda: SerialArm([(0.1, 0.2)]), "dh_rows must be rows of"),
        (lambda: SerialArm([(0.1, 0.2, np.nan)]), "dh_rows contains NaN"),
        (lambda: SerialArm([(0.1, 0.2, 0.0)], base=np.eye(3)), "base must be a 4 x 4"),
        (lambda: SerialArm([(0.1, 0.2, 0.0)], base=2 * np.eye(4)), "base must be a rigid transform"),
        (lambda: SerialArm([(0.1, 0.2, 0.0)], joint_names=["a", "b"]), "joint_names must be 1 distinct"),
        (lambda: spatial_arm(1), "num_links must be an integer >= 2"),
        (lambda: spatial_arm(3, reach=0.0), "reach must be positive"),
        (lambda: LockedJointArm(PlanarArm([1.0, 1.0]), ["q9"], [0.0, 0.0]), "active_joints must be"),
        (lambda: LockedJointArm(PlanarArm([1.0, 1.0]), ["q1", "q1"], [0.0, 0.0]), "active_joints must be"),
        (lambda: LockedJointArm(PlanarArm([1.0, 1.0]), ["q1"], [0.0]), r"pose must have shape \(2,\)"),
        (lambda: LockedJointArm(PlanarArm([1.0, 1.0]), ["q1"], [0.0, 4.0]), "outside the joint limits"),
    ],
)
def test_rejects_bad_construction(build, message):
    with pytest.raises(ValueError, match=message):
        build()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda arm: arm.fk(np.zeros((4, 2))), r"q must have shape \(N, 3\)"),
        (lambda arm: arm.fk(np.zeros((2, 2, 3))), r"q must have shape \(N, 3\)"),
        (lambda arm: arm.fk([0.0, np.nan, 0.0]), "q contains NaN"),
        (lambda arm: arm.clip(np.zeros(2)), "q must have 3 columns"),
        (lambda arm: arm.jitter(np.zeros(2), 5), r"q0 must have shape \(3,\)"),
        (lambda arm: arm.jitter(np.zeros(3), 0), "n must be an integer >= 1"),
        (lambda arm: arm.jitter(np.zeros(3), 5, -1.0), "degrees must be finite and non-negative"),
    ],
)
def test_rejects_bad_calls(call, message):
    with pytest.raises(ValueError, match=message):
        call(spatial_arm(3))


def test_beyond_reach_measures_from_the_base_origin():
    planar = PlanarArm([0.5, 0.5])
    assert planar.beyond_reach([[0.99, 0.0], [0.0, 1.01]]).tolist() == [False, True]
    base = np.eye(4)
    base[:3, 3] = [1.0, 2.0, 3.0]
    arm = SerialArm([(0.5, 0.0, 0.0)], base=base)
    np.testing.assert_array_equal(arm.base_origin, [1.0, 2.0, 3.0])
    assert arm.beyond_reach([[1.4, 2.0, 3.0], [1.6, 2.0, 3.0]]).tolist() == [False, True]
    with pytest.raises(ValueError, match="positions must be N x 3"):
        arm.beyond_reach([[0.0, 0.0]])
