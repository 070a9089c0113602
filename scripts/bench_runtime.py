"""Prediction at control rate while a trainer process learns: the parallel runtime on a Table I case.

Runs the case in the parallel runtime (:func:`solar_gp.teleop.run_parallel_teleop`) at ``--rate`` Hz
and prints the latency of every prediction while the trainer was busy beside it (training passes)
against the frozen pass (trainer stopped), the updates the trainer managed, and the tracking RMSE per
pass beside the sequential loop's on the same case and seed.

    python scripts/bench_runtime.py [--config configs/table1/pentagon.yaml] [--rate 50 100] [--seed 0]
"""

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, run_case

ROOT = Path(__file__).resolve().parent.parent


def latency(seconds: np.ndarray) -> str:
    """Median, 99th percentile and maximum of ``seconds``, in microseconds."""
    median, p99, top = np.percentile(seconds, [50, 99, 100]) * 1e6
    return f"{median:6.0f} {p99:7.0f} {top:7.0f}"


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "table1" / "pentagon.yaml")
    parser.add_argument("--rate", type=float, nargs="+", default=[50.0, 100.0], help="command rates [Hz]")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    case = load_config(TeleopConfig, args.config)
    sequential = run_case(replace(case, loop=replace(case.loop, rate_hz=None)), args.seed)
    print(f"case {case.name}, seed {args.seed}: RMSE per pass [mm], last is frozen")
    print(f"  sequential loop: {np.round(sequential.pass_rmse * 1e3, 2)}, {sequential.num_models[-1]} models")
    print(
        f"{'rate [Hz]':>9s} {'predict [us] while training: median p99 max':>44s} "
        f"{'frozen: median p99 max':>24s} {'updates':>7s} {'update [s]':>10s} {'models':>6s}  RMSE per pass"
    )
    for rate in args.rate:
        result = run_case(replace(case, loop=replace(case.loop, rate_hz=rate)), args.seed)
        training = result.pass_index < result.num_train_passes
        passes = np.round(result.pass_rmse * 1e3, 2)
        print(
            f"{rate:9.0f} {latency(result.predict_seconds[training]):>44s} "
            f"{latency(result.predict_seconds[~training]):>24s} {result.update_steps.size:7d} "
            f"{np.median(result.update_seconds):10.3f} {result.num_models[-1]:6d}  {passes}"
        )


if __name__ == "__main__":
    main()
