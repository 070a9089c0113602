"""How much of an output-scale scenario's gap to its unit-scale run is the scale, and how much rounding.

The suite's output-scale floor compares each seed's relative RMSE with the same seed's at unit scale.
Multiplying the outputs by a power of two is exact in floating point, and SolarGP standardises each
model's outputs, so its relative RMSE is then the same to the last bit; multiplying them by
``1 + 2**-40`` changes nothing but their rounding. This script runs SOLAR-GP at its defaults on one
stream scenario at those scales and at others, and prints each seed's relative RMSE, its deviation
from the unit-scale run and the local models it ended with: a deviation at ``1 + 2**-40`` is the
learner's sensitivity to rounding, the floor below which no scale's deviation can be told from it.
See docs/scenarios.md.

    python scripts/scale_sensitivity.py [--scenario scale_x1] [--scales 2 1.0000000000009095 100]
        [--seeds 0 1 2] [--jobs 2]
"""

import argparse
import dataclasses

import numpy as np
from joblib import Parallel, delayed

from solar_gp.experiment.scenarios import SOLAR, ScenarioRun, load_scenarios

ROUNDING = 1.0 + 2.0**-40
"""A scale that changes the outputs' rounding only."""


def relative_rmse(scenario, scale: float, seed: int) -> tuple[float, int]:
    """SOLAR-GP's relative RMSE and local models on ``scenario`` with its outputs at ``scale``."""
    stream = dataclasses.replace(scenario.stream, output_scale=scenario.stream.output_scale * scale)
    scaled = dataclasses.replace(scenario, stream=stream)
    figures = ScenarioRun(scaled, "solar", seed).execute()["methods"][SOLAR]
    return figures["relative_rmse"], figures["num_models"]


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="scale_x1", help="a stream scenario of configs/scenarios")
    parser.add_argument("--scales", type=float, nargs="+", default=[2.0, ROUNDING, 100.0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()
    (scenario,) = load_scenarios([args.scenario])
    if scenario.kind != "stream":
        parser.error(f"{args.scenario} is a {scenario.kind} scenario; the script scales a stream's outputs")
    if any(scale <= 0 for scale in args.scales):
        parser.error("--scales must be positive")
    scales = [1.0, *args.scales]
    jobs = [(scale, seed) for seed in args.seeds for scale in scales]
    figures = dict(
        zip(jobs, Parallel(n_jobs=args.jobs)(delayed(relative_rmse)(scenario, *job) for job in jobs))
    )
    print(f"{args.scenario}: SOLAR-GP's relative RMSE (deviation from scale 1; local models) by output scale")
    print(f"{'seed':>5s} " + " ".join(f"{f'x{scale:.17g}':>36s}" for scale in scales))
    deviations = {scale: [] for scale in scales}
    for seed in args.seeds:
        unit = figures[1.0, seed][0]
        cells = []
        for scale in scales:
            error, models = figures[scale, seed]
            deviations[scale].append(abs(error / unit - 1.0))
            cells.append(f"{error:.6g} ({error / unit - 1.0:+.2g}; {models})")
        print(f"{seed:5d} " + " ".join(f"{cell:>36s}" for cell in cells))
    print("absolute deviations from scale 1 over the seeds:")
    print(f"{'worst':>5s} " + " ".join(f"{f'{max(deviations[s]):.2g}':>36s}" for s in scales))
    print(f"{'mean':>5s} " + " ".join(f"{f'{np.mean(deviations[s]):.2g}':>36s}" for s in scales))


if __name__ == "__main__":
    main()
