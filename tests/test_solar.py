"""SolarGP: partition semantics, equivalence with one OSGPR chain, growing domains, snapshots, bad input."""

import logging
import pickle

import GPy
import numpy as np
import paramz
import pytest

from solar_gp import OSGPR, SolarGP
from solar_gp.gp.lazy import LazyOSGPR
from solar_gp.gp.training import train
from solar_gp.local import solar as solar_module
from solar_gp.local.inducing import generation_radius, within_generation_distance

MAX_ITERS = 30


def sine_batch(low, high, n=20, *, seed=0, noise=0.05):
    """n pairs of x in [low, high) -> [sin x, cos x] plus noise: X [n, 1], Y [n, 2]."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(low, high, (n, 1))
    return X, np.hstack([np.sin(X), np.cos(X)]) + noise * rng.standard_normal((n, 2))


def grown(solar, num_batches, width=1.0, n=20):
    """Initialise on [0, width) and stream the next num_batches - 1 adjacent intervals."""
    solar.initialize(*sine_batch(0.0, width, n=n, seed=0))
    for i in range(1, num_batches):
        solar.update(*sine_batch(i * width, (i + 1) * width, n=n, seed=i))
    return solar


def state_of(solar):
    """Everything observable about a SolarGP's learned state, for before/after comparisons."""
    Xs = np.linspace(-1, 6, 15)[:, None]
    return (
        solar.num_models,
        solar.centers.copy(),
        solar.pair_counts.copy(),
        solar.W.copy(),
        *solar.predict(Xs),
        solar.base_model.param_array.copy(),
        solar.fallback_shares,
    )


def assert_same_state(a, b):
    assert a[0] == b[0]
    for x, y in zip(a[1:], b[1:]):
        np.testing.assert_array_equal(x, y)


# ---------------------------------------------------------------- partition semantics


def sharing_model(share_radius):
    return SolarGP(num_inducing=6, w_gen=0.9, share_radius=share_radius, min_new_pairs=1, max_iters=5, seed=0)


def recorded_labels(monkeypatch) -> dict:
    """A dict that holds, under ``"labels"``, the labels of the latest ``Partition.assign``."""
    recorded = {}
    original = solar_module.Partition.assign

    def recording(self, *args, **kwargs):
        recorded["labels"], partition = original(self, *args, **kwargs)
        return recorded["labels"], partition

    monkeypatch.setattr(solar_module.Partition, "assign", recording)
    return recorded


def shared_update(share_radius, monkeypatch=None):
    """A SolarGP grown over [0, 6) in five models, then updated with pairs across the second to fourth.

    :returns: ``(solar, X, labels, models_before)``: the batch X [N, 1], the partition's labels of the
        batch (recorded when ``monkeypatch`` is given, else None) and the number of models before it.
    """
    recorded = {} if monkeypatch is None else recorded_labels(monkeypatch)
    solar = grown(sharing_model(share_radius), num_batches=4, width=1.5)
    models_before = solar.num_models
    X, Y = sine_batch(2.0, 4.5, n=16, seed=7)
    solar.update(X, Y)
    return solar, X, recorded.get("labels"), models_before


def rows(X):
    return {tuple(np.round(x, 12)) for x in np.asarray(X)}


@pytest.mark.parametrize("share_radius", [1.5, 3.0])
def test_share_radius_gives_each_existing_model_the_pairs_near_its_center(monkeypatch, share_radius):
    counts_before = grown(sharing_model(share_radius), num_batches=4, width=1.5).pair_counts
    solar, X, labels, models_before = shared_update(share_radius, monkeypatch)
    near = solar_module.log_proximity(X, solar.centers[:models_before], solar.W) >= share_radius**2 * np.log(
        solar.w_gen
    )
    assert near.any() and not np.all(near == (labels[:, None] == np.arange(models_before)))
    for k in range(models_before):
        learned = (labels == k) | near[:, k]
        if learned.any():
            assert rows(solar.local_models[k].X) == rows(X[learned])
    # the shared pairs train the models and are counted where they were assigned only
    opened = np.zeros(solar.num_models - models_before, dtype=int)
    added = solar.pair_counts - np.concatenate([counts_before, opened])
    assert added.sum() == X.shape[0]
    np.testing.assert_array_equal(added, np.bincount(labels[labels >= 0], minlength=solar.num_models))


def test_a_share_radius_that_reaches_no_pair_is_the_partition_and_a_wider_one_is_not():
    alone, _, _, _ = shared_update(None)
    tiny, _, _, _ = shared_update(1e-9)
    wide, _, _, _ = shared_update(2.0)
    assert_same_state(state_of(alone), state_of(tiny))
    assert not np.array_equal(state_of(alone)[4], state_of(wide)[4])


@pytest.mark.parametrize(
    ("settings", "kept_out"),
    [({"max_models": 5, "on_cap": "drop"}, solar_module.DROPPED), ({"min_new_pairs": 10}, None)],
    ids=["dropped at a cap", "unopened"],
)
def test_share_radius_keeps_dropped_pairs_out_and_shares_unopened_ones(monkeypatch, settings, kept_out):
    recorded = recorded_labels(monkeypatch)
    solar = grown(
        SolarGP(num_inducing=6, w_gen=0.9, share_radius=float("inf"), max_iters=5, seed=0, **settings),
        num_batches=4,
        width=1.5,
    )
    models_before = solar.num_models
    X = np.vstack([sine_batch(2.0, 3.0, n=8, seed=7)[0], sine_batch(9.0, 9.5, n=4, seed=8)[0]])
    Y = np.hstack([np.sin(X), np.cos(X)])
    solar.update(X, Y)
    labels = recorded["labels"]
    far = labels < 0
    assert far.sum() == 4 and np.all(labels[far] == (solar_module.UNOPENED if kept_out is None else kept_out))
    learned = ~far if kept_out is not None else np.ones(X.shape[0], dtype=bool)
    for k in range(models_before):
        assert rows(solar.local_models[k].X) == rows(X[learned])


def test_an_infinite_share_radius_gives_every_existing_model_every_pair():
    solar, X, _, models_before = shared_update(float("inf"))
    for k in range(models_before):
        assert rows(solar.local_models[k].X) == rows(X)


def test_near_pair_joins_and_far_pair_opens_a_model():
    solar = SolarGP(num_inducing=8, w_gen=0.5, min_new_pairs=1, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, n=25))
    center = solar.centers[0].copy()
    solar.update(np.array([[center[0] + 1e-3]]), np.array([[0.5, 0.8]]))
    assert solar.num_models == 1 and solar.pair_counts.tolist() == [26]
    far = center + 10.0 / np.sqrt(solar.W)
    solar.update(far[None, :], np.array([[0.0, 1.0]]))
    assert solar.num_models == 2 and solar.pair_counts.tolist() == [26, 1]
    np.testing.assert_allclose(solar.centers[1], far)


def test_initialising_a_trained_model_again_needs_reset():
    solar = SolarGP(num_inducing=8, w_gen=0.5, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, n=25))
    solar.update(*sine_batch(3.0, 4.0, n=10, seed=1))
    assert solar.num_models == 2
    with pytest.raises(ValueError, match="already initialised.*reset=True"):
        solar.initialize(*sine_batch(0.0, 1.0, n=25, seed=2))
    assert solar.num_models == 2 and int(solar.pair_counts.sum()) == 35
    solar.initialize(*sine_batch(0.0, 1.0, n=25, seed=2), reset=True)
    assert solar.num_models == 1 and solar.pair_counts.tolist() == [25]


def test_centers_are_running_means_of_their_pairs():
    solar = SolarGP(num_inducing=8, w_gen=0.0, max_iters=MAX_ITERS, seed=0)
    X0, Y0 = sine_batch(0.0, 1.0, n=25, seed=1)
    X1, Y1 = sine_batch(0.5, 2.0, n=15, seed=2)
    solar.initialize(X0, Y0)
    solar.update(X1, Y1)
    np.testing.assert_allclose(solar.centers, np.vstack([X0, X1]).mean(axis=0, keepdims=True), atol=1e-12)


def test_metric_follows_the_base_models_lengthscales():
    solar = grown(SolarGP(num_inducing=8, w_gen=0.5, max_iters=MAX_ITERS, seed=0), 3)
    np.testing.assert_allclose(solar.W, 1.0 / solar.base_model.kern.lengthscale.values**2)
    before = solar.W.copy()
    solar.update(*sine_batch(3.0, 4.0, seed=9))
    np.testing.assert_allclose(solar.W, 1.0 / solar.base_model.kern.lengthscale.values**2)
    assert not np.allclose(before, solar.W)


def test_w_gen_zero_equals_one_osgpr_chain():
    M, seed = 10, 3
    solar = SolarGP(
        num_inducing=M, w_gen=0.0, scale_outputs=False, inducing_refresh=0.0, max_iters=MAX_ITERS, seed=seed
    )
    batches = [sine_batch(i * 1.0, (i + 1) * 1.5, n=20, seed=i) for i in range(4)]
    solar.initialize(*batches[0])
    X0 = batches[0][0]
    Z0 = X0[np.random.default_rng(seed).choice(X0.shape[0], M, replace=False)]
    chain = OSGPR(
        *batches[0],
        GPy.kern.RBF(1, ARD=True),
        Z0,
        likelihood=GPy.likelihoods.Gaussian(variance=solar.noise_variance),
    )
    train(chain, MAX_ITERS)
    for X, Y in batches[1:]:
        solar.update(X, Y)
        chain = chain.update(X, Y)
        train(chain, MAX_ITERS)
    assert solar.num_models == 1
    Xs = np.linspace(-1, 7, 40)[:, None]
    mean, var = solar.predict(Xs)
    chain_mean, chain_var = chain.predict(Xs)
    np.testing.assert_allclose(mean, chain_mean, atol=1e-10)
    np.testing.assert_allclose(var, np.broadcast_to(chain_var, var.shape), atol=1e-10)


def test_growing_domain_spawns_models_and_keeps_old_regions():
    solar = grown(
        SolarGP(num_inducing=8, w_gen=0.5, weighting="precision", max_iters=MAX_ITERS, seed=0),
        num_batches=8,
        width=1.5,
    )
    assert solar.num_models >= 3
    assert solar.pair_counts.sum() == 8 * 20
    Xs = np.linspace(0.0, 12.0, 200)[:, None]
    rmse = np.sqrt(np.mean((solar.predict(Xs)[0] - np.hstack([np.sin(Xs), np.cos(Xs)])) ** 2))
    assert rmse < 0.1


def test_new_local_models_grow_their_inducing_inputs_to_m():
    solar = SolarGP(
        num_inducing=6,
        w_gen=0.5,
        new_model_seeding="hyperparameters",
        min_new_pairs=1,
        max_iters=MAX_ITERS,
        seed=0,
    )
    solar.initialize(*sine_batch(0.0, 1.0, n=20))
    far = solar.centers[0] + 10.0 / np.sqrt(solar.W)
    solar.update(np.vstack([far, far + 0.01])[:, :], np.zeros((2, 2)))
    assert solar.local_models[1].Z.shape[0] == 2
    solar.update(far + np.linspace(0.0, 0.05, 8)[:, None], np.zeros((8, 2)))
    assert solar.local_models[1].Z.shape[0] == 6


@pytest.mark.parametrize("seeding", ["hyperparameters", "posterior", "restricted"])
def test_every_seeding_rule_opens_working_models(seeding):
    solar = grown(
        SolarGP(num_inducing=8, w_gen=0.5, new_model_seeding=seeding, max_iters=MAX_ITERS, seed=0),
        num_batches=4,
        width=1.5,
    )
    new = solar.local_models[-1]
    assert (new.prior is not None) == (seeding != "hyperparameters")
    assert new.Z.shape[0] == 8
    Xs = np.linspace(4.5, 6.0, 20)[:, None]
    assert np.sqrt(np.mean((new.predict(Xs)[0] - np.hstack([np.sin(Xs), np.cos(Xs)])) ** 2)) < 0.3


def validated_choices(caplog):
    """The seedings ``"validated"`` chose, in order, from the records of ``caplog``."""
    return [r.args[0] for r in caplog.records if r.getMessage().startswith("validated seeding chose")]


@pytest.mark.parametrize(("width", "chosen"), [(1.5, "restricted"), (5.0, "hyperparameters")])
def test_validated_seeding_makes_the_model_that_the_seeding_it_chose_makes(caplog, width, chosen):
    """With M = 4 the base model holds [0, 1.5) and [1.5, 3), not [0, 5) and [5, 10): there the base
    posterior misleads a new model on its held-out pairs and the unseeded candidate wins."""
    caplog.set_level(logging.DEBUG, logger="solar_gp.local.solar")
    models = {}
    for seeding in ("validated", chosen):
        solar = SolarGP(num_inducing=4, w_gen=0.5, new_model_seeding=seeding, max_iters=MAX_ITERS, seed=0)
        solar.initialize(*sine_batch(0.0, width, seed=0))
        solar.update(*sine_batch(width, 2 * width, seed=1))
        models[seeding] = solar
    choices = validated_choices(caplog)
    assert len(choices) == models["validated"].num_models - 1 >= 1
    assert set(choices) == {chosen}
    for validated, plain in zip(models["validated"].local_models, models[chosen].local_models):
        assert (validated.prior is None) == (plain.prior is None) == (chosen == "hyperparameters")
        np.testing.assert_array_equal(validated.param_array, plain.param_array)


@pytest.mark.parametrize(
    ("densities", "chosen"),
    [((-1.0, -2.0), "restricted"), ((-2.0, -1.0), "hyperparameters"), ((-1.0, -1.0), "restricted")],
)
def test_validated_seeding_keeps_the_candidate_of_higher_held_out_density(
    monkeypatch, caplog, densities, chosen
):
    """Candidates are scored on the second half of the new pairs only; ties keep the restricted prior."""
    caplog.set_level(logging.DEBUG, logger="solar_gp.local.solar")
    scored = []

    def scripted(model, X, Y):
        unseeded = model.model.prior is None
        scored.append((unseeded, X.shape[0], model.model.X.shape[0]))
        return densities[unseeded]

    monkeypatch.setattr(solar_module, "held_out_log_density", scripted)
    solar = SolarGP(num_inducing=8, w_gen=0.5, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.5, seed=0))
    solar.update(*sine_batch(1.5, 3.0, n=11, seed=1))
    assert solar.num_models == 2
    new_pairs = int(solar.pair_counts[1])
    assert new_pairs >= 5
    assert scored == [(False, new_pairs - new_pairs // 2, new_pairs // 2), (True, *scored[0][1:])]
    assert validated_choices(caplog) == [chosen]
    assert (solar.local_models[1].prior is None) == (chosen == "hyperparameters")
    assert solar.local_models[1].X.shape[0] == new_pairs


def test_a_validated_candidate_that_cannot_be_trained_loses(monkeypatch, caplog):
    """The restricted candidate's training raising LinAlgError: no prior is chosen, and said so."""
    original = solar_module.SolarGP._optimized

    def failing(self, model, **kwargs):
        if model.name == "osgpr" and model.model.prior is not None:  # the restricted candidate
            raise np.linalg.LinAlgError("not positive definite")
        return original(self, model, **kwargs)

    monkeypatch.setattr(solar_module.SolarGP, "_optimized", failing)
    solar = SolarGP(num_inducing=8, w_gen=0.5, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.5, seed=0))
    with caplog.at_level(logging.WARNING, logger="solar_gp.local.solar"):
        solar.update(*sine_batch(1.5, 3.0, n=11, seed=1))
    assert solar.num_models == 2
    assert solar.local_models[1].prior is None
    assert "the 'restricted' candidate could not be trained" in caplog.text


def test_held_out_log_density_is_the_predictive_log_density_of_the_pairs():
    model = SolarGP(num_inducing=6, w_gen=0.0, max_iters=MAX_ITERS, seed=0)
    model.initialize(*sine_batch(0.0, 2.0, seed=0))
    X, Y = sine_batch(0.0, 2.0, n=7, seed=3)
    lazy = LazyOSGPR(model.local_models[0])
    mean, var = model.local_models[0].predict(X)
    expected = np.sum(-0.5 * np.log(2 * np.pi * var) - 0.5 * (Y - mean) ** 2 / var)
    np.testing.assert_allclose(solar_module.held_out_log_density(lazy, X, Y), expected, rtol=1e-10)


def test_inducing_refresh_mixes_in_new_pairs():
    solar = SolarGP(num_inducing=10, w_gen=0.0, inducing_refresh=0.5, max_iters=0, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, n=20))
    X1, Y1 = sine_batch(5.0, 6.0, n=20, seed=1)
    solar.update(X1, Y1)
    Z = solar.local_models[0].Z.values
    assert np.sum(Z >= 5.0) == 5


@pytest.mark.parametrize(("settings", "num_new"), [({}, 2), ({"inducing_refresh": 0.0}, 0)])
def test_by_default_an_update_replaces_a_tenth_of_the_inducing_inputs_with_new_pairs(settings, num_new):
    solar = SolarGP(num_inducing=20, w_gen=0.0, max_iters=0, seed=0, **settings)
    solar.initialize(*sine_batch(0.0, 1.0, n=30))
    solar.update(*sine_batch(5.0, 6.0, n=20, seed=1))
    assert np.sum(solar.base_model.Z.values >= 5.0) == num_new
    assert np.sum(solar.local_models[0].Z.values >= 5.0) == num_new


@pytest.mark.parametrize("radius", [None, 2.0])
def test_restricted_seeding_hands_on_the_base_posterior_on_the_inducing_inputs_near_the_new_pairs(
    monkeypatch, radius
):
    """Near: within d_gen of a new pair (radius None), or within ``restricted_radius`` lengthscales."""
    seen = {}
    original = solar_module.SolarGP._new_local

    def recording(self, base, W, X, Y, region, rng, **kwargs):
        seen.update(prior=base.streaming_prior(), W=W, X=X)
        return original(self, base, W, X, Y, region, rng, **kwargs)

    monkeypatch.setattr(solar_module.SolarGP, "_new_local", recording)
    solar = grown(
        SolarGP(
            num_inducing=8,
            w_gen=0.5,
            new_model_seeding="restricted",
            restricted_radius=radius,
            max_iters=MAX_ITERS,
            seed=0,
        ),
        num_batches=4,
        width=1.5,
    )
    new, base_prior = solar.local_models[-1], seen["prior"]
    threshold = solar.w_gen if radius is None else np.exp(-0.5 * radius**2)
    near = within_generation_distance(base_prior.Z, seen["X"], seen["W"], threshold)
    assert 0 < near.sum() < base_prior.num_inducing
    d_gen_near = within_generation_distance(base_prior.Z, seen["X"], seen["W"], solar.w_gen)
    assert (near.sum() > d_gen_near.sum()) == (radius is not None)
    np.testing.assert_array_equal(np.sort(new.prior.Z, axis=0), np.sort(base_prior.Z[near], axis=0))
    kept = [int(np.flatnonzero(np.all(base_prior.Z == z, axis=1))[0]) for z in new.prior.Z]
    m, S = base_prior.mean_and_covariance()
    m_s, S_s = new.prior.mean_and_covariance()
    np.testing.assert_allclose(m_s, m[kept], atol=1e-9)
    np.testing.assert_allclose(S_s, S[np.ix_(kept, kept)], atol=1e-9)
    Xs = np.linspace(4.5, 6.0, 20)[:, None]
    assert np.sqrt(np.mean((new.predict(Xs)[0] - np.hstack([np.sin(Xs), np.cos(Xs)])) ** 2)) < 0.3


def test_inducing_region_keeps_local_inducing_inputs_in_the_box_around_their_pairs():
    solar = grown(
        SolarGP(num_inducing=8, w_gen=0.5, inducing_region=True, max_iters=MAX_ITERS, seed=0),
        num_batches=6,
        width=1.5,
    )
    assert solar.num_models >= 3
    rho = generation_radius(solar.W, solar.w_gen)
    for k, model in enumerate(solar.local_models[1:], start=1):
        low, high = solar._state.extents[k]
        assert np.all(high + rho - (low - rho) < 9.0)  # a region, narrower than the domain [0, 9)
        assert np.all(model.Z.values >= low - rho - 1e-12) and np.all(model.Z.values <= high + rho + 1e-12)


@pytest.mark.parametrize("factor", [2.0**-7, 2.0**13])
def test_scaled_outputs_give_the_same_fit_at_any_output_scale(factor):
    """Multiplying Y by a power of two (exact in floating point) multiplies the mean and std by it."""
    options = {"num_inducing": 6, "w_gen": 0.6, "scale_outputs": True, "max_iters": MAX_ITERS, "seed": 0}
    unit = SolarGP(**options)
    scaled = SolarGP(**options)
    unit.initialize(*sine_batch(0.0, 1.0, seed=0))
    X0, Y0 = sine_batch(0.0, 1.0, seed=0)
    scaled.initialize(X0, factor * Y0)
    for i in range(1, 4):
        X, Y = sine_batch(i * 1.0, (i + 1) * 1.0, seed=i)
        unit.update(X, Y)
        scaled.update(X, factor * Y)
    assert unit.num_models == scaled.num_models >= 2
    Xs = np.linspace(-0.5, 4.5, 30)[:, None]
    mean, var = unit.predict(Xs)
    scaled_mean, scaled_var = scaled.predict(Xs)
    np.testing.assert_allclose(scaled_mean, factor * mean, rtol=1e-12, atol=1e-12 * factor)
    np.testing.assert_allclose(scaled_var, factor**2 * var, rtol=1e-12)
    for ours, theirs in zip(scaled.snapshot().predict(Xs), (scaled_mean, scaled_var)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-9)
    base_mean, base_var = unit.predict_base(Xs)
    np.testing.assert_allclose(
        scaled.predict_base(Xs)[0], factor * base_mean, rtol=1e-12, atol=1e-12 * factor
    )
    np.testing.assert_allclose(scaled.predict_base(Xs)[1], factor**2 * base_var, rtol=1e-12)
    assert scaled.output_scale == factor * unit.output_scale


def dyadic_sine_batch(low, high, *, seed):
    """``sine_batch`` of 16 pairs with outputs rounded to multiples of 2**-20, so that adding a power of
    two to them, and taking their mean, is exact in floating point."""
    X, Y = sine_batch(low, high, n=16, seed=seed)
    return X, np.round(Y * 2.0**20) / 2.0**20


@pytest.mark.parametrize("offset", [[16.0, -64.0], [0.0, 2.0**10]])
def test_centered_outputs_give_the_same_fit_whatever_constant_is_added_to_them(offset):
    """With ``center_outputs``, adding a constant c to Y (exactly, in floating point) leaves every model
    the same and shifts every mean by c; the variances are bit for bit the same."""
    options = {"num_inducing": 6, "w_gen": 0.6, "center_outputs": True, "max_iters": MAX_ITERS, "seed": 0}
    c = np.array(offset)
    plain, shifted = SolarGP(**options), SolarGP(**options)
    X0, Y0 = dyadic_sine_batch(0.0, 1.0, seed=0)
    plain.initialize(X0, Y0)
    shifted.initialize(X0, Y0 + c)
    for i in range(1, 4):
        X, Y = dyadic_sine_batch(i * 1.0, (i + 1) * 1.0, seed=i)
        plain.update(X, Y)
        shifted.update(X, Y + c)
    assert plain.num_models == shifted.num_models >= 2
    np.testing.assert_array_equal(shifted.output_offset, plain.output_offset + c)
    assert shifted.output_scale == plain.output_scale == np.sqrt(np.mean((Y0 - Y0.mean(axis=0)) ** 2))
    for ours, theirs in zip(
        shifted.local_models + (shifted.base_model,), plain.local_models + (plain.base_model,)
    ):
        np.testing.assert_array_equal(ours.param_array, theirs.param_array)
    Xs = np.linspace(-0.5, 4.5, 30)[:, None]
    for predict in ("predict", "predict_base"):
        (mean, var), (shifted_mean, shifted_var) = getattr(plain, predict)(Xs), getattr(shifted, predict)(Xs)
        np.testing.assert_allclose(shifted_mean, mean + c, rtol=0, atol=1e-12 * np.abs(c).max())
        np.testing.assert_array_equal(shifted_var, var)
    for ours, theirs in zip(shifted.snapshot().predict(Xs), shifted.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(  # one query takes the snapshot's single-query path
        shifted.snapshot().predict(Xs[:1])[0], shifted.predict(Xs[:1])[0], rtol=1e-9, atol=1e-9
    )


def test_outputs_are_not_centered_by_default():
    """The default learns Y / s: the offset is zero and s the root mean square of the initial outputs."""
    X0, Y0 = sine_batch(0.0, 1.0, seed=0)
    solar = SolarGP(num_inducing=6, max_iters=MAX_ITERS, seed=0)
    solar.initialize(X0 + 0.0, Y0 + 3.0)
    np.testing.assert_array_equal(solar.output_offset, np.zeros(2))
    assert solar.output_scale == pytest.approx(np.sqrt(np.mean((Y0 + 3.0) ** 2)), rel=1e-12)
    np.testing.assert_array_equal(solar.snapshot().output_offset, np.zeros(2))


def test_base_fallback_weighs_the_base_model_as_an_expert_at_the_generation_distance():
    solar = grown(
        SolarGP(
            num_inducing=6,
            w_gen=0.8,
            base_fallback=True,
            fallback_share="none",
            scale_outputs=False,
            max_iters=MAX_ITERS,
            seed=0,
        ),
        5,
    )
    assert solar.num_models >= 3
    Xs = np.linspace(-0.5, 6.5, 11)[:, None]
    d2 = (Xs - solar.centers.T) ** 2 * solar.W  # [N, K]
    d2_gen = -2.0 * np.log(solar.w_gen)
    experts = [*solar.local_models, solar.base_model]
    predictions = [model.predict(Xs, include_likelihood=False) for model in experts]
    V = np.stack([var.mean(axis=1) for _, var in predictions], axis=1)  # [N, K + 1], of f: "latent"
    c = solar.weighting_sharpness
    p = np.hstack([np.exp(-c * d2 / d2_gen), np.full((len(Xs), 1), np.exp(-c))]) / V
    p /= p.sum(axis=1, keepdims=True)
    expected = sum(p[:, [k]] * mean for k, (mean, _) in enumerate(predictions))
    np.testing.assert_allclose(solar.predict(Xs)[0], expected, rtol=1e-9, atol=1e-12)
    assert p[-1, -1] > 0.5  # beyond the last model's pairs the base model carries the prediction
    for ours, theirs in zip(solar.snapshot().predict(Xs), solar.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-12)


def noisy_grown(num_inducing=6, **settings):
    """Six noisy adjacent batches: five local models whose own pairs the base model predicts about as
    well as they do, so that every fallback share is far from 0 and from 1."""
    solar = SolarGP(num_inducing=num_inducing, w_gen=0.8, max_iters=MAX_ITERS, seed=0, **settings)
    solar.initialize(*sine_batch(0.0, 1.0, seed=0, noise=0.3))
    for i in range(1, 6):
        solar.update(*sine_batch(float(i), i + 1.0, seed=i, noise=0.3))
    return solar


@pytest.mark.parametrize("num_inducing", [6, 20])
def test_the_base_model_takes_its_fallback_share_of_each_local_models_weight(num_inducing):
    """The fallback's log proximity is ``-c``, plus ``rbar / 2`` where the nearest model holds M pairs
    or more (``fallback_evidence``; at M = 20 some models hold fewer); then each local model hands it
    its share."""
    solar = noisy_grown(num_inducing)
    shares, log_ratio = solar.fallback_shares, solar._state.log_ratio
    assert solar.fallback_share == "pooled" and solar.fallback_evidence and solar.num_models >= 5
    assert np.all((shares > 0.05) & (shares < 0.97))
    informed = solar.pair_counts >= solar.num_inducing
    assert log_ratio is not None and abs(log_ratio) > 0.01 and informed.any()
    assert informed.all() == (num_inducing == 6)
    Xs = np.linspace(-0.5, 6.5, 11)[:, None]
    d2 = (Xs - solar.centers.T) ** 2 * solar.W
    experts = [*solar.local_models, solar.base_model]
    predictions = [model.predict(Xs, include_likelihood=False) for model in experts]
    V = np.stack([var.mean(axis=1) for _, var in predictions], axis=1)
    c = solar.weighting_sharpness
    log_fallback = -c + 0.5 * log_ratio * informed[np.argmin(d2, axis=1)]
    p = np.hstack([np.exp(-c * d2 / (-2.0 * np.log(solar.w_gen))), np.exp(log_fallback)[:, None]]) / V
    p /= p.sum(axis=1, keepdims=True)
    p = np.hstack([p[:, :-1] * (1 - shares), p[:, -1:] + p[:, :-1] @ shares[:, None]])
    expected = solar.output_scale * sum(p[:, [k]] * mean for k, (mean, _) in enumerate(predictions))
    np.testing.assert_allclose(solar.predict(Xs)[0], expected, rtol=1e-9, atol=1e-12)
    for ours, theirs in zip(solar.snapshot().predict(Xs), solar.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(solar.snapshot().fallback_shares, shares)


def test_fallback_shares_are_scored_for_a_kernel_other_than_rbf():
    solar = noisy_grown(kernel=GPy.kern.Matern52(1, ARD=True))
    assert solar.num_models >= 4 and np.all(solar.fallback_shares > 0.05)
    Xs = np.linspace(-0.5, 6.5, 11)[:, None]
    for ours, theirs in zip(solar.snapshot().predict(Xs), solar.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-12)


def test_fallback_shares_change_the_mixture_not_what_the_models_learn():
    pooled, none = noisy_grown(), noisy_grown(fallback_share="none")
    np.testing.assert_array_equal(pooled.base_model.param_array, none.base_model.param_array)
    for a, b in zip(pooled.local_models, none.local_models):
        np.testing.assert_array_equal(a.param_array, b.param_array)
    np.testing.assert_array_equal(none.fallback_shares, np.zeros(5))
    assert none._state.reservoir is None and none.snapshot().fallback_shares is None
    Xs = np.linspace(0.0, 6.0, 13)[:, None]
    assert not np.allclose(pooled.predict(Xs)[0], none.predict(Xs)[0])
    assert_same_state(
        state_of(noisy_grown(base_fallback=False)),
        state_of(noisy_grown(base_fallback=False, fallback_share="none")),
    )


def test_the_fallback_share_setting_can_change_after_training():
    """Switched off, the mixture is the rule's alone at once; switched on, pairs are kept from the next
    update on, as for a model loaded from a file saved before the shares."""
    pooled, none = noisy_grown(), noisy_grown(fallback_share="none")
    Xs = np.linspace(0.0, 6.0, 13)[:, None]
    pooled.fallback_share = "none"
    np.testing.assert_array_equal(pooled.predict(Xs)[0], none.predict(Xs)[0])
    pooled.update(*sine_batch(6.0, 7.0, seed=6, noise=0.3))
    assert pooled._state.reservoir is None
    before = none.pair_counts
    none.fallback_share = "pooled"
    none.update(*sine_batch(6.0, 7.0, seed=6, noise=0.3))
    reservoir = none._state.reservoir
    received = none.pair_counts - np.pad(before, (0, none.num_models - before.size))
    np.testing.assert_array_equal(reservoir.seen, received)
    assert received.sum() == 20 and reservoir.owners.size == np.minimum(received, 30).sum()
    for ours, theirs in zip(none.snapshot().predict(Xs), none.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-12)


def test_fallback_shares_are_zero_until_enough_models_have_pairs_kept():
    solar = SolarGP(num_inducing=6, w_gen=0.8, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, seed=0, noise=0.3))
    solar.update(*sine_batch(1.0, 3.0, seed=1, noise=0.3))
    assert 1 < solar.num_models < 4
    np.testing.assert_array_equal(solar.fallback_shares, np.zeros(solar.num_models))


def test_each_local_model_keeps_at_most_validation_pairs_of_its_own_pairs():
    solar = noisy_grown(validation_pairs=7)
    reservoir = solar._state.reservoir
    np.testing.assert_array_equal(reservoir.seen, solar.pair_counts)
    given = np.vstack([sine_batch(float(i), i + 1.0, seed=i, noise=0.3)[0] for i in range(6)])
    for k in range(solar.num_models):
        X, Y = reservoir.pairs(k)
        assert X.shape[0] == min(7, solar.pair_counts[k])
        assert np.all(np.isin(X[:, 0], given[:, 0]))


def test_a_failure_while_scoring_the_shares_leaves_the_model_as_it_was(monkeypatch):
    solar = noisy_grown()
    before, reservoir = state_of(solar), solar._state.reservoir

    def failing(*args):
        raise np.linalg.LinAlgError("injected failure in scoring")

    monkeypatch.setattr(solar_module, "log_error_ratios", failing)
    with pytest.raises(np.linalg.LinAlgError, match="injected"):
        solar.update(*sine_batch(6.0, 7.0, seed=6, noise=0.3))
    assert_same_state(before, state_of(solar))
    assert solar._state.reservoir is reservoir


def test_base_fallback_sits_at_fallback_distance_times_the_generation_distance():
    def fallback_log_proximity(solar):
        return solar._mixture_options(solar._state)["fallback_log_proximity"]

    c = solar_module.LOCAL_PRECISION_SHARPNESS
    near = grown(SolarGP(num_inducing=6, w_gen=0.8, fallback_distance=0.5, max_iters=MAX_ITERS, seed=0), 3)
    assert fallback_log_proximity(near) == pytest.approx(-c * 0.25, rel=1e-12)
    at_gen = grown(SolarGP(num_inducing=6, w_gen=0.8, max_iters=MAX_ITERS, seed=0), 3)
    assert fallback_log_proximity(at_gen) == pytest.approx(-c, rel=1e-12)
    sharp = grown(SolarGP(num_inducing=6, w_gen=0.8, weighting_sharpness=5.0, max_iters=MAX_ITERS, seed=0), 3)
    assert fallback_log_proximity(sharp) == pytest.approx(-5.0, rel=1e-12)
    Xs = np.linspace(-0.5, 3.5, 9)[:, None]
    for ours, theirs in zip(near.snapshot().predict(Xs), near.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-12)


# ---------------------------------------------------------------- new local models


def far_batch(solar, n, *, seed=5):
    """n pairs about 10 base lengthscales beyond the first model's center, within 0.01 of each other."""
    x0 = solar.centers[0, 0] + 10.0 / np.sqrt(solar.W[0])
    rng = np.random.default_rng(seed)
    X = x0 + 0.01 * rng.uniform(size=(n, 1))
    return X, np.hstack([np.sin(X), np.cos(X)])


def test_a_new_model_keeps_the_base_hyperparameters_in_its_first_optimisation():
    fixed = SolarGP(
        num_inducing=6, w_gen=0.5, min_new_pairs=1, new_model_noise="base", max_iters=MAX_ITERS, seed=0
    )
    fixed.initialize(*sine_batch(0.0, 1.0, n=25))
    Z_before = far_batch(fixed, 6)[0]
    fixed.update(*far_batch(fixed, 6))
    new, base = fixed.local_models[1], fixed.base_model
    np.testing.assert_array_equal(new.kern.param_array, base.kern.param_array)
    np.testing.assert_array_equal(new.likelihood.param_array, base.likelihood.param_array)
    assert not np.allclose(new.Z.values[: len(Z_before)], Z_before)  # its inducing inputs were optimised
    assert new.constraints[paramz.transformations.__fixed__].size == 0  # nothing is left fixed
    fixed.update(*far_batch(fixed, 6, seed=6))  # from its second batch on it learns its own
    assert not np.allclose(fixed.local_models[1].kern.param_array, fixed.base_model.kern.param_array)

    learned = SolarGP(
        num_inducing=6,
        w_gen=0.5,
        min_new_pairs=1,
        new_model_hyperparameters="learned",
        max_iters=MAX_ITERS,
        seed=0,
    )
    learned.initialize(*sine_batch(0.0, 1.0, n=25))
    learned.update(*far_batch(learned, 6))
    assert not np.allclose(learned.local_models[1].kern.param_array, learned.base_model.kern.param_array)


def test_holding_a_new_models_hyperparameters_keeps_what_the_caller_fixed():
    kernel = GPy.kern.RBF(1, ARD=True)
    kernel.variance.fix(warning=False)
    solar = SolarGP(num_inducing=6, w_gen=0.5, kernel=kernel, min_new_pairs=1, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, n=25))
    solar.update(*far_batch(solar, 6))
    new = solar.local_models[1]
    assert new.kern.variance.is_fixed and not new.kern.lengthscale._has_fixes()
    assert not new.likelihood.variance._has_fixes()


# ---------------------------------------------------------------- the base model's collapse to noise


def kernel_and_noise(model):
    """The kernel's and the noise's parameters of a GPy model, as one array."""
    return np.concatenate([model.kern.param_array, model.likelihood.param_array])


def noise_after_signal(base_collapse_guard, *, first_noise=0.01, loud=5.0):
    """A SolarGP initialised on a sine with noise ``first_noise``, then updated with white noise of
    standard deviation ``loud`` over the same inputs. Returns (model, base before the update, batch X)."""
    rng = np.random.default_rng(0)
    X0 = np.linspace(0.0, 3.0, 30)[:, None]
    solar = SolarGP(
        num_inducing=5, w_gen=0.5, base_collapse_guard=base_collapse_guard, max_iters=MAX_ITERS, seed=0
    )
    solar.initialize(X0, np.sin(2 * X0) + first_noise * rng.standard_normal(X0.shape))
    before = solar.base_model.copy()
    X1 = rng.uniform(0.0, 3.0, (40, 1))
    solar.update(X1, loud * rng.standard_normal(X1.shape))
    return solar, before, X1


def signal_over_noise(model):
    return model.kern.variance.item() / model.likelihood.variance.item()


def test_without_the_guard_loud_noise_makes_the_base_explain_its_outputs_as_noise():
    solar, before, _ = noise_after_signal(False)
    assert signal_over_noise(before) > 1.0 > 10.0 * signal_over_noise(solar.base_model)


def test_the_guard_holds_the_base_kernel_and_noise_when_its_optimum_explains_the_outputs_as_noise(caplog):
    with caplog.at_level(logging.INFO, logger="solar_gp.local.solar"):
        solar, before, X1 = noise_after_signal(True)
    base = solar.base_model
    np.testing.assert_array_equal(kernel_and_noise(base), kernel_and_noise(before))
    starts = np.vstack([before.Z.values, X1])  # where its inducing inputs could start from
    at_a_start = np.all(np.isclose(base.Z.values[:, None], starts[None]), axis=2).any(axis=1)
    assert not at_a_start.all()  # its inducing inputs were still optimised
    assert "explains its outputs as noise" in caplog.text
    assert all(not parameter.is_fixed for parameter in base.flattened_parameters)  # nothing left fixed


def test_the_guard_leaves_a_base_that_explained_its_outputs_as_noise_before_the_update():
    guarded, before, _ = noise_after_signal(True, first_noise=3.0)
    unguarded, _, _ = noise_after_signal(False, first_noise=3.0)
    assert signal_over_noise(before) < 1.0  # noise from the start: nothing collapsed
    assert_same_state(state_of(guarded), state_of(unguarded))


def test_the_guard_changes_nothing_where_the_base_keeps_explaining_its_outputs_as_signal():
    guarded = grown(SolarGP(num_inducing=6, w_gen=0.9, max_iters=5, seed=0), num_batches=4)
    unguarded = grown(SolarGP(num_inducing=6, w_gen=0.9, base_collapse_guard=False, max_iters=5, seed=0), 4)
    assert signal_over_noise(guarded.base_model) > 1.0
    assert_same_state(state_of(guarded), state_of(unguarded))


def test_a_new_model_opens_only_with_more_pairs_than_hyperparameters_by_default():
    solar = SolarGP(num_inducing=6, w_gen=0.5, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, n=25))
    num_hyperparameters = solar.base_model.kern.size + solar.base_model.likelihood.size  # d + 2 = 3
    base_before = solar.base_model.param_array.copy()
    solar.update(*far_batch(solar, num_hyperparameters))
    assert solar.num_models == 1 and solar.pair_counts.tolist() == [25] and solar.num_dropped == 0
    assert solar.num_unassigned == num_hyperparameters
    assert not np.array_equal(solar.base_model.param_array, base_before)  # the base model learned them
    solar.update(*far_batch(solar, num_hyperparameters + 1, seed=6))
    assert solar.num_models == 2 and solar.pair_counts.tolist() == [25, num_hyperparameters + 1]

    paper = SolarGP(num_inducing=6, w_gen=0.5, min_new_pairs=1, max_iters=MAX_ITERS, seed=0)
    paper.initialize(*sine_batch(0.0, 1.0, n=25))
    paper.update(*far_batch(paper, 1))
    assert paper.num_models == 2


def test_the_base_model_grows_with_the_pairs_no_local_model_holds():
    def run(**settings):
        solar = SolarGP(num_inducing=6, w_gen=0.5, min_new_pairs=50, max_iters=5, seed=0, **settings)
        solar.initialize(*sine_batch(0.0, 1.0, n=25))
        sizes, alone = [], []
        for i in range(1, 7):
            alone.append(solar.num_unassigned)
            solar.update(*sine_batch(i, i + 1, n=10, seed=i))
            sizes.append(solar.base_model.Z.shape[0])
        return solar, sizes, alone

    solar, sizes, alone = run(base_growth=4, max_base_inducing=9)
    expected, size = [], 6
    for count in alone:  # the target of each update, from the pairs held alone before it
        size = max(size, min(min(9, 6 + count // 4), size + 10))
        expected.append(size)
    assert sizes == expected and sizes[-1] == 9 and solar.num_unassigned > 12
    assert solar.num_models == 1
    assert run(base_growth=None)[1] == [6] * 6
    assert run(base_growth=4)[1][-1] == 12  # twice base_inducing when max_base_inducing is None


def test_base_growth_changes_nothing_while_every_pair_is_in_a_local_model():
    settings = {"num_inducing": 6, "w_gen": 0.9, "min_new_pairs": 1, "max_iters": 5, "seed": 0}
    grows = grown(SolarGP(base_growth=1, **settings), 4)
    fixed = grown(SolarGP(base_growth=None, **settings), 4)
    assert grows.num_unassigned == 0 and grows.base_model.Z.shape[0] == 6
    assert_same_state(state_of(grows), state_of(fixed))


# ---------------------------------------------------------------- the cap


def test_cap_sends_pairs_to_the_nearest_model_by_default():
    solar = grown(SolarGP(num_inducing=6, w_gen=0.9, max_models=2, max_iters=MAX_ITERS, seed=0), 5)
    assert solar.num_models == 2 and solar.num_dropped == 0
    assert solar.pair_counts.sum() == 100


def test_cap_with_drop_counts_and_warns(caplog):
    with caplog.at_level(logging.WARNING):
        solar = grown(
            SolarGP(num_inducing=6, w_gen=0.9, max_models=1, on_cap="drop", max_iters=MAX_ITERS, seed=0), 3
        )
    assert solar.num_models == 1 and solar.num_dropped > 0
    assert solar.pair_counts.sum() + solar.num_dropped == 60
    assert "dropped" in caplog.text


def test_pairs_dropped_at_the_cap_grow_the_base_model():
    def capped(base_growth):
        settings = {
            "num_inducing": 6,
            "w_gen": 0.9,
            "max_models": 1,
            "on_cap": "drop",
            "max_iters": 5,
            "seed": 0,
        }
        return grown(SolarGP(base_growth=base_growth, **settings), 4)

    solar = capped(5)
    assert solar.num_unassigned == 0 and solar.num_dropped >= 10
    assert solar.base_model.Z.shape[0] > 6
    assert capped(None).base_model.Z.shape[0] == 6


# ---------------------------------------------------------------- prediction and snapshot


@pytest.mark.parametrize(
    "weighting, top_k",
    [
        ("paper", None),
        ("nearest", None),
        ("top_k", 2),
        ("inverse_variance", None),
        ("precision", None),
        ("local_precision", None),
    ],
)
def test_snapshot_equals_predict(weighting, top_k):
    solar = grown(
        SolarGP(num_inducing=6, w_gen=0.6, weighting=weighting, top_k=top_k, max_iters=MAX_ITERS, seed=0), 4
    )
    snapshot = pickle.loads(pickle.dumps(solar.snapshot()))
    for Xs in (np.array([[1.3]]), np.linspace(-2, 6, 1000)[:, None]):
        for ours, theirs in zip(snapshot.predict(Xs), solar.predict(Xs)):
            np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("sharpness", [None, 0.5, 6.0], ids=["default", "0.5", "6"])
def test_local_precision_is_precision_with_proximity_in_units_of_the_generation_distance(sharpness):
    """p_k ∝ exp(-c d_k^2 / d_gen^2) / V_k, checked against the mixture computed by hand."""
    settings = {} if sharpness is None else {"weighting_sharpness": sharpness}
    solar = grown(
        SolarGP(
            num_inducing=6,
            w_gen=0.8,
            weighting="local_precision",
            **settings,
            base_fallback=False,
            scale_outputs=False,
            max_iters=MAX_ITERS,
            seed=0,
        ),
        5,
    )
    assert solar.num_models >= 3
    Xs = np.linspace(-0.5, 4.5, 9)[:, None]
    d2 = (Xs - solar.centers.T) ** 2 * solar.W  # [N, K] squared W-distances, d = 1
    d2_gen = -2.0 * np.log(solar.w_gen)  # w_k = exp(-d_k^2 / 2) equals w_gen at d_gen
    predictions = [model.predict(Xs, include_likelihood=False) for model in solar.local_models]
    V = np.stack([var.mean(axis=1) for _, var in predictions], axis=1)  # [N, K], of f: "latent"
    c = solar_module.LOCAL_PRECISION_SHARPNESS if sharpness is None else sharpness
    assert solar.weighting_sharpness == c
    p = np.exp(-c * d2 / d2_gen) / V
    p /= p.sum(axis=1, keepdims=True)
    expected = sum(p[:, [k]] * mean for k, (mean, _) in enumerate(predictions))

    np.testing.assert_allclose(solar.predict(Xs)[0], expected, rtol=1e-9, atol=1e-12)
    for ours, theirs in zip(solar.snapshot().predict(Xs), solar.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-12)


def test_the_sharpness_changes_how_models_are_weighed_not_what_they_learn():
    soft, sharp = (
        grown(SolarGP(num_inducing=6, w_gen=0.8, weighting_sharpness=c, max_iters=MAX_ITERS, seed=0), 4)
        for c in (1.0, 8.0)
    )
    assert soft.num_models == sharp.num_models >= 3
    np.testing.assert_array_equal(soft.centers, sharp.centers)
    for a, b in zip((soft.base_model, *soft.local_models), (sharp.base_model, *sharp.local_models)):
        np.testing.assert_array_equal(a.param_array, b.param_array)
    Xs = np.linspace(-0.5, 4.5, 21)[:, None]
    assert not np.allclose(soft.predict(Xs)[0], sharp.predict(Xs)[0], rtol=1e-6, atol=0)


@pytest.mark.parametrize("w_gen, limit", [(1.0, "nearest"), (0.0, "precision")])
def test_local_precision_at_the_ends_of_w_gen_is_its_limit(w_gen, limit):
    solar = grown(SolarGP(num_inducing=6, w_gen=w_gen, weighting="local_precision", max_iters=2, seed=0), 3)
    reference = grown(SolarGP(num_inducing=6, w_gen=w_gen, weighting=limit, max_iters=2, seed=0), 3)
    Xs = np.linspace(0, 3, 7)[:, None]
    for ours, theirs in zip(solar.predict(Xs), reference.predict(Xs)):
        np.testing.assert_allclose(ours, theirs, rtol=1e-12)


def test_predict_shapes_and_positive_variance():
    solar = grown(SolarGP(num_inducing=6, w_gen=0.6, max_iters=MAX_ITERS, seed=0), 3)
    mean, var = solar.predict(np.linspace(0, 3, 7)[:, None])
    assert mean.shape == var.shape == (7, 2) and np.all(var > 0)


# ---------------------------------------------------------------- bad input; nothing lost


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"num_inducing": 0}, "num_inducing"),
        ({"w_gen": 1.5}, "w_gen"),
        ({"weighting": "magic"}, "weighting"),
        ({"weighting": "top_k"}, "top_k"),
        ({"weighting": "local_precision", "top_k": 2}, "top_k"),
        ({"max_models": 0}, "max_models"),
        ({"on_cap": "ignore"}, "on_cap"),
        ({"new_model_seeding": "both"}, "new_model_seeding"),
        ({"inducing_refresh": -0.1}, "inducing_refresh"),
        ({"noise_variance": 0.0}, "noise_variance"),
        ({"kernel": GPy.kern.Linear(1)}, "lengthscale"),
        ({"base_inducing": 0}, "base_inducing"),
        ({"base_growth": 0.0}, "base_growth must be positive or None"),
        ({"base_growth": "fast"}, "base_growth must be a number"),
        ({"max_base_inducing": 0}, "max_base_inducing"),
        ({"num_inducing": 8, "max_base_inducing": 5}, r"max_base_inducing must be at least base_inducing"),
        ({"max_iters": -1}, "max_iters"),
        ({"w_gen": "0.5"}, r"w_gen must be a number \(float\), got '0.5'"),
        ({"inducing_refresh": None}, "inducing_refresh must be a number"),
        ({"inducing_region": "yes"}, "inducing_region"),
        ({"scale_outputs": 1}, "scale_outputs"),
        ({"center_outputs": "yes"}, "center_outputs"),
        ({"base_fallback": None}, "base_fallback"),
        ({"base_collapse_guard": "yes"}, "base_collapse_guard must be True or False"),
        ({"new_model_hyperparameters": "fixed"}, "new_model_hyperparameters must be one of"),
        ({"new_model_noise": "smallest"}, "new_model_noise must be one of"),
        ({"min_new_pairs": 0}, "min_new_pairs"),
        ({"min_new_pairs": 2.5}, "min_new_pairs"),
        ({"fallback_distance": 0.0}, "fallback_distance must be positive"),
        ({"fallback_distance": "far"}, "fallback_distance must be a number"),
        ({"restricted_radius": 0.0}, "restricted_radius must be positive or None"),
        ({"restricted_radius": float("nan")}, "restricted_radius must be positive or None"),
        ({"restricted_radius": "wide"}, "restricted_radius must be a number"),
        ({"share_radius": 0.0}, "share_radius must be positive or None"),
        ({"share_radius": -1.0}, "share_radius must be positive or None"),
        ({"share_radius": float("nan")}, "share_radius must be positive or None"),
        ({"share_radius": "wide"}, "share_radius must be a number"),
        ({"weighting_variance": "noise"}, r"weighting_variance must be one of \('predictive', 'latent'\)"),
        ({"weighting_sharpness": 0.0}, "weighting_sharpness must be positive and finite, got 0.0"),
        ({"weighting_sharpness": float("inf")}, "weighting_sharpness must be positive and finite"),
        ({"weighting_sharpness": "sharp"}, "weighting_sharpness must be a number"),
        ({"fallback_share": "mean"}, r"fallback_share must be one of \('pooled', 'none'\)"),
        ({"validation_pairs": 0}, "validation_pairs must be an integer >= 1"),
        ({"fallback_evidence": "yes"}, "fallback_evidence must be True or False"),
        ({"validation_pairs": 2.5}, "validation_pairs must be an integer >= 1"),
    ],
)
def test_bad_settings_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SolarGP(**kwargs)


def test_use_before_initialize_is_a_clear_error():
    solar = SolarGP()
    for call in (
        lambda: solar.update(np.zeros((1, 1)), np.zeros((1, 2))),
        lambda: solar.predict(np.zeros((1, 1))),
        solar.snapshot,
        lambda: solar.num_models,
    ):
        with pytest.raises(RuntimeError, match="initialize"):
            call()


@pytest.mark.parametrize(
    "X, Y, message",
    [
        (np.zeros((3, 2)), np.zeros((3, 2)), "X must have 1 column"),
        (np.zeros((3, 1)), np.zeros((3, 3)), "Y must have 2 column"),
        (np.zeros((3, 1)), np.zeros((2, 2)), "same number of rows"),
        (np.full((3, 1), np.nan), np.zeros((3, 2)), "X contains"),
        (np.zeros((0, 1)), np.zeros((0, 2)), "X is empty"),
        (np.zeros(3), np.zeros((3, 2)), "X must be a 2-D"),
    ],
)
def test_bad_update_raises_and_changes_nothing(X, Y, message):
    solar = grown(SolarGP(num_inducing=6, w_gen=0.6, max_iters=MAX_ITERS, seed=0), 2)
    before = state_of(solar)
    with pytest.raises(ValueError, match=message):
        solar.update(X, Y)
    with pytest.raises(ValueError):
        solar.predict(X[:, :0] if X.ndim == 2 else X)
    assert_same_state(before, state_of(solar))


def test_failure_during_training_leaves_the_model_as_it_was(monkeypatch):
    solar = grown(SolarGP(num_inducing=6, w_gen=0.6, max_iters=MAX_ITERS, seed=0), 2)
    before = state_of(solar)
    calls = []
    original_train = LazyOSGPR.train

    def failing_train(self, *args, **kwargs):
        calls.append(self.name)
        if len(calls) == 2:
            raise np.linalg.LinAlgError("injected failure in the second model trained")
        return original_train(self, *args, **kwargs)

    monkeypatch.setattr(solar_module.LazyOSGPR, "train", failing_train)
    with pytest.raises(np.linalg.LinAlgError, match="injected"):
        solar.update(*sine_batch(1.0, 5.0, n=20, seed=7))
    assert calls[0] == "base"
    assert_same_state(before, state_of(solar))
    monkeypatch.undo()
    twin = grown(SolarGP(num_inducing=6, w_gen=0.6, max_iters=MAX_ITERS, seed=0), 2)
    for model in (solar, twin):
        model.update(*sine_batch(1.0, 5.0, n=20, seed=7))
    assert_same_state(state_of(twin), state_of(solar))


def test_bad_initialize_input():
    with pytest.raises(ValueError, match="Y contains"):
        SolarGP().initialize(np.zeros((5, 1)), np.full((5, 2), np.inf))
    with pytest.raises(ValueError, match="kernel has input_dim 2"):
        SolarGP(kernel=GPy.kern.RBF(2)).initialize(np.zeros((5, 1)), np.zeros((5, 2)))


def test_repr_shows_the_settings_and_what_was_learned():
    solar = SolarGP(num_inducing=6, w_gen=0.5, max_iters=5, seed=0)
    assert repr(solar) == (
        "SolarGP(num_inducing=6, w_gen=0.5, weighting='local_precision', new_model_seeding='validated', "
        "max_iters=5; not initialised)"
    )
    X, Y = sine_batch(0.0, 1.0)
    solar.initialize(X, Y)
    assert repr(solar).endswith(
        f"; 1 local model(s) of [{X.shape[0]}] pairs, a base model of 6 inducing inputs, d=1, R={Y.shape[1]})"
    )
    assert repr(solar.snapshot()) == (
        f"PredictorSnapshot(K=1 models + a fallback expert, M=[6, 6], d=1, R={Y.shape[1]}, "
        "weighting='precision', weighting_variance='latent', numpy_only=True)"
    )


def test_new_model_noise_variance_is_the_median_of_the_base_and_the_informed_local_models():
    assert solar_module.new_model_noise_variance(0.5, []) == 0.5
    assert solar_module.new_model_noise_variance(0.5, [0.01]) == pytest.approx(0.255)
    assert solar_module.new_model_noise_variance(4.0, [0.01, 0.02]) == 0.02
    assert solar_module.new_model_noise_variance(4.0, [0.01, 0.02, 0.03]) == pytest.approx(0.025)


@pytest.mark.parametrize("rule", ["median", "base"])
def test_a_new_local_model_starts_from_the_noise_its_rule_gives(rule):
    """Untrained (max_iters 0 for its batch), a new model keeps the noise variance it started from."""
    solar = SolarGP(5, 0.9, new_model_noise=rule, min_new_pairs=1, max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, n=30, seed=0))
    solar.update(*sine_batch(4.0, 5.0, n=30, seed=1, noise=0.2))
    assert solar.num_models == 2
    noises = [m.likelihood.variance.item() for m in (solar.base_model, *solar.local_models)]
    solar.max_iters = 0
    solar.update(*sine_batch(8.0, 8.5, n=8, seed=2))
    assert solar.num_models == 3
    new = solar.local_models[2].likelihood.variance.item()
    expected = np.median(noises) if rule == "median" else noises[0]
    assert new == pytest.approx(expected, rel=1e-12)
    if rule == "median":
        assert expected != pytest.approx(noises[0])  # the rules differ here


def test_a_new_local_model_ignores_local_models_with_fewer_than_m_pairs():
    solar = SolarGP(5, 0.9, min_new_pairs=1, new_model_hyperparameters="learned", max_iters=MAX_ITERS, seed=0)
    solar.initialize(*sine_batch(0.0, 1.0, n=30, seed=0))
    solar.update(*sine_batch(4.0, 5.0, n=4, seed=1, noise=0.2))  # a second local model of 4 pairs
    assert solar.num_models == 2
    base, first, small = (m.likelihood.variance.item() for m in (solar.base_model, *solar.local_models))
    solar.max_iters = 0
    solar.update(*sine_batch(8.0, 8.5, n=8, seed=2))
    assert solar.local_models[2].likelihood.variance.item() == pytest.approx(np.median([base, first]))
    assert np.median([base, first]) != pytest.approx(np.median([base, first, small]))
