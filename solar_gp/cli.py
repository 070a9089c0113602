"""The ``solar-gp`` command line: ``solar-gp`` alone runs the default job on its built-in configuration."""

from __future__ import annotations

import argparse
import inspect
import logging
import sys
from pathlib import Path

import numpy as np

from .experiment import benchmarks
from .experiment.config import load_config, parse_assignments, parse_grid
from .experiment.plots import plot_error_timeline, plot_teleop_paths
from .experiment.runner import TeleopConfig, run_case
from .experiment.scenarios import SCENARIO_DIR, ScenarioResults, run_scenarios
from .experiment.sine import GrowingSineConfig, run_growing_sine
from .experiment.sweep import execute_all, grid_runs, load_records, setting_label, summarize
from .local.mixture import WEIGHTING_RULES

DEFAULT_COMMAND = "run"


def _run(args: argparse.Namespace) -> int:
    """Run one teleoperation case (the built-in default, or a YAML config) and print what happened."""
    config = load_config(TeleopConfig, args.config) if args.config else TeleopConfig()
    seeds = args.seeds or config.seeds[:1]
    print(
        f"case '{config.name}': {config.robot.kind} arm, {config.trajectory.shape} path of "
        f"{config.trajectory.num_points} waypoints, model {config.model.name} {config.model.params}"
    )
    for seed in seeds:
        result = run_case(config, seed)
        summary = result.summary()
        passes = " ".join(f"{rmse * 1000:7.2f}" for rmse in result.pass_rmse)
        print(
            f"seed {seed}: RMSE per pass [mm] {passes} (last is frozen); {summary['num_models']} model(s), "
            f"{summary['num_updates']} updates, median update {summary['median_update_seconds']:.2f} s, "
            f"median predict {summary['median_predict_seconds'] * 1e6:.0f} us"
        )
    if config.paper.rmse is not None:
        print(f"paper: RMSE {config.paper.rmse * 1000:.1f} mm with {config.paper.num_models} models")
    return 0


def _demo(args: argparse.Namespace) -> int:
    """Stream a growing sine into SolarGP and print what it learned beside single sparse GPs."""
    config = GrowingSineConfig(
        num_batches=args.batches,
        num_inducing=args.inducing,
        base_inducing=args.base_inducing,
        w_gen=args.w_gen,
        weighting=args.weighting,
        seed=args.seed,
    )
    result = run_growing_sine(config)
    solar = result.solar
    print(
        f"streamed sin(x) + noise over [0, {config.num_batches * config.batch_width:g}) "
        f"in {config.num_batches} batches of {config.batch_size} pairs"
    )
    print(
        f"SOLAR-GP: {solar.num_models} local models of {config.num_inducing} inducing inputs "
        f"(w_gen {config.w_gen}, weighting '{config.weighting}')"
    )
    for k, (model, centre, count) in enumerate(zip(solar.local_models, solar.centers, solar.pair_counts)):
        print(
            f"  model {k}: centre {centre[0]:6.2f}, {count:3d} pairs, lengthscale "
            f"{model.kern.lengthscale.values[0]:.3f}, noise variance {model.likelihood.variance.item():.2e}"
        )
    print(f"base model lengthscale {solar.base_model.kern.lengthscale.values[0]:.3f} -> W = {solar.W[0]:.4f}")
    print(
        f"RMSE against sin(x) over the whole range (single models: {result.total_inducing} inducing inputs):"
    )
    for name, rmse in result.rmse.items():
        print(f"  {name:14s} {rmse:.4f}   (trained in {result.seconds[name]:.1f} s)")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    """Run cases over a grid of model settings and seeds (resumable), and print the summary table."""
    cases = [load_config(TeleopConfig, path) for path in args.config] if args.config else [TeleopConfig()]
    runs = grid_runs(cases, parse_grid(args.grid), args.seeds)
    table = summarize(
        execute_all(
            runs, args.out, n_jobs=args.jobs, force=args.force, scheduler=args.scheduler, progress=True
        )
    )
    print(f"{len(runs)} runs in {args.out}; RMSE [mm] mean (std) over seeds")
    print(
        f"{'case':10s} {'model':40s} {'seeds':>5s} {'first pass':>14s} {'frozen':>14s} {'models':>6s} "
        f"{'update [s]':>10s}"
    )
    for (case, model), row in table.items():
        first, frozen = row["first_pass_rmse"], row["frozen_rmse"]
        print(
            f"{case:10s} {model:40s} {row['seeds'][0]:5d} {first[0] * 1e3:7.2f} ({first[1] * 1e3:4.2f}) "
            f"{frozen[0] * 1e3:7.2f} ({frozen[1] * 1e3:4.2f}) {row['num_models'][0]:6.1f} "
            f"{row['median_update_seconds'][0]:10.3f}"
        )
    return 0


def _plot(args: argparse.Namespace) -> int:
    """Draw Fig. 4 (paths) or Fig. 5 (error timelines) from the records of a result store."""
    records = load_records(args.store)
    seed = min(record["seed"] for record in records) if args.seed is None else args.seed

    def wanted(record: dict) -> bool:
        own_model = all(
            record["model_config"][key] == record["config"]["model"][key] for key in ("kind", "params")
        )
        return (
            (own_model if args.model is None else record["model"] == args.model)
            and record["seed"] == seed
            and (args.cases is None or record["case"] in args.cases)
        )

    chosen = [record for record in records if wanted(record)]
    if not chosen:
        available = sorted({(record["model"], record["seed"]) for record in records})
        model = "each case's own model" if args.model is None else f"model {args.model!r}"
        cases = f", cases {args.cases}" if args.cases else ""
        raise ValueError(
            f"no record of {model}, seed {seed}{cases} in {str(args.store)!r}; "
            f"it holds (model, seed) {available}"
        )
    labels = {record["model"] for record in chosen}
    label = labels.pop() if len(labels) == 1 else "own"
    out = args.out or Path(args.store) / f"{args.figure}_{label}_seed{seed}.png"
    if args.figure == "paths":
        figure = plot_teleop_paths(chosen, out)
    else:
        rates = {record["config"]["loop"].get("rate_hz") for record in chosen}
        rate_hz = args.rate_hz or (rates.pop() if len(rates) == 1 else None)
        figure = plot_error_timeline(chosen, rate_hz, out)
    print(f"wrote {figure} ({len(chosen)} run(s): {', '.join(record['case'] for record in chosen)})")
    return 0


def _bench_predict(args: argparse.Namespace) -> int:
    """Print prediction latencies: the snapshot against GPy's predict, one query and a batch."""
    result = benchmarks.predict_latency(
        num_models=args.models,
        num_inducing=args.inducing,
        input_dim=args.input_dim,
        num_outputs=args.outputs,
        batch=args.batch,
        repeats=args.repeats,
        weighting=args.weighting,
        seed=args.seed,
    )

    def fmt(ns: float) -> str:
        return f"{ns / 1e3:9.1f} us" if ns < 1e6 else f"{ns / 1e6:9.2f} ms"

    print(
        f"K={args.models} models, M={args.inducing} inducing, d={args.input_dim}, R={args.outputs}, "
        f"weighting={args.weighting!r}"
    )
    width = max(len(name) for name in result.times_ns)
    print(f"{'':{width}}  {'median':>12}  {'p90':>12}  {'calls':>6}")
    for name, times in result.times_ns.items():
        print(f"{name:{width}}  {fmt(np.median(times))}  {fmt(np.percentile(times, 90))}  {len(times):6d}")
    single, gpy_one, gpy_loop = (np.median(times) for times in list(result.times_ns.values())[:3])
    print(f"one GPy predict (1 model) / snapshot predict ({args.models} models): {gpy_one / single:.1f}x")
    print(f"GPy loop over {args.models} models / snapshot predict: {gpy_loop / single:.1f}x")
    difference = result.max_abs_difference
    print(f"max |snapshot - reference| over {args.batch} queries (mean and var): {difference:.1e}")
    return 0


def _bench_update(args: argparse.Namespace) -> int:
    """Print a SolarGP update's time against the SGPR refit's after more and more pairs."""
    rows = benchmarks.update_cost(
        args.pairs,
        batch=args.batch,
        repeats=args.repeats,
        num_inducing=args.inducing,
        max_iters=args.max_iters,
        refit_max_iters=args.refit_max_iters,
    )
    print(
        f"update of {args.batch} pairs, M={args.inducing}: SolarGP (median of {args.repeats}, "
        f"{args.max_iters} iterations per model) against SGPR refit on all data (median of "
        f"{min(benchmarks.REFIT_REPEATS, args.repeats)}, at most {args.refit_max_iters} iterations)"
    )
    print(
        f"{'pairs seen':>10s} {'models':>7s} {'SolarGP [s]':>12s} {'SGPR refit [s]':>15s} "
        f"{'refit evals':>12s} {'refit/SolarGP':>14s}"
    )
    for row in rows:
        print(
            f"{row.pairs_seen:10d} {row.num_models:7d} {row.solar_seconds:12.3f} {row.refit_seconds:15.3f} "
            f"{row.refit_evaluations:12d} {row.refit_seconds / row.solar_seconds:14.1f}"
        )
    first, last = rows[0], rows[-1]
    solar_growth = last.solar_seconds / first.solar_seconds
    refit_growth = last.refit_seconds / first.refit_seconds
    print(
        f"growth {first.pairs_seen} -> {last.pairs_seen} pairs: SolarGP x{solar_growth:.2f}, "
        f"SGPR refit x{refit_growth:.2f}"
    )
    return 0


# ------------------------------------------------------------------------------ bench scenarios


def _bench_scenarios(args: argparse.Namespace) -> int:
    """Run the scenario suite (or some of it) and print each scenario's table and the targets."""
    settings = parse_assignments(args.set)
    label = args.label or setting_label("solar", settings)
    out = args.out or Path("results") / ("scenarios-quick" if args.quick else "scenarios")
    results = run_scenarios(
        args.names or None,
        settings=settings,
        label=label,
        seeds=args.seeds,
        quick=args.quick,
        out=out,
        n_jobs=args.jobs,
        scheduler=args.scheduler,
        force=args.force,
        progress=True,
        directory=args.dir,
    )
    print(f"SOLAR-GP as {label!r}; results in {out}")
    for scenario in results.scenarios:
        _print_scenario_table(results, scenario, label)
    _print_targets(results, label)
    return 0


def _print_scenario_table(results: ScenarioResults, scenario: str, label: str) -> None:
    """One scenario's methods: accuracy mean (std) over seeds, worst/median, update times, size."""
    rows = results.summary(scenario, label)
    first = results.of(scenario, label)[rows[0].method][0]
    teleop = first.kind == "teleop"
    factor = 1e3 if teleop else 1.0
    accuracy = "frozen-pass RMSE [mm]" if teleop else "test RMSE against the noise-free map"
    print(f"\n{scenario} ({first.kind}, {first.regime}, {rows[0].seeds} seed(s)): {accuracy}")
    extra = f" {'first pass':>10s} {'last train':>10s}" if teleop else f" {'rel. RMSE':>9s}"
    print(
        f"{'method':16s} {'RMSE mean (std)':>22s} {'worst/med':>9s}{extra} {'update med':>10s} "
        f"{'update p95':>10s} {'models':>6s} {'inducing':>8s}"
    )
    for row in rows:
        spread = f"{row.rmse * factor:.4g} ({row.rmse_std * factor:.2g})"
        if teleop:
            passes = f" {row.first_pass_rmse * 1e3:10.3g} {row.last_train_pass_rmse * 1e3:10.3g}"
        else:
            passes = f" {row.relative_rmse:9.3g}"
        print(
            f"{row.method:16s} {spread:>22s} {row.worst_to_median:9.2f}{passes} "
            f"{_seconds(row.median_update_seconds):>10s} {_seconds(row.p95_update_seconds):>10s} "
            f"{row.num_models:6.1f} {row.num_inducing:8.0f}"
        )


def _seconds(value: float) -> str:
    return "-" if np.isnan(value) else f"{value:.3f} s"


def _print_targets(results: ScenarioResults, label: str) -> None:
    """The issue's targets per scenario: each floor's worst ratio and whether it is met."""
    targets = results.targets(label)
    print(
        "\ntargets (worst over seeds; ok/MISS for floors): SOLAR-GP / base and / SSGP (M) <= 1.05, "
        "worst seed / median <= 3,\nfrozen / last training pass <= 1, mean last / first training pass <= 1, "
        "|relative RMSE / unit scale - 1| <= 0.1;\naim against SSGP (total M): RMSE ratio <= 1.5 at >= 5x "
        "lower median update time (growing and tour regimes)"
    )
    columns = ("vs base", "vs SSGP (M)", "no collapse", "frozen <= last", "passes improve", "output scale")
    print(
        f"{'scenario':20s} " + " ".join(f"{name:>14s}" for name in columns) + f" {'RMSE/total':>10s} "
        f"{'speed-up':>8s} {'aim':>4s}"
    )
    met = missed = 0
    for target in targets:
        checks = target.checks()
        values = (
            target.vs_base,
            target.vs_ssgp,
            target.collapse,
            target.frozen_vs_last,
            target.passes_trend,
            target.scale_deviation,
        )
        cells = []
        for name, value in zip(columns, values):
            check = checks[name]
            met += check is True
            missed += check is False
            cells.append("-" if check is None else f"{value:.3g} {'ok' if check else 'MISS'}")
        aim = {None: "-", True: "yes", False: "no"}[checks["aim vs total M"]]
        print(
            f"{target.scenario:20s} "
            + " ".join(f"{cell:>14s}" for cell in cells)
            + f" {target.accuracy_vs_total:10.3g} {target.speed_vs_total:8.2f} {aim:>4s}"
        )
    print(f"floors met: {met} of {met + missed}")


def _add_scenarios_parser(benches) -> None:
    """``solar-gp bench scenarios``: its own parser block."""
    scenarios = benches.add_parser(
        "scenarios", help="the scenario suite: SOLAR-GP at its defaults (or --set) against baselines"
    )
    scenarios.add_argument("names", nargs="*", metavar="NAME", help="scenarios to run (default: all)")
    scenarios.add_argument("--seeds", nargs="+", type=int, help="seeds (default: each scenario's)")
    where = scenarios.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, default=1, help="local processes (joblib)")
    where.add_argument("--scheduler", help="a Dask scheduler's address (tcp://host:8786) to run on")
    scenarios.add_argument(
        "--out", type=Path, help="the result store (default: results/scenarios, or results/scenarios-quick)"
    )
    scenarios.add_argument(
        "--set",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="SolarGP keyword arguments of the SOLAR-GP column, e.g. --set new_model_seeding=hyperparameters",
    )
    scenarios.add_argument("--label", help="the setting's name in the store (default: solar[KEY=VALUE,...])")
    scenarios.add_argument("--quick", action="store_true", help="small forms of the scenarios (smoke runs)")
    scenarios.add_argument("--force", action="store_true", help="rerun runs already stored")
    scenarios.add_argument("--dir", type=Path, default=SCENARIO_DIR, help="where the scenario files are")
    scenarios.set_defaults(run=_bench_scenarios)


def _defaults_of(function) -> dict:
    """The default of every keyword argument of ``function``, for the options that mirror them."""
    return {
        name: parameter.default
        for name, parameter in inspect.signature(function).parameters.items()
        if parameter.default is not inspect.Parameter.empty
    }


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``solar-gp``."""
    parser = argparse.ArgumentParser(prog="solar-gp", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress (INFO)")
    commands = parser.add_subparsers(dest="command")
    run = commands.add_parser("run", help="one teleoperation case (default: the built-in planar pentagon)")
    run.add_argument("--config", help="a case YAML, e.g. configs/table1/star.yaml")
    run.add_argument("--seeds", nargs="+", type=int, help="seeds (default: the config's first)")
    run.set_defaults(run=_run)
    demo = commands.add_parser("demo", help="growing-sine demo: what SolarGP learns from a stream")
    defaults = GrowingSineConfig()
    demo.add_argument("--batches", type=int, default=defaults.num_batches)
    demo.add_argument("--inducing", type=int, default=defaults.num_inducing)
    demo.add_argument("--base-inducing", type=int, default=defaults.base_inducing)
    demo.add_argument("--w-gen", type=float, default=defaults.w_gen)
    demo.add_argument("--weighting", default=defaults.weighting)
    demo.add_argument("--seed", type=int, default=defaults.seed)
    demo.set_defaults(run=_demo)
    sweep = commands.add_parser(
        "sweep", help="cases over a grid of model settings and seeds, locally or on a Dask cluster"
    )
    sweep.add_argument("--config", nargs="+", help="case YAML files (default: the built-in case)")
    sweep.add_argument(
        "--grid",
        nargs="+",
        default=[],
        metavar="KEY=V1,V2",
        help="model settings to sweep, e.g. --grid w_gen=0.8,0.98 weighting=nearest,precision",
    )
    sweep.add_argument("--seeds", nargs="+", type=int, help="seeds (default: each config's)")
    sweep.add_argument("--jobs", type=int, default=1, help="local processes (joblib)")
    sweep.add_argument("--scheduler", help="a Dask scheduler's address (tcp://host:8786) to run on")
    sweep.add_argument("--out", type=Path, default=Path("results") / "sweep", help="the result store")
    sweep.add_argument("--force", action="store_true", help="rerun runs already stored")
    sweep.set_defaults(run=_sweep)
    plot = commands.add_parser("plot", help="Fig. 4 paths or Fig. 5 error timelines from a result store")
    plot.add_argument("store", type=Path, help="a result store, e.g. results/table1")
    plot.add_argument("--figure", choices=("paths", "timeline"), default="paths")
    plot.add_argument("--model", help="the label of the model to draw (default: each case's own model)")
    plot.add_argument("--seed", type=int, help="the seed of the records to draw (default: the smallest)")
    plot.add_argument("--cases", nargs="+", help="the cases to draw (default: all in the store)")
    plot.add_argument("--rate-hz", type=float, help="timeline: steps per second (default: the configs')")
    plot.add_argument("--out", type=Path, help="the PNG (default: <store>/<figure>_<label>_seed<k>.png)")
    plot.set_defaults(run=_plot)
    bench = commands.add_parser(
        "bench", help="benchmarks: prediction latency, update cost, the scenario suite"
    )
    benches = bench.add_subparsers(dest="benchmark", required=True)
    predict = benches.add_parser("predict", help="the snapshot's predict against GPy's, one process")
    defaults = _defaults_of(benchmarks.predict_latency)
    predict.add_argument(
        "--models", type=int, default=defaults["num_models"], help="number of local models K"
    )
    predict.add_argument(
        "--inducing", type=int, default=defaults["num_inducing"], help="inducing inputs per model M"
    )
    predict.add_argument("--input-dim", type=int, default=defaults["input_dim"], help="input dimension d")
    predict.add_argument("--outputs", type=int, default=defaults["num_outputs"], help="output dimension R")
    predict.add_argument("--batch", type=int, default=defaults["batch"], help="queries in the batched call")
    predict.add_argument("--repeats", type=int, default=defaults["repeats"], help="timed single-query calls")
    predict.add_argument("--weighting", choices=WEIGHTING_RULES, default=defaults["weighting"])
    predict.add_argument("--seed", type=int, default=defaults["seed"])
    predict.set_defaults(run=_bench_predict)
    update = benches.add_parser("update", help="a SolarGP update against SGPR refit, as data grows")
    defaults = _defaults_of(benchmarks.update_cost)
    update.add_argument("--pairs", type=int, nargs="+", default=list(defaults["pairs"]), help="pairs seen")
    update.add_argument("--batch", type=int, default=defaults["batch"], help="pairs per timed update")
    update.add_argument(
        "--repeats", type=int, default=defaults["repeats"], help="timed SolarGP updates per size (median)"
    )
    update.add_argument("--inducing", type=int, default=defaults["num_inducing"])
    update.add_argument(
        "--max-iters", type=int, default=defaults["max_iters"], help="SolarGP iterations per model"
    )
    update.add_argument(
        "--refit-max-iters",
        type=int,
        default=defaults["refit_max_iters"],
        help="cap on the refit's iterations",
    )
    update.set_defaults(run=_bench_update)
    _add_scenarios_parser(benches)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``solar-gp``; with no command, the default job."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(argv + [DEFAULT_COMMAND])
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(asctime)s %(name)s %(levelname)s: %(message)s",
    )
    try:
        return args.run(args)
    except ValueError as err:
        parser.error(str(err))


if __name__ == "__main__":
    sys.exit(main())
