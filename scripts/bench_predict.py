"""Prediction latency: ``solar-gp bench predict`` (see ``solar_gp.experiment.benchmarks``).

python scripts/bench_predict.py                 # K=10, M=25, d=3, R=8
python scripts/bench_predict.py --models 20 --inducing 50
"""

import sys

from solar_gp.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "predict", *sys.argv[1:]]))
