"""Stability under training lag: the Fig. 5 task with the trainer slowed artificially.

Runs configs/fig5_baxter.yaml in the parallel runtime (:func:`solar_gp.teleop.run_parallel_teleop`)
with the trainer slowed by each ``--factors`` value (after each update the trainer process sleeps
``factor - 1`` times the update's duration, so it learns ``factor`` times slower; 1 is unslowed), with
and without an update budget (``--max-pairs`` pairs per update at most, iterations cut to keep an
update near ``--budget-seconds``), and prints the frozen-pass RMSE, the model count, the updates and
their median duration, and the pairs left pending at the end of the last training pass.

    python scripts/bench_lag.py [--factors 1 2 4 8] [--seeds 0] [--num-points 400] [--passes 3]
        [--mode budget none] [--max-pairs 25] [--budget-seconds 0.5]
"""

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from solar_gp.experiment.config import load_config
from solar_gp.experiment.runner import TeleopConfig, build_model, build_robot, build_waypoints
from solar_gp.teleop import UpdateBudget, run_parallel_teleop

ROOT = Path(__file__).resolve().parent.parent


def run(case: TeleopConfig, seed: int, factor: float, budget: UpdateBudget | None):
    """One run of ``case``: ``(result, seconds of the whole run)``."""
    robot = build_robot(case.robot)
    q0 = np.asarray(case.q0, dtype=float)
    waypoints = build_waypoints(case.trajectory, robot.fk(q0[np.newaxis, :])[0])
    np.random.seed(seed)
    model = build_model(case.model, seed)
    loop = case.loop
    start = time.perf_counter()
    result, _ = run_parallel_teleop(
        model,
        robot,
        waypoints,
        q0=q0,
        rate_hz=loop.rate_hz,
        num_init=loop.num_init,
        init_jitter_degrees=loop.init_jitter_degrees,
        min_batch=loop.train_every,
        budget=budget,
        num_train_passes=loop.num_train_passes,
        slowdown=factor,
        rng=seed,
    )
    return result, time.perf_counter() - start


def main():
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=formatter)
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "fig5_baxter.yaml")
    parser.add_argument("--factors", type=float, nargs="+", default=[1.0, 2.0, 4.0, 8.0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--num-points", type=int, default=None, help="waypoints per pass (the config's)")
    parser.add_argument("--passes", type=int, default=None, help="training passes (the config's)")
    parser.add_argument("--mode", nargs="+", choices=["budget", "none"], default=["budget", "none"])
    parser.add_argument("--max-pairs", type=int, default=25)
    parser.add_argument("--budget-seconds", type=float, default=0.5)
    args = parser.parse_args()
    case = load_config(TeleopConfig, args.config)
    if args.num_points is not None:
        case = replace(case, trajectory=replace(case.trajectory, num_points=args.num_points))
    if args.passes is not None:
        case = replace(case, loop=replace(case.loop, num_train_passes=args.passes))
    budgets = {
        "budget": UpdateBudget(max_pairs=args.max_pairs, seconds=args.budget_seconds),
        "none": None,
    }
    print(
        f"{case.name}: {case.trajectory.num_points} waypoints x {case.loop.num_train_passes} training passes "
        f"at {case.loop.rate_hz:g} Hz; budget = {args.max_pairs} pairs, {args.budget_seconds:g} s per update"
    )
    print(
        f"{'mode':>6s} {'slowdown':>8s} {'seed':>4s} {'frozen [mm]':>11s} {'last train [mm]':>15s} "
        f"{'models':>6s} {'updates':>7s} {'median update [s]':>17s} {'faults':>6s} {'run [s]':>7s}"
    )
    for mode in args.mode:
        for factor in args.factors:
            for seed in args.seeds:
                result, seconds = run(case, seed, factor, budgets[mode])
                summary = result.summary()
                print(
                    f"{mode:>6s} {factor:8g} {seed:4d} {summary['frozen_rmse'] * 1e3:11.2f} "
                    f"{summary['last_train_pass_rmse'] * 1e3:15.2f} {summary['num_models']:6d} "
                    f"{summary['num_updates']:7d} {summary['median_update_seconds']:17.3f} "
                    f"{len(result.faults):6d} {seconds:7.1f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
