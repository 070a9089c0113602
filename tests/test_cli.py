"""The solar-gp command: default job routing, run with a config, the demo, and clear errors."""

import pytest
import yaml

from solar_gp import cli


def small_case(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "tiny",
                "trajectory": {
                    "shape": "circle",
                    "num_points": 12,
                    "center_offset": [-0.1, 0.0],
                    "params": {"radius": 0.1},
                },
                "model": {"kind": "solar", "params": {"num_inducing": 10, "max_iters": 10}},
                "loop": {"num_init": 15, "num_train_passes": 1},
                "paper": {"rmse": 0.005, "num_models": 2},
            }
        )
    )
    return path


def test_no_command_is_the_default_run(monkeypatch):
    seen = []
    monkeypatch.setattr(cli, "_run", lambda args: seen.append(args.command) or 0)
    assert cli.main([]) == 0 and seen == ["run"]


def test_run_with_a_config_prints_every_pass(tmp_path, capsys):
    assert cli.main(["run", "--config", str(small_case(tmp_path)), "--seeds", "0"]) == 0
    out = capsys.readouterr().out
    assert "case 'tiny'" in out and "seed 0: RMSE per pass [mm]" in out and "paper: RMSE 5.0 mm" in out


def test_demo_prints_what_it_learned(capsys):
    assert cli.main(["demo", "--batches", "3", "--inducing", "6"]) == 0
    out = capsys.readouterr().out
    assert "local models of 6 inducing inputs" in out and "SGPR (batch)" in out and "streaming SGP" in out


def test_bad_config_is_a_usage_error(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("robot: {kind: hexapod}\n")
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["run", "--config", str(bad)])
    assert exit_info.value.code == 2
    assert "robot.kind must be one of" in capsys.readouterr().err


def test_sweep_runs_the_grid_and_prints_every_combination(tmp_path, capsys):
    store = tmp_path / "store"
    argv = ["sweep", "--config", str(small_case(tmp_path)), "--grid", "w_gen=0.5,0.9", "--seeds", "0", "1"]
    assert cli.main([*argv, "--out", str(store)]) == 0
    out = capsys.readouterr().out
    assert "4 runs in" in out
    assert "solar[w_gen=0.5]" in out and "solar[w_gen=0.9]" in out
    assert len(list((store / "tiny").glob("*.json"))) == 4


@pytest.mark.parametrize(
    "grid, message",
    [
        (["w_gen"], "expected KEY=VALUE"),
        (["w_gen=0.5,"], "empty value"),
        (["w=1"], "unexpected keyword argument 'w'"),
    ],
)
def test_bad_sweep_grid_is_a_usage_error(tmp_path, capsys, grid, message):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["sweep", "--config", str(small_case(tmp_path)), "--out", str(tmp_path), "--grid", *grid])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """A result store of the tiny case, two seeds."""
    root = tmp_path_factory.mktemp("plot")
    config = small_case(root)
    assert (
        cli.main(["sweep", "--config", str(config), "--seeds", "0", "1", "--out", str(root / "store")]) == 0
    )
    return root / "store"


@pytest.mark.parametrize("figure", ["paths", "timeline"])
def test_plot_draws_a_figure_of_the_stored_runs(store, tmp_path, capsys, figure):
    out = tmp_path / f"{figure}.png"
    assert cli.main(["plot", str(store), "--figure", figure, "--seed", "1", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out} (1 run(s): tiny)" in capsys.readouterr().out


def test_plot_defaults_to_the_smallest_seed_inside_the_store(store, capsys):
    assert cli.main(["plot", str(store)]) == 0
    assert (store / "paths_solar_seed0.png").exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--model", "exact"], "no record of model 'exact', seed 0"),
        (["--cases", "helix"], "no record of each case's own model, seed 0, cases ['helix']"),
        (["--seed", "7"], "it holds (model, seed) [('solar', 0), ('solar', 1)]"),
        (["--figure", "surface"], "invalid choice: 'surface'"),
    ],
)
def test_plot_with_nothing_to_draw_is_a_usage_error(store, capsys, argv, message):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["plot", str(store), *argv])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_plot_of_a_missing_store_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        cli.main(["plot", str(tmp_path / "nowhere")])
    assert "is not a directory" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["plot", str(tmp_path)])
    assert "holds no record" in capsys.readouterr().err


def test_bench_update_prints_both_costs_at_every_size(capsys):
    argv = ["bench", "update", "--pairs", "40", "60", "--batch", "5", "--repeats", "1", "--max-iters", "2"]
    assert cli.main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "median of 1" in lines[0] and "at most 200 iterations" in lines[0]
    rows = [line.split() for line in lines[2:4]]
    assert [int(row[0]) for row in rows] == [40, 60]
    for row in rows:
        solar, refit, evaluations, ratio = float(row[2]), float(row[3]), int(row[4]), float(row[5])
        assert solar > 0 and refit > 0 and 0 < evaluations <= 400
        # the ratio of the unrounded times, so within what the times' three printed decimals allow
        half = 0.0005
        assert (refit - half) / (solar + half) - 0.05 <= ratio <= (refit + half) / (solar - half) + 0.05
    assert lines[4].startswith("growth 40 -> 60 pairs")


def test_bench_predict_prints_every_timing_and_the_agreement(capsys):
    argv = ["bench", "predict", "--models", "3", "--inducing", "5", "--repeats", "40", "--batch", "20"]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "snapshot.predict, 1 query" in out and "GPy predict looped over the 3 models" in out
    difference = float(out.rsplit(":", 1)[1])
    assert difference < 1e-8


@pytest.mark.parametrize("pairs", [["20", "40"], ["60", "40"]])
def test_bench_update_rejects_bad_pair_counts(capsys, pairs):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["bench", "update", "--pairs", *pairs])
    assert exit_info.value.code == 2
    assert "pairs must be increasing counts of at least 30" in capsys.readouterr().err


def test_bench_needs_a_benchmark(capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["bench"])
    assert exit_info.value.code == 2


def test_help_describes_every_command_and_shows_the_defaults(capsys):
    with pytest.raises(SystemExit):
        cli.main(["demo", "--help"])
    out = capsys.readouterr().out
    assert "Stream a growing sine into SolarGP" in out
    assert "--batches BATCHES     batches streamed (default: 8)" in out
    assert "(default: local_precision)" in out
    parser = cli.build_parser()
    commands = parser._subparsers._group_actions[0].choices
    benches = commands["bench"]._subparsers._group_actions[0].choices
    for name, command in [*commands.items(), *benches.items()]:
        for action in command._actions:
            assert action.help, f"{name} {action.option_strings or action.dest} has no help"


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "name: t\nmodel:\n  kind: solar\n  params: {w_gen: high}\n",
            "line 4: model.params.w_gen must be of type float",
        ),
        (
            "name: t\ntrajectroy: {shape: circle}\n",
            "line 2: unknown key(s) ['trajectroy'] in TeleopConfig (did you mean 'trajectory'?)",
        ),
        (
            "name: t\ntrajectory:\n  shape: circle\n  params: {radus: 0.1}\n",
            "line 4: trajectory.params.radus: trajectory 'circle' got an unexpected keyword argument "
            "'radus' (did you mean 'radius'?)",
        ),
        ("# only a comment\n", "the config file is empty"),
        ("name: t\nrobot: {kind: [planar\n", "line 3: not valid YAML"),
    ],
)
def test_config_errors_name_file_line_and_key_without_a_usage_line(tmp_path, capsys, text, message):
    path = tmp_path / "case.yaml"
    path.write_text(text)
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["run", "--config", str(path)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert f"solar-gp: error: {path}, {message}" in err or f"solar-gp: error: {path}: {message}" in err
    assert "usage:" not in err and "Traceback" not in err


def test_a_directory_as_config_is_refused_clearly(tmp_path, capsys):
    (tmp_path / "star.yaml").write_text("name: star\n")
    with pytest.raises(SystemExit):
        cli.main(["run", "--config", str(tmp_path)])
    err = capsys.readouterr().err
    assert f"{tmp_path} is a directory: give a case file, e.g. {tmp_path / 'star.yaml'}" in err


def test_run_reports_progress_on_stderr_as_plain_lines(tmp_path, capsys):
    assert cli.main(["run", "--config", str(small_case(tmp_path))]) == 0
    captured = capsys.readouterr()
    assert "seed 0: 24/24 steps" in captured.err and "\r" not in captured.err
    assert "steps" not in captured.out


def test_verbose_shows_solar_gp_and_hides_gpy_log_lines(tmp_path, capsys):
    assert cli.main(["-v", "run", "--config", str(small_case(tmp_path))]) == 0
    err = capsys.readouterr().err
    assert "solar_gp.teleop.loop INFO: initialised SolarGP" in err and "initializing Y" not in err
    assert "update at step" not in err  # the loop's DEBUG records move the progress bar only
    assert cli.main(["-vv", "run", "--config", str(small_case(tmp_path))]) == 0
    err = capsys.readouterr().err
    assert "GP INFO: initializing Y" in err and "update at step" in err


def test_every_weighting_rule_is_accepted_by_bench_predict(capsys):
    argv = ["bench", "predict", "--models", "3", "--inducing", "5", "--repeats", "40", "--batch", "20"]
    assert cli.main([*argv, "--weighting", "local_precision"]) == 0
    out = capsys.readouterr().out
    assert "weighting='local_precision'" in out and float(out.rsplit(":", 1)[1]) < 1e-8


def test_w_gen_near_one_and_an_unreachable_path_are_warned_about(tmp_path, capsys):
    path = tmp_path / "far.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "far",
                "robot": {"kind": "planar", "link_lengths": [0.4, 0.35, 0.25]},
                "trajectory": {
                    "shape": "circle",
                    "num_points": 8,
                    "center_offset": [0.0, 0.0],
                    "params": {"radius": 0.5},
                },
                "model": {"kind": "solar", "params": {"num_inducing": 8, "max_iters": 2, "w_gen": 0.999}},
                "loop": {"num_init": 10, "num_train_passes": 1, "frozen_pass": False},
            }
        )
    )
    assert cli.main(["run", "--config", str(path)]) == 0
    err = capsys.readouterr().err
    assert "model 'solar': w_gen 0.999 opens a new local model for nearly every pair" in err
    assert "waypoints lie beyond the arm's reach of 1.000 m" in err


def test_sweep_reports_progress_on_stderr(tmp_path, capsys):
    argv = ["sweep", "--config", str(small_case(tmp_path)), "--seeds", "0", "--out", str(tmp_path / "s")]
    assert cli.main(argv) == 0
    err = capsys.readouterr().err
    assert "sweep: 1/1 runs" in err and "\r" not in err


def test_bench_update_compare_replays_each_update_on_both_paths(tmp_path, capsys):
    assert cli.main(["bench", "update", "--compare", "--config", str(small_case(tmp_path))]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "GPy's training path" in lines[0] and "lean path" in lines[0]
    case, every = lines[2].split(), lines[3].split()
    assert case[0] == "tiny" and every[0] == "all" and int(case[1]) >= 1 and float(case[2]) >= 1
    gpy, lean, ratio = float(case[3]), float(case[4]), float(case[5])
    assert gpy > 0 and lean > 0 and ratio == pytest.approx(gpy / lean, rel=0.02)
    assert float(case[-1]) < 1e-2  # both paths learn the same model


def test_bench_update_compare_refuses_a_baseline_case(tmp_path, capsys):
    path = tmp_path / "baseline.yaml"
    path.write_text(yaml.safe_dump({"name": "b", "model": {"kind": "batch_sgpr", "params": {}}}))
    with pytest.raises(SystemExit):
        cli.main(["bench", "update", "--compare", "--config", str(path)])
    assert "needs SolarGP" in capsys.readouterr().err


def small_parallel_case(tmp_path, **loop):
    """The small case in the parallel runtime at 200 Hz, with ``loop`` settings added."""
    path = small_case(tmp_path)
    case = yaml.safe_load(path.read_text())
    case["loop"].update(rate_hz=200.0, train_every=3, **loop)
    path.write_text(yaml.safe_dump(case))
    return path


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_bench_lag_runs_every_factor_and_budget_and_writes_the_figures(tmp_path, capsys, suffix):
    import csv
    import json

    out = tmp_path / f"lag{suffix}"
    path = small_parallel_case(tmp_path, max_batch=4)
    argv = [
        "bench",
        "lag",
        "--config",
        str(path),
        "--factors",
        "1",
        "2",
        "--seeds",
        "0",
        "--budget-seconds",
        "0",
    ]
    assert cli.main([*argv, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "budget: 4 pairs, no time target per update" in printed and f"wrote {out}" in printed
    if suffix == ".json":
        rows = json.loads(out.read_text())
    else:
        with out.open() as handle:
            rows = list(csv.DictReader(handle))
    assert [(row["budget"], float(row["slowdown"])) for row in rows] == [
        ("budget", 1.0),
        ("budget", 2.0),
        ("none", 1.0),
        ("none", 2.0),
    ]
    assert all(int(row["most_update_pairs"]) <= 4 for row in rows if row["budget"] == "budget")
    assert all(float(row["frozen_rmse"]) >= 0 and int(row["num_faults"]) == 0 for row in rows)


def test_bench_lag_budget_defaults_to_the_rule_and_must_bound_something(tmp_path, capsys, monkeypatch):
    path = small_parallel_case(tmp_path)
    seen = []
    monkeypatch.setattr(
        cli.benchmarks, "lag_benchmark", lambda case, budgets, **options: seen.append(budgets)
    )
    assert cli.main(["bench", "lag", "--config", str(path), "--mode", "budget"]) == 0
    assert seen == [{"budget": cli.UpdateBudget(max_pairs=6, seconds=3 / 200.0)}], (
        "twice train_every; 3 at 200 Hz"
    )
    assert "budget: 6 pairs, 0.015 s per update" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        cli.main(["bench", "lag", "--config", str(path), "--max-pairs", "0", "--budget-seconds", "0"])
    assert "would bound nothing" in capsys.readouterr().err
    argv = ["bench", "lag", "--config", str(path), "--factors", "1", "--mode", "none", "--out", "lag.txt"]
    with pytest.raises(SystemExit):
        cli.main(argv)
    assert "--out must name a .json or a .csv file" in capsys.readouterr().err
