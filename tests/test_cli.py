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
                    "centre_offset": [-0.1, 0.0],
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
        assert ratio == pytest.approx(refit / solar, abs=0.1)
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
