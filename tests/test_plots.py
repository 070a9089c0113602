"""solar_gp.experiment.plots: every figure is written, with the axes, legends and scales a reader expects."""

import warnings
from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np
import pytest

import solar_gp.experiment.plots as plots
from solar_gp import cli
from solar_gp.experiment.config import LoopConfig, ModelConfig, TeleopConfig
from solar_gp.experiment.records import RunRecord

PNG = b"\x89PNG\r\n\x1a\n"


def fake_record(*, case="pentagon", model=None, seed=0, errors=None, dim=2, num_inducing=25, w_gen=0.8):
    """A record of 2 training passes and a frozen pass of 10 steps each, two local models."""
    rng = np.random.default_rng(seed)
    errors = np.abs(rng.normal(0.002, 0.001, 30)) if errors is None else np.asarray(errors)
    targets = rng.normal(size=(10, dim))
    model_config = ModelConfig("solar", {"num_inducing": num_inducing, "w_gen": w_gen}, label=model)
    return RunRecord(
        case=case,
        model=model_config.name,
        seed=seed,
        summary={"first_pass_rmse": float(errors[:10].std()), "frozen_rmse": float(errors[20:].std())},
        pass_rmse=tuple(float(np.sqrt(np.mean(errors[i : i + 10] ** 2))) for i in (0, 10, 20)),
        errors=tuple(errors.tolist()),
        update_steps=(4, 9, 14, 19),
        update_seconds=(0.1, 0.1, 0.1, 0.1),
        new_model_steps=(9,),
        last_pass_targets=tuple(map(tuple, targets.tolist())),
        last_pass_reached=tuple(map(tuple, (targets + 0.001).tolist())),
        inducing_inputs=tuple(tuple(map(tuple, rng.normal(size=(3, dim)).tolist())) for _ in range(2)),
        config=TeleopConfig(name=case, loop=LoopConfig(num_train_passes=2)),
        model_config=model_config,
    )


@pytest.fixture
def figures(monkeypatch):
    """The figures each plot function draws, kept open for inspection."""
    drawn, close = [], plt.close
    monkeypatch.setattr(plt, "close", drawn.append)
    yield drawn
    for figure in drawn:
        close(figure)


@pytest.mark.parametrize("dim", [2, 3])
def test_paths_have_labelled_axes_and_name_the_inducing_colours(tmp_path, figures, dim):
    out = plots.plot_teleop_paths([fake_record(dim=dim)], tmp_path / "paths.png")
    assert out.read_bytes()[:8] == PNG
    axis = figures[0].axes[0]
    labels = [axis.get_xlabel(), axis.get_ylabel()] + ([axis.get_zlabel()] if dim == 3 else [])
    assert labels == ["x [m]", "y [m]", "z [m]"][:dim]
    legend = [text.get_text() for text in axis.get_legend().get_texts()]
    assert legend[:2] == ["commanded", "traced (last pass)"]
    assert "colour = local model" in legend[2]
    commanded, traced = axis.get_lines()[:2]
    assert commanded.get_linewidth() > traced.get_linewidth()  # the commanded path shows beneath


def test_timelines_name_every_pass_and_go_logarithmic_over_decades(tmp_path, figures):
    flat = fake_record()
    decades = fake_record(errors=np.geomspace(0.1, 1e-6, 30))
    plots.plot_error_timeline([flat, decades], 50.0, tmp_path / "timeline.png")
    top, bottom = figures[0].axes
    texts = [text.get_text().split("\n")[0] for text in top.texts]
    assert texts == ["training pass 1", "training pass 2", "frozen pass"]
    assert (top.get_yscale(), bottom.get_yscale()) == ("linear", "log")
    assert top.get_ylabel() == "error [mm]" and bottom.get_xlabel() == "time [s]"


def test_pass_names_follow_the_loop():
    record = fake_record()
    assert plots.pass_names(record) == ["training pass 1", "training pass 2", "frozen pass"]
    unfrozen = replace(record, config=TeleopConfig(loop=LoopConfig(num_train_passes=3, frozen_pass=False)))
    assert plots.pass_names(unfrozen) == ["training pass 1", "training pass 2", "training pass 3"]


def synthetic_sweep():
    """Runs over 3 inducing counts x 2 w_gen x 2 seeds; the error is lowest at 25 and at w_gen 0.8."""
    records = []
    for M in (10, 25, 40):
        for w_gen in (0.8, 0.95):
            for seed in (0, 1):
                error = 0.001 * (1 + abs(M - 25) / 10 + 2 * (w_gen - 0.8) + 0.1 * seed)
                records.append(
                    fake_record(
                        model=f"solar[num_inducing={M},w_gen={w_gen}]",
                        seed=seed,
                        errors=np.full(30, error),
                        num_inducing=M,
                        w_gen=w_gen,
                    )
                )
    return records


def test_sensitivity_draws_both_panels_with_the_mean_and_spread(tmp_path, figures):
    plots.plot_sensitivity(synthetic_sweep(), tmp_path / "sensitivity.png", metric="training_rmse")
    inducing, w_gen = figures[0].axes
    assert (
        inducing.get_xlabel() == "(a) inducing inputs per local model" and w_gen.get_xlabel() == "(b) w_gen"
    )
    assert inducing.get_ylabel() == "RMSE over the training passes [mm]"
    mean_line = inducing.get_lines()[1]
    np.testing.assert_allclose(mean_line.get_xdata(), [10, 25, 40])
    np.testing.assert_allclose(mean_line.get_ydata(), [2.7, 1.2, 2.7])  # mm, over w_gen and seeds
    # the bars: each seed's mean over w_gen (1.15 and 1.25 mm at M = 25) spread over the two seeds
    bars = inducing.containers[0].lines[2][0].get_segments()
    np.testing.assert_allclose([segment[1, 1] - segment[0, 1] for segment in bars], [0.1, 0.1, 0.1])
    legend = [text.get_text() for text in inducing.get_legend().get_texts()]
    assert "lowest mean: 25" in legend and "lowest mean: 0.8" in [
        text.get_text() for text in w_gen.get_legend().get_texts()
    ]


def test_sensitivity_of_an_unfinished_sweep_averages_what_each_repeat_has(tmp_path, figures):
    records = [
        r for r in synthetic_sweep() if not (r.seed == 1 and r.model_config.params["num_inducing"] == 40)
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plots.plot_sensitivity(records, tmp_path / "sensitivity.png")
    mean_line = figures[0].axes[0].get_lines()[1]
    np.testing.assert_allclose(mean_line.get_ydata(), [2.7, 1.2, 2.65])  # M = 40: seed 0 alone


def test_sensitivity_refuses_runs_without_the_swept_settings(tmp_path):
    record = replace(fake_record(), model_config=ModelConfig("solar", {"num_inducing": 25}))
    with pytest.raises(ValueError, match=r"sets no \['w_gen'\]"):
        plots.plot_sensitivity([record], tmp_path / "s.png")
    with pytest.raises(ValueError, match="no metric 'nope'"):
        plots.plot_sensitivity([fake_record()], tmp_path / "s.png", metric="nope")


def test_the_sensitivity_command_draws_from_a_store(tmp_path, capsys):
    store = tmp_path / "fig6"
    for record in synthetic_sweep():
        record.write(store / record.relative_path)
    assert (
        sorted(p.name for p in (store / "pentagon").iterdir())[0]
        == "solar_num_inducing_10_w_gen_0.8_seed0.json"
    )
    assert cli.main(["plot", str(store), "--figure", "sensitivity"]) == 0
    assert (store / "sensitivity_training_rmse.png").read_bytes()[:8] == PNG
    assert "(12 run(s), training_rmse)" in capsys.readouterr().out


def test_plot_file_names_hold_no_shell_special_character(tmp_path, capsys):
    store = tmp_path / "store"
    record = fake_record(model="SGPR refit")
    record.write(store / record.relative_path)
    assert cli.main(["plot", str(store), "--model", "SGPR refit"]) == 0
    assert (store / "paths_sgpr_refit_seed0.png").exists()
