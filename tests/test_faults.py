"""Trainer faults: the child killed (SIGKILL) while idle, inside an update, while sending a snapshot and
with thousands of pairs queued; each time the next call raises TrainerError, every pair is accounted
for, a restart learns each exactly once, and the parent process exits promptly (no hang at exit).

Each scenario runs tests/fault_scenario.py in its own interpreter (the four at once); the time limit is
generous (the interpreter's imports take seconds on a busy machine), a hang would exceed it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent / "fault_scenario.py"
SCENARIOS = [("idle", "restart"), ("update", "exit"), ("sending", "restart"), ("queued", "exit")]
PAIRS_PENDING = {"idle": 5, "update": 10, "sending": 10, "queued": 5011}


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Each scenario's JSON record, or its failure (exit code, stderr), run in parallel."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SCRIPT.parent.parent), *sys.path]))
    runs = {}
    for scenario, ending in SCENARIOS:
        directory = tmp_path_factory.mktemp(scenario)
        command = [sys.executable, str(SCRIPT), scenario, str(directory), ending]
        runs[scenario] = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
        )
    outcomes = {}
    for scenario, process in runs.items():
        try:
            stdout, stderr = process.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            process.kill()
            process.communicate()
            outcomes[scenario] = f"{scenario}: the parent did not exit within 120 s"
            continue
        outcomes[scenario] = (
            json.loads(stdout) if process.returncode == 0 else f"exit {process.returncode}: {stderr}"
        )
    return outcomes


@pytest.mark.parametrize(("scenario", "ending"), SCENARIOS)
def test_a_killed_trainer_is_noticed_and_loses_no_pair(outcomes, scenario, ending):
    record = outcomes[scenario]
    assert isinstance(record, dict), record
    assert record["error"] == "the trainer process died (exit code -9)"
    assert record["learned"] == 10 and record["pending"] == PAIRS_PENDING[scenario]
    assert record["served"] == 10, "the last good snapshot keeps serving"
    if ending == "restart":
        assert record["final_rows"], "after the restart every pair is learned exactly once"
