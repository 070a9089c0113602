"""solar_gp.experiment.sine (Fig. 3): the growing stream and its comparison of equal total size."""

import numpy as np

from solar_gp.experiment.sine import GrowingSineConfig, run_growing_sine, sine_batches


def test_batches_grow_the_range():
    config = GrowingSineConfig(num_batches=4, batch_size=10, batch_width=2.0)
    batches = sine_batches(config)
    for i, (X, Y) in enumerate(batches):
        assert X.shape == (10, 1) and np.all((X >= 2.0 * i) & (X < 2.0 * (i + 1)))
        assert np.max(np.abs(Y - np.sin(X))) < 5 * config.noise


def test_growing_sine_spawns_models_and_compares_at_equal_total_size():
    config = GrowingSineConfig(
        num_batches=5, batch_size=25, num_inducing=8, base_inducing=12, weighting="precision", max_iters=40
    )
    result = run_growing_sine(config)
    assert result.solar.num_models >= 3
    assert result.solar.base_model.Z.shape[0] == 12
    assert result.sgpr.Z.shape[0] == result.total_inducing == result.chain.Z.shape[0]
    assert set(result.rmse) == {"SOLAR-GP", "SGPR (batch)", "streaming SGP"}
    assert result.rmse["SOLAR-GP"] < 0.1
    assert result.rmse["SGPR (batch)"] < 0.05
