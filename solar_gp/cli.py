"""The solar-gp command line: teleoperation runs, sweeps, figures and benchmarks of SOLAR-GP.

With no command, solar-gp runs the default job, "solar-gp run" on the built-in case. Every option is
described in docs/cli.md; "solar-gp COMMAND --help" gives each command's options and defaults.
"""

from __future__ import annotations

import argparse
import inspect
import logging
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from .experiment import benchmarks
from .experiment.config import TeleopConfig, load_config, parse_grid
from .experiment.outputs import (
    SeedRun,
    checkpoints,
    prepare_directory,
    read_checkpoint,
    remove_checkpoint,
    write_config,
    write_run_outputs,
)
from .experiment.plots import plot_error_timeline, plot_sensitivity, plot_teleop_paths
from .experiment.progress import LoopProgress, progress_bar
from .experiment.records import RunRecord, file_stem
from .experiment.runner import MODELS, case_waypoints, train_case
from .experiment.sine import GrowingSineConfig, run_growing_sine
from .experiment.sweep import execute_all, grid_runs, load_records, summarize
from .experiment.tables import mean_std
from .local.solar import SOLAR_WEIGHTING_RULES

DEFAULT_COMMAND = "run"


def _run(args: argparse.Namespace) -> int:
    """Run one teleoperation case and print the tracking RMSE of every pass.

    The case is the built-in default (a planar 3-link arm tracking a pentagon: three training passes,
    then a frozen pass) or a case YAML (configs/table1/*.yaml, configs/fig5_baxter.yaml, ...). Each
    seed prints its RMSE per pass, the number of local models and the median update and prediction
    times; progress goes to stderr. With --out DIR the run's outputs are written there too (and
    checkpoints with --checkpoint-every); --resume DIR goes on from the last checkpoint in DIR.
    """
    if args.resume is not None:
        return _resume(args)
    config = load_config(TeleopConfig, args.config) if args.config else TeleopConfig()
    seeds = args.seeds or config.seeds[:1]
    every = args.checkpoint_every
    if every is not None:
        _check_checkpointing(args, config, seeds)
    out = prepare_directory(args.out, force=args.force) if args.out is not None else None
    if every is not None:
        write_config(out, replace(config, seeds=tuple(seeds)))
    runs = []
    num_waypoints = case_waypoints(config).shape[0]
    print(
        f"case '{config.name}': {config.robot.kind} arm, {config.trajectory.shape} path of "
        f"{num_waypoints} waypoints, model {config.model.name} {config.model.params}",
        flush=True,
    )
    loop = config.loop
    num_steps = (loop.num_train_passes + int(loop.frozen_pass)) * num_waypoints
    for seed in seeds:
        if loop.rate_hz is None:
            bar = progress_bar(total=num_steps, desc=f"seed {seed}", unit="step")
        else:  # the parallel runtime runs in wall-clock time and logs no steps
            duration = f"{num_steps / loop.rate_hz:.0f} s at {loop.rate_hz:g} Hz"
            bar = progress_bar(total=None, desc=f"seed {seed}, parallel, {duration}", unit="step")
        with LoopProgress(bar):
            result, model = train_case(
                config, seed, checkpoint=checkpoints(out, seed, every) if every else None
            )
        runs.append(SeedRun(seed, result, model))
        _print_seed_run(seed, result)
    if config.paper.rmse is not None:
        print(f"paper: RMSE {config.paper.rmse * 1000:.1f} mm with {config.paper.num_models} models")
    if out is not None:
        _write_run_outputs(out, config, runs)
        remove_checkpoint(out)
    return 0


def _print_seed_run(seed: int, result) -> None:
    summary = result.summary()
    passes = " ".join(f"{rmse * 1000:7.2f}" for rmse in result.pass_rmse)
    print(
        f"seed {seed}: RMSE per pass [mm] {passes} (last is frozen); {summary['num_models']} model(s), "
        f"{summary['num_updates']} updates, median update {summary['median_update_seconds']:.2f} s, "
        f"median predict {summary['median_predict_seconds'] * 1e6:.0f} us"
    )


def _write_run_outputs(out: Path, config: TeleopConfig, runs: list[SeedRun]) -> None:
    """``run --out``: the config, metrics, traces, trained models and plots of the run in ``out``."""
    written = write_run_outputs(out, config, runs)
    print(f"wrote {len(written)} files to {out}: {', '.join(path.name for path in written)}")


def _check_checkpointing(args: argparse.Namespace, config: TeleopConfig, seeds) -> None:
    """``--checkpoint-every`` needs ``--out``, one seed, the sequential loop and a model that can be saved."""
    if args.out is None:
        raise ValueError("--checkpoint-every needs --out DIR, where the checkpoints are written")
    if len(seeds) != 1:
        raise ValueError(
            f"--checkpoint-every runs one seed, got {len(seeds)}: run each seed in its own --out"
        )
    if config.loop.rate_hz is not None:
        raise ValueError("--checkpoint-every needs the sequential loop (loop.rate_hz: null)")
    if not hasattr(MODELS.get(config.model.kind), "save"):
        raise ValueError(f"--checkpoint-every: a {config.model.kind!r} model has no file format")


def _resume(args: argparse.Namespace) -> int:
    """``run --resume DIR``: go on from the last checkpoint in DIR, then write the run's outputs there."""
    if args.config or args.seeds or args.out or args.checkpoint_every:
        raise ValueError("--resume DIR takes the config, seed and checkpoint interval of the run in DIR")
    config, seed, every, state, model = read_checkpoint(args.resume)
    print(f"resuming case '{config.name}', seed {seed}, from step {state.step} ({args.resume})")
    checkpoint = checkpoints(args.resume, seed, every)
    result, model = train_case(config, seed, checkpoint=checkpoint, resume=(state, model))
    _print_seed_run(seed, result)
    _write_run_outputs(args.resume, config, [SeedRun(seed, result, model)])
    remove_checkpoint(args.resume)
    return 0


def _demo(args: argparse.Namespace) -> int:
    """Stream a growing sine into SolarGP and print what it learned beside single sparse GPs.

    sin(x) + noise arrives in batches over an input range that grows batch by batch (the paper's
    Fig. 3). Prints each local model (centre, pairs, lengthscale, noise), the base model's metric W,
    and the RMSE against sin(x) over the whole range of SOLAR-GP, Titsias' SGPR fitted on all the data
    and one streaming sparse GP, the single models holding as many inducing inputs as SOLAR-GP's local
    models together.
    """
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
    """Run cases over a grid of model settings and seeds, and print the mean (std) over seeds.

    Every combination of the --grid values (keyword arguments of the case's model, read as YAML) runs
    with every seed; each run is stored as JSON under --out/<case>/<label>_seed<k>.json. A run stored
    with the same configs is not run again, so an interrupted sweep resumes; --force reruns all.
    --jobs runs local processes (joblib), --scheduler a Dask cluster's workers.
    """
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
        first, frozen = (mean_std(row[metric], scale=1e3) for metric in ("first_pass_rmse", "frozen_rmse"))
        print(
            f"{case:10s} {model:40s} {row['seeds'][0]:5d} {first:>14s} {frozen:>14s} "
            f"{row['num_models'][0]:6.1f} {row['median_update_seconds'][0]:10.3f}"
        )
    return 0


def _plot(args: argparse.Namespace) -> int:
    """Draw Fig. 4 (paths), Fig. 5 (error timelines) or Fig. 6 (sensitivity) from a result store.

    One panel per case, for one model and one seed: --figure paths draws the commanded and traced
    paths of the frozen pass with each local model's inducing inputs, --figure timeline the tracking
    error against time with a tick at every update and new model. --figure sensitivity draws, from
    every SOLAR-GP record of a sweep over num_inducing and w_gen, each setting against the mean of
    --metric over the runs that had it, with the spread over repeats.
    """
    records = load_records(args.store)
    if args.figure == "sensitivity":
        return _plot_sensitivity(args, records)
    seed = min(record.seed for record in records) if args.seed is None else args.seed

    def wanted(record: RunRecord) -> bool:
        return (
            (record.is_own_model if args.model is None else record.model == args.model)
            and record.seed == seed
            and (args.cases is None or record.case in args.cases)
        )

    chosen = [record for record in records if wanted(record)]
    if not chosen:
        available = sorted({(record.model, record.seed) for record in records})
        model = "each case's own model" if args.model is None else f"model {args.model!r}"
        cases = f", cases {args.cases}" if args.cases else ""
        raise ValueError(
            f"no record of {model}, seed {seed}{cases} in {str(args.store)!r}; "
            f"it holds (model, seed) {available}"
        )
    labels = {record.model for record in chosen}
    label = labels.pop() if len(labels) == 1 else "own"
    out = args.out or Path(args.store) / f"{args.figure}_{file_stem(label)}_seed{seed}.png"
    if args.figure == "paths":
        figure = plot_teleop_paths(chosen, out)
    else:
        rates = {record.config.loop.rate_hz for record in chosen}
        rate_hz = args.rate_hz or (rates.pop() if len(rates) == 1 else None)
        figure = plot_error_timeline(chosen, rate_hz, out)
    print(f"wrote {figure} ({len(chosen)} run(s): {', '.join(record.case for record in chosen)})")
    return 0


def _plot_sensitivity(args: argparse.Namespace, records: list[RunRecord]) -> int:
    """Fig. 6 from a sweep's store: every SOLAR-GP record (of --cases), by num_inducing and w_gen."""
    chosen = [
        record
        for record in records
        if record.model_config.kind == "solar" and (args.cases is None or record.case in args.cases)
    ]
    if not chosen:
        raise ValueError(f"no SOLAR-GP record in {str(args.store)!r} to draw a sensitivity figure from")
    out = args.out or Path(args.store) / f"sensitivity_{file_stem(args.metric)}.png"
    figure = plot_sensitivity(chosen, out, metric=args.metric)
    print(f"wrote {figure} ({len(chosen)} run(s), {args.metric})")
    return 0


def _bench_predict(args: argparse.Namespace) -> int:
    """Print prediction latencies: the snapshot against GPy's predict, one query and a batch.

    K random sparse GPs (GPy's SparseGPRegression) are timed in one process, side by side: the
    numpy-only PredictorSnapshot over all K at once, one GPy predict, GPy's predict looped over the K
    models, and the reference mixture; then the snapshot's largest difference from the reference.
    """
    result = benchmarks.predict_latency(
        num_models=args.models,
        num_inducing=args.inducing,
        input_dim=args.input_dim,
        num_outputs=args.outputs,
        batch=args.batch,
        repeats=args.repeats,
        weighting=args.weighting,
        w_gen=args.w_gen,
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
    """Print a SolarGP update's time against the SGPR refit's after more and more pairs.

    A smooth 2-D to 4-D map is streamed into SolarGP; at each --pairs count the median time of a
    SolarGP update of --batch pairs is printed beside refitting Titsias' SGPR from scratch on all the
    pairs seen (BatchSGPR), and the growth of both from the first count to the last.
    """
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


def _defaults_of(function) -> dict:
    """The default of every keyword argument of ``function``, for the options that mirror them."""
    return {
        name: parameter.default
        for name, parameter in inspect.signature(function).parameters.items()
        if parameter.default is not inspect.Parameter.empty
    }


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Help with every option's default (unless the help says it, or there is none), text as written."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if any(action.default is unshown for unshown in (None, False, argparse.SUPPRESS)) or "default" in (
            action.help or ""
        ):
            return action.help or ""
        return super()._get_help_string(action)


def _add_command(commands, name: str, function, summary: str) -> argparse.ArgumentParser:
    """A subcommand ``name`` running ``function``; its description is the function's docstring."""
    parser = commands.add_parser(
        name, help=summary, description=inspect.getdoc(function), formatter_class=_HelpFormatter
    )
    parser.set_defaults(run=function)
    return parser


def _add_run(commands) -> None:
    run = _add_command(
        commands, "run", _run, "one teleoperation case (default: the built-in planar pentagon)"
    )
    run.add_argument(
        "--config", help="a case YAML, e.g. configs/table1/star.yaml (default: the built-in case)"
    )
    run.add_argument("--seeds", nargs="+", type=int, help="seeds to run (default: the config's first)")
    run.add_argument(
        "--out",
        type=Path,
        help="a directory for the resolved config, metrics, per-step traces, trained models and plots",
    )
    run.add_argument("--force", action="store_true", help="with --out: replace the outputs of an earlier run")
    run.add_argument(
        "--checkpoint-every",
        type=int,
        metavar="N",
        help="with --out: checkpoint the model and the loop every N training steps (one seed, sequential)",
    )
    run.add_argument(
        "--resume", type=Path, metavar="DIR", help="go on from the last checkpoint of the run in DIR"
    )


def _add_demo(commands) -> None:
    demo = _add_command(commands, "demo", _demo, "growing-sine demo: what SolarGP learns from a stream")
    defaults = GrowingSineConfig()
    demo.add_argument("--batches", type=int, default=defaults.num_batches, help="batches streamed")
    demo.add_argument(
        "--inducing", type=int, default=defaults.num_inducing, help="inducing inputs per local model M"
    )
    demo.add_argument(
        "--base-inducing", type=int, default=defaults.base_inducing, help="inducing inputs of the base model"
    )
    demo.add_argument(
        "--w-gen", type=float, default=defaults.w_gen, help="new-model threshold on the proximity w_k"
    )
    demo.add_argument(
        "--weighting", choices=SOLAR_WEIGHTING_RULES, default=defaults.weighting, help="mixture rule"
    )
    demo.add_argument("--seed", type=int, default=defaults.seed, help="seed of the stream and the models")


def _add_sweep(commands) -> None:
    sweep = _add_command(
        commands,
        "sweep",
        _sweep,
        "cases over a grid of model settings and seeds, locally or on a Dask cluster",
    )
    sweep.add_argument("--config", nargs="+", help="case YAML files (default: the built-in case)")
    sweep.add_argument(
        "--grid",
        nargs="+",
        default=[],
        metavar="KEY=V1,V2",
        help="model settings to sweep, e.g. --grid w_gen=0.8,0.98 weighting=nearest,precision "
        "(default: none, each case's own model)",
    )
    sweep.add_argument("--seeds", nargs="+", type=int, help="seeds (default: each config's)")
    sweep.add_argument("--jobs", type=int, default=1, help="local processes (joblib)")
    sweep.add_argument("--scheduler", help="a Dask scheduler's address (tcp://host:8786) to run on instead")
    sweep.add_argument("--out", type=Path, default=Path("results") / "sweep", help="the result store")
    sweep.add_argument("--force", action="store_true", help="rerun runs already stored")


def _add_plot(commands) -> None:
    plot = _add_command(
        commands,
        "plot",
        _plot,
        "Fig. 4 paths, Fig. 5 error timelines or Fig. 6 sensitivity from a result store",
    )
    plot.add_argument("store", type=Path, help="a result store, e.g. results/table1")
    plot.add_argument(
        "--figure", choices=("paths", "timeline", "sensitivity"), default="paths", help="what to draw"
    )
    plot.add_argument(
        "--metric",
        default="training_rmse",
        help="sensitivity: the RMSE of each run (training_rmse, first_pass_rmse, frozen_rmse, ...)",
    )
    plot.add_argument("--model", help="the label of the model to draw (default: each case's own model)")
    plot.add_argument("--seed", type=int, help="the seed of the records to draw (default: the smallest)")
    plot.add_argument("--cases", nargs="+", help="the cases to draw (default: all in the store)")
    plot.add_argument("--rate-hz", type=float, help="timeline: steps per second (default: the configs')")
    plot.add_argument("--out", type=Path, help="the PNG (default: <store>/<figure>_<label>_seed<k>.png)")


def _add_bench(commands) -> None:
    bench = commands.add_parser(
        "bench",
        help="speed benchmarks: prediction latency, update cost",
        description="Speed benchmarks that print their figures; ratios are measured side by side.",
        formatter_class=_HelpFormatter,
    )
    benches = bench.add_subparsers(
        dest="benchmark", required=True, metavar="{predict,update}", help="the benchmark to run"
    )
    predict = _add_command(benches, "predict", _bench_predict, "the snapshot's predict against GPy's")
    defaults = _defaults_of(benchmarks.predict_latency)
    predict.add_argument("--models", type=int, default=defaults["num_models"], help="local models K")
    predict.add_argument(
        "--inducing", type=int, default=defaults["num_inducing"], help="inducing inputs per model M"
    )
    predict.add_argument("--input-dim", type=int, default=defaults["input_dim"], help="input dimension d")
    predict.add_argument("--outputs", type=int, default=defaults["num_outputs"], help="output dimension R")
    predict.add_argument("--batch", type=int, default=defaults["batch"], help="queries in the batched call")
    predict.add_argument("--repeats", type=int, default=defaults["repeats"], help="timed single-query calls")
    predict.add_argument(
        "--weighting", choices=SOLAR_WEIGHTING_RULES, default=defaults["weighting"], help="mixture rule"
    )
    predict.add_argument(
        "--w-gen", type=float, default=defaults["w_gen"], help="w_gen of the local_precision rule"
    )
    predict.add_argument("--seed", type=int, default=defaults["seed"], help="seed of the random models")
    update = _add_command(
        benches, "update", _bench_update, "a SolarGP update against SGPR refit, as data grows"
    )
    defaults = _defaults_of(benchmarks.update_cost)
    update.add_argument(
        "--pairs", type=int, nargs="+", default=list(defaults["pairs"]), help="counts of pairs seen"
    )
    update.add_argument("--batch", type=int, default=defaults["batch"], help="pairs per timed update")
    update.add_argument(
        "--repeats", type=int, default=defaults["repeats"], help="timed SolarGP updates per size (median)"
    )
    update.add_argument(
        "--inducing", type=int, default=defaults["num_inducing"], help="inducing inputs per model M"
    )
    update.add_argument(
        "--max-iters", type=int, default=defaults["max_iters"], help="SolarGP iterations per model"
    )
    update.add_argument(
        "--refit-max-iters",
        type=int,
        default=defaults["refit_max_iters"],
        help="cap on the refit's iterations",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``solar-gp``."""
    parser = argparse.ArgumentParser(prog="solar-gp", description=__doc__, formatter_class=_HelpFormatter)
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="-v: log what solar_gp does (INFO); -vv: debug detail, GPy's and paramz's log lines too",
    )
    commands = parser.add_subparsers(
        dest="command",
        metavar="{run,demo,sweep,plot,bench}",
        help=f"the command (default: {DEFAULT_COMMAND})",
    )
    _add_run(commands)
    _add_demo(commands)
    _add_sweep(commands)
    _add_plot(commands)
    _add_bench(commands)
    return parser


def configure_logging(verbosity: int) -> None:
    """Log to stderr: warnings only by default; solar_gp's INFO with ``-v``; everything with ``-vv``.

    GPy and paramz log a line for every model built ("initializing Y", ...); they are shown only at
    ``-vv``, so that ``-v`` says what SolarGP does.
    """
    level = {0: logging.WARNING, 1: logging.INFO}.get(verbosity, logging.DEBUG)
    handler = logging.StreamHandler(sys.stderr)
    handler.setLevel(level)
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s: %(message)s"))
    logging.basicConfig(
        level=logging.DEBUG if verbosity >= 2 else logging.WARNING, handlers=[handler], force=True
    )
    logging.getLogger("solar_gp").setLevel(level)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``solar-gp``; with no command, the default job.

    A bad config or argument value ends the command with its message on stderr and exit status 2.
    """
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(argv + [DEFAULT_COMMAND])
    configure_logging(args.verbose)
    try:
        return args.run(args)
    except ValueError as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")


if __name__ == "__main__":
    sys.exit(main())
