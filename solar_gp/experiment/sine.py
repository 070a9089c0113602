"""The toy sine of the paper's Fig. 3: sin(x) streamed over an input range that grows batch by batch.

SolarGP is compared with single sparse GPs holding the same number of inducing inputs in total as
SolarGP's local models together: Titsias' SGPR fitted on all the data at the end (``GPy``'s
``SparseGPRegression``), and one streaming sparse GP chain (:class:`~solar_gp.OSGPR`) fed the same
batches. RMSE is measured against the noise-free sin(x) over the whole range.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import GPy
import numpy as np

from ..gp import OSGPR
from ..gp.training import train
from ..local import SolarGP
from ..metrics import rmse


@dataclass(frozen=True)
class GrowingSineConfig:
    """Settings of the growing-sine stream and of the models fitted to it."""

    num_batches: int = 8
    batch_size: int = 30
    batch_width: float = 2.5
    noise: float = 0.05
    num_inducing: int = 10
    base_inducing: int | None = 30  # None: num_inducing
    w_gen: float = 0.5
    weighting: str = "local_precision"
    max_iters: int = 100
    seed: int = 0


@dataclass
class GrowingSineResult:
    """What :func:`run_growing_sine` learned, with the data and the test grid."""

    config: GrowingSineConfig
    X: np.ndarray  # [N, 1] all streamed inputs
    Y: np.ndarray  # [N, 1]
    X_test: np.ndarray  # [T, 1] grid over the whole range
    solar: SolarGP
    sgpr: GPy.models.SparseGPRegression
    chain: OSGPR
    rmse: dict  # model name -> RMSE against sin(x) on X_test
    seconds: dict  # model name -> total training time

    @property
    def total_inducing(self) -> int:
        """Inducing inputs of SolarGP's local models together (= each single model's count)."""
        return sum(m.Z.shape[0] for m in self.solar.local_models)


def sine_batches(config: GrowingSineConfig) -> list[tuple[np.ndarray, np.ndarray]]:
    """The stream: batch i has ``batch_size`` inputs uniform on [i w, (i + 1) w), outputs sin(x) + noise."""
    rng = np.random.default_rng(config.seed)
    batches = []
    for i in range(config.num_batches):
        X = rng.uniform(i * config.batch_width, (i + 1) * config.batch_width, (config.batch_size, 1))
        batches.append((X, np.sin(X) + config.noise * rng.standard_normal(X.shape)))
    return batches


def run_growing_sine(config: GrowingSineConfig = GrowingSineConfig()) -> GrowingSineResult:
    """Stream the growing sine into SolarGP, then fit the single-model comparators of equal total size."""
    batches = sine_batches(config)
    solar = SolarGP(
        config.num_inducing,
        config.w_gen,
        weighting=config.weighting,
        base_inducing=config.base_inducing,
        max_iters=config.max_iters,
        seed=config.seed,
    )
    start = time.perf_counter()
    solar.initialize(*batches[0])
    for X, Y in batches[1:]:
        solar.update(X, Y)
    seconds = {"SOLAR-GP": time.perf_counter() - start}
    total = sum(m.Z.shape[0] for m in solar.local_models)
    rng = np.random.default_rng(config.seed)

    X_all, Y_all = (np.vstack(parts) for parts in zip(*batches))
    start = time.perf_counter()
    sgpr = GPy.models.SparseGPRegression(
        X_all,
        Y_all,
        kernel=GPy.kern.RBF(1, ARD=True),
        Z=X_all[rng.choice(X_all.shape[0], total, replace=False)],
    )
    train(sgpr, config.max_iters * config.num_batches)
    seconds["SGPR (batch)"] = time.perf_counter() - start

    start = time.perf_counter()
    X0, Y0 = batches[0]
    chain = OSGPR(
        X0, Y0, GPy.kern.RBF(1, ARD=True), X0[rng.choice(X0.shape[0], min(total, X0.shape[0]), replace=False)]
    )
    train(chain, config.max_iters)
    for X, Y in batches[1:]:
        grow = X[: max(total - chain.Z.shape[0], 0)]
        chain = chain.update(X, Y, Z=np.vstack([chain.Z.values, grow]))
        train(chain, config.max_iters)
    seconds["streaming SGP"] = time.perf_counter() - start

    X_test = np.linspace(0.0, config.num_batches * config.batch_width, 500)[:, None]
    truth = np.sin(X_test)
    predictions = {
        "SOLAR-GP": solar.predict(X_test)[0],
        "SGPR (batch)": sgpr.predict(X_test)[0],
        "streaming SGP": chain.predict(X_test)[0],
    }
    errors = {name: rmse(mean - truth) for name, mean in predictions.items()}
    return GrowingSineResult(config, X_all, Y_all, X_test, solar, sgpr, chain, errors, seconds)
