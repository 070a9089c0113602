"""Screen candidate SolarGP defaults on the scenario suite: SOLAR-GP runs only, then a table of all labels.

    python scripts/screen_candidates.py LABEL [--set KEY=VALUE ...] [--base-factor F] [--names ...]
        [--dir configs/scenarios] [--seeds 0 1 2] [--jobs 2] [--out results/scenarios]
    python scripts/screen_candidates.py --table LABEL [LABEL ...] [--out results/scenarios]
    python scripts/screen_candidates.py --against LABEL [LABEL ...] [--out results/scenarios]
    python scripts/screen_candidates.py --gap LABEL [LABEL ...] [--out results/scenarios]

The runs are the suite's own SOLAR-GP runs (``solar-gp bench scenarios --set ... --label LABEL`` stores
the same records), without the second round that trains one streaming SGP of SOLAR-GP's total inducing
count, which costs more than everything else together. ``--base-factor F`` sets each scenario's
``base_inducing`` to F times its M; ``--dir configs/heldout`` runs the held-out variants (their
comparators must be in ``--out`` already: ``solar-gp bench scenarios --dir configs/heldout``).
``--table`` prints, per scenario, each label's SOLAR-GP error as mean (min-max) over seeds beside the
stored SSGP (M) and SGPR refit; teleoperation scenarios in mm (frozen pass), streams in the units of the
outputs (test RMSE). ``--against`` prints, per scenario and label, the mean (worst seed) and the seeds
more than 5 % worse than the run's own base model alone / more than 3 times the label's median over
seeds, then per label the geometric mean over scenarios of its mean error against the first label's, of
the per-seed ratios, and the scenarios more than 5 % better / worse. ``--gap`` prints, per scenario and
label, the label's error against the better, seed by seed, of its base model alone and SSGP (M): the
worst seed's ratio, the seeds within 5 % of both (the floors' test) and the geometric mean over seeds.
See docs/choices.md.
"""

from __future__ import annotations

import argparse
import collections
from pathlib import Path

import numpy as np
from scipy.stats import gmean

from solar_gp.experiment.config import parse_assignments
from solar_gp.experiment.scenarios import (
    BASE,
    COLLAPSE_RATIO,
    SCENARIO_DIR,
    SGPR,
    SOLAR,
    SSGP,
    WITHIN,
    ScenarioRun,
    load_scenarios,
)
from solar_gp.experiment.sweep import execute_all, load_records


def run(label, settings, base_factor, names, seeds, jobs, out, directory):
    runs = []
    for scenario in load_scenarios(names, directory):
        options = dict(settings)
        if base_factor is not None:
            options["base_inducing"] = round(base_factor * scenario.num_inducing)
        runs += [ScenarioRun(scenario, "solar", seed, options, label) for seed in seeds]
    execute_all(runs, Path(out), n_jobs=jobs)


def stored_errors(out):
    """``case -> column -> seed -> RMSE`` of every stored run, in mm for teleoperation scenarios.

    A label's SOLAR-GP runs are under the label, its base model alone under ``(label, BASE)``, the
    other methods under their names.
    """
    errors = collections.defaultdict(lambda: collections.defaultdict(dict))
    for record in load_records(Path(out), ScenarioRun):
        unit = 1e3 if record["kind"] == "teleop" else 1.0
        for method, figures in record["methods"].items():
            column = {SOLAR: record["model"], BASE: (record["model"], BASE)}.get(method, method)
            errors[record["case"]][column][record["seed"]] = unit * figures["rmse"]
    return errors


def table(labels, out):
    errors = stored_errors(out)
    columns = [*labels, SSGP, SGPR]
    print("| scenario | " + " | ".join(columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for case in sorted(errors):
        cells = []
        for column in columns:
            by_seed = errors[case].get(column, {})
            x = np.array([by_seed[s] for s in sorted(by_seed)])
            cells.append(f"{x.mean():.3g} ({x.min():.3g}-{x.max():.3g})" if x.size else "-")
        print(f"| {case} | " + " | ".join(cells) + " |")


def against(labels, out):
    errors = stored_errors(out)
    ratios, seed_ratios = collections.defaultdict(list), collections.defaultdict(list)
    print("| scenario | " + " | ".join(labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    for case in sorted(errors):
        if not any(label in errors[case] for label in labels):
            continue
        reference = errors[case].get(labels[0], {})
        cells = []
        for label in labels:
            by_seed = errors[case].get(label, {})
            seeds = sorted(by_seed)
            if not seeds:
                cells.append("-")
                continue
            x = np.array([by_seed[s] for s in seeds])
            b = np.array([errors[case][(label, BASE)][s] for s in seeds])
            worse = int(np.sum(x > (1 + WITHIN) * b))
            collapsed = int(np.sum(x > COLLAPSE_RATIO * np.median(x)))
            cells.append(f"{x.mean():.3g} ({x.max():.3g}) {worse}/{collapsed}")
            if set(seeds) <= set(reference):
                ratios[label].append(x.mean() / np.mean([reference[s] for s in seeds]))
                seed_ratios[label] += [by_seed[s] / reference[s] for s in seeds]
        print(f"| {case} | " + " | ".join(cells) + " |")
    print()
    print("| label | mean-error ratio | per-seed ratio | better / worse |")
    print("|---|---|---|---|")
    for label in labels:
        r = np.array(ratios[label])
        seed_mean = gmean(seed_ratios[label])
        print(
            f"| {label} | {gmean(r):.3f} | {seed_mean:.3f} "
            f"| {int(np.sum(r < 1 - WITHIN))} / {int(np.sum(r > 1 + WITHIN))} |"
        )


def gap(labels, out):
    """Per scenario and label: how SOLAR-GP does against the better, seed by seed, of its own base model
    alone and one streaming SGP of the same M (the two single models the floors compare it with)."""
    errors = stored_errors(out)
    print(
        "| scenario | label | seeds where the base model beats SSGP (M) | worst seed's ratio to the better "
        "| seeds within 5 % of both | geometric mean of the ratio |"
    )
    print("|---|---|---|---|---|---|")
    for case in sorted(errors):
        for label in labels:
            by_seed = errors[case].get(label, {})
            seeds = [s for s in sorted(by_seed) if s in errors[case].get(SSGP, {})]
            if not seeds:
                continue
            x = np.array([by_seed[s] for s in seeds])
            b = np.array([errors[case][(label, BASE)][s] for s in seeds])
            m = np.array([errors[case][SSGP][s] for s in seeds])
            ratio = x / np.minimum(b, m)
            print(
                f"| {case} | {label} | {int(np.sum(b < m))}/{len(seeds)} | {ratio.max():.3f} "
                f"| {int(np.sum(ratio <= 1 + WITHIN))}/{len(seeds)} | {gmean(ratio):.3f} |"
            )


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("labels", nargs="+")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--base-factor", type=float, default=None)
    parser.add_argument("--names", nargs="*", default=None)
    parser.add_argument("--dir", default=SCENARIO_DIR, help="the scenarios' directory")
    parser.add_argument("--seeds", nargs="*", type=int, default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="results/scenarios")
    parser.add_argument("--table", action="store_true", help="print the table of LABELs only")
    parser.add_argument(
        "--against", action="store_true", help="print the LABELs against the first one and their base models"
    )
    parser.add_argument(
        "--gap",
        action="store_true",
        help="print each LABEL against the better, per seed, of its base model alone and SSGP (M)",
    )
    args = parser.parse_args()
    if args.against:
        against(args.labels, args.out)
        return
    if args.gap:
        gap(args.labels, args.out)
        return
    if not args.table:
        settings = parse_assignments(args.set)
        run(args.labels[0], settings, args.base_factor, args.names, args.seeds, args.jobs, args.out, args.dir)
    table(args.labels, args.out)


if __name__ == "__main__":
    main()
