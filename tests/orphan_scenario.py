"""A control process that starts a Trainer and waits, run as a script by tests/test_faults.py.

    python tests/orphan_scenario.py START_METHOD

It prints the trainer process's pid once the trainer has answered (its first snapshot), then sleeps
until it is killed. The test kills it with SIGKILL and checks that the trainer process exits too.
"""

import sys
import time

import numpy as np

from solar_gp.teleop import Trainer


class Model:
    """The smallest streaming regressor the trainer accepts."""

    input_dim = output_dim = num_models = 1
    is_initialized = True

    def update(self, X, Y):
        pass

    def predict(self, X):
        return np.zeros((len(X), 1)), np.ones((len(X), 1))


if __name__ == "__main__":
    trainer = Trainer(Model(), min_batch=1, start_method=sys.argv[1])
    trainer.submit(np.zeros((1, 1)), np.zeros((1, 1)))
    while not trainer.reports:  # the child is up and learning
        trainer.snapshot()
        time.sleep(0.05)
    print(trainer._process.pid, flush=True)
    time.sleep(600)
