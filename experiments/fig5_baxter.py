"""Fig. 5: Baxter's left arm (simulated) learned from scratch while teleoperated, training in parallel.

    python experiments/fig5_baxter.py [--config configs/fig5_baxter_tour.yaml] [--seeds 0 1 2]
                                      [--lowpass none 0.2] [--out results/fig5] [--force]

Runs the case of --config with SOLAR-GP and with one streaming sparse GP of 40 inducing inputs (the
paper's Fig. 5(c) baseline, at SOLAR-GP's 50 optimiser iterations per update), each in the parallel
runtime (a trainer process beside prediction at the config's command rate), once per --lowpass value
(the coefficient of the joint-space low-pass filter on commands; none: unfiltered), stores every run
under --out (resumable), prints the first-pass RMSE and maximum error, the RMSE over all training
passes and the frozen-pass RMSE beside the paper's, and plots the error against time of the first
seed's runs with a tick at every update and new local model. Runs go one at a time: each already uses
two processes, and its timing is part of the result.
"""

import argparse
import logging
from dataclasses import replace
from pathlib import Path

from solar_gp.experiment.config import ModelConfig, TeleopConfig, load_config
from solar_gp.experiment.plots import plot_error_timeline
from solar_gp.experiment.sweep import execute_all, runs_of, summarize
from solar_gp.experiment.tables import mean_std

ROOT = Path(__file__).resolve().parent.parent
PAPER = {
    "SOLAR-GP": "first pass under 10 mm RMS (max about 30 mm), final pass 4.4 mm",
    "streaming SGP (40)": "first pass 26 mm RMS (max about 60 mm), final pass 7.7 mm",
}


def with_lowpass(case: TeleopConfig, value: str) -> TeleopConfig:
    """``case`` with the joint-space low-pass coefficient ``value`` ('none': unfiltered), named for it."""
    if value.lower() == "none":
        return replace(case, loop=replace(case.loop, lowpass_coefficient=None))
    coefficient = float(value)
    return replace(
        case,
        name=f"{case.name}_lowpass{coefficient:g}",
        loop=replace(case.loop, lowpass_coefficient=coefficient),
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "fig5_baxter_tour.yaml")
    parser.add_argument(
        "--lowpass",
        nargs="+",
        default=["none", "0.2"],
        help="joint-space low-pass coefficients to run, 'none' for unfiltered",
    )
    parser.add_argument("--seeds", nargs="+", type=int, help="override the config's seeds")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "fig5")
    parser.add_argument("--force", action="store_true", help="rerun runs already stored")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    case = load_config(TeleopConfig, args.config)
    if case.loop.rate_hz is None:
        raise SystemExit(f"{args.config}: loop.rate_hz must be set (Fig. 5 runs the parallel runtime)")
    case = replace(
        case,
        model=replace(case.model, label="SOLAR-GP"),
        seeds=tuple(args.seeds) if args.seeds else case.seeds,
        baselines=(
            ModelConfig("streaming_sgp", {"num_inducing": 40, "max_iters": 50}, label="streaming SGP (40)"),
        ),
    )
    cases = [with_lowpass(case, value) for value in args.lowpass]
    records = execute_all(runs_of(cases), args.out, force=args.force, progress=True)
    table = summarize(records)

    metrics = ("first_pass_rmse", "max_error", "training_rmse", "frozen_rmse")
    print(f"Fig. 5: RMSE [mm], mean (std) over seeds {list(case.seeds)}")
    print(
        f"{'case':24s} {'model':20s} {'first pass':>14s} {'max error':>14s} {'training':>14s} "
        f"{'frozen':>14s} {'models':>6s}  paper"
    )
    for each in cases:
        for name in PAPER:
            row = table[(each.name, name)]
            cells = [mean_std(row[key], scale=1e3) for key in metrics]
            print(
                f"{each.name:24s} {name:20s} "
                + " ".join(f"{c:>14s}" for c in cells)
                + f" {row['num_models'][0]:6.1f}  {PAPER[name]}"
            )
    first = [r for r in records if r.seed == case.seeds[0]]
    figure = plot_error_timeline(first, case.loop.rate_hz, args.out / "fig5_error.png")
    print(f"\nwrote {figure}")


if __name__ == "__main__":
    main()
