"""Where a teleoperated scenario's frozen-pass error lies: near the positions trained on, or away from them.

    python scripts/teleop_coverage.py SCENARIO [--seeds 0 1 2] [--radius 0.01] [--jobs 2]
        [--set KEY=VALUE ...]

Runs the scenario's SOLAR-GP case (its defaults, the scenario's own arguments, then ``--set``) once per
seed and splits the frozen pass's waypoints by their distance to the nearest end-effector position the
arm reached during training. Prints per seed: the frozen-pass and first-pass RMSE, the number of
waypoints farther than ``radius`` from every training position, the RMSE over the waypoints within and
beyond it, and the share of the frozen pass's squared error beyond it (all in mm). A first pass that
strays from the path leaves parts of it without training pairs, and the frozen pass is then judged where
the model never saw data. A development aid behind docs/choices.md.
"""

import argparse
import warnings

import numpy as np
from joblib import Parallel, delayed
from scipy.spatial.distance import cdist

from solar_gp.experiment.config import parse_assignments
from solar_gp.experiment.runner import ModelConfig, build_model, run_case
from solar_gp.experiment.scenarios import load_scenarios
from solar_gp.metrics import rmse


def coverage(name, seed, settings, radius):
    """``(seed, frozen, first pass, number beyond, number of waypoints, RMSE within, RMSE beyond,
    share beyond)`` for one seed of the teleoperated scenario ``name``, from the run's own frozen pass;
    errors in mm."""
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    scenario = load_scenarios([name])[0]
    config = ModelConfig("solar", {"num_inducing": scenario.num_inducing, **scenario.solar, **settings})
    result = run_case(scenario.teleop.case(scenario.name, config), seed, regressor=build_model(config, seed))
    if not result.frozen_pass:
        raise ValueError(f"{name} has no frozen pass to split")
    frozen = result.pass_index == result.num_train_passes
    errors = 1e3 * result.errors[frozen]
    trained = result.reached[result.pass_index < result.num_train_passes]
    beyond = cdist(result.targets[frozen], trained).min(axis=1) > radius
    summary = result.summary()
    return (
        seed,
        1e3 * summary["frozen_rmse"],
        1e3 * summary["first_pass_rmse"],
        int(beyond.sum()),
        beyond.size,
        _rmse(errors[~beyond]),
        _rmse(errors[beyond]),
        float(np.sum(errors[beyond] ** 2) / np.sum(errors**2)),
    )


def _rmse(errors):
    """:func:`~solar_gp.metrics.rmse`, NaN over no waypoints."""
    return rmse(errors) if errors.size else float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--radius", type=float, default=0.01, help="metres (default 0.01)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE", help="SolarGP options")
    args = parser.parse_args()
    if load_scenarios([args.scenario])[0].kind != "teleop":
        parser.error(f"{args.scenario} is not a teleoperated scenario")
    settings = parse_assignments(args.set)
    rows = Parallel(n_jobs=args.jobs)(
        delayed(coverage)(args.scenario, seed, settings, args.radius) for seed in args.seeds
    )
    mm = 1e3 * args.radius
    print(f"| seed | frozen | first pass | beyond {mm:g} mm | RMSE within | RMSE beyond | share beyond |")
    print("|---|---|---|---|---|---|---|")
    for seed, frozen, first, num_beyond, num, within, far, share in rows:
        cells = [f"{frozen:.2f}", f"{first:.1f}", f"{num_beyond}/{num}"]
        cells += [f"{within:.2f}", f"{far:.2f}", f"{share:.2f}"]
        print(f"| {seed} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
