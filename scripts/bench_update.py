"""Training cost against data seen: a SolarGP update against SGPR retrained from scratch.

An OSGPR update sees only its new batch and the frozen summary of the old posterior, so its cost must
not grow with the pairs seen before; Titsias' SGPR retrained on all data so far (the
:class:`solar_gp.baselines.BatchSGPR` of the Table I runs) grows with them. Both run as the Table I
configs run them: SolarGP with 10 warm-started optimiser iterations per model, the refit from
scratch with up to 200 (it converges before the cap: the L-BFGS function evaluations it used are
printed). The refit is timed as ``BatchSGPR.update``: all pairs so far plus the new batch, one fit.

    python scripts/bench_update.py [--batch 10] [--repeats 5] [--max-iters 10] [--refit-max-iters 200]
                                   [--pairs 330 1000 5000 20000]
"""

import argparse
import statistics
import time

import numpy as np

from solar_gp import SolarGP
from solar_gp.baselines import BatchSGPR


def stream(rng, n):
    """n pairs of a smooth 2-D -> 4-D map on a bounded region (revisited, as a robot's workspace is)."""
    X = rng.uniform(-1.0, 1.0, (n, 2))
    Y = np.hstack([np.sin(2 * X), np.cos(3 * X)])
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def seconds(update, batches):
    """Median seconds of ``update(X, Y)`` over the batches."""
    durations = []
    for X, Y in batches:
        start = time.perf_counter()
        update(X, Y)
        durations.append(time.perf_counter() - start)
    return statistics.median(durations)


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--batch", type=int, default=10, help="pairs per timed update")
    parser.add_argument("--repeats", type=int, default=5, help="timed updates per size (median)")
    parser.add_argument("--max-iters", type=int, default=10, help="SolarGP iterations per model")
    parser.add_argument("--refit-max-iters", type=int, default=200, help="cap on the refit's iterations")
    parser.add_argument("--inducing", type=int, default=25)
    parser.add_argument(
        "--pairs", type=int, nargs="+", default=[330, 1000, 5000, 20000], help="pairs seen first"
    )
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    solar = SolarGP(args.inducing, 0.5, max_iters=args.max_iters, seed=0)
    solar.initialize(*stream(rng, 30))
    seen, X_all, Y_all = 30, [], []
    rows = []
    for target in args.pairs:
        while seen < target:
            X, Y = stream(rng, min(250, target - seen))
            solar.update(X, Y)
            X_all.append(X)
            Y_all.append(Y)
            seen += X.shape[0]
        batches = [stream(rng, args.batch) for _ in range(args.repeats)]
        solar_seconds = seconds(solar.update, batches)
        refit = BatchSGPR(args.inducing, max_iters=args.refit_max_iters, seed=0)
        refit_seconds, evaluations = [], []
        for X, Y in batches[:3]:
            refit.initialize(np.vstack(X_all), np.vstack(Y_all))
            refit_seconds.append(seconds(refit.update, [(X, Y)]))
            evaluations.append(refit.model.optimization_runs[-1].funct_eval)
        for X, Y in batches:
            X_all.append(X)
            Y_all.append(Y)
        seen += args.batch * args.repeats
        rows.append(
            (target, solar.num_models, solar_seconds, statistics.median(refit_seconds), max(evaluations))
        )
    print(
        f"update of {args.batch} pairs, M={args.inducing}: SolarGP (median of {args.repeats}, "
        f"{args.max_iters} iterations per model) against SGPR refit on all data (median of 3, "
        f"at most {args.refit_max_iters} iterations)"
    )
    print(
        f"{'pairs seen':>10s} {'models':>7s} {'SolarGP [s]':>12s} {'SGPR refit [s]':>15s} "
        f"{'refit evals':>12s} {'refit/SolarGP':>14s}"
    )
    for seen_, models, solar_s, refit_s, evals in rows:
        print(
            f"{seen_:10d} {models:7d} {solar_s:12.3f} {refit_s:15.3f} {evals:12d} {refit_s / solar_s:14.1f}"
        )
    first, last = rows[0], rows[-1]
    print(
        f"growth {first[0]} -> {last[0]} pairs: SolarGP x{last[2] / first[2]:.2f}, "
        f"SGPR refit x{last[3] / first[3]:.2f}"
    )


if __name__ == "__main__":
    main()
