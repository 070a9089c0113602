"""Table I and Fig. 4: sequential teleoperation of n-link arms, SolarGP and the baselines.

    python experiments/table1.py [--cases pentagon spiral ...] [--no-baselines] [--jobs 2]
                                 [--scheduler tcp://host:8786] [--out results/table1] [--force]
                                 [--shrink] [--set KEY=VALUE ...]

Runs every case of configs/table1/ over its seeds (3 by default), in --jobs local processes or on a Dask
cluster, stores each run under --out (a run already stored with the same config is not run again:
delete it or pass --force), prints the paper's figures beside ours
(mean over seeds, std in brackets) and draws Fig. 4 from the first seed's runs.
"""

import argparse
import logging
from dataclasses import replace
from pathlib import Path

from solar_gp.experiment.config import load_config, parse_assignments
from solar_gp.experiment.plots import plot_teleop_paths
from solar_gp.experiment.runner import ModelConfig, TeleopConfig, shrunk
from solar_gp.experiment.sweep import execute_all, runs_of, summarize

ROOT = Path(__file__).resolve().parent.parent
CASES = ("pentagon", "spiral", "star", "helix", "circle", "triangle")
REFIT = "SGPR refit"  # the label of the SGPR-refit baseline, whose update time the table compares


def with_baselines(case: TeleopConfig) -> TeleopConfig:
    """The case with the baselines of EXPERIMENTS.md, at the case's inducing count where they have one.

    The streaming sparse GP and the SGPR refit run over every seed (they are the comparisons of the
    targets); the exact GP and local GPR over the first seed only, to keep the reproduction short.
    """
    M = case.model.params.get("num_inducing", 25)
    return replace(
        case,
        baselines=(
            ModelConfig("streaming_sgp", {"num_inducing": M}, label="streaming SGP"),
            ModelConfig("batch_sgpr", {"num_inducing": M}, label=REFIT),
            ModelConfig("exact_gp", {"max_points": 400}, label="exact GP (400)", seeds=case.seeds[:1]),
            ModelConfig(
                "local_gpr",
                {"w_gen": 0.5, "max_points_per_model": 100},
                label="local GPR",
                seeds=case.seeds[:1],
            ),
        ),
    )


def cell(table, key, metric, scale=1000.0, digits=2):
    if metric not in table.get(key, {}):
        return "-"
    mean, std = table[key][metric]
    return f"{mean * scale:.{digits}f} ({std * scale:.{digits}f})"


def print_update_costs(table, cases) -> None:
    """SolarGP's update time against the SGPR refit's, over the run and over the last training pass."""
    metrics = ("median_update_seconds", "last_train_pass_update_seconds")
    print("\nUpdate time [s], mean (std) over seeds of each run's median: whole run | last training pass")
    print(f"{'case':9s} {'SolarGP':>29s} {'SGPR refit':>29s} {'refit / SolarGP':>16s}")
    for case in cases:
        keys = [(case.name, case.model.name), (case.name, REFIT)]
        cells = [" | ".join(cell(table, key, metric, 1.0, 3) for metric in metrics) for key in keys]
        ratios = [
            f"{table[keys[1]][metric][0] / table[keys[0]][metric][0]:.1f}"
            if all(metric in table.get(key, {}) for key in keys)
            else "-"
            for metric in metrics
        ]
        print(f"{case.name:9s} {cells[0]:>29s} {cells[1]:>29s} {' | '.join(ratios):>16s}")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    parser.add_argument("--no-baselines", action="store_true")
    parser.add_argument("--jobs", type=int, default=1, help="parallel processes (joblib)")
    parser.add_argument("--scheduler", help="run on this Dask scheduler instead (tcp://host:8786)")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "table1")
    parser.add_argument("--force", action="store_true", help="rerun runs already stored")
    parser.add_argument("--seeds", nargs="+", type=int, help="override every case's seeds")
    parser.add_argument(
        "--set",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="override SolarGP options of every case, e.g. --set w_gen=0.98 weighting=precision",
    )
    parser.add_argument("--shrink", action="store_true", help="a quick smoke run: small paths, one seed")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    cases = [load_config(TeleopConfig, ROOT / "configs" / "table1" / f"{name}.yaml") for name in args.cases]
    cases = [shrunk(case) if args.shrink else case for case in cases]
    cases = [replace(case, seeds=tuple(args.seeds)) if args.seeds else case for case in cases]
    if args.set:
        overrides = parse_assignments(args.set)
        label = "solar " + " ".join(f"{key}={value}" for key, value in overrides.items())
        cases = [
            replace(case, model=replace(case.model, params={**case.model.params, **overrides}, label=label))
            for case in cases
        ]
    cases = [case if args.no_baselines else with_baselines(case) for case in cases]
    records = execute_all(
        runs_of(cases), args.out, n_jobs=args.jobs, force=args.force, scheduler=args.scheduler, progress=True
    )
    table = summarize(records)

    print("Table I: RMSE [mm] of the end-effector path, mean (std) over seeds")
    print(
        f"{'case':9s} {'paper':>7s} {'first pass':>17s} {'last training':>17s} {'frozen':>17s} "
        f"{'models p/ours':>14s} {'sup pts':>8s}"
    )
    for case in cases:
        key = (case.name, case.model.name)
        models = f"{case.paper.num_models}/{cell(table, key, 'num_models', scale=1.0, digits=1)}"
        print(
            f"{case.name:9s} {case.paper.rmse * 1000:7.2f} {cell(table, key, 'first_pass_rmse'):>17s} "
            f"{cell(table, key, 'last_train_pass_rmse'):>17s} {cell(table, key, 'frozen_rmse'):>17s} "
            f"{models:>14s} {case.model.params.get('num_inducing', '-'):>8}"
        )
    if not args.no_baselines:
        print("\nFrozen-pass RMSE [mm] and median update time [s], mean (std) over seeds")
        names = [case.model.name] + [b.name for b in cases[0].baselines]
        print(f"{'case':9s} " + " ".join(f"{name:>30s}" for name in names))
        for case in cases:
            row = []
            for name in names:
                key = (case.name, name)
                seconds = cell(table, key, "median_update_seconds", scale=1.0)
                row.append(f"{cell(table, key, 'frozen_rmse')} {seconds}")
            print(f"{case.name:9s} " + " ".join(f"{r:>30s}" for r in row))
        print_update_costs(table, cases)
    first = [
        r
        for r in records
        for case in cases
        if (r.case, r.model, r.seed) == (case.name, case.model.name, case.seeds[0])
    ]
    figure = plot_teleop_paths(first, args.out / "fig4_paths.png")
    print(f"\nwrote {figure}")


if __name__ == "__main__":
    main()
