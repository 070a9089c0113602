"""solar_gp.teleop.trainers: update budgets (even sub-sampling, iterations cut by time), the Learner
(pending pairs, failures, artificial slow-down), the in-process trainer and the restart rule."""

import numpy as np
import pytest

from solar_gp.teleop import InProcessTrainer, UpdateBudget
from solar_gp.teleop.trainers import Learner, Restarts, TrainerError


class RecordingModel:
    """Learns rows; records the batches and the max_iters each update ran with; fails as told."""

    input_dim, output_dim, num_models = 1, 1, 1

    def __init__(self, failures=()):
        self.max_iters = 50
        self.batches, self.iterations = [], []
        self.failures = set(failures)

    def update(self, X, Y):
        call = len(self.iterations)
        self.iterations.append(self.max_iters)
        if call in self.failures:
            raise np.linalg.LinAlgError("not positive definite")
        self.batches.append(X[:, 0].astype(int).tolist())

    def predict(self, X):
        return np.zeros((len(X), 1)), np.ones((len(X), 1))


def rows(first, count):
    return (
        np.arange(first, first + count),
        np.arange(first, first + count, dtype=float)[:, None],
        np.zeros((count, 1)),
    )


def test_even_sub_sampling_keeps_the_oldest_and_the_newest():
    budget = UpdateBudget(max_pairs=4)
    np.testing.assert_array_equal(budget.choose(10), [0, 3, 6, 9])
    np.testing.assert_array_equal(budget.choose(3), [0, 1, 2])
    np.testing.assert_array_equal(UpdateBudget().choose(7), np.arange(7))
    assert all(np.unique(budget.choose(n)).size == min(n, 4) for n in range(1, 40))


def test_iterations_are_cut_in_proportion_to_an_overrun_and_raised_after_short_updates():
    budget = UpdateBudget(seconds=0.5, min_iters=3)
    assert budget.next_iterations(40, 2.0, ceiling=50) == 10
    assert budget.next_iterations(40, 100.0, ceiling=50) == 3
    assert budget.next_iterations(40, 0.4, ceiling=50) == 40, "within [budget/2, budget]: unchanged"
    assert budget.next_iterations(10, 0.1, ceiling=50) == 50
    assert budget.next_iterations(10, 0.24, ceiling=50) == 20
    assert UpdateBudget().next_iterations(40, 9.0, ceiling=50) == 40


def test_a_capped_update_keeps_the_rest_pending_in_order():
    model = RecordingModel()
    learner = Learner(model, budget=UpdateBudget(max_pairs=3))
    learner.add(*rows(0, 7))
    report = learner.update()
    assert model.batches == [[0, 3, 6]] and report.learned == (0, 3, 6) and report.num_pairs == 3
    assert learner.pending()[0].tolist() == [1, 2, 4, 5]
    learner.add(*rows(7, 2))
    assert learner.update(everything=True).learned == (1, 2, 4, 5, 7, 8) and learner.num_pending == 0


def test_a_failed_update_keeps_every_pair_and_the_model_setting():
    model = RecordingModel(failures={0})
    learner = Learner(model, budget=UpdateBudget(seconds=1e-9, min_iters=2))
    learner.add(*rows(0, 4))
    report = learner.update()
    assert report.failed and "not positive definite" in report.message and report.learned == ()
    assert learner.num_pending == 4
    assert learner.update().learned == (0, 1, 2, 3)
    learner.add(*rows(4, 1))
    learner.update()
    assert model.iterations[0] == 50 and model.iterations[-1] == 2, "cut after the overruns"
    assert model.max_iters == 50, "the model's own setting is restored after every update"


def test_slowdown_stretches_each_update_by_its_factor():
    class SleepyModel(RecordingModel):
        def update(self, X, Y):
            import time

            time.sleep(0.02)

    learner = Learner(SleepyModel(), slowdown=3.0)
    learner.add(*rows(0, 2))
    assert learner.update().seconds >= 0.06


def test_bad_budgets_and_slowdowns_raise_value_error_naming_them():
    for options, name in [
        ({"max_pairs": 0}, "max_pairs"),
        ({"seconds": -1.0}, "seconds"),
        ({"min_iters": -1}, "min_iters"),
    ]:
        with pytest.raises(ValueError, match=name):
            UpdateBudget(**options)
    with pytest.raises(ValueError, match="slowdown"):
        Learner(RecordingModel(), slowdown=0.5)

    class NoIterations:
        num_models = 1

    with pytest.raises(ValueError, match="max_iters"):
        Learner(NoIterations(), budget=UpdateBudget(seconds=0.1))


def test_in_process_trainer_updates_every_train_every_pairs_and_closes_with_the_rest():
    model = RecordingModel()
    trainer = InProcessTrainer(model, train_every=4, use_snapshot=False)
    for i in range(10):
        trainer.submit([[float(i)]], [[0.0]])
    assert model.batches == [[0, 1, 2, 3], [4, 5, 6, 7]]
    np.testing.assert_array_equal(trainer.pending()[0], [[8.0], [9.0]])
    assert trainer.snapshot() is model
    assert trainer.close() is model and model.batches[-1] == [8, 9] and trainer.pending()[0].shape == (0, 1)
    assert [r.learned for r in trainer.reports] == [(0, 1, 2, 3), (4, 5, 6, 7), (8, 9)]
    with pytest.raises(ValueError, match="closed"):
        trainer.submit([[0.0]], [[0.0]])


def test_a_cap_below_the_batch_an_update_waits_for_is_warned_of(caplog):
    with caplog.at_level("WARNING", logger="solar_gp.teleop.trainers"):
        InProcessTrainer(
            RecordingModel(), train_every=10, use_snapshot=False, budget=UpdateBudget(max_pairs=9)
        )
    assert "max_pairs (9) is below the batch an update waits for (10)" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="solar_gp.teleop.trainers"):
        InProcessTrainer(
            RecordingModel(), train_every=10, use_snapshot=False, budget=UpdateBudget(max_pairs=10)
        )
        InProcessTrainer(
            RecordingModel(), train_every=10, use_snapshot=False, budget=UpdateBudget(seconds=1.0)
        )
    assert caplog.text == ""


class DyingTrainer:
    """Raises TrainerError at the calls listed in ``deaths`` (0-based), counts its restarts."""

    def __init__(self, deaths):
        self.deaths, self.calls, self.restarts = set(deaths), 0, 0

    def snapshot(self):
        call, self.calls = self.calls, self.calls + 1
        if call in self.deaths:
            raise TrainerError(f"trainer process died at call {call}")
        return call

    def restart(self):
        self.restarts += 1


def test_restarts_restart_the_trainer_until_max_restarts_then_raise_the_next_fault():
    restarts, trainer, seen = Restarts(2), DyingTrainer(deaths={0, 2, 4}), []

    def on_fault(error, restarting):
        seen.append((str(error), restarting))

    assert restarts.call(trainer, trainer.snapshot, on_fault) == 1
    assert restarts.call(trainer, trainer.snapshot, on_fault) == 3
    assert trainer.restarts == restarts.num_restarts == 2
    with pytest.raises(TrainerError, match="call 4"):
        restarts.call(trainer, trainer.snapshot, on_fault)
    assert trainer.restarts == 2
    assert seen == [
        ("trainer process died at call 0", True),
        ("trainer process died at call 2", True),
        ("trainer process died at call 4", False),
    ]


def test_restarts_count_over_every_trainer_and_zero_raises_the_first_fault():
    restarts = Restarts(1)
    restarts.recover(DyingTrainer(()), TrainerError("first"), lambda error, restarting: None)
    with pytest.raises(TrainerError, match="second"):
        restarts.recover(DyingTrainer(()), TrainerError("second"), lambda error, restarting: None)
    trainer = DyingTrainer({0})
    with pytest.raises(TrainerError, match="call 0"):
        Restarts(0).call(trainer, trainer.snapshot, lambda error, restarting: None)
    assert trainer.restarts == 0
    with pytest.raises(ValueError, match="max_restarts"):
        Restarts(-1)
