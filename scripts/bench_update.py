"""Training cost against data seen: ``solar-gp bench update`` (see ``solar_gp.experiment.benchmarks``).

python scripts/bench_update.py [--batch 10] [--repeats 5] [--max-iters 10] [--refit-max-iters 200]
                               [--pairs 330 1000 5000 20000]
"""

import sys

from solar_gp.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "update", *sys.argv[1:]]))
