"""Training cost against data seen: SolarGP's update time after 500, 5,000 and 20,000 pairs.

An OSGPR update sees only its new batch and the frozen summary of the old posterior, so its cost must
not grow with the pairs seen before. Titsias' SGPR retrained on all data so far is timed beside it.

    python scripts/bench_update.py [--batch 10] [--repeats 5] [--max-iters 50] [--pairs 500 5000 20000]
"""

import argparse
import statistics
import time

import GPy
import numpy as np

from solar_gp import SolarGP
from solar_gp.gp.linalg import single_threaded_blas


def stream(rng, n):
    """n pairs of a smooth 2-D -> 4-D map on a bounded region (revisited, as a robot's workspace is)."""
    X = rng.uniform(-1.0, 1.0, (n, 2))
    Y = np.hstack([np.sin(2 * X), np.cos(3 * X)])
    return X, Y + 0.01 * rng.standard_normal(Y.shape)


def timed_updates(solar, rng, batch, repeats):
    """Median seconds of ``repeats`` SolarGP updates of ``batch`` pairs each."""
    seconds = []
    for _ in range(repeats):
        X, Y = stream(rng, batch)
        start = time.perf_counter()
        solar.update(X, Y)
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds)


def sgpr_refit_seconds(X, Y, num_inducing, max_iters, rng):
    """Seconds to fit Titsias' SGPR from scratch on all of (X, Y)."""
    start = time.perf_counter()
    model = GPy.models.SparseGPRegression(X, Y, Z=X[rng.choice(X.shape[0], num_inducing, replace=False)])
    with single_threaded_blas():
        model.optimize(max_iters=max_iters)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--batch", type=int, default=10, help="pairs per timed update")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--max-iters", type=int, default=50)
    parser.add_argument("--inducing", type=int, default=25)
    parser.add_argument("--pairs", type=int, nargs="+", default=[500, 5000, 20000], help="pairs seen first")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    solar = SolarGP(args.inducing, 0.5, max_iters=args.max_iters, seed=0)
    solar.initialize(*stream(rng, 100))
    seen, X_all, Y_all = 100, [], []
    rows = []
    for target in args.pairs:
        while seen < target:
            X, Y = stream(rng, min(250, target - seen))
            solar.update(X, Y)
            X_all.append(X)
            Y_all.append(Y)
            seen += X.shape[0]
        median = timed_updates(solar, rng, args.batch, args.repeats)
        seen += args.batch * args.repeats
        sgpr = sgpr_refit_seconds(np.vstack(X_all), np.vstack(Y_all), args.inducing, args.max_iters, rng)
        rows.append((target, solar.num_models, median, sgpr))
    print(
        f"SolarGP update of {args.batch} pairs (median of {args.repeats}), M={args.inducing}, "
        f"max_iters={args.max_iters}; SGPR refit on all data with the same M and max_iters"
    )
    print(f"{'pairs seen':>10s} {'models':>7s} {'SolarGP update [s]':>19s} {'SGPR refit [s]':>15s}")
    for seen_, models, median, sgpr in rows:
        print(f"{seen_:10d} {models:7d} {median:19.3f} {sgpr:15.3f}")
    first, last = rows[0], rows[-1]
    print(
        f"ratio {last[0]}/{first[0]} pairs: SolarGP {last[2] / first[2]:.2f}, "
        f"SGPR refit {last[3] / first[3]:.2f}"
    )


if __name__ == "__main__":
    main()
