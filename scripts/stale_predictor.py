"""Training lag without a clock: a case run sequentially, its predictor held some updates stale.

    python scripts/stale_predictor.py [--config configs/fig5_baxter.yaml] [--stale 0 1 2]
        [--batches 10 50] [--seeds 0 1]

Runs the case in the sequential loop (an update after every ``--batches`` value of pairs, the case's
model and passes) with the robot predicting through the snapshot of ``--stale`` updates ago (0: the
newest, the sequential loop itself; the final snapshot once training stops), and prints the RMSE of
every pass, the local models at the end and the base model's lengthscales. Unlike the parallel
runtime it involves no timing, so a run is the same on any machine: it separates what the lag does to
learning from what the machine's load does. A development aid behind docs/runtime.md ("Stability
under lag").
"""

import argparse
import collections
from dataclasses import replace
from pathlib import Path

import numpy as np

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, build_model, build_robot, case_waypoints, run_options
from solar_gp.teleop import InProcessTrainer, teleoperate
from solar_gp.teleop.loop import prepare_run

ROOT = Path(__file__).resolve().parent.parent


class StaleTrainer:
    """A trainer whose ``snapshot()`` is ``trainer``'s predictor of ``stale`` updates ago (the newest
    once closed); everything else is ``trainer``'s."""

    def __init__(self, trainer, *, stale: int) -> None:
        self._trainer = trainer
        self._history = collections.deque([trainer.snapshot()] * (stale + 1), maxlen=stale + 1)
        self._num_reports = 0
        self._closed = False

    @property
    def reports(self):
        return self._trainer.reports

    def __enter__(self):
        return self

    def __exit__(self, *exc_info) -> None:
        self._closed = True

    def submit(self, X, Y) -> None:
        self._trainer.submit(X, Y)
        for report in self.reports[self._num_reports :]:
            if not report.failed:
                self._history.append(self._trainer.snapshot())
        self._num_reports = len(self.reports)

    def snapshot(self):
        return self._trainer.snapshot() if self._closed else self._history[0]

    def close(self):
        self._closed = True
        return self._trainer.close()


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "fig5_baxter.yaml")
    parser.add_argument("--stale", type=int, nargs="+", default=[0, 1, 2], help="updates the predictor lags")
    parser.add_argument("--batches", type=int, nargs="+", default=[10, 50], help="pairs per update")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    args = parser.parse_args()
    case = load_config(TeleopConfig, args.config)
    print(f"{case.name}, sequential, the predictor held stale; RMSE per pass [mm] (the last frozen)")
    for batch in args.batches:
        for stale in args.stale:
            for seed in args.seeds:
                run = replace(case, loop=replace(case.loop, rate_hz=None, train_every=batch))
                np.random.seed(seed)
                model = build_model(run.model, seed)
                setup = prepare_run(
                    model, build_robot(run.robot), case_waypoints(run), **run_options(run, seed)
                )
                trainer = StaleTrainer(InProcessTrainer(model, train_every=batch), stale=stale)
                result, trained = teleoperate(trainer, setup)
                passes = " ".join(f"{rmse * 1e3:7.2f}" for rmse in result.pass_rmse)
                lengthscales = np.array2string(1.0 / np.sqrt(trained.W), precision=3)
                print(
                    f"batch {batch:3d} stale {stale} seed {seed}: {passes}  models {trained.num_models:3d}  "
                    f"base lengthscales {lengthscales}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
