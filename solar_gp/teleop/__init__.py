"""Teleoperation: the loop in which a learner drives a robot along commanded paths and learns from it.

``loop`` holds the one teleoperation loop and :func:`run_teleop`, the sequential simulation (predict,
move, record, train in turn; Table I); ``trainers`` what learns (the trainer interface, the in-process
trainer, update budgets); ``runtime`` the trainer process and :func:`run_parallel_teleop` (prediction
at a fixed rate while the trainer learns beside it; Fig. 5). See docs/runtime.md.
"""

from solar_gp.teleop.loop import TeleopResult, TrainerFault, run_teleop, teleoperate
from solar_gp.teleop.runtime import Trainer, run_parallel_teleop
from solar_gp.teleop.trainers import InProcessTrainer, TrainerError, UpdateBudget, UpdateReport

__all__ = [
    "InProcessTrainer",
    "TeleopResult",
    "Trainer",
    "TrainerError",
    "TrainerFault",
    "UpdateBudget",
    "UpdateReport",
    "run_parallel_teleop",
    "run_teleop",
    "teleoperate",
]
