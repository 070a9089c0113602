"""solar_gp.experiment.progress: plain progress lines off a terminal, the loop's steps counted."""

import io
import logging

from solar_gp.experiment.config import TeleopConfig, from_mapping
from solar_gp.experiment.progress import LOOP_LOGGER, LoopProgress, progress_bar
from solar_gp.experiment.runner import run_case


def test_off_a_terminal_each_refresh_is_its_own_line():
    stream = io.StringIO()
    bar = progress_bar(total=3, desc="sweep", unit="run", stream=stream)
    bar.update(3)
    bar.close()
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    assert lines[0].startswith("sweep: 0/3 runs") and lines[-1].startswith("sweep: 3/3 runs")


def test_a_disabled_bar_writes_nothing():
    stream = io.StringIO()
    with progress_bar(total=3, desc="sweep", unit="run", enabled=False, stream=stream) as bar:
        bar.update(3)
    assert stream.getvalue() == ""


def test_loop_progress_follows_the_updates_the_loop_logs():
    case = from_mapping(
        TeleopConfig,
        {
            "trajectory": {
                "shape": "circle",
                "num_points": 12,
                "center_offset": [-0.1, 0.0],
                "params": {"radius": 0.1},
            },
            "model": {"kind": "solar", "params": {"num_inducing": 8, "max_iters": 2}},
            "loop": {"num_init": 10, "num_train_passes": 1},
        },
    )
    bar = progress_bar(total=24, desc="seed 0", unit="step", stream=io.StringIO())
    level = logging.getLogger(LOOP_LOGGER).level
    with LoopProgress(bar):
        result = run_case(case, seed=0)
        assert bar.n == result.update_steps[-1] + 1 == 12  # the last update closes the training pass
    assert bar.n == 24 and logging.getLogger(LOOP_LOGGER).level == level
