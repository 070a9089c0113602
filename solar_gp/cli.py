"""The solar-gp command line: teleoperation runs, sweeps, figures and benchmarks of SOLAR-GP.

With no command, solar-gp runs the default job, "solar-gp run" on the built-in case. Every option is
described in docs/cli.md; "solar-gp COMMAND --help" gives each command's options and defaults.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import inspect
import json
import logging
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from .experiment import benchmarks
from .experiment.config import TeleopConfig, case_files, load_config, parse_assignments, parse_grid
from .experiment.outputs import (
    SeedRun,
    checkpoints,
    json_number,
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
from .experiment.scenarios import SCENARIO_DIR, ScenarioResults, run_scenarios
from .experiment.sine import GrowingSineConfig, run_growing_sine
from .experiment.sweep import execute_all, grid_runs, load_records, setting_label, summarize
from .experiment.tables import mean_std
from .local.solar import SOLAR_WEIGHTING_RULES
from .teleop import UpdateBudget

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
    Fig. 3). Prints each local model (center, pairs, lengthscale, noise), the base model's metric W,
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
    for k, (model, center, count) in enumerate(zip(solar.local_models, solar.centers, solar.pair_counts)):
        print(
            f"  model {k}: center {center[0]:6.2f}, {count:3d} pairs, lengthscale "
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
    pairs seen (BatchSGPR), and the growth of both from the first count to the last. With --compare,
    instead, the updates of Table I cases are replayed through GPy's training path and the lean path
    side by side (docs/training.md).
    """
    if args.compare:
        return _bench_update_compare(args)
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


TABLE1_CONFIGS = Path("configs") / "table1"
"""Where ``bench update --compare`` looks for its cases by default (from the repository's root)."""


def _bench_update_compare(args: argparse.Namespace) -> int:
    """Print each Table I case's updates timed on GPy's training path and on the lean path."""
    paths = args.config or list(case_files(TABLE1_CONFIGS).values())
    cases = [load_config(TeleopConfig, path) for path in paths]
    rows = benchmarks.update_comparison(cases, seed=args.seed)
    print(
        "SolarGP updates replayed from the same models and data: GPy's training path (today's) against "
        f"the lean path, seed {args.seed}; medians in ms, wall clock and this thread's CPU time"
    )
    header = (
        f"{'case':>10s} {'updates':>7s} {'models':>6s} {'GPy wall':>9s} {'lean wall':>9s} {'ratio':>6s} "
        f"{'GPy CPU':>8s} {'lean CPU':>8s} {'ratio':>6s} {'max |mean diff|':>15s}"
    )
    print(header)

    def line(name, trained, gpy, lean, gpy_cpu, lean_cpu, difference):
        gpy, lean, gpy_cpu, lean_cpu = (1e3 * np.median(t) for t in (gpy, lean, gpy_cpu, lean_cpu))
        print(
            f"{name:>10s} {trained.size:7d} {np.mean(trained):6.2f} {gpy:9.2f} {lean:9.2f} {gpy / lean:6.2f} "
            f"{gpy_cpu:8.2f} {lean_cpu:8.2f} {gpy_cpu / lean_cpu:6.2f} {difference:15.1e}"
        )

    for row in rows:
        line(
            row.case,
            row.models_trained,
            row.gpy_seconds,
            row.lean_seconds,
            row.gpy_cpu_seconds,
            row.lean_cpu_seconds,
            row.max_mean_difference,
        )
    every = [
        np.concatenate([getattr(row, name) for row in rows])
        for name in ("models_trained", "gpy_seconds", "lean_seconds", "gpy_cpu_seconds", "lean_cpu_seconds")
    ]
    line("all", *every, max(row.max_mean_difference for row in rows))
    return 0


def _import_ros(module: str):
    """``solar_gp.ros.<module>``, imported only when a ``ros`` command runs (ROS 2 is an extra)."""
    import importlib

    try:
        return importlib.import_module(f"solar_gp.ros.{module}")
    except ImportError as err:
        raise ValueError(
            f"'solar-gp ros' needs ROS 2's Python packages ({err}); "
            "install them with: pip install 'solar_gp[ros]'"
        ) from None


def _ros_node(args: argparse.Namespace) -> int:
    """Run one ROS node (predictor, trainer or sim-arm) until interrupted."""
    launch = _import_ros("launch")
    scheduling = _import_ros("scheduling").Scheduling(
        **({} if args.executor is None else {"executor": args.executor}),
        fifo_priority=args.fifo_priority,
        nice=args.nice,
    )
    config = load_config(TeleopConfig, args.config) if args.config else TeleopConfig()
    return launch.spin_node(args.node, config, args.ros_args, scheduling)


def _ros_demo(args: argparse.Namespace) -> int:
    """Start the three nodes in processes of their own, stream the config's path, print what happened."""
    import tempfile

    demo = _import_ros("demo")
    launch = _import_ros("launch")
    scheduling = _import_ros("scheduling")
    predictor = scheduling.Scheduling(
        **({} if args.executor is None else {"executor": args.executor}), fifo_priority=args.fifo_priority
    )
    nodes = {
        "predictor": predictor,
        "trainer": scheduling.Scheduling(nice=args.trainer_nice),
        "tester": scheduling.Scheduling(fifo_priority=args.fifo_priority),
    }
    config = load_config(TeleopConfig, args.config) if args.config else TeleopConfig()
    workdir = Path(args.workdir or tempfile.mkdtemp(prefix="solar_gp_ros_"))
    domain_id = launch.default_domain_id() if args.domain_id is None else args.domain_id
    print(
        f"case '{config.name}' over ROS 2 (domain {domain_id}, discovery on this host only); node logs in "
        f"{workdir}"
    )
    priority = "normal priority" if args.fifo_priority is None else f"SCHED_FIFO {args.fifo_priority}"
    print(
        f"predictor on the {predictor.executor} executor at {priority} (the tester too), trainer at nice "
        f"{args.trainer_nice}"
    )
    try:
        result = demo.run_demo(
            config, workdir, domain_id=domain_id, init_timeout=args.timeout, scheduling=nodes
        )
    except launch.NodeFailure as err:
        print(f"solar-gp ros demo failed: {err}", file=sys.stderr)
        return 1
    passes = " ".join(f"{rmse * 1000:7.2f}" for rmse in result.pass_rmse)
    last = "last is frozen" if config.loop.frozen_pass else "no frozen pass"
    print(f"RMSE per pass [mm] {passes} ({last}); unanswered commands per pass {result.unanswered.tolist()}")
    trainer = result.trainer_status
    print(f"predictor ran at {result.predictor_status.get('scheduling')}")
    print(
        f"trainer: {trainer.get('updates')} updates, {trainer.get('num_models')} local model(s), "
        f"{trainer.get('learned_pairs')} pairs learned, {trainer.get('snapshots_published')} snapshots"
    )
    for training, label in ((True, "training passes (trainer busy)"), (False, "frozen pass")):
        if (result.num_train_passes > 0) if training else config.loop.frozen_pass:
            p50, p99 = result.latency_percentiles(training=training)
            print(f"command -> joint command latency, {label}: p50 {p50 * 1e3:.2f}, p99 {p99 * 1e3:.2f} ms")
    return 0


def _add_ros_parser(commands) -> None:
    """The ``ros`` command: one node, or the three-process demo (ROS 2 is imported only when run)."""
    ros = commands.add_parser(
        "ros",
        help="ROS 2 nodes: predictor, trainer, simulated arm, and a demo",
        description=inspect.getdoc(_add_ros_parser),
        formatter_class=_HelpFormatter,
    )
    nodes = ros.add_subparsers(dest="ros_command", required=True, help="the node to run, or the demo")
    for name, text in (
        ("predictor", "commanded positions -> joint commands from the newest snapshot"),
        ("trainer", "the robot's measurements -> snapshots"),
        ("sim-arm", "the config's simulated arm as a ROS robot"),
    ):
        node = nodes.add_parser(name, help=text, description=text, formatter_class=_HelpFormatter)
        node.add_argument("--config", help="a case YAML (default: the built-in case)")
        _add_scheduling_arguments(node)
        node.add_argument(
            "--nice", type=int, default=0, help="the process's nice value, -20..19 (lower runs first)"
        )
        node.add_argument(
            "ros_args", nargs="*", help="after --: ROS arguments, e.g. -- --ros-args -p rate_hz:=100"
        )
        node.set_defaults(run=_ros_node, node=name)
    demo = _add_command(nodes, "demo", _ros_demo, "the three nodes in processes of their own and a tester")
    demo.add_argument("--config", help="a case YAML, e.g. configs/table1/pentagon.yaml")
    demo.add_argument("--domain-id", type=int, help="the demo's ROS domain id (default: from the process id)")
    demo.add_argument("--workdir", help="for the nodes' logs and the checkpoint (default: a new temp dir)")
    demo.add_argument("--timeout", type=float, default=180.0, help="seconds to wait for the first model")
    _add_scheduling_arguments(demo, owner="the predictor's", runs="the predictor and the tester")
    demo.add_argument("--trainer-nice", type=int, default=10, help="the trainer's nice value")


def _add_scheduling_arguments(parser, *, owner: str = "the node's", runs: str = "the node") -> None:
    """A ``ros`` command's ``--executor`` and ``--fifo-priority`` (docs/ros.md, "Latency")."""
    parser.add_argument(
        "--executor",
        help=f"{owner} executor: multi-threaded or single-threaded (default: multi-threaded)",
    )
    parser.add_argument(
        "--fifo-priority",
        type=int,
        help=f"run {runs} at this SCHED_FIFO real-time priority, 1..99 (needs CAP_SYS_NICE; a warning "
        "if not permitted)",
    )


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
        total=not args.no_total,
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
            passes = (
                f" {_figure(row.first_pass_rmse * 1e3):>10s} {_figure(row.last_train_pass_rmse * 1e3):>10s}"
            )
        else:
            passes = f" {_figure(row.relative_rmse):>9s}"
        print(
            f"{row.method:16s} {spread:>22s} {row.worst_to_median:9.2f}{passes} "
            f"{_seconds(row.median_update_seconds):>10s} {_seconds(row.p95_update_seconds):>10s} "
            f"{row.num_models:6.1f} {row.num_inducing:8.0f}"
        )


def _seconds(value: float) -> str:
    return "-" if np.isnan(value) else f"{value:.3f} s"


def _figure(value: float) -> str:
    return "-" if np.isnan(value) else f"{value:.3g}"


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
            + f" {_figure(target.accuracy_vs_total):>10s} {_figure(target.speed_vs_total):>8s} {aim:>4s}"
        )
    print(f"floors met: {met} of {met + missed}")


def _add_scenarios_parser(benches) -> None:
    """``solar-gp bench scenarios``: its own parser block."""
    scenarios = _add_command(
        benches,
        "scenarios",
        _bench_scenarios,
        "the scenario suite: SOLAR-GP at its defaults (or --set) against baselines",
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
    scenarios.add_argument(
        "--no-total",
        action="store_true",
        help="leave out the streaming SGP of SOLAR-GP's total inducing count (the costliest run)",
    )


# ------------------------------------------------------------------------------ bench lag

FIG5_CONFIG = Path("configs") / "fig5_baxter.yaml"
"""The case ``bench lag`` runs by default (from the repository's root)."""


def _bench_lag(args: argparse.Namespace) -> int:
    """Run a case in the parallel runtime with its trainer slowed 1x, 2x, 4x, 8x, with and without a budget.

    The trainer learns --factors times slower than the machine allows (after each update it sleeps
    factor - 1 times the update's duration). Under "budget" each update learns at most --max-pairs
    pairs (an even sub-sample of those pending, the rest later) and its optimiser iterations are cut
    to keep it near --budget-seconds; under "none" nothing bounds it. The budget is the config's
    (loop.max_batch, loop.update_budget), or where it sets none the rule docs/runtime.md gives: twice
    the least batch (loop.train_every) and the time a batch takes to arrive. One line per run: the frozen
    and last training pass RMSE, the local models at the end, the updates and their median duration,
    pairs and iterations, the most pairs an update learned while training ran, the pairs of the final
    update (when training stops), and the median cost of the model checkpoint sent with each snapshot.
    The runs are paced in wall-clock time: their figures depend on the machine's load.
    """
    if args.out is not None and args.out.suffix not in ROW_FILE_TYPES:
        raise ValueError(f"--out must name a .json or a .csv file, got {str(args.out)!r}")
    case = load_config(TeleopConfig, args.config)
    if args.num_points is not None:
        case = replace(case, trajectory=replace(case.trajectory, num_points=args.num_points))
    if args.passes is not None:
        case = replace(case, loop=replace(case.loop, num_train_passes=args.passes))
    loop = case.loop
    if args.max_pairs is None:
        max_pairs = loop.max_batch or 2 * loop.train_every
    else:
        max_pairs = args.max_pairs or None
    if args.budget_seconds is not None:
        seconds = args.budget_seconds or None
    elif loop.update_budget is not None or loop.rate_hz is None:  # (no rate: refused below)
        seconds = loop.update_budget
    else:
        seconds = loop.train_every / loop.rate_hz
    if "budget" in args.mode and max_pairs is None and seconds is None:
        raise ValueError("--mode budget with --max-pairs 0 and --budget-seconds 0 would bound nothing")
    budget = UpdateBudget(max_pairs=max_pairs, seconds=seconds, min_iters=args.min_iters)
    budgets = {mode: budget if mode == "budget" else None for mode in dict.fromkeys(args.mode)}
    pairs = "no cap" if max_pairs is None else f"{max_pairs} pairs"
    target = "no time target" if seconds is None else f"{seconds:g} s"
    print(
        f"{case.name}: {case_waypoints(case).shape[0]} waypoints x {case.loop.num_train_passes} training "
        f"passes at {case.loop.rate_hz:g} Hz, at least {case.loop.train_every} pairs an update; budget: "
        f"{pairs}, {target} per update, at least {args.min_iters} iteration(s)"
    )
    print(
        f"{'budget':>6s} {'slowdown':>8s} {'seed':>4s} {'frozen [mm]':>11s} {'last train [mm]':>15s} "
        f"{'models':>6s} {'updates':>7s} {'update [s]':>10s} {'pairs':>5s} {'most':>5s} {'iters':>5s} "
        f"{'final':>5s} {'ckpt [ms]':>9s} {'ckpt [kB]':>9s} {'faults':>6s} {'run [s]':>7s}"
    )

    def line(run: benchmarks.LagRun) -> None:
        print(
            f"{run.budget:>6s} {run.slowdown:8g} {run.seed:4d} {run.frozen_rmse * 1e3:11.2f} "
            f"{run.last_train_pass_rmse * 1e3:15.2f} {run.num_models:6d} {run.num_updates:7d} "
            f"{run.median_update_seconds:10.3f} {run.median_update_pairs:5.0f} {run.most_update_pairs:5d} "
            f"{_figure(run.median_iterations):>5s} {run.final_update_pairs:5d} "
            f"{run.median_checkpoint_seconds * 1e3:9.1f} {run.median_checkpoint_bytes / 1e3:9.0f} "
            f"{run.num_faults:6d} {run.run_seconds:7.1f}",
            flush=True,
        )

    runs = benchmarks.lag_benchmark(
        case, budgets, slowdowns=args.factors, seeds=args.seeds or case.seeds[:1], progress=line
    )
    if args.out is not None:
        print(f"wrote {_write_rows(args.out, runs)}")
    return 0


ROW_FILE_TYPES = (".json", ".csv")
"""The files ``_write_rows`` writes, by suffix."""


def _write_rows(path: Path, rows: list) -> Path:
    """Write dataclass ``rows`` to ``path``: a JSON list of objects (.json) or a CSV table (.csv)."""
    records = [dataclasses.asdict(row) for row in rows]
    if path.suffix == ".json":
        numbers = [{k: json_number(v) for k, v in record.items()} for record in records]
        path.write_text(json.dumps(numbers, indent=1, allow_nan=False) + "\n")
    else:
        with path.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(records[0]) if records else [])
            writer.writeheader()
            writer.writerows(records)
    return path


def _add_lag_parser(benches) -> None:
    """``solar-gp bench lag``: its own parser block."""
    lag = _add_command(
        benches, "lag", _bench_lag, "Fig. 5 with the trainer slowed 1x-8x, with and without an update budget"
    )
    lag.add_argument("--config", type=Path, default=FIG5_CONFIG, help="a case YAML with loop.rate_hz set")
    lag.add_argument(
        "--factors",
        type=float,
        nargs="+",
        default=list(benchmarks.LAG_SLOWDOWNS),
        help="the trainer's slow-down factors (1: unslowed)",
    )
    lag.add_argument("--seeds", type=int, nargs="+", help="seeds (default: the config's first)")
    lag.add_argument(
        "--mode",
        nargs="+",
        choices=("budget", "none"),
        default=["budget", "none"],
        help="with the update budget, without one, or both",
    )
    lag.add_argument(
        "--max-pairs",
        type=int,
        help="the budget's most pairs per update, 0 for no cap (default: loop.max_batch, else twice "
        "loop.train_every)",
    )
    lag.add_argument(
        "--budget-seconds",
        type=float,
        help="the budget's target update duration [s], 0 for none (default: loop.update_budget, else "
        "loop.train_every / loop.rate_hz)",
    )
    lag.add_argument(
        "--min-iters", type=int, default=1, help="the fewest iterations the budget allows an update"
    )
    lag.add_argument("--num-points", type=int, help="waypoints per pass (default: the config's)")
    lag.add_argument("--passes", type=int, help="training passes (default: the config's)")
    lag.add_argument("--out", type=Path, help="also write every run's figures to this .json or .csv file")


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
        help="benchmarks: prediction latency, update cost, the scenario suite",
        description="Speed benchmarks that print their figures; ratios are measured side by side.",
        formatter_class=_HelpFormatter,
    )
    benches = bench.add_subparsers(
        dest="benchmark", required=True, metavar="{predict,update,scenarios,lag}", help="the benchmark to run"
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
    update.add_argument(
        "--compare",
        action="store_true",
        help="instead: replay Table I cases' updates through GPy's training path and the lean path",
    )
    update.add_argument(
        "--config",
        nargs="+",
        type=Path,
        help=f"--compare: case YAML files (default: {TABLE1_CONFIGS}/*.yaml)",
    )
    update.add_argument("--seed", type=int, default=0, help="--compare: the run's seed")
    _add_scenarios_parser(benches)
    _add_lag_parser(benches)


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
        metavar="{run,demo,sweep,plot,bench,ros}",
        help=f"the command (default: {DEFAULT_COMMAND})",
    )
    _add_run(commands)
    _add_demo(commands)
    _add_sweep(commands)
    _add_plot(commands)
    _add_bench(commands)
    _add_ros_parser(commands)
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
