"""A trainer process killed (SIGKILL) at one point of its work, run as a script by tests/test_faults.py.

    python tests/fault_scenario.py SCENARIO DIRECTORY [restart|exit]

SCENARIO is where the child is killed: ``idle`` (waiting for pairs), ``update`` (inside an update),
``sending`` (while it sends a large snapshot) or ``queued`` (inside an update, with thousands of pairs
queued behind it). Pair i is x = i, so the pairs can be accounted one by one. The script checks that
the fault is raised by the next ``submit`` or ``snapshot``, that every pair is either reported learned
or still pending, and then either restarts the trainer and closes it (``restart``: every pair learned
exactly once) or exits at once (``exit``). It prints one JSON line; the test bounds how long it runs.
"""

import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from solar_gp.teleop import Trainer, TrainerError

DIRECTORY = Path(sys.argv[2])


class Predictor:
    def __init__(self, num_learned, payload=None):
        self.num_learned, self.payload = num_learned, payload

    def predict(self, X):
        return np.full((len(X), 1), float(self.num_learned)), np.ones((len(X), 1))


class Model:
    """Learns pair indices; hangs in ``update`` while DIRECTORY/hang exists (once it has learned some),
    and makes 40 MB snapshots while DIRECTORY/big exists."""

    input_dim = output_dim = num_models = 1
    is_initialized = True

    def __init__(self):
        self.rows = []

    def update(self, X, Y):
        if self.rows and (DIRECTORY / "hang").exists():
            (DIRECTORY / "updating").touch()
            time.sleep(600)
        self.rows.extend(X[:, 0].astype(int).tolist())

    def predict(self, X):
        return self.snapshot().predict(X)

    def snapshot(self):
        if self.rows and (DIRECTORY / "big").exists():
            (DIRECTORY / "sending").touch()
            return Predictor(len(self.rows), np.zeros(5_000_000))
        return Predictor(len(self.rows))


def wait_for(condition, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise SystemExit("timed out waiting")
        time.sleep(0.01)


def submit(trainer, first, count):
    for i in range(first, first + count):
        trainer.submit([[float(i)]], [[0.0]])
    return first + count


def main():
    scenario, ending = sys.argv[1], sys.argv[3]
    trainer = Trainer(Model(), min_batch=10, start_method="fork")
    submitted = submit(trainer, 0, 10)
    wait_for(lambda: trainer.snapshot().num_learned == 10)
    if scenario == "idle":
        submitted = submit(trainer, submitted, 5)
        time.sleep(0.3)
    elif scenario == "update":
        (DIRECTORY / "hang").touch()
        submitted = submit(trainer, submitted, 10)
        wait_for((DIRECTORY / "updating").exists)
    elif scenario == "sending":
        (DIRECTORY / "big").touch()
        submitted = submit(trainer, submitted, 10)
        wait_for((DIRECTORY / "sending").exists)
        time.sleep(0.5)
    elif scenario == "queued":
        (DIRECTORY / "hang").touch()
        submitted = submit(trainer, submitted, 10)
        wait_for((DIRECTORY / "updating").exists)
        submitted = submit(trainer, submitted, 5000)
    os.kill(trainer.pid, signal.SIGKILL)
    time.sleep(0.2)
    try:
        submit(trainer, submitted, 1) if scenario == "queued" else trainer.snapshot()
    except TrainerError as err:
        error = str(err)
    else:
        raise SystemExit("the dead trainer was not noticed")
    if scenario == "queued":
        submitted += 1
    learned = sorted(i for report in trainer.reports for i in report.learned)
    pending = trainer.pending()[0][:, 0].astype(int).tolist()
    assert sorted(learned + pending) == list(range(submitted)), "a pair was lost or counted twice"
    record = {
        "error": error,
        "learned": len(learned),
        "pending": len(pending),
        "served": trainer.last_snapshot.num_learned,
    }
    if ending == "restart":
        for name in ("hang", "big"):
            (DIRECTORY / name).unlink(missing_ok=True)
        trainer.restart()
        model = trainer.close(timeout=60)
        record["final_rows"] = sorted(model.rows) == list(range(submitted)) and len(model.rows) == submitted
    print(json.dumps(record))


if __name__ == "__main__":
    main()
