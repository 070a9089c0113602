"""One stream scenario of the suite with a constant added to every output, training and test alike.

    python scripts/probe_offset.py SCENARIO OFFSET --seeds 0 1 2 [--set KEY=VALUE ...] [--jitter J]

Per seed and in the mean over seeds, the test RMSE against the noise-free map (plus the constant) of
SolarGP (``num_inducing`` the scenario's, then ``--set``), of its base model alone and of one streaming
SGP of the same M at its defaults (the suite's ``SSGP (M)``). ``--jitter`` sets the package's jitter
(``solar_gp.set_jitter``) first. A development aid behind docs/choices.md: a zero-mean GP of outputs
whose constant part is large against their variation.
"""

import argparse
import warnings

import numpy as np

from solar_gp import SolarGP, set_jitter
from solar_gp.baselines import StreamingSparseGP
from solar_gp.experiment.config import parse_assignments
from solar_gp.experiment.scenarios import learn_stream, load_scenarios, stream_batches, stream_test_set
from solar_gp.metrics import rmse


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("offset", type=float)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--jitter", type=float)
    args = parser.parse_args()
    if args.jitter is not None:
        set_jitter(args.jitter)
    settings = parse_assignments(args.set)
    scenario = load_scenarios([args.scenario])[0]
    rows = []
    for seed in args.seeds:
        batches = [(X, Y + args.offset) for X, Y in stream_batches(scenario.stream, seed)]
        X_test, F_test = stream_test_set(scenario.stream, seed)
        F_test = F_test + args.offset
        solar = SolarGP(num_inducing=scenario.num_inducing, seed=seed, **settings)
        ssgp = StreamingSparseGP(num_inducing=scenario.num_inducing, seed=seed)
        for model in (solar, ssgp):
            learn_stream(model, batches)
        rows.append(
            [
                rmse(solar.predict(X_test)[0] - F_test),
                rmse(solar.predict_base(X_test)[0] - F_test),
                rmse(ssgp.predict(X_test)[0] - F_test),
            ]
        )
        solar_rmse, base_rmse, ssgp_rmse = rows[-1]
        print(f"seed {seed}: SOLAR-GP {solar_rmse:.4g}  base alone {base_rmse:.4g}  SSGP (M) {ssgp_rmse:.4g}")
    mean = np.mean(rows, axis=0)
    print(
        f"{args.scenario} + {args.offset:g}, mean over {len(rows)} seed(s): SOLAR-GP {mean[0]:.4g}  "
        f"base alone {mean[1]:.4g}  SSGP (M) {mean[2]:.4g}"
    )


if __name__ == "__main__":
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    main()
