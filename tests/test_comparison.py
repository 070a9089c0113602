"""solar_gp.experiment.comparison: the rows a reproduction compares; and the records' derived figures."""

from dataclasses import replace

import numpy as np
import pytest

from solar_gp.experiment.comparison import (
    PAPER_METHOD,
    package_defaults,
    paper_method,
    total_inducing,
    total_inducing_baseline,
)
from solar_gp.experiment.config import LoopConfig, ModelConfig, PaperFigures, TeleopConfig
from solar_gp.experiment.records import RunRecord, file_stem, record_path
from solar_gp.experiment.runner import build_model
from solar_gp.local import SolarGP


def record_of(model_config, inducing=(), errors=(0.01,), num_train_passes=3, steps_per_pass=1):
    return RunRecord(
        case="pentagon",
        model=model_config.name,
        seed=0,
        summary={"frozen_rmse": 0.01},
        pass_rmse=(0.01,),
        errors=tuple(errors),
        update_steps=(),
        update_seconds=(),
        new_model_steps=(),
        last_pass_targets=((0.0, 0.0),) * steps_per_pass,
        last_pass_reached=((0.0, 0.0),) * steps_per_pass,
        inducing_inputs=tuple(tuple(map(tuple, np.zeros((m, 2)))) for m in inducing),
        config=TeleopConfig(loop=LoopConfig(num_train_passes=num_train_passes)),
        model_config=model_config,
    )


def test_the_paper_row_is_eq17_with_posterior_seeding_at_the_papers_inducing_count():
    case = TeleopConfig(paper=PaperFigures(num_inducing=40))
    config = paper_method(case)
    assert config.params["weighting"] == "paper" and config.params["new_model_seeding"] == "posterior"
    assert config.params["num_inducing"] == 40 and config.params["w_gen"] == PAPER_METHOD["w_gen"]
    assert config.params.get("max_iters") == case.model.params.get("max_iters")  # the case's other settings
    model = build_model(config, seed=0)
    assert (model.weighting, model.new_model_seeding, model.num_inducing) == ("paper", "posterior", 40)
    assert not model.base_fallback and not model.scale_outputs  # none of the package's additions
    paper_seeding = (model.new_model_hyperparameters, model.new_model_noise, model.min_new_pairs)
    assert paper_seeding == ("learned", "base", 1) and model.inducing_refresh == 0.0


def test_the_defaults_row_sets_only_the_inducing_count():
    config = package_defaults(TeleopConfig())
    assert config.params == {"num_inducing": 25}
    model, reference = build_model(config, seed=0), SolarGP(25)
    for name in ("w_gen", "weighting", "new_model_seeding", "max_iters"):
        assert getattr(model, name) == getattr(reference, name)


def test_total_inducing_counts_every_local_model_and_the_base():
    solar = ModelConfig("solar", {"num_inducing": 25})
    assert total_inducing(record_of(solar, inducing=(25, 25, 25))) == 100
    with_base = ModelConfig("solar", {"num_inducing": 25, "base_inducing": 10})
    assert total_inducing(record_of(with_base, inducing=(25, 25))) == 60
    with pytest.raises(ValueError, match="not a SOLAR-GP run"):
        total_inducing(record_of(ModelConfig("streaming_sgp", {"num_inducing": 25})))


def test_the_total_baseline_rounds_the_mean_up_and_is_labelled_with_its_count():
    solar = ModelConfig("solar", {"num_inducing": 25})
    records = [record_of(solar, inducing=(25, 25)), record_of(solar, inducing=(25, 25, 25))]
    config = total_inducing_baseline(records, max_iters=50)
    assert config.kind == "streaming_sgp" and config.params == {"num_inducing": 88, "max_iters": 50}
    assert config.name == "streaming SGP (88)"
    with pytest.raises(ValueError, match="at least one"):
        total_inducing_baseline([])


def test_training_rmse_pools_the_training_passes_and_leaves_out_the_frozen_one():
    solar = ModelConfig("solar", {"num_inducing": 25})
    record = record_of(solar, errors=(3.0, 4.0, 100.0), num_train_passes=2)
    assert record.training_rmse == pytest.approx(np.sqrt(12.5))
    assert record.metrics()["training_rmse"] == record.training_rmse
    assert record.metrics()["frozen_rmse"] == 0.01
    frozen_only = replace(record, config=TeleopConfig(loop=LoopConfig(num_train_passes=0)))
    assert np.isnan(frozen_only.training_rmse)


@pytest.mark.parametrize(
    "name, stem",
    [
        ("SGPR refit", "sgpr_refit"),
        ("solar[w_gen=0.8]", "solar_w_gen_0.8"),
        ("streaming SGP (125)", "streaming_sgp_125"),
    ],
)
def test_file_names_hold_no_shell_special_character(name, stem):
    assert file_stem(name) == stem
    assert record_path("Pentagon noise", name, 2).as_posix() == f"pentagon_noise/{stem}_seed2.json"


def test_a_name_with_nothing_left_is_refused():
    with pytest.raises(ValueError, match="no file name"):
        file_stem("()")
