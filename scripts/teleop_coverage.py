"""Where a teleoperated scenario's frozen-pass error lies: near the positions trained on, or away from them.

    python scripts/teleop_coverage.py SCENARIO [--seeds 0 1 2] [--radius 0.01] [--jobs 2]
        [--set KEY=VALUE ...] [--agreement]

Runs the scenario's SOLAR-GP case (its defaults, the scenario's own arguments, then ``--set``) once per
seed and splits the frozen pass's waypoints by their distance to the nearest end-effector position the
arm reached during training. Prints per seed: the frozen-pass and first-pass RMSE, the number of
waypoints farther than ``radius`` from every training position, the RMSE over the waypoints within and
beyond it, and the share of the frozen pass's squared error beyond it (all in mm). A first pass that
strays from the path leaves parts of it without training pairs, and the frozen pass is then judged where
the model never saw data.

``--agreement`` prints instead how far the final base model's mean lies from the mixture's at the frozen
pass's waypoints: ``z``, the largest over the outputs of ``|mixture mean - base mean|`` over the base
model's standard deviation of f (in the units the models learn), as its 10 %, 50 % and 90 % quantiles,
and the share of waypoints where the base model is more certain of f than the local model nearest to
them (in the metric ``W``). A base model that agrees with the mixture within its variance (``z`` near 1)
holds the region; one far outside it has forgotten the region and does not know it. A development aid
behind docs/choices.md.
"""

import argparse
import warnings

import numpy as np
from joblib import Parallel, delayed
from scipy.spatial.distance import cdist

from solar_gp.experiment.config import parse_assignments
from solar_gp.experiment.runner import ModelConfig, build_model, run_case
from solar_gp.experiment.scenarios import load_scenarios
from solar_gp.local.partition import log_proximity
from solar_gp.metrics import rmse

QUANTILES = (0.1, 0.5, 0.9)


def run_seed(name, seed, settings):
    """``(result, model)`` of one seed of the teleoperated scenario ``name``'s SOLAR-GP case."""
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    scenario = load_scenarios([name])[0]
    config = ModelConfig("solar", {"num_inducing": scenario.num_inducing, **scenario.solar, **settings})
    solar = build_model(config, seed)
    result = run_case(scenario.teleop.case(scenario.name, config), seed, regressor=solar)
    if not result.frozen_pass:
        raise ValueError(f"{name} has no frozen pass")
    return result, solar


def coverage(name, seed, settings, radius):
    """``(seed, frozen, first pass, number beyond, number of waypoints, RMSE within, RMSE beyond,
    share beyond)`` for one seed of the teleoperated scenario ``name``, from the run's own frozen pass;
    errors in mm."""
    result, _ = run_seed(name, seed, settings)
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


def agreement(name, seed, settings):
    """``(seed, frozen RMSE in mm, the quantiles of z, the share of waypoints where the base model is the
    more certain)`` for one seed of the teleoperated scenario ``name``."""
    result, solar = run_seed(name, seed, settings)
    X = result.targets[result.pass_index == result.num_train_passes]
    mixture = (solar.predict(X)[0] - solar.output_offset) / solar.output_scale
    base_mean, base_var = solar.base_model.predict(X, include_likelihood=False)
    z = np.max(np.abs(mixture - base_mean), axis=1) / np.sqrt(base_var[:, 0])
    nearest = np.argmax(log_proximity(X, solar.centers, solar.W), axis=1)
    local_var = np.stack([m.predict(X, include_likelihood=False)[1][:, 0] for m in solar.local_models])
    base_surer = float(np.mean(base_var[:, 0] < local_var[nearest, np.arange(X.shape[0])]))
    return seed, 1e3 * result.summary()["frozen_rmse"], np.quantile(z, QUANTILES), base_surer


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
    parser.add_argument("--agreement", action="store_true", help="the base model against the mixture")
    args = parser.parse_args()
    if load_scenarios([args.scenario])[0].kind != "teleop":
        parser.error(f"{args.scenario} is not a teleoperated scenario")
    settings = parse_assignments(args.set)
    if args.agreement:
        print_agreement(args.scenario, args.seeds, settings, args.jobs)
        return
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


def print_agreement(name, seeds, settings, jobs):
    """The ``--agreement`` table, a row per seed."""
    rows = Parallel(n_jobs=jobs)(delayed(agreement)(name, seed, settings) for seed in seeds)
    header = " | ".join(f"z {100 * q:g} %" for q in QUANTILES)
    print(f"| seed | frozen | {header} | base model the more certain |")
    print("|---|---|" + "---|" * len(QUANTILES) + "---|")
    for seed, frozen, z, base_surer in rows:
        cells = [f"{frozen:.2f}", *(f"{value:.2f}" for value in z), f"{base_surer:.2f}"]
        print(f"| {seed} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
