"""Teleoperation: the loop in which a learner drives a robot along commanded paths and learns from it.

``loop`` holds the sequential simulation (predict, move, record, train in turn; Table I, Fig. 5).
"""

from solar_gp.teleop.loop import TeleopResult, run_teleop

__all__ = ["TeleopResult", "run_teleop"]
