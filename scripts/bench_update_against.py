"""SolarGP updates of this tree against another checkout's, on the same batches, side by side.

    git worktree add ../solar_gp_2c853c2 2c853c2
    python scripts/bench_update_against.py ../solar_gp_2c853c2 [--configs configs/table1/*.yaml]
        [--seed 0] [--repeats 2]

Each Table I case runs once in this tree, as its config runs it (sequentially, a frozen pass last); the
pairs it initialises on and the batches it updates with are recorded. Each checkout then replays them
open-loop in its own process (its own ``solar_gp`` first on the path): a SolarGP of the case's inducing
count, w_gen, weighting and iterations (this tree's defaults where the case sets none), initialised on
the recorded pairs and updated with every recorded batch, the CPU time of each update taken
(``time.thread_time``, garbage collection off). The other checkout runs the algorithm as it had it; this
tree runs it with the settings that reproduce that algorithm (``SAME_ALGORITHM``: a new model seeded
from the base posterior, its hyperparameters learned at once and its noise the base model's, opened for
any pair, no output scaling, no fallback expert, no inducing inputs refreshed, the mixture weighed by
predictive variances). The checkouts
alternate, ``--repeats`` times each, and each update's time is the least over the repeats. Prints,
per case, the updates, the local models at the end of each checkout's replay, the median update of
each and their ratio, and the median cost per model trained (an update's time over the L-BFGS-B
minimisations it ran, counted in both checkouts at ``scipy.optimize.fmin_l_bfgs_b``), which compares
the training paths where rounding has taken the two replays to different numbers of local models.
See docs/training.md.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

SAME_ALGORITHM = {
    "new_model_seeding": "posterior",
    "new_model_hyperparameters": "learned",
    "min_new_pairs": 1,
    "scale_outputs": False,
    "base_fallback": False,
    "new_model_noise": "base",
    "inducing_refresh": 0.0,
    "weighting_variance": "predictive",
}
"""This tree's SolarGP settings that reproduce the algorithm of the commits before they existed."""

CASE_SETTINGS = ("num_inducing", "w_gen", "weighting", "max_iters")
"""The model settings both checkouts run with: the case's, else this tree's SolarGP defaults."""


def record_batches(config: Path, seed: int, out: Path) -> dict:
    """Run ``config`` sequentially here, write its initial pairs and update batches to ``out`` (.npz)."""
    from solar_gp import SolarGP
    from solar_gp.experiment.config import load_config
    from solar_gp.experiment.runner import TeleopConfig, run_case

    case = load_config(TeleopConfig, config)
    calls = []

    class Recording(SolarGP):
        def initialize(self, X, Y, **kwargs):
            calls.append((np.array(X), np.array(Y)))
            super().initialize(X, Y, **kwargs)

        def update(self, X, Y):
            calls.append((np.array(X), np.array(Y)))
            super().update(X, Y)

    run_case(case, seed, regressor=Recording(**{"seed": seed, **case.model.params}))
    np.savez(
        out,
        **{f"X{i}": X for i, (X, _) in enumerate(calls)},
        **{f"Y{i}": Y for i, (_, Y) in enumerate(calls)},
    )
    defaults = inspect.signature(SolarGP).parameters
    settings = {k: case.model.params.get(k, defaults[k].default) for k in CASE_SETTINGS}
    return {"name": case.name, "settings": {**settings, "seed": seed}, "num_updates": len(calls) - 1}


def replay(batches: Path, settings: dict) -> dict:
    """Initialise a SolarGP of ``settings`` on the first recorded pairs, update with the rest, timed."""
    import gc
    import time

    import scipy.optimize

    from solar_gp import SolarGP

    data = np.load(batches)
    pairs = [(data[f"X{i}"], data[f"Y{i}"]) for i in range(len(data.files) // 2)]
    model = SolarGP(**settings)
    model.initialize(*pairs[0])
    lbfgsb, calls = scipy.optimize.fmin_l_bfgs_b, []

    def counted(*args, **kwargs):
        calls.append(None)
        return lbfgsb(*args, **kwargs)

    scipy.optimize.fmin_l_bfgs_b = counted  # both checkouts' models (GPy's optimiser too) call it
    seconds, minimizations = [], []
    for X, Y in pairs[1:]:
        calls.clear()
        gc.collect()
        gc.disable()
        start = time.thread_time()
        model.update(X, Y)
        seconds.append(time.thread_time() - start)
        gc.enable()
        minimizations.append(len(calls))
    return {"seconds": seconds, "minimizations": minimizations, "num_models": model.num_models}


def run_in(tree: Path, batches: Path, settings: dict) -> dict:
    """:func:`replay` in a new process whose ``solar_gp`` is ``tree``'s."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    output = subprocess.run(
        [sys.executable, __file__, "--replay", str(batches), json.dumps(settings)],
        env=env,
        cwd=tempfile.gettempdir(),
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(output.splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("other", nargs="?", type=Path, help="the other checkout's root")
    parser.add_argument(
        "--configs", type=Path, nargs="+", default=sorted((ROOT / "configs" / "table1").glob("*.yaml"))
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=2, help="runs of each checkout per case")
    parser.add_argument("--replay", nargs=2, metavar=("BATCHES", "SETTINGS"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.replay:
        print(json.dumps(replay(Path(args.replay[0]), json.loads(args.replay[1]))))
        return
    if args.other is None or not (args.other / "solar_gp" / "__init__.py").is_file():
        parser.error(f"{args.other} is not a checkout of solar_gp (no solar_gp/__init__.py)")
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    print(f"SolarGP updates, median CPU [ms]: {args.other} against this tree ({ROOT}), seed {args.seed}")
    print(f"{'':>26s} {'update':>22s} {'per model trained':>24s}")
    print(
        f"{'case':>10s} {'updates':>7s} {'models':>7s} {'other':>8s} {'this':>8s} {'ratio':>6s}"
        f" {'other':>8s} {'this':>8s} {'ratio':>6s}"
    )
    pooled = {"other": [], "this": []}
    pooled_per_model = {"other": [], "this": []}
    with tempfile.TemporaryDirectory() as scratch:
        for config in args.configs:
            batches = Path(scratch) / f"{config.stem}.npz"
            case = record_batches(config, args.seed, batches)
            runs = {"other": [], "this": []}
            for repeat in range(args.repeats):
                order = ("other", "this") if repeat % 2 == 0 else ("this", "other")
                for side in order:
                    tree = args.other if side == "other" else ROOT
                    settings = case["settings"] if side == "other" else {**case["settings"], **SAME_ALGORITHM}
                    runs[side].append(run_in(tree, batches, settings))
            least = {side: np.min([r["seconds"] for r in runs[side]], axis=0) for side in runs}
            per_model = {side: least[side] / np.maximum(runs[side][0]["minimizations"], 1) for side in runs}
            models = "/".join(str(runs[side][0]["num_models"]) for side in ("other", "this"))
            medians = {side: float(np.median(least[side])) * 1e3 for side in least}
            model_medians = {side: float(np.median(per_model[side])) * 1e3 for side in per_model}
            for side in pooled:
                pooled[side].extend(least[side])
                pooled_per_model[side].extend(per_model[side])
            print(
                f"{case['name']:>10s} {case['num_updates']:7d} {models:>7s} {medians['other']:8.2f} "
                f"{medians['this']:8.2f} {medians['other'] / medians['this']:6.2f} "
                f"{model_medians['other']:8.2f} {model_medians['this']:8.2f} "
                f"{model_medians['other'] / model_medians['this']:6.2f}"
            )
    other, this = (float(np.median(pooled[side])) * 1e3 for side in ("other", "this"))
    other_model, this_model = (float(np.median(pooled_per_model[side])) * 1e3 for side in ("other", "this"))
    print(
        f"{'all':>10s} {len(pooled['this']):7d} {'':>7s} {other:8.2f} {this:8.2f} {other / this:6.2f} "
        f"{other_model:8.2f} {this_model:8.2f} {other_model / this_model:6.2f}"
    )


if __name__ == "__main__":
    main()
