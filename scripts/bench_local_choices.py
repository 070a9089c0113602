"""SolarGP's local-model choices measured on the Table I cases: mixture weighting x new-model seeding.

At the paper's w_gen of 0.8 the base model's lengthscales are long enough that no second local model
opens on the Table I paths, so these choices only matter at a higher w_gen; this runs every case at
``--w-gen`` (0.98 by default, as the configs, where 2-25 models open) over three seeds for each
combination (at ``--max-iters`` optimiser iterations per update when given) and prints
the first-pass and frozen-pass RMSE and the number of models. Runs are stored under --out and resumed.

    python scripts/bench_local_choices.py [--w-gen 0.98] [--max-iters 200] [--jobs 2] [--cases pentagon star]
                                          [--configs configs/larger_pentagon.yaml]
"""

import argparse
from dataclasses import replace
from itertools import product
from pathlib import Path

from solar_gp.experiment.config import TeleopConfig, case_files, load_config
from solar_gp.experiment.sweep import Run, execute_all, summarize
from solar_gp.experiment.tables import mean_std

ROOT = Path(__file__).resolve().parent.parent
CASES = case_files(ROOT / "configs" / "table1")  # {name: path} of every Table I case
WEIGHTINGS = ("paper", "inverse_variance", "precision", "nearest", "local_precision")
SEEDINGS = ("hyperparameters", "posterior")


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--w-gen", type=float, default=0.98)
    parser.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    parser.add_argument("--configs", nargs="+", default=[], type=Path, help="further case YAML files")
    parser.add_argument("--weightings", nargs="+", default=list(WEIGHTINGS))
    parser.add_argument("--seedings", nargs="+", default=list(SEEDINGS))
    parser.add_argument(
        "--max-iters", type=int, default=None, help="optimiser iterations per update (default: the configs')"
    )
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "local_choices")
    args = parser.parse_args()
    paths = [CASES[name] for name in args.cases] + args.configs
    cases = [load_config(TeleopConfig, path) for path in paths]
    combos = list(product(args.weightings, args.seedings))
    runs = []
    for case in cases:
        for weighting, seeding in combos:
            params = {
                **case.model.params,
                "w_gen": args.w_gen,
                "weighting": weighting,
                "new_model_seeding": seeding,
            }
            if args.max_iters is not None:
                params["max_iters"] = args.max_iters
            model = replace(case.model, params=params, label=f"{weighting}+{seeding}@{args.w_gen:g}")
            runs += [Run(case, model, seed) for seed in case.seeds]
    table = summarize(execute_all(runs, args.out, n_jobs=args.jobs))

    print(
        f"SolarGP at w_gen {args.w_gen:g}: frozen-pass RMSE [mm] mean (std) over seeds / first pass [mm] / "
        "models"
    )
    print(f"{'case':9s} " + " ".join(f"{w + ' + ' + s:>34s}" for w, s in combos))
    for case in cases:
        cells = []
        for weighting, seeding in combos:
            entry = table[(case.name, f"{weighting}+{seeding}@{args.w_gen:g}")]
            cells.append(
                f"{mean_std(entry['frozen_rmse'], scale=1e3)} / {entry['first_pass_rmse'][0] * 1e3:6.1f} / "
                f"{entry['num_models'][0]:4.1f}"
            )
        print(f"{case.name:9s} " + " ".join(f"{c:>34s}" for c in cells))


if __name__ == "__main__":
    main()
