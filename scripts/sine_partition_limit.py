"""How well can any local model do on the growing sine? Exact GPs on SolarGP's own partition.

Fig. 3 compares SolarGP with one sparse GP holding as many inducing inputs as all local models together.
This script takes the partition SolarGP made of the stream (each pair to its nearest center under W),
fits an exact GP with its own optimised RBF hyperparameters to each part, combines them with SolarGP's
weighting rules, and prints the RMSE against sin(x) beside SolarGP's and the single models'. Exact
local GPs are what SolarGP's sparse local models approximate, so their RMSE is the reference for what
a mixture of models each trained on its own part can reach; the single exact GP is the same for one
model on all the data.

    python scripts/sine_partition_limit.py [--seeds 0 1 2]
"""

import argparse

import GPy
import numpy as np

from solar_gp.experiment.sine import GrowingSineConfig, run_growing_sine
from solar_gp.gp.training import train
from solar_gp.local.mixture import combine, mixture_weights
from solar_gp.local.partition import log_proximity
from solar_gp.metrics import rmse

RULES = ("precision", "nearest")


def exact_gp(X, Y):
    """An exact GP with an RBF kernel, optimised on (X, Y)."""
    model = GPy.models.GPRegression(X, Y, GPy.kern.RBF(1))
    train(model, 200)
    return model


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = parser.parse_args()
    print(
        f"RMSE against sin(x); SolarGP weighting {GrowingSineConfig().weighting!r}; "
        "exact local GPs on SolarGP's partition"
    )
    print(
        f"{'seed':>4s} {'models':>6s} {'SolarGP':>8s} {'SGPR':>8s} {'exact GP':>8s} "
        + " ".join(f"{'local ' + rule:>16s}" for rule in RULES)
    )
    for seed in args.seeds:
        result = run_growing_sine(GrowingSineConfig(seed=seed))
        solar = result.solar
        labels = np.argmax(log_proximity(result.X, solar.centers, solar.W), axis=1)
        truth = np.sin(result.X_test)
        parts = [exact_gp(result.X[labels == k], result.Y[labels == k]) for k in np.unique(labels)]
        predictions = [part.predict_noiseless(result.X_test) for part in parts]
        means = np.stack([mean for mean, _ in predictions])  # [K, T, 1]
        variances = np.stack([var for _, var in predictions])  # [K, T, 1]
        log_w = log_proximity(result.X_test, solar.centers[np.unique(labels)], solar.W)
        weights = {rule: mixture_weights(log_w, variances[..., 0].T, rule) for rule in RULES}
        local = {rule: rmse(combine(p, means, variances)[0] - truth) for rule, p in weights.items()}
        single = rmse(exact_gp(result.X, result.Y).predict_noiseless(result.X_test)[0] - truth)
        ours, sgpr = result.rmse["SOLAR-GP"], result.rmse["SGPR (batch)"]
        print(
            f"{seed:4d} {solar.num_models:6d} {ours:8.4f} {sgpr:8.4f} {single:8.4f} "
            + " ".join(f"{local[rule]:16.4f}" for rule in RULES)
        )


if __name__ == "__main__":
    main()
