"""SolarGP's update time at two settings, side by side on the scenario suite's streams.

    python scripts/bench_update_settings.py --set base_growth=null [--against KEY=VALUE ...]
        [--names growing_disc growing_ball] [--seeds 0 1 2]

For each stream scenario and seed, the scenario's batches are learned twice in this process: by
``SolarGP(num_inducing=M)`` with the ``--against`` settings (none: the defaults) and with the
``--set`` ones, the order alternating from seed to seed. Each update's CPU time is taken
(``time.thread_time``, garbage collection off; ``SolarGP.update`` runs its linear algebra on one
thread). Prints per scenario the updates timed, the median update of each setting over all seeds,
their ratio, and the base model's inducing count at the end (median over seeds). Values are read as
YAML, as ``solar-gp bench scenarios --set`` reads them. See docs/choices.md.
"""

import argparse
import gc
import time

import numpy as np

from solar_gp import SolarGP
from solar_gp.experiment.config import parse_assignments
from solar_gp.experiment.scenarios import load_scenarios, stream_batches


def timed_stream(scenario, seed, settings):
    """The CPU time of each update of one stream, and the base model's inducing count at the end."""
    batches = stream_batches(scenario.stream, seed)
    model = SolarGP(num_inducing=scenario.num_inducing, seed=seed, **settings)
    model.initialize(*batches[0])
    times = []
    gc.disable()
    try:
        for X, Y in batches[1:]:
            start = time.thread_time()
            model.update(X, Y)
            times.append(time.thread_time() - start)
    finally:
        gc.enable()
    return times, model.base_model.Z.shape[0]


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--set", nargs="+", required=True, metavar="KEY=VALUE", help="the setting timed")
    parser.add_argument("--against", nargs="*", default=[], metavar="KEY=VALUE", help="the reference")
    parser.add_argument("--names", nargs="*", default=None, help="stream scenarios (default: all)")
    parser.add_argument("--seeds", nargs="*", type=int, default=[0, 1, 2])
    args = parser.parse_args()
    reference = parse_assignments(args.against)
    candidate = {**reference, **parse_assignments(args.set)}
    print("| scenario | updates | median update, reference | median update, --set | ratio | base inducing |")
    print("|---|---|---|---|---|---|")
    for scenario in load_scenarios(args.names):
        if scenario.kind != "stream":
            continue
        times = {"reference": [], "candidate": []}
        sizes = {"reference": [], "candidate": []}
        for i, seed in enumerate(args.seeds):
            order = [("reference", reference), ("candidate", candidate)]
            for name, settings in order if i % 2 == 0 else order[::-1]:
                stream_times, size = timed_stream(scenario, seed, settings)
                times[name] += stream_times
                sizes[name].append(size)
        a, b = (float(np.median(times[name])) for name in ("reference", "candidate"))
        print(
            f"| {scenario.name} | {len(times['reference'])} | {a * 1e3:.1f} ms | {b * 1e3:.1f} ms "
            f"| {b / a:.2f} | {np.median(sizes['reference']):.0f} / {np.median(sizes['candidate']):.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
