"""solar_gp.experiment.scenarios: the scenario files, streams, runs, the store, the target checks, the CLI."""

from dataclasses import replace

import numpy as np
import pytest

from solar_gp.cli import main
from solar_gp.experiment import scenarios as sc
from solar_gp.experiment.records import record_path
from solar_gp.experiment.runner import build_model, run_case
from solar_gp.experiment.scenarios import (
    BASE,
    METHODS,
    SGPR,
    SOLAR,
    SSGP,
    SSGP_TOTAL,
    MethodResult,
    ScenarioConfig,
    ScenarioResults,
    ScenarioRun,
    StreamConfig,
    load_scenarios,
    quick_form,
    run_scenarios,
    stream_batches,
    stream_test_set,
)

TINY_STREAM = """\
name: tiny
kind: stream
regime: growing
num_inducing: 5
seeds: [0, 1, 2]
stream: {function: sine, start_extent: 1.0, end_extent: 4.0, num_batches: 3, batch_size: 10, num_test: 50}
"""

HELD_OUT = sc.SCENARIO_DIR.parent / "heldout"
"""Variants of the suite's scenarios, checked after the defaults were chosen (docs/scenarios.md)."""


@pytest.fixture(scope="module")
def shipped():
    return load_scenarios()


def test_every_shipped_scenario_loads_with_three_seeds_and_the_regimes_are_covered(shipped):
    assert len(shipped) >= 12
    assert all(len(scenario.seeds) >= 3 for scenario in shipped)
    regimes = {scenario.regime for scenario in shipped}
    assert {"growing", "tour", "noise", "coarse", "nonstationary", "output_scale", "long"} <= regimes
    growing = {s.stream.input_dim for s in shipped if s.regime == "growing" and s.kind == "stream"}
    assert growing == {1, 2, 3}
    robots = {s.teleop.robot.kind for s in shipped if s.regime == "tour"}
    assert robots == {"planar", "spatial", "baxter"}
    scales = {s.stream.output_scale for s in shipped if s.regime == "output_scale"}
    assert {0.01, 1.0, 1e4} <= scales
    (long,) = [s for s in shipped if s.regime == "long"]
    assert long.stream.num_pairs >= 20_000 and "sgpr" not in long.comparators
    noisy = [s for s in shipped if s.regime == "noise"]
    assert noisy and all(
        s.teleop.loop.position_noise == 0.001 and s.teleop.loop.joint_noise_degrees == 0.5 for s in noisy
    )


def test_the_held_out_scenarios_load_apart_from_the_suite(shipped):
    """configs/heldout: variants of the suite's scenarios, checked after the defaults were chosen."""
    held_out = load_scenarios(None, HELD_OUT)
    assert len(held_out) >= 10
    assert not {s.name for s in held_out} & {s.name for s in shipped}
    assert {s.kind for s in held_out} == {"stream", "teleop"}
    for path in sorted(HELD_OUT.glob("*.yaml")):
        assert path.read_text().startswith("# Held out"), path.name


def test_held_out_scenarios_run_end_to_end_in_their_quick_form(tmp_path):
    names = ["sine_w_gen_half", "tour_small_loops"]
    results = run_scenarios(names, quick=True, out=tmp_path, directory=HELD_OUT)
    for name in names:
        table = results.of(name, "solar")
        assert all(np.isfinite(rows[0].rmse) for rows in table.values()), name


def test_teleop_waypoints_stay_within_the_arms_reach(shipped):
    from scipy.spatial import cKDTree

    from solar_gp.experiment.runner import build_robot, build_waypoints

    for scenario in (s for s in shipped + load_scenarios(None, HELD_OUT) if s.kind == "teleop"):
        task = scenario.teleop
        robot = build_robot(task.robot)
        start = robot.fk(np.asarray(task.q0)[np.newaxis, :])[0]
        waypoints = build_waypoints(task.trajectory, start)
        assert np.linalg.norm(waypoints[0] - start) < 1e-6, f"{scenario.name} starts at the start pose"
        if task.robot.kind in ("planar", "spatial"):  # base at the origin, every point within reach reachable
            assert np.linalg.norm(waypoints, axis=1).max() < 0.95 * robot.reach, scenario.name
        else:  # Baxter: near the positions of 400,000 random poses within the joint limits
            limits = robot.joint_limits
            q = np.random.default_rng(0).uniform(limits[:, 0], limits[:, 1], (400_000, robot.num_joints))
            distance, _ = cKDTree(robot.fk(q)).query(waypoints)
            assert distance.max() < 0.03, scenario.name


def test_all_shipped_scenarios_run_end_to_end_in_their_quick_form(tmp_path, shipped, monkeypatch):
    results = run_scenarios(quick=True, out=tmp_path)
    assert results.scenarios == [scenario.name for scenario in shipped]
    for scenario in shipped:
        table = results.of(scenario.name, "solar")
        expected = [m for m in METHODS if m != SGPR or "sgpr" in scenario.comparators]
        assert list(table) == expected, scenario.name
        for method, rows in table.items():
            assert len(rows) == 1 and np.isfinite(rows[0].rmse) and rows[0].rmse > 0, (scenario.name, method)
        solar, total = table[SOLAR][0], table[SSGP_TOTAL][0]
        assert total.num_inducing == solar.num_inducing
        if scenario.kind == "teleop":
            assert np.isfinite(solar.first_pass_rmse) and np.isfinite(solar.last_train_pass_rmse)
    assert {t.scenario for t in results.targets("solar")} == set(results.scenarios)

    monkeypatch.setattr(ScenarioRun, "execute", lambda self: pytest.fail("a stored run was run again"))
    again = run_scenarios([shipped[0].name], quick=True, out=tmp_path)
    # repr: NaN figures (the base model's update time) compare unequal to themselves
    assert repr(again.of(shipped[0].name, "solar")) == repr(results.of(shipped[0].name, "solar"))


def test_settings_reach_the_solar_column_only_and_are_labelled(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY_STREAM)
    settings = {"max_models": 1, "max_iters": 5}
    results = run_scenarios(
        settings=settings, seeds=[0], out=tmp_path / "store", directory=tmp_path, quick=True
    )
    label = "solar[max_models=1,max_iters=5]"
    assert results.labels == [label]
    table = results.of("tiny", label)
    assert table[SOLAR][0].num_models == 1
    assert (tmp_path / "store" / record_path("tiny", label, 0)).exists()
    assert (tmp_path / "store" / "tiny" / "ssgp_seed0.json").exists()
    assert not (tmp_path / "store" / "tiny" / "ssgp_seed0.json").read_text().count("max_models")
    with pytest.raises(ValueError, match="comparator's"):
        run_scenarios(label="ssgp", out=tmp_path / "store", directory=tmp_path)


def test_the_base_alone_frozen_pass_is_the_loops_own_frozen_pass(shipped):
    scenario = quick_form(next(s for s in shipped if s.name == "tour_planar"))
    case = scenario.teleop.case(scenario.name, sc._solar_config(scenario, {}))
    solar = build_model(case.model, 0)
    result = run_case(case, 0, regressor=solar)
    offline = sc._frozen_pass_rmse(solar.predict, scenario)
    assert offline == pytest.approx(result.summary()["frozen_rmse"], rel=1e-6)


def test_stream_batches_grow_region_by_region_and_scale_exactly():
    config = StreamConfig(
        function="waves",
        domain="disc",
        center=(1.0, -1.0),
        start_extent=0.5,
        end_extent=2.0,
        num_batches=4,
        batch_size=50,
        num_test=200,
    )
    batches = stream_batches(config, 3)
    extents = np.linspace(0.5, 2.0, 4)
    for i, (X, Y) in enumerate(batches):
        radius = np.linalg.norm(X - (1.0, -1.0), axis=1)
        assert X.shape == (50, 2) and Y.shape == (50, 2)
        assert radius.min() >= (extents[i - 1] if i else 0.0) and radius.max() <= extents[i]
    X_test, F_test = stream_test_set(config, 3)
    assert np.linalg.norm(X_test - (1.0, -1.0), axis=1).max() <= 2.0
    np.testing.assert_array_equal(F_test, sc._waves(X_test))
    scaled = stream_batches(replace(config, output_scale=100.0), 3)
    for (X, Y), (X_scaled, Y_scaled) in zip(batches, scaled):
        np.testing.assert_array_equal(X, X_scaled)
        np.testing.assert_allclose(Y_scaled, 100.0 * Y, rtol=1e-12)
    again = stream_batches(config, 3)
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(batches, again))
    interval = stream_batches(StreamConfig(start_extent=1.0, end_extent=3.0, num_batches=3), 0)
    assert interval[2][0].min() >= 2.0 and interval[2][0].max() <= 3.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (TINY_STREAM + "colour: red\n", r"bad.yaml, line 7: unknown key\(s\) \['colour'\] in ScenarioConfig"),
        (TINY_STREAM.replace("num_inducing: 5", "num_inducing: five"), "num_inducing must be of type int"),
        (TINY_STREAM.replace("kind: stream", "kind: batch"), r"kind must be one of \('stream', 'teleop'\)"),
        (TINY_STREAM.replace("function: sine", "function: cosine"), "stream.function must be one of"),
        (
            TINY_STREAM.replace("function: sine", "function: arm_fk"),
            "takes 2-D inputs; domain 'interval' is 1-D",
        ),
        (TINY_STREAM.replace("end_extent: 4.0", "end_extent: 0.5"), "start_extent <= end_extent"),
        (TINY_STREAM + "comparators: [ssgp, exact]\n", r"unknown comparator\(s\) \['exact'\]"),
        (TINY_STREAM + "solar: {num_inducing: 3}\n", "set num_inducing at the top level"),
        (TINY_STREAM.replace("name: tiny\n", ""), "a scenario needs a name"),
        (TINY_STREAM.replace("name: tiny", "name: other"), "names its scenario 'other'"),
        (TINY_STREAM + "teleop: {loop: {position_noise: -1.0}}\n", "loop.position_noise must be finite"),
        (TINY_STREAM + "teleop: {robot: {kind: scara}}\n", "teleop.robot.kind must be one of"),
    ],
)
def test_bad_scenario_files_get_clear_errors(tmp_path, text, message):
    (tmp_path / "bad.yaml").write_text(text.replace("name: tiny", "name: bad"))
    with pytest.raises(ValueError, match=message):
        load_scenarios(["bad"], tmp_path)


def test_an_unknown_scenario_name_lists_the_available_ones(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY_STREAM)
    with pytest.raises(ValueError, match=r"no scenario file for \['tony'\] .* available: \['tiny'\]"):
        load_scenarios(["tony"], tmp_path)


def test_quick_form_is_small():
    scenario = ScenarioConfig(name="s", stream=StreamConfig(num_batches=40, batch_size=400))
    quick = quick_form(scenario)
    assert quick.seeds == (0,) and quick.stream.num_batches == 4 and quick.stream.batch_size == 20
    assert quick.solar["max_iters"] == quick.baseline["max_iters"] == sc.QUICK_MAX_ITERS
    assert quick.teleop.loop.num_train_passes == 1 and quick.teleop.trajectory.num_points <= 10


# ------------------------------------------------------------------------------ the target checks


def _row(method, seed, rmse, *, scenario="s", label="solar", kind="stream", regime="growing", **figures):
    defaults = {
        "relative_rmse": rmse,
        "median_update_seconds": 1.0,
        "p95_update_seconds": 2.0,
        "num_models": 1,
        "num_inducing": 10,
    }
    return MethodResult(
        scenario=scenario,
        regime=regime,
        kind=kind,
        label=label,
        method=method,
        seed=seed,
        rmse=rmse,
        **{**defaults, **figures},
    )


def test_targets_on_hand_made_stream_results():
    label = "solar[w_gen=0.9]"
    rows = []
    for seed, (solar, base, ssgp, total) in enumerate(
        [(1.0, 1.0, 2.0, 0.5), (2.0, 1.8, 2.0, 1.0), (7.0, 8.0, 8.0, 7.0)]
    ):
        rows += [
            _row(SOLAR, seed, solar, label=label, num_inducing=40, median_update_seconds=0.1),
            _row(BASE, seed, base, label=label),
            _row(SSGP, seed, ssgp, label="ssgp"),
            _row(SSGP_TOTAL, seed, total, label="ssgp_total_M40", num_inducing=40, median_update_seconds=0.8),
            # another setting's SOLAR-GP, and an SSGP of another total count: neither belongs to ``label``
            _row(SOLAR, seed, 100.0, label="solar"),
            _row(SSGP_TOTAL, seed, 100.0, label="ssgp_total_M10", num_inducing=10),
        ]
    results = ScenarioResults(tuple(rows))
    assert results.labels == [label, "solar"]
    assert [len(v) for v in results.of("s", label).values()] == [3, 3, 3, 3]
    (targets,) = results.targets(label)
    assert targets.vs_base == pytest.approx(2.0 / 1.8)
    assert targets.vs_ssgp == pytest.approx(1.0)
    assert targets.collapse == pytest.approx(7.0 / 2.0)
    assert targets.accuracy_vs_total == pytest.approx((2.0 * 2.0 * 1.0) ** (1 / 3))
    assert targets.speed_vs_total == pytest.approx(8.0)
    assert np.isnan(targets.frozen_vs_last) and np.isnan(targets.scale_deviation)
    checks = targets.checks()
    assert checks["vs base"] is False and checks["vs SSGP (M)"] is True and checks["no collapse"] is False
    assert checks["aim vs total M"] is False and checks["frozen <= last"] is None
    (summary,) = [s for s in results.summary("s", label) if s.method == SOLAR]
    assert summary.rmse == pytest.approx(10 / 3) and summary.worst_to_median == pytest.approx(3.5)
    assert summary.seeds == 3 and summary.median_update_seconds == pytest.approx(0.1)


def test_targets_on_hand_made_teleop_and_output_scale_results():
    teleop = [
        _row(
            SOLAR,
            seed,
            frozen,
            kind="teleop",
            regime="tour",
            first_pass_rmse=first,
            last_train_pass_rmse=last,
        )
        for seed, (frozen, first, last) in enumerate([(1.0, 3.0, 1.0), (1.1, 3.0, 1.0), (0.9, 2.0, 1.5)])
    ]
    scale = [
        _row(
            SOLAR,
            seed,
            rmse,
            scenario=name,
            regime="output_scale",
            relative_rmse=relative,
            output_scale=factor,
        )
        for name, factor, values in [("x1", 1.0, [0.10, 0.20]), ("x100", 100.0, [0.105, 0.25])]
        for seed, (rmse, relative) in enumerate(zip(values, values))
    ]
    targets = {t.scenario: t for t in ScenarioResults(tuple(teleop + scale)).targets("solar")}
    tour = targets["s"]
    assert tour.frozen_vs_last == pytest.approx(1.1) and tour.checks()["frozen <= last"] is False
    assert tour.passes_trend == pytest.approx(3.5 / 8.0) and tour.checks()["passes improve"] is True
    assert np.isnan(tour.vs_base) and tour.checks()["vs base"] is None
    assert targets["x1"].scale_deviation == 0.0
    assert targets["x100"].scale_deviation == pytest.approx(0.25)
    assert targets["x100"].checks()["output scale"] is False


# ------------------------------------------------------------------------------------------- the CLI


def test_bench_scenarios_without_the_total_leaves_that_run_out(tmp_path, capsys):
    (tmp_path / "tiny.yaml").write_text(TINY_STREAM)
    store = tmp_path / "store"
    argv = [
        "bench",
        "scenarios",
        "tiny",
        "--dir",
        str(tmp_path),
        "--out",
        str(store),
        "--quick",
        "--no-total",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    methods = [line.split("  ")[0] for line in out.splitlines()]
    assert SSGP in methods and SSGP_TOTAL not in methods and "floors met:" in out
    (line,) = [line for line in out.splitlines() if line.startswith("tiny ") and "ok" in line]
    assert line.split()[-3:] == ["-", "-", "-"]  # no ratio or speed-up against the total, no aim
    assert not any(path.name.startswith("ssgp_total") for path in (store / "tiny").iterdir())


def test_bench_scenarios_prints_the_tables_and_the_targets(tmp_path, capsys):
    (tmp_path / "tiny.yaml").write_text(TINY_STREAM)
    store = tmp_path / "store"
    argv = ["bench", "scenarios", "tiny", "--dir", str(tmp_path), "--out", str(store), "--quick"]
    assert main(argv + ["--set", "max_iters=5", "w_gen=0.6"]) == 0
    out = capsys.readouterr().out
    assert "SOLAR-GP as 'solar[max_iters=5,w_gen=0.6]'" in out
    assert "tiny (stream, growing, 1 seed(s))" in out
    for method in METHODS:
        assert method in out
    assert "floors met:" in out and "vs SSGP (M)" in out
    assert (store / record_path("tiny", "solar[max_iters=5,w_gen=0.6]", 0)).exists()
    with pytest.raises(SystemExit):
        main(argv + ["--set", "max_iters"])
    assert "expected KEY=VALUE" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["bench", "scenarios", "nope", "--dir", str(tmp_path)])
    assert "no scenario file for ['nope']" in capsys.readouterr().err
