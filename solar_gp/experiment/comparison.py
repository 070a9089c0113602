"""The models a reproduction sets side by side, so that each row compares like with like.

For a case, :func:`paper_method` is SOLAR-GP as the paper publishes it, :func:`package_defaults` is
SOLAR-GP at the package's own defaults, and :func:`total_inducing_baseline` is one streaming sparse GP
holding as many inducing inputs as a SOLAR-GP run held in all its models together (known only after
that run). See docs/experiments.md.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence

import numpy as np

from ..local import SolarGP
from .config import ModelConfig, TeleopConfig
from .records import RunRecord

PAPER_METHOD = {
    "weighting": "paper",
    "weighting_variance": "predictive",
    "new_model_seeding": "posterior",
    "w_gen": 0.975,
    "base_fallback": False,
    "scale_outputs": False,
    "new_model_hyperparameters": "learned",
    "new_model_noise": "base",
    "min_new_pairs": 1,
    "inducing_refresh": 0.0,
    "base_collapse_guard": False,
    "base_growth": None,
}
"""SOLAR-GP's settings as the authors publish them: the mixture of eq. (17) (by predictive variances,
noise included, as their code weighs), a new local model seeded
with the base model's posterior (their code), the w_gen of their launch file (the paper's Table I
does not state one; its Fig. 6 found 0.8 best on Baxter, which opens no second model on our Table I
paths), and none of the package's additions (no base model in the mixture, no output scaling, a new
model for any pair, a new model's hyperparameters learned on its first pairs and started from the base
model's noise, the previous inducing inputs kept at an update, every optimum of the base model kept,
a base model of fixed size;
see docs/choices.md)."""

PAPER_LABEL = "SOLAR-GP paper"
DEFAULTS_LABEL = "SOLAR-GP defaults"


def case_inducing(case: TeleopConfig) -> int:
    """The inducing inputs per model of ``case``: the paper's count for it, else its model's, else 25."""
    if case.paper.num_inducing is not None:
        return case.paper.num_inducing
    return int(case.model.params.get("num_inducing", _solar_default("num_inducing")))


def paper_method(case: TeleopConfig) -> ModelConfig:
    """SOLAR-GP as published (:data:`PAPER_METHOD`) at the paper's inducing count for ``case``; the
    case's other settings (its optimiser iterations per update) as the case's own model has them."""
    own = case.model.params if case.model.kind == "solar" else {}
    params = {**own, **PAPER_METHOD, "num_inducing": case_inducing(case)}
    return ModelConfig("solar", params, label=PAPER_LABEL)


def package_defaults(case: TeleopConfig) -> ModelConfig:
    """SOLAR-GP with only its inducing count set (the case's): every other setting is ``SolarGP()``'s."""
    return ModelConfig("solar", {"num_inducing": case_inducing(case)}, label=DEFAULTS_LABEL)


def total_inducing(record: RunRecord) -> int:
    """The inducing inputs a SOLAR-GP run held at its end, over all its local models and its base model.

    :raises ValueError: if ``record`` is not a run of a ``solar`` model.
    """
    if record.model_config.kind != "solar":
        raise ValueError(f"record of model {record.model!r} is not a SOLAR-GP run (kind 'solar')")
    params = record.model_config.params
    per_model = params.get("num_inducing", _solar_default("num_inducing"))
    base = params.get("base_inducing") or per_model
    return int(sum(len(Z) for Z in record.inducing_inputs) + base)


def total_inducing_baseline(records: Sequence[RunRecord], **params) -> ModelConfig:
    """One streaming sparse GP with the inducing count SOLAR-GP's ``records`` held in total (the mean
    over them, rounded up), labelled ``streaming SGP (<count>)``.

    :param records: SOLAR-GP runs of one case (its seeds).
    :param params: other keyword arguments of the streaming sparse GP (e.g. ``max_iters``).
    :raises ValueError: for no record.
    """
    if not records:
        raise ValueError("total_inducing_baseline needs at least one SOLAR-GP record")
    count = math.ceil(np.mean([total_inducing(record) for record in records]))
    return ModelConfig("streaming_sgp", {"num_inducing": count, **params}, label=f"streaming SGP ({count})")


def _solar_default(name: str):
    return inspect.signature(SolarGP).parameters[name].default
