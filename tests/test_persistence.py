"""solar_gp.persistence: round trips, refused damaged files, and the copies the saved state relies on.

A file must give back a model that predicts bit for bit as the saved one and updates to the same model;
everything a model keeps must be its own copy, or what a file (or a pickle) holds depends on what the
caller did with its buffers afterwards.
"""

import dataclasses
import inspect
import io
import json
import pickle

import GPy
import numpy as np
import paramz
import pytest

from solar_gp import OSGPR, PredictorSnapshot, SolarGP, StreamingPrior, baselines, persistence
from solar_gp.gp.lazy import LazyOSGPR
from solar_gp.local.snapshot import _STATE as SNAPSHOT_STATE
from solar_gp.local.solar import _State


def pairs(rng, n, d=2):
    X = rng.uniform(-2.0, 2.0, size=(n, d))
    return X, np.column_stack([np.sin(X[:, 0]), np.cos(X[:, -1])])


KERNELS = {
    "default RBF": lambda: None,
    "RBF": lambda: GPy.kern.RBF(2),
    "Matern52 ARD": lambda: GPy.kern.Matern52(2, ARD=True),
    "RBF + White (sum)": lambda: GPy.kern.RBF(2, ARD=True) + GPy.kern.White(2, variance=1e-3),
}


def trained_solar(kernel=None, seed=0):
    rng = np.random.default_rng(seed)
    model = SolarGP(8, 0.7, kernel=kernel, max_iters=5, seed=seed)
    model.initialize(*pairs(rng, 20))
    for _ in range(2):
        model.update(*pairs(rng, 12))
    return model


def round_trip(obj, cls=None):
    buffer = io.BytesIO()
    obj.save(buffer)
    buffer.seek(0)
    return (cls or type(obj)).load(buffer)


def assert_same_prediction(a, b, X):
    for got, want in zip(b.predict(X), a.predict(X)):
        np.testing.assert_array_equal(got, want)


def same(a, b) -> bool:
    """Whether two settings or state fields hold the same thing (models: same data, parameters, prior)."""
    if isinstance(a, LazyOSGPR):  # SolarGP's models: compared as the GPy models they are
        return isinstance(b, LazyOSGPR) and same(a.model, b.model)
    if isinstance(a, OSGPR):
        return (
            isinstance(b, OSGPR)
            and a.name == b.name
            and np.array_equal(a.X, b.X)
            and np.array_equal(a.Y, b.Y)
            and np.array_equal(a.param_array, b.param_array)
            and constraints_of(a) == constraints_of(b)
            and (a.prior is None) == (b.prior is None)
            and (
                a.prior is None
                or all(same(getattr(a.prior, k), getattr(b.prior, k)) for k in "Z Kaa Delta eta".split())
            )
        )
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(a, np.random.Generator):
        return a.bit_generator.state == b.bit_generator.state
    if isinstance(a, GPy.kern.Kern):
        return a.to_dict() == b.to_dict() and np.array_equal(a.param_array, b.param_array)
    if dataclasses.is_dataclass(a):  # Partition
        return type(a) is type(b) and all(
            same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    return type(a) is type(b) and a == b


def constraints_of(obj):
    """Each parameter's constraints, as a set (paramz lists them in the order they were added)."""
    return [
        (p.name, sorted((str(t), i.tolist()) for t, i in p.constraints.items() if i.size))
        for p in obj.flattened_parameters
    ]


# ---------------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("kernel", list(KERNELS), ids=list(KERNELS))
def test_solar_round_trip_predicts_and_updates_bit_for_bit(kernel):
    model = trained_solar(KERNELS[kernel]())
    loaded = round_trip(model)
    X = np.random.default_rng(5).uniform(-2, 2, size=(9, 2))
    assert_same_prediction(model, loaded, X)
    assert_same_prediction(model.snapshot(), loaded.snapshot(), X)
    batch = pairs(np.random.default_rng(6), 15)
    model.update(*batch)
    loaded.update(*batch)
    assert loaded.num_models == model.num_models
    assert_same_prediction(model, loaded, X)


def test_every_setting_and_state_field_survives_the_round_trip():
    """Fails, naming it, when SolarGP's constructor or _State gains a field the format does not keep."""
    model = trained_solar(GPy.kern.RBF(2, ARD=True), seed=3)
    loaded = round_trip(model)
    for name in inspect.signature(SolarGP).parameters:
        assert same(getattr(model, name), getattr(loaded, name)), f"setting {name!r} changed in the file"
    for field in dataclasses.fields(_State):
        assert same(getattr(model._state, field.name), getattr(loaded._state, field.name)), (
            f"state field {field.name!r} changed in the file"
        )


def test_uninitialised_solar_keeps_its_settings():
    model = SolarGP(5, 0.9, weighting="nearest", max_models=3, on_cap="drop", seed=7)
    loaded = round_trip(model)
    assert not loaded.is_initialized
    assert {n: getattr(loaded, n) for n in inspect.signature(SolarGP).parameters} == {
        n: getattr(model, n) for n in inspect.signature(SolarGP).parameters
    }


def test_osgpr_round_trip_keeps_constraints_prior_and_values(tmp_path):
    rng = np.random.default_rng(1)
    X, Y = pairs(rng, 25)
    first = OSGPR(X, Y, GPy.kern.RBF(2, ARD=True), X[:6], likelihood=GPy.likelihoods.Gaussian(variance=0.1))
    first.likelihood.variance.constrain_bounded(1e-6, 10.0, warning=False)
    first.kern.lengthscale[[1]].fix(warning=False)
    first.optimize(max_iters=10)
    second = first.update(*pairs(rng, 10))
    second.optimize(max_iters=10)
    X_test = rng.uniform(-2, 2, size=(6, 2))
    for model in (first, second):
        path = tmp_path / f"{model.name}_{model.num_old_inducing}.npz"
        model.save(path)
        loaded = OSGPR.load(path)
        assert same(model, loaded)
        assert constraints_of(loaded) == constraints_of(model)
        assert loaded.log_likelihood() == model.log_likelihood()
        assert_same_prediction(model, loaded, X_test)
        batch = pairs(np.random.default_rng(2), 8)
        a, b = model.update(*batch), loaded.update(*batch)
        a.optimize(max_iters=5)
        b.optimize(max_iters=5)
        np.testing.assert_array_equal(a.param_array, b.param_array)
    assert not list(tmp_path.glob("*.partial")), "a path is written atomically"


@pytest.mark.parametrize(
    "kernel", [None, GPy.kern.Matern32(2, ARD=True)], ids=["RBF (numpy only)", "Matern32"]
)
def test_snapshot_round_trip_predicts_bit_for_bit(kernel, tmp_path):
    snapshot = trained_solar(kernel).snapshot()
    snapshot.save(tmp_path / "snapshot.npz")
    loaded = PredictorSnapshot.load(tmp_path / "snapshot.npz")
    assert loaded.numpy_only == snapshot.numpy_only == (kernel is None)
    for name in SNAPSHOT_STATE:
        assert same(getattr(snapshot, name), getattr(loaded, name)) or name == "_kernels", name
    X = np.random.default_rng(4).uniform(-2, 2, size=(11, 2))
    assert_same_prediction(snapshot, loaded, X)
    assert_same_prediction(snapshot, loaded, X[:1])
    assert loaded.weighting == snapshot.weighting and loaded.top_k == snapshot.top_k


def test_snapshot_travels_as_bytes():
    snapshot = trained_solar().snapshot()
    buffer = io.BytesIO()
    snapshot.save(buffer)
    loaded = PredictorSnapshot.load(io.BytesIO(buffer.getvalue()))
    assert_same_prediction(snapshot, loaded, np.zeros((1, 2)))


def test_loading_a_numpy_only_snapshot_builds_no_gpy_object(monkeypatch):
    snapshot = trained_solar().snapshot()
    buffer = io.BytesIO()
    snapshot.save(buffer)

    def refuse(*args, **kwargs):
        raise AssertionError("a GPy kernel was built")

    monkeypatch.setattr(GPy.kern.Kern, "__init__", refuse)
    with pytest.raises(AssertionError, match="a GPy kernel was built"):
        GPy.kern.RBF(2)
    loaded = PredictorSnapshot.load(io.BytesIO(buffer.getvalue()))
    monkeypatch.undo()
    assert loaded.numpy_only
    X = np.random.default_rng(7).uniform(-2, 2, size=(13, 2))
    assert_same_prediction(snapshot, loaded, X)
    assert_same_prediction(snapshot, loaded, X[:1])


def test_version_1_model_files_load_and_version_1_snapshots_are_refused(saved, tmp_path):
    """Version 2 changed only how a snapshot is stored: older model files still load, older snapshots not."""
    old_model = tmp_path / "model_v1.npz"
    old_model.write_bytes(rewritten(saved, lambda m, a: m.update(format_version=1)))
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert_same_prediction(SolarGP.load(io.BytesIO(saved)), SolarGP.load(old_model), X)
    buffer = io.BytesIO()
    trained_solar().snapshot().save(buffer)
    old_snapshot = tmp_path / "snapshot_v1.npz"
    old_snapshot.write_bytes(rewritten(buffer.getvalue(), lambda m, a: m.update(format_version=1)))
    with pytest.raises(
        ValueError,
        match=r"snapshot_v1\.npz: a PredictorSnapshot of format version 1, .* "
        r"reads only from version 2 on",
    ):
        PredictorSnapshot.load(old_snapshot)


def as_saved_before(version: int):
    """A rewrite of a SolarGP file's metadata as format version ``version - 1`` wrote it: without the
    settings added from ``version`` on (``persistence.SOLAR_SETTINGS_ADDED``) and without the state
    fields of versions 3, 10 and 12 when it is older."""

    def rewrite(metadata, arrays):
        metadata["format_version"] = version - 1
        body = metadata["SolarGP"]
        for added_in, settings in persistence.SOLAR_SETTINGS_ADDED:
            if added_in >= version:
                for name in settings:
                    del body["settings"][name]
        if version <= 3 and body["state"] is not None:
            for name in persistence.SOLAR_BEFORE_VERSION_3["state"]:
                del body["state"][name]
        if version <= 10 and body["state"] is not None:
            for name in persistence.BEFORE_VERSION_10["state"]:
                del body["state"][name]
        if version <= 12 and body["state"] is not None:
            for name in persistence.BEFORE_VERSION_12["state"]:
                del body["state"][name]

    return rewrite


def loaded_as_saved_before(model: SolarGP, rewrite, path) -> SolarGP:
    """``model`` saved, its file rewritten by ``rewrite`` as an older version wrote it, then loaded."""
    buffer = io.BytesIO()
    model.save(buffer)
    path.write_bytes(rewritten(buffer.getvalue(), rewrite))
    return SolarGP.load(path)


def saved_before(rewrite, path, **settings):
    """A SolarGP of several local models (with ``settings``), the same saved, rewritten by ``rewrite``
    and loaded, and the generator of their pairs: ``(model, loaded, rng)``. Before version 12 no model
    gave the base model a share of the local models' weights (``fallback_share="none"``)."""
    settings = {"fallback_share": "none"} | settings
    model = SolarGP(8, 0.9, min_new_pairs=1, max_iters=5, seed=0, **settings)
    rng = np.random.default_rng(0)
    model.initialize(*pairs(rng, 20))
    model.update(*pairs(rng, 30))
    assert model.num_models > 1
    return model, loaded_as_saved_before(model, rewrite, path), rng


def round_tripped(model: SolarGP) -> SolarGP:
    buffer = io.BytesIO()
    model.save(buffer)
    return SolarGP.load(io.BytesIO(buffer.getvalue()))


def assert_update_alike(model: SolarGP, loaded: SolarGP, rng) -> None:
    """Both learn the same next batch of ``rng``'s pairs and then predict the same."""
    batch = pairs(rng, 12)
    model.update(*batch)
    loaded.update(*batch)
    assert_same_prediction(model, loaded, np.random.default_rng(8).uniform(-2, 2, size=(6, 2)))


def test_a_solar_gp_saved_before_version_12_gives_the_base_model_no_share(tmp_path):
    before, loaded, rng = saved_before(as_saved_before(12), tmp_path / "solar_v11.npz")
    assert loaded.fallback_share == "none" and loaded.validation_pairs == 30
    assert loaded._state.reservoir is None and loaded._state.fallback_shares is None
    assert SolarGP(8).fallback_share == "pooled"
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert_same_prediction(before.snapshot(), loaded.snapshot(), X)
    assert_update_alike(before, loaded, rng)


def test_a_solar_gp_keeps_its_pairs_and_shares_through_the_file():
    rng = np.random.default_rng(0)
    model = SolarGP(8, 0.9, min_new_pairs=1, max_iters=5, seed=0, validation_pairs=6)
    model.initialize(*pairs(rng, 20))
    model.update(*pairs(rng, 30))
    assert model.num_models >= 4 and np.any(model.fallback_shares > 0)
    loaded = round_tripped(model)
    assert loaded.validation_pairs == 6
    assert same(model._state.reservoir, loaded._state.reservoir)
    np.testing.assert_array_equal(loaded.fallback_shares, model.fallback_shares)
    assert_same_prediction(model, loaded, np.random.default_rng(8).uniform(-2, 2, size=(6, 2)))
    assert_update_alike(model, loaded, rng)
    assert same(model._state.reservoir, loaded._state.reservoir)
    buffer = io.BytesIO()
    model.snapshot().save(buffer)
    snapshot = PredictorSnapshot.load(io.BytesIO(buffer.getvalue()))
    np.testing.assert_array_equal(snapshot.fallback_shares, model.fallback_shares)
    assert model._state.log_ratio is not None and loaded._state.log_ratio == model._state.log_ratio
    np.testing.assert_array_equal(snapshot.fallback_offsets, model.snapshot().fallback_offsets)


def snapshot_saved_as(snapshot, version: int, field: str, path) -> PredictorSnapshot:
    """``snapshot`` saved to ``path`` as format ``version`` wrote it, without the array entry ``field``
    that the next version added, and loaded."""
    buffer = io.BytesIO()
    snapshot.save(buffer)

    def rewrite(metadata, arrays):
        metadata["format_version"] = version
        name = metadata["PredictorSnapshot"].pop(field)
        del arrays[name], metadata["arrays"][name]

    path.write_bytes(rewritten(buffer.getvalue(), rewrite))
    return PredictorSnapshot.load(path)


def test_a_snapshot_saved_before_version_12_has_no_fallback_shares(tmp_path):
    model = SolarGP(8, 0.9, min_new_pairs=1, max_iters=5, seed=0)
    rng = np.random.default_rng(0)
    model.initialize(*pairs(rng, 20))
    model.update(*pairs(rng, 30))
    assert model.snapshot().fallback_shares is not None
    loaded = snapshot_saved_as(model.snapshot(), 11, "fallback_shares", tmp_path / "snapshot_v11.npz")
    assert loaded.fallback_shares is None


def test_a_solar_gp_saved_before_version_11_keeps_its_base_model_of_fixed_size(tmp_path):
    rewrite, path = as_saved_before(11), tmp_path / "solar_v10.npz"
    before, loaded, rng = saved_before(rewrite, path, base_growth=None)
    assert loaded.base_growth is None and loaded.max_base_inducing is None
    assert SolarGP(8).base_growth == 20.0
    assert_update_alike(before, loaded, rng)
    grows = round_tripped(SolarGP(8, 0.9, base_growth=5, max_base_inducing=12))
    assert (grows.base_growth, grows.max_base_inducing) == (5.0, 12)


def test_a_solar_gp_saved_before_version_10_does_not_center_its_outputs(tmp_path):
    before, loaded, rng = saved_before(as_saved_before(10), tmp_path / "solar_v9.npz")
    assert loaded.center_outputs is False
    np.testing.assert_array_equal(loaded.output_offset, np.zeros(2))
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert_same_prediction(before, loaded, X)
    assert_same_prediction(before.snapshot(), loaded.snapshot(), X)
    assert_update_alike(before, loaded, rng)


def test_a_solar_gp_with_centered_outputs_is_saved_with_its_offset(tmp_path):
    model = SolarGP(8, 0.9, center_outputs=True, min_new_pairs=1, max_iters=5, seed=0)
    rng = np.random.default_rng(0)
    X0, Y0 = pairs(rng, 20)
    model.initialize(X0, Y0 + [3.0, -2.0])
    X1, Y1 = pairs(rng, 30)
    model.update(X1, Y1 + [3.0, -2.0])
    loaded = round_tripped(model)
    assert loaded.center_outputs is True
    np.testing.assert_array_equal(loaded.output_offset, (Y0 + [3.0, -2.0]).mean(axis=0))
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert_same_prediction(model, loaded, X)
    buffer = io.BytesIO()
    model.snapshot().save(buffer)
    snapshot = PredictorSnapshot.load(io.BytesIO(buffer.getvalue()))
    np.testing.assert_array_equal(snapshot.output_offset, model.output_offset)
    assert_same_prediction(model.snapshot(), snapshot, X)


def test_a_snapshot_saved_before_version_10_has_no_output_offset(tmp_path):
    loaded = snapshot_saved_as(trained_solar().snapshot(), 9, "output_offset", tmp_path / "snapshot_v9.npz")
    np.testing.assert_array_equal(loaded.output_offset, np.zeros(2))
    assert_same_prediction(
        trained_solar().snapshot(), loaded, np.random.default_rng(8).uniform(-2, 2, (6, 2))
    )


def test_a_solar_gp_saved_before_version_9_keeps_every_optimum_of_its_base_model(tmp_path):
    rewrite, path = as_saved_before(9), tmp_path / "solar_v8.npz"
    before, loaded, rng = saved_before(rewrite, path, base_collapse_guard=False)
    assert loaded.base_collapse_guard is False and SolarGP(8).base_collapse_guard is True
    assert_update_alike(before, loaded, rng)
    assert round_tripped(SolarGP(8, 0.9)).base_collapse_guard is True


def test_a_solar_gp_saved_before_version_8_gives_each_pair_to_one_model(tmp_path):
    before, loaded, rng = saved_before(as_saved_before(8), tmp_path / "solar_v7.npz")
    assert loaded.share_radius is None
    assert_update_alike(before, loaded, rng)
    assert round_tripped(SolarGP(8, 0.9, share_radius=2.0)).share_radius == 2.0


def test_a_solar_gp_saved_before_version_7_weighs_with_the_sharpness_it_had(tmp_path):
    before, loaded, rng = saved_before(as_saved_before(7), tmp_path / "solar_v6.npz", weighting_sharpness=4.0)
    assert loaded.weighting_sharpness == 4.0 != SolarGP(8).weighting_sharpness
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert_same_prediction(before, loaded, X)
    assert_same_prediction(before.snapshot(), loaded.snapshot(), X)
    assert_update_alike(before, loaded, rng)
    assert round_tripped(SolarGP(8, 0.9, weighting_sharpness=3.0)).weighting_sharpness == 3.0


MIXTURE_BEFORE_VERSION_6 = {
    "weighting_variance": "predictive",
    "weighting_sharpness": 4.0,
    "fallback_share": "none",
}
"""The mixture of a SolarGP saved before format version 6: weighed by predictive variance, sharpness 4
(version 7), no fallback shares (version 12)."""


def test_a_solar_gp_saved_before_version_6_weighs_its_models_by_predictive_variance(tmp_path):
    before = SolarGP(8, 0.9, **MIXTURE_BEFORE_VERSION_6, min_new_pairs=1, max_iters=5, seed=0)
    rng = np.random.default_rng(0)
    before.initialize(*pairs(rng, 20))
    before.update(*pairs(rng, 30))
    assert before.num_models > 1
    loaded = loaded_as_saved_before(before, as_saved_before(6), tmp_path / "solar_v5.npz")
    assert loaded.weighting_variance == "predictive" and SolarGP(8).weighting_variance == "latent"
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert_same_prediction(before, loaded, X)
    assert_same_prediction(before.snapshot(), loaded.snapshot(), X)
    latent = SolarGP(8, 0.9)
    buffer = io.BytesIO()
    latent.save(buffer)
    assert SolarGP.load(io.BytesIO(buffer.getvalue())).weighting_variance == "latent"


def test_a_snapshot_saved_before_version_6_weighs_its_models_by_predictive_variance(tmp_path):
    model = SolarGP(8, 0.9, fallback_share="none", min_new_pairs=1, max_iters=5, seed=0)
    rng = np.random.default_rng(0)
    model.initialize(*pairs(rng, 20))
    model.update(*pairs(rng, 30))
    buffer = io.BytesIO()
    model.snapshot().save(buffer)
    assert PredictorSnapshot.load(io.BytesIO(buffer.getvalue())).weighting_variance == "latent"

    def as_version_5(metadata, arrays):
        metadata["format_version"] = 5
        del metadata["PredictorSnapshot"]["mixture"]["weighting_variance"]

    path = tmp_path / "snapshot_v5.npz"
    path.write_bytes(rewritten(buffer.getvalue(), as_version_5))
    loaded = PredictorSnapshot.load(path)
    assert loaded.weighting_variance == "predictive"
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert not np.allclose(model.snapshot().predict(X)[0], loaded.predict(X)[0], rtol=1e-6, atol=0)
    model.weighting_variance = "predictive"
    assert_same_prediction(model.snapshot(), loaded, X)


def test_a_solar_gp_saved_before_version_5_restricts_new_models_to_the_generation_distance(tmp_path):
    before = SolarGP(8, 0.9, **MIXTURE_BEFORE_VERSION_6, min_new_pairs=1, max_iters=5, seed=0)
    rng = np.random.default_rng(0)
    before.initialize(*pairs(rng, 20))
    before.update(*pairs(rng, 12))
    loaded = loaded_as_saved_before(before, as_saved_before(5), tmp_path / "solar_v4.npz")
    assert loaded.restricted_radius is None
    batch = pairs(rng, 30)
    before.update(*batch)
    loaded.update(*batch)
    assert loaded.num_models == before.num_models > 1
    assert_same_prediction(before, loaded, np.random.default_rng(8).uniform(-2, 2, size=(6, 2)))
    wider = SolarGP(8, 0.9, restricted_radius=1.5)
    buffer = io.BytesIO()
    wider.save(buffer)
    assert SolarGP.load(io.BytesIO(buffer.getvalue())).restricted_radius == 1.5


def test_a_solar_gp_saved_before_version_4_starts_new_models_from_the_base_noise_as_it_did(tmp_path):
    before = SolarGP(
        8,
        0.9,
        **MIXTURE_BEFORE_VERSION_6,
        new_model_noise="base",
        min_new_pairs=1,
        max_iters=5,
        seed=0,
    )
    rng = np.random.default_rng(0)
    before.initialize(*pairs(rng, 20))
    before.update(*pairs(rng, 12))
    loaded = loaded_as_saved_before(before, as_saved_before(4), tmp_path / "solar_v3.npz")
    assert loaded.new_model_noise == "base" and SolarGP(8).new_model_noise == "median"
    batch = pairs(rng, 30)
    before.update(*batch)
    loaded.update(*batch)
    assert loaded.num_models == before.num_models > 1
    assert_same_prediction(before, loaded, np.random.default_rng(8).uniform(-2, 2, size=(6, 2)))


def test_a_solar_gp_saved_before_version_3_loads_with_the_behaviour_it_had(tmp_path):
    before = SolarGP(
        8,
        0.7,
        new_model_hyperparameters="learned",
        min_new_pairs=1,
        new_model_noise="base",
        **MIXTURE_BEFORE_VERSION_6,
        max_iters=5,
        seed=0,
    )
    rng = np.random.default_rng(0)
    before.initialize(*pairs(rng, 20))
    before.update(*pairs(rng, 12))
    loaded = loaded_as_saved_before(before, as_saved_before(3), tmp_path / "solar_v2.npz")
    assert (loaded.new_model_hyperparameters, loaded.min_new_pairs, loaded.fallback_distance) == (
        "learned",
        1,
        1.0,
    )
    assert loaded.num_unassigned == 0
    X = np.random.default_rng(8).uniform(-2, 2, size=(6, 2))
    assert_same_prediction(before, loaded, X)
    batch = pairs(rng, 12)
    before.update(*batch)
    loaded.update(*batch)
    assert_same_prediction(before, loaded, X)
    untrained = loaded_as_saved_before(SolarGP(8), as_saved_before(3), tmp_path / "untrained_v2.npz")
    assert untrained.min_new_pairs == 1


def resealed(data: bytes, change) -> bytes:
    """``rewritten``, with the metadata's checksums recomputed: an edit that passes the container's checks."""

    def change_and_reseal(metadata, arrays):
        change(metadata["PredictorSnapshot"], arrays)
        metadata["arrays"] = {name: persistence._describe(np.asarray(a)) for name, a in arrays.items()}

    return rewritten(data, change_and_reseal)


def set_array(name, value):
    return lambda meta, arrays: arrays.update({name: np.array(value, dtype=arrays[name].dtype)})


SNAPSHOT_DAMAGES = {
    "negative lengthscale": (
        lambda meta, arrays: set_array("snapshot.kernel.lengthscale", -arrays["snapshot.kernel.lengthscale"])(
            meta, arrays
        ),
        "lengthscales must be",
    ),
    "unknown kernel type": (
        lambda meta, arrays: meta["kernel"].update(type="Matern"),
        "unknown snapshot kernel",
    ),
    "num_inducing too large": (
        lambda meta, arrays: set_array("snapshot.num_inducing", arrays["snapshot.num_inducing"] + 100)(
            meta, arrays
        ),
        "num_inducing .* does not fit Z",
    ),
    "unknown mixture setting": (
        lambda meta, arrays: meta["mixture"].update(temperature=2.0),
        "unexpected keyword argument 'temperature'",
    ),
    "bad weighting": (lambda meta, arrays: meta["mixture"].update(weighting="mean"), "valid rules are"),
}


@pytest.mark.parametrize("damage", list(SNAPSHOT_DAMAGES), ids=list(SNAPSHOT_DAMAGES))
def test_snapshot_contents_are_checked_when_loading(tmp_path, damage):
    change, message = SNAPSHOT_DAMAGES[damage]
    buffer = io.BytesIO()
    trained_solar().snapshot().save(buffer)
    path = tmp_path / "snapshot.npz"
    path.write_bytes(resealed(buffer.getvalue(), change))
    with pytest.raises(ValueError, match=f"snapshot.npz: invalid PredictorSnapshot in the file: .*{message}"):
        PredictorSnapshot.load(path)


def test_pickle_keeps_working():
    """Unpickling rebuilds GPy's posterior on a multi-threaded BLAS: equal to rounding, not bit for bit."""
    model = trained_solar()
    loaded = pickle.loads(pickle.dumps(model))
    X = np.random.default_rng(0).uniform(-2, 2, size=(5, 2))
    for got, want in zip(loaded.predict(X), model.predict(X)):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_a_file_of_another_kind_is_refused(tmp_path):
    model = trained_solar()
    model.save(tmp_path / "solar.npz")
    with pytest.raises(ValueError, match=r"solar\.npz: the file holds 'SolarGP', not 'OSGPR'"):
        OSGPR.load(tmp_path / "solar.npz")
    with pytest.raises(ValueError, match="cannot save or load"):
        persistence.save(object(), tmp_path / "x.npz")


def test_unsupported_content_is_refused_when_saving(tmp_path):
    model = trained_solar()
    model.base_model.kern.variance.set_prior(GPy.priors.Gamma(1.0, 1.0), warning=False)
    with pytest.raises(ValueError, match="priors cannot be saved"):
        model.save(tmp_path / "prior.npz")
    assert not list(tmp_path.iterdir()), "nothing is written"


# ---------------------------------------------------------------------------------------- damaged files


@pytest.fixture(scope="module")
def saved():
    buffer = io.BytesIO()
    trained_solar().save(buffer)
    return buffer.getvalue()


def rewritten(data: bytes, change) -> bytes:
    """The file ``data`` with its entries changed by ``change(metadata, arrays)`` and written again."""
    with np.load(io.BytesIO(data), allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    metadata = json.loads(str(arrays.pop("metadata")))
    change(metadata, arrays)
    out = io.BytesIO()
    np.savez(out, metadata=np.array(json.dumps(metadata)), **arrays)
    return out.getvalue()


def set_kernel_class(metadata, arrays, name):
    metadata["SolarGP"]["state"]["base"]["value"]["kernel"]["gpy"]["class"] = name


def tamper_array(metadata, arrays):
    name = metadata["SolarGP"]["state"]["base"]["value"]["X"]
    arrays[name] = arrays[name] + 1e-9


def swap_shares_for_the_kept_inputs(metadata, arrays):
    state = metadata["SolarGP"]["state"]
    state["fallback_shares"] = {"type": "array", "value": state["reservoir"]["inputs"]}


DAMAGES = {
    "truncated": (lambda data: data[: len(data) // 2], "truncated or corrupted"),
    "empty": (lambda data: b"", "not a solar_gp model file|truncated or corrupted"),
    "corrupted": (lambda data: data[:2000] + bytes([data[2000] ^ 0xFF]) + data[2001:], "corrupted|checksum"),
    "wrong version": (
        lambda data: rewritten(data, lambda m, a: m.update(format_version=99)),
        "format version 99; this package .* reads versions 1 to 12",
    ),
    "tampered array": (lambda data: rewritten(data, tamper_array), "does not match its SHA-256 checksum"),
    "missing array": (
        lambda data: rewritten(data, lambda m, a: a.pop(next(iter(a)))),
        "arrays do not match the metadata",
    ),
    "tampered setting": (
        lambda data: rewritten(data, lambda m, a: m["SolarGP"]["settings"]["w_gen"].update(value=2.0)),
        "w_gen must be in",
    ),
    "kept pairs of no size": (
        lambda data: rewritten(data, lambda m, a: m["SolarGP"]["state"]["reservoir"].update(size=0)),
        "a reservoir's size must be a positive integer",
    ),
    "shares of the wrong models": (
        lambda data: rewritten(data, swap_shares_for_the_kept_inputs),
        "the fallback shares must be",
    ),
    "kernel class not allowed": (
        lambda data: rewritten(data, lambda m, a: set_kernel_class(m, a, "GPy.util.linalg.jitchol")),
        "GPy class 'GPy.util.linalg.jitchol' is not among the classes",
    ),
    "not this format": (
        lambda data: rewritten(data, lambda m, a: m.update(format="other")),
        "not a solar_gp",
    ),
}


@pytest.mark.parametrize("damage", list(DAMAGES), ids=list(DAMAGES))
def test_damaged_files_are_refused_naming_the_file(saved, tmp_path, damage):
    spoil, message = DAMAGES[damage]
    path = tmp_path / "model.npz"
    path.write_bytes(spoil(saved))
    with pytest.raises(ValueError, match=message) as error:
        SolarGP.load(path)
    assert str(path) in str(error.value)


def test_loading_never_runs_code_from_the_file(saved, tmp_path):
    marker = tmp_path / "ran"
    code = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    evil = tmp_path / "evil.npz"
    evil.write_bytes(rewritten(saved, lambda m, a: set_kernel_class(m, a, code)))
    with pytest.raises(ValueError, match="is not among the classes a file may hold"):
        SolarGP.load(evil)

    class Payload:
        def __reduce__(self):
            return (marker.touch, ())

    pickled = tmp_path / "pickled.npz"
    pickled.write_bytes(pickle.dumps(Payload()))
    with pytest.raises(ValueError, match="pickled.npz: not a solar_gp model file"):
        SolarGP.load(pickled)
    in_npz = tmp_path / "object_array.npz"
    np.savez(in_npz, metadata=np.array([Payload()], dtype=object))
    with pytest.raises(ValueError, match="object_array.npz"):
        SolarGP.load(in_npz)
    assert not marker.exists()


def test_a_missing_file_a_directory_and_a_single_array_are_refused(tmp_path):
    with pytest.raises(ValueError, match=r"missing\.npz: cannot be read"):
        SolarGP.load(tmp_path / "missing.npz")
    with pytest.raises(ValueError, match="cannot be read"):
        SolarGP.load(tmp_path)
    single = tmp_path / "single.npz"
    with single.open("wb") as handle:
        np.save(handle, np.zeros(3))
    with pytest.raises(ValueError, match=r"single\.npz: not a solar_gp model file \(a single \.npy array"):
        SolarGP.load(single)


def test_a_bytes_object_is_named_in_the_error():
    with pytest.raises(ValueError, match="<BytesIO>: truncated or corrupted|<BytesIO>: not a solar_gp"):
        SolarGP.load(io.BytesIO(b"PK\x03\x04 not really a zip"))


def test_constraint_transforms_are_read_from_a_closed_list(saved, tmp_path):
    def bad_transform(metadata, arrays):
        base = metadata["SolarGP"]["state"]["base"]["value"]
        base["model"]["constraints"][0]["transform"] = "os.system"

    path = tmp_path / "transform.npz"
    path.write_bytes(rewritten(saved, bad_transform))
    with pytest.raises(ValueError, match="unknown parameter transformation 'os.system'"):
        SolarGP.load(path)
    assert paramz.transformations.Logexp.__name__ in persistence._TRANSFORMS


# ------------------------------------------------------------------------------ copies at the boundary


def test_solar_keeps_no_view_of_the_callers_buffers():
    """The issue's case: the caller reuses its buffers after update; a pickle must not change with them."""
    rng = np.random.default_rng(8)
    X0, Y0 = pairs(rng, 20)
    batches = [pairs(rng, 10) for _ in range(2)]
    clean = SolarGP(8, 0.7, max_iters=5, seed=0)
    reused = SolarGP(8, 0.7, max_iters=5, seed=0)
    clean.initialize(X0.copy(), Y0.copy())
    buffer_X, buffer_Y = X0.copy(), Y0.copy()
    reused.initialize(buffer_X, buffer_Y)
    clean.update(*(a.copy() for a in batches[0]))
    buffer_X, buffer_Y = batches[0][0].copy(), batches[0][1].copy()
    reused.update(buffer_X, buffer_Y)
    buffer_X[:] = 10.0 * rng.normal(size=buffer_X.shape)  # the caller reuses its buffers
    buffer_Y[:] = rng.normal(size=buffer_Y.shape)
    saved, pickled = round_trip(reused), pickle.loads(pickle.dumps(reused))
    for model in (clean, reused, saved, pickled):
        model.update(*batches[1])
    X = rng.uniform(-2, 2, size=(5, 2))
    assert_same_prediction(clean, reused, X)
    assert_same_prediction(clean, saved, X)
    for got, want in zip(pickled.predict(X), clean.predict(X)):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_osgpr_and_streaming_prior_copy_their_arrays():
    rng = np.random.default_rng(9)
    X, Y = pairs(rng, 15)
    Z = X[:5].copy()
    model = OSGPR(X, Y, GPy.kern.RBF(2), Z)
    kept = [model.X.copy(), model.Y.copy(), model.Z.values.copy()]
    for array in (X, Y, Z):
        array[:] = 7.0
    for before, now in zip(kept, (model.X, model.Y, model.Z.values)):
        np.testing.assert_array_equal(now, before)
    prior = model.streaming_prior()
    arrays = {name: np.array(getattr(prior, name)) for name in ("Z", "Kaa", "Delta", "eta")}
    copy = StreamingPrior(**arrays)
    for name, array in arrays.items():
        array[...] = 3.0
        assert not np.array_equal(getattr(copy, name), array), name


def test_snapshot_copies_its_arrays():
    model = trained_solar()
    rng = np.random.default_rng(10)
    arrays = {
        "centers": np.array(model.centers),
        "W": np.array(model.W),
        "Z": [np.array(m.Z.values) for m in model.local_models],
        "woodbury_vector": [np.array(m.posterior.woodbury_vector) for m in model.local_models],
        "woodbury_inv": [np.array(m.posterior.woodbury_inv) for m in model.local_models],
        "noise_variance": np.array([m.likelihood.variance.item() for m in model.local_models]),
    }
    snapshot = PredictorSnapshot(
        **arrays, kernels=[m.kern for m in model.local_models], weighting="precision"
    )
    X = rng.uniform(-2, 2, size=(4, 2))
    before = snapshot.predict(X)
    for value in arrays.values():
        for array in value if isinstance(value, list) else [value]:
            array[...] = 0.5
    for got, want in zip(snapshot.predict(X), before):
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(
    "make",
    [
        lambda: baselines.StreamingSparseGP(num_inducing=6, max_iters=5, seed=0),
        lambda: baselines.BatchSGPR(num_inducing=6, max_iters=5, seed=0),
        lambda: baselines.ExactGP(max_iters=5),
        lambda: baselines.LocalGPR(w_gen=0.5, max_iters=5),
    ],
    ids=["StreamingSparseGP", "BatchSGPR", "ExactGP", "LocalGPR"],
)
def test_baselines_keep_no_view_of_the_callers_buffers(make):
    rng = np.random.default_rng(11)
    (X0, Y0), (X1, Y1) = pairs(rng, 15), pairs(rng, 8)
    clean, reused = make(), make()
    clean.initialize(X0.copy(), Y0.copy())
    clean.update(X1.copy(), Y1.copy())
    buffers = [X0.copy(), Y0.copy(), X1.copy(), Y1.copy()]
    reused.initialize(buffers[0], buffers[1])
    reused.update(buffers[2], buffers[3])
    for array in buffers:
        array[:] = 5.0
    assert_same_prediction(clean, reused, rng.uniform(-2, 2, size=(5, 2)))
