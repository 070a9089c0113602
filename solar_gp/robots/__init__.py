"""Simulated robots and commanded paths: where the learner's experience comes from.

``kinematics`` holds DH chains and planar / 3-D n-link arms, ``baxter`` Baxter's left arm,
``trajectories`` the tester's waypoint paths (Table I, Fig. 5, Fig. 7).
"""

from solar_gp.robots.baxter import BAXTER_JOINT_LIMITS, BAXTER_JOINT_NAMES, BAXTER_NEUTRAL, baxter_left_arm
from solar_gp.robots.kinematics import Arm, DHRow, LockedJointArm, PlanarArm, SerialArm, spatial_arm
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

__all__ = [
    "BAXTER_JOINT_LIMITS",
    "BAXTER_JOINT_NAMES",
    "BAXTER_NEUTRAL",
    "TRAJECTORIES",
    "Arm",
    "DHRow",
    "LockedJointArm",
    "PlanarArm",
    "SerialArm",
    "baxter_left_arm",
    "circle",
    "helix",
    "make_trajectory",
    "pentagon",
    "rectangle",
    "setpoints",
    "spatial_arm",
    "spiral",
    "star",
    "tour",
    "triangle",
]
