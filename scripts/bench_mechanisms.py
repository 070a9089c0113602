"""SolarGP's learning options on three small streams where data arrive region by region.

    python scripts/bench_mechanisms.py [--seeds 0 1 2] [--jobs 2] [--streams sine disc tour]
        [--candidate NAME KEY=VALUE ...]...

Streams (each SolarGP candidate gets the stream's own num_inducing / w_gen unless it sets them):

- ``sine``: y = sin(2x) + N(0, 0.05^2), 40 batches of 20 pairs from a window [0.3 i, 0.3 i + 1) sliding
  over a 13-fold range; M = 10, w_gen 0.5; RMSE of the noiseless function over the whole range.
- ``disc``: a 2-D to 2-D map on a disc whose radius grows from 0.2 to 1 over 18 batches (each from the
  new ring); M = 15, w_gen 0.6; RMSE over the disc.
- ``tour``: a planar 3-link arm tracks four small circles across its reach in turn (one training
  pass), then a frozen pass over all four; M = 25, w_gen 0.98; frozen-pass RMSE [mm].
- ``scale``: the sine stream with outputs multiplied by 1e-2, 1, 1e2, 1e4: RMSE / scale at each.

Prints, per stream and candidate, the mean (min-max) over seeds. This is a quick development aid; the
scenario suite (``solar-gp bench scenarios``) is where defaults are chosen (docs/choices.md).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import yaml
from joblib import Parallel, delayed

from solar_gp import SolarGP
from solar_gp.robots import PlanarArm, make_trajectory
from solar_gp.teleop import run_teleop

STREAMS = {
    "sine": {"num_inducing": 10, "w_gen": 0.5},
    "disc": {"num_inducing": 15, "w_gen": 0.6},
    "tour": {"num_inducing": 25, "w_gen": 0.98, "max_iters": 10},
    "scale": {"num_inducing": 10, "w_gen": 0.5},
}
SCALES = (1e-2, 1.0, 1e2, 1e4)


def sine_stream(seed: int, scale: float = 1.0):
    rng = np.random.default_rng(seed)
    batches = []
    for i in range(40):
        X = rng.uniform(0.3 * i, 0.3 * i + 1.0, (20, 1))
        batches.append((X, scale * (np.sin(2 * X) + 0.05 * rng.standard_normal(X.shape))))
    Xs = np.linspace(0.0, 12.7, 400)[:, None]
    return batches, Xs, scale * np.sin(2 * Xs)


def disc_map(X):
    return np.hstack([np.sin(3 * X[:, :1]) * np.cos(2 * X[:, 1:]), np.cos(2 * X[:, :1] + X[:, 1:])])


def disc_stream(seed: int):
    rng = np.random.default_rng(seed)
    radii = np.linspace(0.2, 1.0, 18)
    batches = []
    for i, r in enumerate(radii):
        inner = 0.0 if i == 0 else radii[i - 1]
        rad = np.sqrt(rng.uniform(inner**2, r**2, 30))
        ang = rng.uniform(0, 2 * np.pi, 30)
        X = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
        batches.append((X, disc_map(X) + 0.02 * rng.standard_normal((30, 2))))
    g = np.linspace(-1, 1, 41)
    Xs = np.array([[a, b] for a in g for b in g if a * a + b * b <= 1.0])
    return batches, Xs, disc_map(Xs)


def run_stream(batches, Xs, Fs, params):
    model = SolarGP(**params)
    model.initialize(*batches[0])
    seconds = []
    for X, Y in batches[1:]:
        start = time.perf_counter()
        model.update(X, Y)
        seconds.append(time.perf_counter() - start)
    mean, _ = model.predict(Xs)
    return float(np.sqrt(np.mean((mean - Fs) ** 2))), model.num_models, float(np.median(seconds))


def tour_waypoints(arm, q0):
    start = arm.fk(np.asarray(q0)[None])[0]
    angle0, radius = np.arctan2(start[1], start[0]), np.hypot(*start)
    path = []
    for j in range(4):
        angle = angle0 + 0.45 * j
        centre = radius * np.array([np.cos(angle), np.sin(angle)])
        loop = make_trajectory("circle", radius=0.08, centre=centre - [0.08, 0.0], num_points=60)
        loop = np.roll(loop, 0, axis=0)
        if path:
            path.append(np.linspace(path[-1][-1], loop[0], 12)[1:-1])
        path.append(loop)
    return np.vstack(path)


def run_tour(seed, params):
    arm = PlanarArm([0.4, 0.35, 0.25])
    q0 = [0.3, 0.9, 0.9]
    result = run_teleop(
        SolarGP(**params),
        arm,
        tour_waypoints(arm, q0),
        q0=q0,
        num_init=30,
        init_jitter_degrees=5.0,
        train_every=10,
        num_train_passes=1,
        rng=seed,
    )
    summary = result.summary()
    return 1e3 * summary["frozen_rmse"], summary["num_models"], summary["median_update_seconds"]


def one(stream, seed, params):
    params = {**STREAMS[stream], "seed": seed, **params}
    if isinstance(params.get("base_inducing"), str):  # "3M": a multiple of the stream's M
        params["base_inducing"] = round(float(params["base_inducing"].rstrip("M")) * params["num_inducing"])
    if stream == "tour":
        return run_tour(seed, params)
    if stream == "disc":
        return run_stream(*disc_stream(seed), params)
    if stream == "sine":
        return run_stream(*sine_stream(seed), params)
    unit = run_stream(*sine_stream(seed), params)[0]
    ratios = [run_stream(*sine_stream(seed, c), params)[0] / c / unit for c in SCALES if c != 1.0]
    return max(ratios), unit, 0.0


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--streams", nargs="+", choices=sorted(STREAMS), default=["sine", "disc", "tour"])
    parser.add_argument(
        "--candidate",
        nargs="+",
        action="append",
        metavar="NAME KEY=VALUE",
        help="a candidate and its options",
    )
    args = parser.parse_args()
    candidates = {"defaults": {}}
    for name, *pairs in args.candidate or []:
        candidates[name] = {k: yaml.safe_load(v) for k, v in (p.split("=", 1) for p in pairs)}
    jobs = [(s, c, seed) for s in args.streams for c in candidates for seed in args.seeds]
    results = Parallel(n_jobs=args.jobs)(delayed(one)(s, seed, candidates[c]) for s, c, seed in jobs)
    table = {}
    for (s, c, _), r in zip(jobs, results):
        table.setdefault((s, c), []).append(r)
    for s in args.streams:
        label = (
            "worst RMSE ratio to unit scale / unit RMSE"
            if s == "scale"
            else "error / models / median update s"
        )
        print(f"\n{s} ({label}):")
        for c in candidates:
            r = np.array(table[(s, c)])
            err = r[:, 0]
            print(
                f"  {c:28s} {err.mean():8.4f} ({err.min():.4f}-{err.max():.4f})  "
                f"{r[:, 1].mean():6.2f}  {r[:, 2].mean():.3f}   per seed: {np.round(err, 4).tolist()}"
            )


if __name__ == "__main__":
    main()
