"""How far the base model's mean lies from the mixture's, in its own standard deviations, on a frozen pass.

    python scripts/probe_agreement.py SCENARIO [--seeds 0 1 2] [--jobs 2] [--set KEY=VALUE ...]

Runs the teleoperated scenario's SOLAR-GP case (its defaults, the scenario's own arguments, then
``--set``) once per seed and, at the frozen pass's waypoints, compares the final model's mixture with its
base model: ``z``, the largest over the outputs of ``|mixture mean - base mean|`` over the base model's
standard deviation of f (both in the units the models learn), and how often the base model is more
certain of f than the local model nearest to the waypoint (in the metric ``W``). Prints per seed the
frozen-pass RMSE (mm), the 10 %, 50 % and 90 % quantiles of ``z``, and that share. A base model that
agrees with the mixture within its variance (``z`` near 1) holds the region; one far outside it (``z``
of 5 or more) has forgotten the region and does not know it. A development aid behind docs/choices.md.
"""

import argparse
import warnings

import numpy as np
from joblib import Parallel, delayed

from solar_gp.experiment.config import parse_assignments
from solar_gp.experiment.runner import ModelConfig, build_model, run_case
from solar_gp.experiment.scenarios import load_scenarios

QUANTILES = (0.1, 0.5, 0.9)


def agreement(name, seed, settings):
    """``(seed, frozen RMSE in mm, quantiles of z, share of waypoints where the base model is the more
    certain)`` for one seed of the teleoperated scenario ``name``."""
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    scenario = load_scenarios([name])[0]
    config = ModelConfig("solar", {"num_inducing": scenario.num_inducing, **scenario.solar, **settings})
    solar = build_model(config, seed)
    result = run_case(scenario.teleop.case(scenario.name, config), seed, regressor=solar)
    if not result.frozen_pass:
        raise ValueError(f"{name} has no frozen pass to compare on")
    X = result.targets[result.pass_index == result.num_train_passes]
    mixture = (solar.predict(X)[0] - solar.output_offset) / solar.output_scale
    base_mean, base_var = solar.base_model.predict(X, include_likelihood=False)
    z = np.max(np.abs(mixture - base_mean), axis=1) / np.sqrt(base_var[:, 0])
    diff = X[:, None, :] - solar.centers[None, :, :]
    nearest = np.argmin(np.einsum("nkd,d->nk", diff * diff, solar.W), axis=1)
    local_var = np.stack([m.predict(X, include_likelihood=False)[1][:, 0] for m in solar.local_models])
    base_surer = float(np.mean(base_var[:, 0] < local_var[nearest, np.arange(X.shape[0])]))
    return seed, 1e3 * result.summary()["frozen_rmse"], np.quantile(z, QUANTILES), base_surer


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE", help="SolarGP options")
    args = parser.parse_args()
    if load_scenarios([args.scenario])[0].kind != "teleop":
        parser.error(f"{args.scenario} is not a teleoperated scenario")
    settings = parse_assignments(args.set)
    rows = Parallel(n_jobs=args.jobs)(
        delayed(agreement)(args.scenario, seed, settings) for seed in args.seeds
    )
    header = " | ".join(f"z {100 * q:g} %" for q in QUANTILES)
    print(f"| seed | frozen | {header} | base model the more certain |")
    print("|---|---|" + "---|" * len(QUANTILES) + "---|")
    for seed, frozen, z, base_surer in rows:
        cells = [f"{frozen:.2f}", *(f"{value:.2f}" for value in z), f"{base_surer:.2f}"]
        print(f"| {seed} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
