"""Teleoperation: the loop in which a learner drives a robot along commanded paths and learns from it.

``loop`` holds the sequential simulation (predict, move, record, train in turn; Table I); ``runtime``
the parallel one (prediction at a fixed rate while a trainer process learns beside it; Fig. 5).
"""

from solar_gp.teleop.loop import TeleopResult, run_teleop
from solar_gp.teleop.runtime import Trainer, TrainerError, UpdateReport, run_parallel_teleop

__all__ = ["TeleopResult", "Trainer", "TrainerError", "UpdateReport", "run_parallel_teleop", "run_teleop"]
