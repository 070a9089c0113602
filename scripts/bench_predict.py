"""Prediction latency: ``PredictorSnapshot.predict`` against GPy's own ``predict``, in one process.

Builds K seeded ``GPy.models.SparseGPRegression`` models (random data and hyperparameters, so valid
GPy posteriors) and times, with ``time.perf_counter_ns`` after a warm-up:

- one query through the snapshot (all K models, weights and mixture);
- one ``SparseGPRegression.predict`` call on one model, and the loop of it over the K models;
- the reference ``mixture_predict`` (the per-model loop plus weighting) at one query;
- a batch of queries in one call, snapshot and reference.

Queries cycle through a pool of distinct arrays so that GPy's kernel cache never answers from memory.

    python scripts/bench_predict.py                 # K=10, M=25, d=3, R=8
    python scripts/bench_predict.py --models 20 --inducing 50
"""

import argparse
import gc
import time

import GPy
import numpy as np

from solar_gp.local.mixture import WEIGHTING_RULES, mixture_predict
from solar_gp.local.snapshot import PredictorSnapshot


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--models", type=int, default=10, help="number of local models K")
    parser.add_argument("--inducing", type=int, default=25, help="inducing inputs per model M")
    parser.add_argument("--input-dim", type=int, default=3, help="input dimension d")
    parser.add_argument("--outputs", type=int, default=8, help="output dimension R")
    parser.add_argument("--batch", type=int, default=1000, help="queries in the batched call")
    parser.add_argument("--repeats", type=int, default=20000, help="timed single-query calls")
    parser.add_argument("--weighting", choices=WEIGHTING_RULES, default="precision")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def build_models(rng, num_models, num_inducing, input_dim, num_outputs):
    """K sparse GPs on random data around random centres; returns (models, centres, W)."""
    centers = rng.uniform(-2.0, 2.0, size=(num_models, input_dim))
    models = []
    for c in centers:
        X = c + 0.5 * rng.normal(size=(4 * num_inducing, input_dim))
        Y = np.sin(X @ rng.normal(size=(input_dim, num_outputs))) + 0.05 * rng.normal(
            size=(len(X), num_outputs)
        )
        kernel = GPy.kern.RBF(
            input_dim,
            variance=rng.uniform(0.5, 2.0),
            ARD=True,
            lengthscale=rng.uniform(0.3, 1.5, size=input_dim),
        )
        model = GPy.models.SparseGPRegression(X, Y, kernel, Z=X[:num_inducing].copy())
        model.likelihood.variance = rng.uniform(0.005, 0.05)
        models.append(model)
    return models, centers, 1.0 / rng.uniform(0.3, 1.5, size=input_dim) ** 2


def time_calls(fn, inputs, repeats, *, warmup=None):
    """Per-call wall times in ns of ``fn(x)`` cycling through ``inputs``."""
    warmup = max(repeats // 10, 10) if warmup is None else warmup
    for i in range(warmup):
        fn(inputs[i % len(inputs)])
    times = np.empty(repeats)
    gc.disable()
    try:
        for i in range(repeats):
            x = inputs[i % len(inputs)]
            start = time.perf_counter_ns()
            fn(x)
            times[i] = time.perf_counter_ns() - start
    finally:
        gc.enable()
    return times


def fmt(ns):
    return f"{ns / 1e3:9.1f} us" if ns < 1e6 else f"{ns / 1e6:9.2f} ms"


def main():
    args = parse_args()
    rng = np.random.default_rng(args.seed)
    models, centers, W = build_models(rng, args.models, args.inducing, args.input_dim, args.outputs)
    snapshot = PredictorSnapshot.from_models(models, centers, W, weighting=args.weighting)
    pool = [centers[rng.integers(args.models)] + rng.normal(size=(1, args.input_dim)) for _ in range(256)]
    batches = [rng.uniform(-2.5, 2.5, size=(args.batch, args.input_dim)) for _ in range(4)]
    few = max(args.repeats // 20, 50)

    def reference(X):
        return mixture_predict(models, centers, W, X, weighting=args.weighting)

    def gpy_loop(X):
        return [m.predict(X) for m in models]

    rows = [
        ("snapshot.predict, 1 query", time_calls(snapshot.predict, pool, args.repeats)),
        ("GPy SparseGPRegression.predict, 1 model, 1 query", time_calls(models[0].predict, pool, few * 4)),
        (f"GPy predict looped over the {args.models} models, 1 query", time_calls(gpy_loop, pool, few)),
        ("mixture_predict (reference), 1 query", time_calls(reference, pool, few)),
        (f"snapshot.predict, {args.batch} queries in one call", time_calls(snapshot.predict, batches, 50)),
        (f"mixture_predict (reference), {args.batch} queries", time_calls(reference, batches, 20)),
    ]
    error = max(np.max(np.abs(a - b)) for a, b in zip(snapshot.predict(batches[0]), reference(batches[0])))

    print(
        f"K={args.models} models, M={args.inducing} inducing, d={args.input_dim}, R={args.outputs}, "
        f"weighting={args.weighting!r}, numpy {np.__version__}, GPy {GPy.__version__}"
    )
    width = max(len(name) for name, _ in rows)
    print(f"{'':{width}}  {'median':>12}  {'p90':>12}  {'calls':>6}")
    for name, times in rows:
        print(f"{name:{width}}  {fmt(np.median(times))}  {fmt(np.percentile(times, 90))}  {len(times):6d}")
    single, gpy_one, gpy_loop_times = (np.median(t) for _, t in rows[:3])
    print(f"one GPy predict (1 model) / snapshot predict ({args.models} models): {gpy_one / single:.1f}x")
    print(f"GPy loop over {args.models} models / snapshot predict: {gpy_loop_times / single:.1f}x")
    print(f"max |snapshot - reference| over {args.batch} queries (mean and var): {error:.1e}")


if __name__ == "__main__":
    main()
