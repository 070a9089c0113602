"""Tests for Baxter's left arm against the reference poses of docs/experiments.md."""

import numpy as np
import pytest

from solar_gp.robots.baxter import BAXTER_JOINT_LIMITS, BAXTER_JOINT_NAMES, BAXTER_NEUTRAL, baxter_left_arm

ZERO_POSE_HAND = [0.79741, 0.99241, 0.32098]
NEUTRAL_HAND = [0.63389, 0.82889, 0.21931]
TABLE_LIMITS = {
    "s0": (-1.70168, 1.70168),
    "s1": (-2.147, 1.047),
    "e0": (-3.05418, 3.05418),
    "e1": (-0.05, 2.618),
    "w0": (-3.059, 3.059),
    "w1": (-1.5708, 2.094),
    "w2": (-3.059, 3.059),
}


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture
def full_arm():
    return baxter_left_arm(BAXTER_JOINT_NAMES)


@pytest.mark.parametrize(
    ("pose", "expected"), [(np.zeros(7), ZERO_POSE_HAND), (BAXTER_NEUTRAL, NEUTRAL_HAND)]
)
def test_left_hand_matches_reference_positions(full_arm, pose, expected):
    np.testing.assert_allclose(full_arm.fk(pose)[0], expected, atol=1e-4)


def test_default_arm_learns_four_joints_from_neutral():
    arm = baxter_left_arm()
    assert arm.num_joints == 4 and arm.workspace_dim == 3
    assert arm.joint_names == ("s0", "s1", "e1", "w1")
    np.testing.assert_allclose(arm.active_pose, [0.0, -0.55, 0.75, 1.26])
    np.testing.assert_allclose(arm.fk(arm.active_pose)[0], NEUTRAL_HAND, atol=1e-4)


@pytest.mark.parametrize("active", [("s0", "s1", "e1", "w1"), ("w2", "e0"), BAXTER_JOINT_NAMES])
def test_joint_limits_come_from_the_table(active):
    np.testing.assert_array_equal(baxter_left_arm(active).joint_limits, [TABLE_LIMITS[j] for j in active])


def test_active_columns_follow_the_given_order(full_arm, rng):
    arm = baxter_left_arm(("w1", "s0"))
    q = rng.uniform(-0.5, 0.5, size=(10, 2))
    full = np.tile(BAXTER_NEUTRAL, (10, 1))
    full[:, 5], full[:, 0] = q[:, 0], q[:, 1]
    np.testing.assert_allclose(arm.fk(q), full_arm.fk(full), atol=1e-12)
    np.testing.assert_allclose(arm.expand(q), full)


def test_fixed_mapping_overrides_neutral_for_named_joints(full_arm, rng):
    arm = baxter_left_arm(fixed={"e0": 0.4, "w2": -1.0})
    q = arm.jitter(arm.active_pose, 8, 5.0, rng)
    full = np.tile(BAXTER_NEUTRAL, (8, 1))
    full[:, [0, 1, 3, 5]] = q
    full[:, 2], full[:, 6] = 0.4, -1.0
    np.testing.assert_allclose(arm.fk(q), full_arm.fk(full), atol=1e-12)


def test_fixed_full_pose_holds_every_locked_joint():
    arm = baxter_left_arm(("s0", "s1"), fixed=np.zeros(7))
    np.testing.assert_allclose(arm.fk([0.0, 0.0])[0], ZERO_POSE_HAND, atol=1e-4)


def test_gripper_frame_lies_five_centimetres_past_the_hand(rng):
    hand, gripper = baxter_left_arm(), baxter_left_arm(gripper=True)
    q = hand.jitter(hand.active_pose, 50, 30.0, rng)
    np.testing.assert_allclose(np.linalg.norm(gripper.fk(q) - hand.fk(q), axis=1), 0.05, atol=1e-12)


def test_jitter_around_neutral_stays_within_limits(rng):
    arm = baxter_left_arm()
    q = arm.jitter(arm.active_pose, 25, 3.0, rng)
    assert q.shape == (25, 4)
    assert np.all((q >= arm.joint_limits[:, 0]) & (q <= arm.joint_limits[:, 1]))
    assert np.all(np.abs(q - arm.active_pose) <= np.deg2rad(3.0))


def test_module_constants_are_read_only():
    assert BAXTER_JOINT_LIMITS.shape == (7, 2)
    with pytest.raises(ValueError):
        BAXTER_NEUTRAL[0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"active_joints": ("s0", "x9")}, "active_joints must be distinct names"),
        ({"active_joints": ("s0", "s0")}, "active_joints must be distinct names"),
        ({"active_joints": ()}, "active_joints must be distinct names"),
        ({"fixed": {"s0": 0.1}}, "fixed may only name locked joints"),
        ({"fixed": {"elbow": 0.1}}, "fixed may only name locked joints"),
        ({"fixed": {"e0": 4.0}}, "outside the joint limits"),
        ({"fixed": np.zeros(6)}, r"pose must have shape \(7,\)"),
    ],
)
def test_rejects_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        baxter_left_arm(**kwargs)
