"""solar_gp.experiment.tables: the "mean (std)" cells of every summary table."""

from solar_gp.experiment.tables import MISSING, mean_std, summary_cell


def test_mean_std_scales_both_numbers():
    assert mean_std((0.00123, 0.0004), scale=1e3) == "1.23 (0.40)"
    assert mean_std((0.0421, 0.0015), digits=3) == "0.042 (0.002)"
    assert mean_std(None) == MISSING


def test_summary_cell_reads_a_summary_table_and_marks_what_is_missing():
    table = {("star", "solar"): {"frozen_rmse": (2e-4, 5e-5)}}
    assert summary_cell(table, ("star", "solar"), "frozen_rmse", scale=1e3) == "0.20 (0.05)"
    assert summary_cell(table, ("star", "solar"), "num_models") == MISSING
    assert summary_cell(table, ("circle", "solar"), "frozen_rmse") == MISSING
