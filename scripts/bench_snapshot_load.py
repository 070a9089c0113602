"""Loading a saved ``PredictorSnapshot`` against predicting with it, for a snapshot of many local models.

A predictor node receives a snapshot (its saved bytes) every few updates; loading should cost little
next to the control loop. This script saves one snapshot of ``--models`` RBF models (synthetic
posteriors of the given sizes), then times, interleaved in one run:

- ``load``: ``PredictorSnapshot.load`` of the bytes (the package's loader);
- ``via GPy kernels``: the same arrays rebuilt the way the loader of format version 1 did, one
  ``GPy.kern.RBF`` per model passed to the validating constructor;
- ``predict``: one single-query ``predict`` on the loaded snapshot, for scale.

    python scripts/bench_snapshot_load.py [--models 60] [--inducing 25] [--repeats 30]

Run it with ``PYTHONPATH`` on an older checkout to time that checkout's ``load`` (the other rows work
with any version).
"""

import argparse
import io
import time

import GPy
import numpy as np

from solar_gp import PredictorSnapshot


def synthetic_snapshot(num_models, num_inducing, input_dim, output_dim, seed=0):
    """A snapshot of ``num_models`` RBF models with random (valid) posteriors."""
    rng = np.random.default_rng(seed)
    roots = rng.normal(size=(num_models, num_inducing, num_inducing))
    return PredictorSnapshot(
        rng.normal(size=(num_models, input_dim)),
        rng.uniform(0.5, 2.0, size=input_dim),
        Z=list(rng.normal(size=(num_models, num_inducing, input_dim))),
        woodbury_vector=list(rng.normal(size=(num_models, num_inducing, output_dim))),
        woodbury_inv=[a @ a.T for a in roots],
        noise_variance=rng.uniform(1e-3, 1e-2, size=num_models),
        kernels=[
            GPy.kern.RBF(input_dim, variance=v, lengthscale=rng.uniform(0.3, 1.0, size=input_dim), ARD=True)
            for v in rng.uniform(0.5, 2.0, size=num_models)
        ],
        weighting="precision",
    )


def rebuilt_through_gpy_kernels(snapshot):
    """The snapshot rebuilt as the version-1 loader did: a GPy RBF per model, then the constructor."""
    state = snapshot.__getstate__()
    sizes = state["_num_inducing"]
    kernels = [
        GPy.kern.RBF(snapshot.input_dim, variance=v, lengthscale=lengths, ARD=True)
        for v, lengths in zip(state["_kern_variance"], state["_lengthscale"])
    ]
    return PredictorSnapshot(
        state["_centers"],
        state["_W"],
        Z=[z[:m] for z, m in zip(state["_Z"], sizes)],
        woodbury_vector=[v[:m] for v, m in zip(state["_woodbury_vector"], sizes)],
        woodbury_inv=[a[:m, :m] for a, m in zip(state["_woodbury_inv"], sizes)],
        noise_variance=state["_noise_variance"],
        kernels=kernels,
        weighting=state["_weighting"],
        top_k=state["_top_k"],
        fallback_log_proximity=state["_fallback_log_proximity"],
    )


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--models", type=int, default=60)
    parser.add_argument("--inducing", type=int, default=25)
    parser.add_argument("--input-dim", type=int, default=2)
    parser.add_argument("--output-dim", type=int, default=6, help="R: 2 per joint ([sin q, cos q])")
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()

    snapshot = synthetic_snapshot(args.models, args.inducing, args.input_dim, args.output_dim)
    buffer = io.BytesIO()
    snapshot.save(buffer)
    data = buffer.getvalue()
    loaded = PredictorSnapshot.load(io.BytesIO(data))
    query = snapshot.centers[:1] + 0.1
    for got, want in zip(loaded.predict(query), snapshot.predict(query)):
        assert np.array_equal(got, want), "the loaded snapshot predicts differently"

    cases = {
        "load": lambda: PredictorSnapshot.load(io.BytesIO(data)),
        "via GPy kernels": lambda: rebuilt_through_gpy_kernels(loaded),
        "predict": lambda: loaded.predict(query),
    }
    times = {name: [] for name in cases}
    for _ in range(args.repeats):  # interleaved, so that the machine's load falls on every case alike
        for name, case in cases.items():
            start = time.perf_counter()
            case()
            times[name].append(time.perf_counter() - start)
    print(
        f"{args.models} models, M = {args.inducing}, d = {args.input_dim}, R = {args.output_dim}: "
        f"{len(data) / 1024:.0f} KiB saved; {args.repeats} repeats"
    )
    for name, values in times.items():
        values = 1e3 * np.array(values)
        print(f"  {name:<16} median {np.median(values):8.3f} ms   min {values.min():8.3f} ms")


if __name__ == "__main__":
    main()
