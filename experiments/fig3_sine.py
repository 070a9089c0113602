"""Fig. 3 (toy sine): SolarGP vs single sparse GPs of equal total inducing count on a growing range.

python experiments/fig3_sine.py [--config configs/fig3_sine.yaml] [--out results/fig3]
"""

import argparse
import copy
import json
from pathlib import Path

import numpy as np

from solar_gp.experiment.config import load_config, to_mapping
from solar_gp.experiment.plots import plot_growing_sine
from solar_gp.experiment.sine import GrowingSineConfig, run_growing_sine
from solar_gp.local.solar import SOLAR_WEIGHTING_RULES
from solar_gp.metrics import rmse

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", default=ROOT / "configs" / "fig3_sine.yaml")
    parser.add_argument("--out", default=ROOT / "results" / "fig3")
    args = parser.parse_args()
    config = load_config(GrowingSineConfig, args.config)
    result = run_growing_sine(config)
    solar, out = result.solar, Path(args.out)
    print(
        f"SOLAR-GP opened {solar.num_models} local models; single models hold {result.total_inducing} "
        "inducing inputs"
    )
    print(f"{'model':28s} {'RMSE':>8s} {'train s':>8s}")
    for name, error in result.rmse.items():
        print(f"{name:28s} {error:8.4f} {result.seconds[name]:8.1f}")
    truth = np.sin(result.X_test)
    rules = {}
    for rule in SOLAR_WEIGHTING_RULES:
        reweighted = copy.copy(solar)  # the same trained models, predicting by another rule
        reweighted.weighting, reweighted.top_k = rule, 2 if rule == "top_k" else None
        mean = reweighted.predict(result.X_test)[0]
        rules[rule] = rmse(mean - truth)
        print(f"{'SOLAR-GP, weighting ' + rule:28s} {rules[rule]:8.4f}")
    figure = plot_growing_sine(result, out / "fig3_sine.png")
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(
        json.dumps(
            {
                "config": to_mapping(config),
                "rmse": result.rmse,
                "seconds": result.seconds,
                "weighting_rmse": rules,
                "num_models": solar.num_models,
            },
            indent=2,
        )
    )
    print(f"wrote {figure} and {out / 'results.json'}")


if __name__ == "__main__":
    main()
