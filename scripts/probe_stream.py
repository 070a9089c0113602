"""One stream scenario of the suite with SolarGP at given options: base model and mixture along the way.

    python scripts/probe_stream.py SCENARIO SEED [KEY=VALUE ...]

Prints every fourth update (and the last): the update's index, the number of local models, the base
model's lengthscales, kernel and noise variances (of Y / s), and the test RMSE of the base model alone
and of the mixture, in the units of the outputs; then how many of the stream's pairs the local models
hold, and how many only the base model learned (``SolarGP.num_unassigned``: too few of an update's pairs
to open a model); last, the noise variance the stream was made with beside the base model's and those of
the local models given M pairs or more, all of ``Y / s``. A development aid behind docs/choices.md.
"""

import sys
import warnings

import numpy as np

from solar_gp import SolarGP
from solar_gp.experiment.config import parse_assignments
from solar_gp.experiment.scenarios import load_scenarios, stream_batches, stream_test_set


def main():
    name, seed = sys.argv[1], int(sys.argv[2])
    settings = parse_assignments(sys.argv[3:])
    scenario = load_scenarios([name])[0]
    batches = stream_batches(scenario.stream, seed)
    X_test, F_test = stream_test_set(scenario.stream, seed)
    model = SolarGP(num_inducing=scenario.num_inducing, seed=seed, **settings)
    model.initialize(*batches[0])
    for i, (X, Y) in enumerate(batches[1:]):
        model.update(X, Y)
        if i % 4 == 0 or i == len(batches) - 2:
            kern, base = model.base_model.kern, model.base_model
            base_rmse = np.sqrt(np.mean((model.predict_base(X_test)[0] - F_test) ** 2))
            rmse = np.sqrt(np.mean((model.predict(X_test)[0] - F_test) ** 2))
            print(
                f"{i} models {model.num_models} lengthscale {np.round(np.asarray(kern.lengthscale), 3)} "
                f"variance {kern.variance.item():.3g} noise {base.likelihood.variance.item():.2e} "
                f"base {base_rmse:.4f} solar {rmse:.4f}",
                flush=True,
            )
    total = sum(X.shape[0] for X, _ in batches)
    print(
        f"local models hold {int(model.pair_counts.sum())} of {total} pairs; "
        f"{model.num_unassigned} only in the base model (too few to open a model)"
    )
    made_with = (scenario.stream.noise * scenario.stream.output_scale / model.output_scale) ** 2
    informed = sorted(
        local.likelihood.variance.item()
        for local, count in zip(model.local_models, model.pair_counts)
        if count >= scenario.num_inducing
    )
    print(
        f"noise variances (of Y / s): the stream's {made_with:.2e}, the base model's "
        f"{model.base_model.likelihood.variance.item():.2e}, the local models of M pairs or more "
        + " ".join(f"{v:.2e}" for v in informed)
    )


if __name__ == "__main__":
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    main()
