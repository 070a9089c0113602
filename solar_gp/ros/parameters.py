"""The ROS parameters of the nodes and their defaults, taken from a teleoperation config.

Every topic name, rate and threshold of a node is a ROS parameter, declared with the default below
(``--ros-args -p name:=value`` or a parameter file sets it at start; ``--ros-args -r from:=to`` remaps a
topic as usual). Defaults that describe the robot or the learner come from the
:class:`~solar_gp.experiment.runner.TeleopConfig` the node is started with (see docs/ros.md).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from rclpy.node import Node

from ..experiment.runner import TeleopConfig, build_robot

__all__ = [
    "DEFAULT_RATE_HZ",
    "TOPICS",
    "declare",
    "predictor_defaults",
    "robot_defaults",
    "sim_arm_defaults",
    "trainer_defaults",
]

DEFAULT_RATE_HZ = 50.0
"""The command and measurement rate when the config sets none (``loop.rate_hz``) [Hz]."""

TOPICS = {
    "target_topic": "solar_gp/target",
    "joint_command_topic": "solar_gp/joint_command",
    "joint_states_topic": "joint_states",
    "reached_topic": "solar_gp/reached",
    "snapshot_topic": "solar_gp/snapshot",
    "predictor_status_topic": "solar_gp/predictor_status",
    "trainer_status_topic": "solar_gp/trainer_status",
}
"""The default topic of each topic parameter (relative names: a node's namespace prefixes them)."""


def robot_defaults(config: TeleopConfig) -> dict:
    """The joints every node agrees on: names and limits [rad] of the config's arm."""
    robot = build_robot(config.robot)
    return {
        "joint_names": list(robot.joint_names),
        "joint_lower_limits": robot.joint_limits[:, 0].tolist(),
        "joint_upper_limits": robot.joint_limits[:, 1].tolist(),
        "workspace_dim": robot.workspace_dim,
        "frame_id": "base",
    }


def predictor_defaults(config: TeleopConfig) -> dict:
    """Parameters of :class:`~solar_gp.ros.predictor.PredictorNode`."""
    lowpass = config.loop.lowpass_coefficient
    return {
        **robot_defaults(config),
        **_topics("target_topic", "joint_command_topic", "snapshot_topic", "predictor_status_topic"),
        "lowpass_coefficient": 1.0 if lowpass is None else lowpass,
        "max_command_age": 0.5,
        "max_snapshot_age": 30.0,
        "status_rate_hz": 2.0,
    }


def trainer_defaults(config: TeleopConfig) -> dict:
    """Parameters of :class:`~solar_gp.ros.trainer.TrainerNode`."""
    rate_hz = config.loop.rate_hz or DEFAULT_RATE_HZ
    return {
        **robot_defaults(config),
        **_topics(
            "joint_states_topic",
            "reached_topic",
            "joint_command_topic",
            "snapshot_topic",
            "trainer_status_topic",
        ),
        "learning": True,
        "min_batch": config.loop.train_every,
        "num_init": config.loop.num_init,
        "init_jitter_degrees": config.loop.init_jitter_degrees,
        "babble": True,
        "babble_rate_hz": rate_hz,
        "pair_tolerance": 0.5 / rate_hz,
        "max_message_age": 1.0,
        "min_joint_change": 1e-4,
        "checkpoint_path": "",
        "max_restarts": config.loop.max_restarts,
        "seed": config.seeds[0],
        "poll_rate_hz": 20.0,
        "status_rate_hz": 2.0,
    }


def sim_arm_defaults(config: TeleopConfig) -> dict:
    """Parameters of :class:`~solar_gp.ros.sim_arm.SimArmNode`."""
    return {
        **robot_defaults(config),
        **_topics("joint_command_topic", "joint_states_topic", "reached_topic"),
        "initial_positions": [float(q) for q in config.q0],
        "rate_hz": config.loop.rate_hz or DEFAULT_RATE_HZ,
    }


def declare(node: Node, defaults: dict) -> SimpleNamespace:
    """Declare ``defaults`` as the node's parameters; their values (as set at start) by name."""
    for name, value in defaults.items():
        node.declare_parameter(name, value)
    values = SimpleNamespace(**{name: node.get_parameter(name).value for name in defaults})
    num_joints = len(values.joint_names)
    limits = np.array([values.joint_lower_limits, values.joint_upper_limits], dtype=float).T
    if limits.shape != (num_joints, 2) or np.any(limits[:, 0] >= limits[:, 1]):
        raise ValueError(
            f"joint_lower_limits and joint_upper_limits must hold {num_joints} values each, lower < upper"
        )
    values.joint_limits = limits
    return values


def _topics(*names: str) -> dict:
    return {name: TOPICS[name] for name in names}
