"""Fig. 7: Baxter's left arm (simulated) learned from scratch on setpoint tasks, sequential loop.

    python experiments/fig7.py [--cases setpoint pickup square] [--seeds 0 1 2] [--jobs 2]
                               [--out results/fig7] [--force]

Runs configs/fig7_<case>.yaml with SOLAR-GP (the config's model) and one streaming sparse GP of the
same inducing count: setpoint control (one goal commanded repeatedly from the jittered start), a
pick-up (setpoints with a pause at each) and an interpolated square. Every run is stored under --out
(resumable); prints the RMSE per pass and, for the setpoint, the distance to the goal after 1, 5, 10,
20 iterations and at the end; draws the distance against the iteration (fig7_setpoint.png), the paths
of the pick-up and the square (fig7_paths.png) and their error timelines (fig7_timelines.png) from
the first seed's runs.
"""

import argparse
import logging
from dataclasses import replace
from pathlib import Path

import numpy as np

from solar_gp.experiment.config import ModelConfig, TeleopConfig, load_config
from solar_gp.experiment.plots import plot_error_timeline, plot_setpoint_convergence, plot_teleop_paths
from solar_gp.experiment.sweep import execute_all, runs_of, summarize
from solar_gp.experiment.tables import summary_cell

ROOT = Path(__file__).resolve().parent.parent
CASES = ("setpoint", "pickup", "square")
ITERATIONS = (1, 5, 10, 20)  # setpoint: the iterations whose distance to the goal is printed


def with_baseline(case: TeleopConfig) -> TeleopConfig:
    """``case`` with SOLAR-GP labelled and one streaming sparse GP of its inducing count beside it."""
    params = case.model.params
    streaming = {"num_inducing": params.get("num_inducing", 25), "max_iters": params.get("max_iters", 200)}
    return replace(
        case,
        model=replace(case.model, label="SOLAR-GP"),
        baselines=(ModelConfig("streaming_sgp", streaming, label="streaming SGP"),),
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    parser.add_argument("--seeds", nargs="+", type=int, help="override the configs' seeds")
    parser.add_argument("--jobs", type=int, default=1, help="parallel processes (joblib)")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "fig7")
    parser.add_argument("--force", action="store_true", help="rerun runs already stored")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    cases = [load_config(TeleopConfig, ROOT / "configs" / f"fig7_{name}.yaml") for name in args.cases]
    cases = [with_baseline(replace(c, seeds=tuple(args.seeds)) if args.seeds else c) for c in cases]
    records = execute_all(runs_of(cases), args.out, n_jobs=args.jobs, force=args.force, progress=True)
    table = summarize(records)

    print("Fig. 7: RMSE [mm] per pass, mean (std) over seeds")
    for case in cases:
        for model in (case.model, *case.baselines):
            key = (case.name, model.name)
            cells = [summary_cell(table, key, m, scale=1e3) for m in ("first_pass_rmse", "frozen_rmse")]
            print(f"{case.name:14s} {model.name:14s} first pass {cells[0]:>14s}  frozen {cells[1]:>14s}")
    first = {
        case.name: [r for r in records if r.case == case.name and r.seed == case.seeds[0]] for case in cases
    }
    written = []
    if "fig7_setpoint" in first:
        setpoint = [r for r in records if r.case == "fig7_setpoint"]
        print(
            "\nsetpoint: distance to the goal [mm] after iteration "
            + ", ".join(map(str, ITERATIONS))
            + ", last"
        )
        for record in setpoint:
            errors = np.asarray(record.errors) * 1e3
            cells = [f"{errors[i - 1]:.2f}" for i in ITERATIONS if i <= errors.size] + [f"{errors[-1]:.3f}"]
            print(f"  {record.model:14s} seed {record.seed}: " + ", ".join(cells))
        written.append(plot_setpoint_convergence(setpoint, args.out / "fig7_setpoint.png"))
    tracked = [r for name in ("fig7_pickup", "fig7_square") for r in first.get(name, [])]
    if tracked:
        written.append(plot_teleop_paths(tracked, args.out / "fig7_paths.png"))
        own = [r for r in tracked if r.model == "SOLAR-GP"]
        written.append(plot_error_timeline(own, None, args.out / "fig7_timelines.png"))
    print("\nwrote " + ", ".join(map(str, written)))


if __name__ == "__main__":
    main()
