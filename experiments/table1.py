"""Table I and Fig. 4: sequential teleoperation of n-link arms; SOLAR-GP as published, as configured and
at the package's defaults, beside the baselines, with exact data and with sensor noise.

    python experiments/table1.py [--cases pentagon spiral ...] [--rows own paper defaults ...]
                                 [--noise 0 0.001] [--seeds 0 1 2] [--jobs 2]
                                 [--scheduler tcp://host:8786] [--out results/table1] [--force]
                                 [--shrink] [--set KEY=VALUE ...] [--table-only]

Rows of every case (--rows picks some; all by default):

- ``own``: the case's model as configs/table1/<case>.yaml sets it (``SOLAR-GP config``);
- ``paper``: SOLAR-GP as published (eq. (17), posterior seeding, w_gen 0.975, the paper's inducing
  count; solar_gp.experiment.comparison.PAPER_METHOD);
- ``defaults``: SOLAR-GP with only its inducing count set;
- ``streaming``, ``refit``, ``exact``, ``local``: one streaming sparse GP and an SGPR refit at the
  case's inducing count (every seed), an exact GP and local GPR (first seed);
- ``total``: one streaming sparse GP with as many inducing inputs as the ``own`` runs held in all
  their models together (run after them; ``total`` runs ``own`` too).

Each case runs once per --noise value (the standard deviation of the sensor noise on recorded
positions [m]; 0 is exact data). Every run is stored under --out (a run already stored with the same
config is not run again: delete it or pass --force); the table is printed and written to
<out>/table1.md, and Fig. 4 is drawn from the first seed's runs of the case's own model.
--table-only runs nothing and prints the table of every run stored in --out for the chosen cases.
"""

import argparse
import logging
from dataclasses import replace
from pathlib import Path

from solar_gp.experiment.comparison import package_defaults, paper_method, total_inducing_baseline
from solar_gp.experiment.config import ModelConfig, TeleopConfig, case_files, load_config, parse_assignments
from solar_gp.experiment.plots import plot_teleop_paths
from solar_gp.experiment.runner import shrunk
from solar_gp.experiment.sweep import Run, execute_all, load_records, runs_of, summarize
from solar_gp.experiment.tables import summary_cell

ROOT = Path(__file__).resolve().parent.parent
CASES = case_files(ROOT / "configs" / "table1")  # {name: path} of every Table I case
OWN_LABEL = "SOLAR-GP config"  # the case's own model, as configs/table1/<case>.yaml sets it
ROWS = ("own", "paper", "defaults", "streaming", "refit", "exact", "local", "total")
COLUMNS = (
    ("first pass", "first_pass_rmse", 1e3, 2),
    ("training passes", "training_rmse", 1e3, 2),
    ("frozen pass", "frozen_rmse", 1e3, 2),
    ("models", "num_models", 1.0, 1),
    ("median update [s]", "median_update_seconds", 1.0, 3),
)


def row_models(case: TeleopConfig, rows) -> tuple[ModelConfig, ...]:
    """The models of ``rows`` (all but ``own`` and ``total``) for ``case``."""
    M = case.model.params.get("num_inducing", 25)
    first_seed = case.seeds[:1]
    models = {
        "paper": paper_method(case),
        "defaults": package_defaults(case),
        "streaming": ModelConfig("streaming_sgp", {"num_inducing": M}, label="streaming SGP"),
        "refit": ModelConfig("batch_sgpr", {"num_inducing": M}, label="SGPR refit"),
        "exact": ModelConfig("exact_gp", {"max_points": 400}, label="exact GP (400)", seeds=first_seed),
        "local": ModelConfig(
            "local_gpr", {"w_gen": 0.5, "max_points_per_model": 100}, label="local GPR", seeds=first_seed
        ),
    }
    return tuple(models[row] for row in rows if row in models)


def with_noise(case: TeleopConfig, noise: float) -> TeleopConfig:
    """``case`` with sensor noise of ``noise`` [m] on the recorded positions, named for it."""
    if noise == 0:
        return case
    return replace(
        case, name=f"{case.name}_noise{noise * 1e3:g}mm", loop=replace(case.loop, position_noise=noise)
    )


def total_runs(cases, records) -> list[Run]:
    """The ``total`` row's runs: per case, one streaming SGP of its own model's total inducing count."""
    runs = []
    for case in cases:
        own = [r for r in records if r.case == case.name and r.model == case.model.name]
        model = total_inducing_baseline(own)
        runs += [Run(replace(case, baselines=()), model, seed) for seed in case.seeds]
    return runs


def independent(run: Run) -> Run:
    """``run`` with its case's list of baselines left out of its identity: a stored run is reused
    whichever other rows are asked for."""
    return Run(replace(run.case, baselines=()), run.model, run.seed)


def markdown_table(table, cases, models_of) -> str:
    """The results as a Markdown table: one row per (case, model), mean (std) over seeds."""
    header = ["case", "noise [mm]", "model", "seeds", "paper"] + [name for name, *_ in COLUMNS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for case in cases:
        paper = f"{case.paper.rmse * 1e3:.1f}" if case.paper.rmse is not None else "-"
        for name in models_of[case.name]:
            key = (case.name, name)
            if key not in table:
                continue
            cells = [
                summary_cell(table, key, metric, scale=scale, digits=d) for _, metric, scale, d in COLUMNS
            ]
            seeds = int(table[key]["seeds"][0])
            noise = f"{case.loop.position_noise * 1e3:g}"
            lines.append("| " + " | ".join([case.name, noise, name, str(seeds), paper, *cells]) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--rows", nargs="+", default=list(ROWS), choices=ROWS, help="the models to run")
    parser.add_argument(
        "--noise", nargs="+", type=float, default=[0.0, 0.001], help="sensor noise on positions [m]"
    )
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
        help="override SolarGP options of every case's own model, e.g. --set w_gen=0.98",
    )
    parser.add_argument(
        "--table-only", action="store_true", help="run nothing: print the table of the runs stored in --out"
    )
    parser.add_argument("--shrink", action="store_true", help="a quick smoke run: small paths, one seed")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    cases = [load_config(TeleopConfig, CASES[name]) for name in args.cases]
    cases = [shrunk(case) if args.shrink else case for case in cases]
    cases = [replace(case, seeds=tuple(args.seeds)) if args.seeds else case for case in cases]
    if args.set:
        overrides = parse_assignments(args.set)
        label = "solar " + " ".join(f"{key}={value}" for key, value in overrides.items())
        cases = [
            replace(case, model=replace(case.model, params={**case.model.params, **overrides}, label=label))
            for case in cases
        ]
    cases = [
        replace(
            case,
            model=replace(case.model, label=case.model.label or OWN_LABEL),
            baselines=row_models(case, args.rows),
        )
        for case in cases
    ]
    cases = [with_noise(case, noise) for noise in args.noise for case in cases]
    run_options = {"n_jobs": args.jobs, "force": args.force, "scheduler": args.scheduler, "progress": True}
    if args.table_only:
        names = {case.name for case in cases}
        records = [record for record in load_records(args.out) if record.case in names]
    else:
        runs = [
            independent(run)
            for run in runs_of(cases)
            if run.model is not run.case.model or "own" in args.rows or "total" in args.rows
        ]
        records = execute_all(runs, args.out, **run_options)
        if "total" in args.rows:
            records += execute_all(total_runs(cases, records), args.out, **run_options)
    table = summarize(records)
    models_of = {}
    for record in records:
        names = models_of.setdefault(record.case, [])
        if record.model not in names:
            names.append(record.model)

    text = markdown_table(table, cases, models_of)
    print("Table I: RMSE [mm] of the end-effector path, mean (std) over seeds; the paper's figure is an")
    print("error while learning: compare it with the first pass and the training passes\n")
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table1.md").write_text(text + "\n")
    first = [
        r
        for r in records
        for case in cases
        if (r.case, r.model, r.seed) == (case.name, case.model.name, case.seeds[0])
        and case.loop.position_noise == 0
    ]
    if first:
        print(f"\nwrote {plot_teleop_paths(first, args.out / 'fig4_paths.png')}")
    print(f"wrote {args.out / 'table1.md'}")


if __name__ == "__main__":
    main()
