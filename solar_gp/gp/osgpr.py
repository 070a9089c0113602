"""``OSGPR``: the streaming sparse GP (Bui, Nguyen & Turner 2017, collapsed VFE) as a GPy model."""

from __future__ import annotations

import numpy as np
from GPy.core import SparseGP
from GPy.likelihoods import Gaussian

from ..validation import as_matrix, matching_rows
from .inference import StreamingVFE
from .linalg import single_threaded
from .streaming import StreamingPrior


class OSGPR(SparseGP):
    """Online (streaming) sparse GP regression with the collapsed VFE bound of Bui et al. (2017).

    A GPy ``SparseGP``: ``optimize()``, ``predict``, ``predict_noiseless``, ``predict_quantiles``,
    ``checkgrad()`` and printing work as for any GPy model. The old data enter only through ``prior``;
    nothing in a model's cost grows with the data seen before its batch.

    :param X: [N, d] the new batch of inputs.
    :param Y: [N, R] the new batch of outputs (R columns share the kernel).
    :param kernel: a GPy kernel on d inputs (the model owns it: pass a copy to reuse one).
    :param Z: [M, d] initial inducing inputs (copied).
    :param prior: the old posterior, from ``previous.streaming_prior()``; None for the first batch,
        where the bound is Titsias' SGPR bound.
    :param likelihood: a ``GPy.likelihoods.Gaussian``; a new one of unit variance by default.
    """

    def __init__(
        self, X, Y, kernel, Z, prior: StreamingPrior | None = None, likelihood=None, name: str = "osgpr"
    ):
        streaming = prior is not None
        X = as_matrix(X, "X", allow_empty=streaming)
        Y = as_matrix(Y, "Y", allow_empty=streaming)
        matching_rows(X, Y)
        Z = as_matrix(Z, "Z", columns=X.shape[1]).copy()
        if kernel.input_dim != X.shape[1]:
            raise ValueError(f"kernel has input_dim {kernel.input_dim} but X has {X.shape[1]} columns")
        if streaming:
            if not isinstance(prior, StreamingPrior):
                raise ValueError(f"prior must be a StreamingPrior or None, got {type(prior).__name__}")
            if prior.input_dim != X.shape[1]:
                raise ValueError(
                    f"prior has input dimension {prior.input_dim} but X has {X.shape[1]} columns"
                )
            if prior.output_dim != Y.shape[1]:
                raise ValueError(f"prior has {prior.output_dim} output column(s) but Y has {Y.shape[1]}")
        if likelihood is None:
            likelihood = Gaussian()
        elif not isinstance(likelihood, Gaussian):
            raise ValueError(
                f"likelihood must be a GPy.likelihoods.Gaussian, got {type(likelihood).__name__}"
            )
        self.prior = prior
        super().__init__(X, Y, Z, kernel, likelihood, inference_method=StreamingVFE(), name=name)

    def parameters_changed(self):
        """Rebuild the bound, the GPy posterior (all prediction caches) and the gradients."""
        self.posterior, self._log_marginal_likelihood, self.grad_dict, self._handoff = (
            self.inference_method.inference(
                self.kern, self.X, self.Y, self.Z.values, self.likelihood, self.prior
            )
        )
        self._update_gradients()

    def _update_gradients(self):
        """Route the bound's gradients to the kernel, Z and the noise through the bound's kernel layout."""
        g = self.grad_dict
        self.likelihood.update_gradients(g["dL_dthetaL"])
        self.kern.gradient, self.Z.gradient = g["layout"].gradients(
            self.kern, self.X, g["dL_dKuu"], g["dL_dKbf"], g["dL_dKdiag"]
        )

    @single_threaded
    def optimize(self, optimizer=None, start=None, messages=False, max_iters=1000, **kwargs):
        """GPy's ``optimize`` (L-BFGS-B by default) with BLAS on one thread (``single_threaded_blas``)."""
        return super().optimize(
            optimizer=optimizer, start=start, messages=messages, max_iters=max_iters, **kwargs
        )

    @property
    def num_old_inducing(self) -> int:
        """M_a, the number of inducing inputs of the old posterior (0 for a first batch)."""
        return 0 if self.prior is None else self.prior.num_inducing

    def streaming_prior(self) -> StreamingPrior:
        """The posterior over f(Z) under the current hyperparameters, frozen, for the next batch."""
        handoff = self._handoff
        return StreamingPrior(Z=self.Z.values, Kaa=handoff.Kbb, Delta=handoff.Delta, eta=handoff.eta)

    def update(self, X_new, Y_new, Z=None) -> OSGPR:
        """The next model, for a new batch, seeded with this model's posterior (not yet optimised).

        It starts from copies of this model's kernel and likelihood parameters (and their constraints).

        :param X_new: [N, d] new inputs.
        :param Y_new: [N, R] new outputs.
        :param Z: [M', d] its initial inducing inputs; a copy of this model's Z by default.
        """
        Z = self.Z.values if Z is None else Z
        return OSGPR(
            X_new,
            Y_new,
            self.kern.copy(),
            Z,
            prior=self.streaming_prior(),
            likelihood=self.likelihood.copy(),
            name=self.name,
        )

    def inducing_posterior(self) -> tuple[np.ndarray, np.ndarray]:
        """``(m_b [M, R], S_b [M, M])``: q(f(Z)) of this model; for inspection and tests."""
        return self.streaming_prior().mean_and_covariance()
