"""The ``solar-gp`` command line: ``solar-gp`` alone runs the default job on its built-in configuration."""

from __future__ import annotations

import argparse
import logging
import sys

from .experiment.config import load_config
from .experiment.runner import TeleopConfig, run_case
from .experiment.sine import GrowingSineConfig, run_growing_sine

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
