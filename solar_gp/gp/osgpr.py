"""``OSGPR``: the streaming sparse GP (Bui, Nguyen & Turner 2017, collapsed VFE) as a GPy model."""

from __future__ import annotations

import numpy as np
from GPy.core import SparseGP
from GPy.likelihoods import Gaussian

from ..validation import as_matrix, matching_rows
from .inference import KernelLayout, StreamingVFE, gradient_dict
from .lean import Evaluation, LeanLBFGSB, evaluate_rbf_bound, lean_path_enabled, lean_path_unsupported
from .linalg import single_threaded
from .rbf import is_plain_rbf
from .streaming import StreamingPrior
from .training import is_noise_floored, warn_if_noise_at_ceiling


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
        X, Y, Z = checked_batch(X, Y, kernel.input_dim, Z, prior)
        if likelihood is None:
            likelihood = Gaussian()
        elif not isinstance(likelihood, Gaussian):
            raise ValueError(
                f"likelihood must be a GPy.likelihoods.Gaussian, got {type(likelihood).__name__}"
            )
        self.prior = prior
        self._precomputed = None
        super().__init__(X, Y, Z, kernel, likelihood, inference_method=StreamingVFE(), name=name)

    def parameters_changed(self):
        """Rebuild the bound, the GPy posterior (all prediction caches) and the gradients.

        One bound (:func:`~solar_gp.gp.inference.evaluate_bound`) by one of three routes: the lean
        optimiser's evaluation at exactly these parameters when it left one (:meth:`expect_evaluation`);
        a plain RBF kernel evaluated in numpy (:func:`~solar_gp.gp.lean.evaluate_rbf_bound`); any other
        kernel through GPy's kernel calls (:class:`~solar_gp.gp.inference.StreamingVFE`).
        """
        precomputed, self._precomputed = self._precomputed, None
        if precomputed is not None and np.array_equal(precomputed.parameters, self.param_array):
            self.posterior, self._log_marginal_likelihood, self.grad_dict = precomputed.result
            self.gradient = precomputed.gradient
            return
        if lean_path_enabled() and is_plain_rbf(self.kern, self.input_dim):
            self._evaluate_rbf_in_numpy()
            return
        self._kernel_layout = KernelLayout.of(self.X, self.Z.values, self.prior)
        self.posterior, self._log_marginal_likelihood, self.grad_dict = self.inference_method.inference(
            self.kern,
            self.X,
            self.Z.values,
            self.likelihood,
            self.Y,
            prior=self.prior,
            layout=self._kernel_layout,
        )
        self._update_gradients()

    def _evaluate_rbf_in_numpy(self):
        """The same as GPy's kernel calls give, for a plain RBF kernel, with the kernel in numpy."""
        bound, dvariance, dlengthscale, dZ = evaluate_rbf_bound(
            self.X,
            self.Y,
            self.Z.values,
            self.kern.variance.values[0],
            self.kern.lengthscale.values,
            self.likelihood.variance.values[0],
            self.prior,
        )
        self.posterior, self._log_marginal_likelihood = bound.posterior, bound.log_marginal
        self.grad_dict = gradient_dict(bound)
        self.likelihood.update_gradients(bound.dL_ds2)
        self.kern.variance.gradient = dvariance
        self.kern.lengthscale.gradient = dlengthscale
        self.Z.gradient = dZ

    def _update_gradients(self):
        """Route the bound's gradients to the kernel, Z and the noise through the bound's kernel layout."""
        g, layout = self.grad_dict, self._kernel_layout
        self.likelihood.update_gradients(g["dL_dthetaL"])
        dL_dKuu = layout.inducing_gradient(g["dL_dKbb"], g["dL_dKba"], g["dL_dKaa"])
        self.kern.gradient, self.Z.gradient = layout.gradients(
            self.kern, self.X, dL_dKuu, g["dL_dKbf"], g["dL_dKdiag"]
        )

    def expect_evaluation(self, evaluation: Evaluation) -> None:
        """Use ``evaluation`` at the next parameter change if it lands on exactly its parameters.

        The lean optimiser's hand-over: GPy's ``optimize`` sets the optimum right after the optimiser
        returns, and the bound already evaluated there is installed (posterior, bound, gradients)
        instead of being computed again. Any other parameters discard it.
        """
        self._precomputed = evaluation

    @single_threaded
    def optimize(self, optimizer=None, start=None, messages=False, max_iters=1000, **kwargs):
        """GPy's ``optimize`` (L-BFGS-B by default) with BLAS on one thread (``single_threaded_blas``).

        With the default optimiser, no messages and a plain RBF kernel it runs on the lean path
        (:class:`~solar_gp.gp.lean.LeanLBFGSB`: the same L-BFGS-B on the same bound, without paramz
        per step; docs/training.md); ``optimizer="lbfgsb"`` sets every step into the model as GPy does.
        """
        if optimizer is None and not messages and lean_path_unsupported(self) is None:
            optimizer = LeanLBFGSB(max_iters=max_iters, **kwargs)
            kwargs = {}
        result = super().optimize(
            optimizer=optimizer, start=start, messages=messages, max_iters=max_iters, **kwargs
        )
        if is_noise_floored(self.likelihood):
            warn_if_noise_at_ceiling(self.likelihood.variance.item(), self.name)
        return result

    @property
    def num_old_inducing(self) -> int:
        """M_a, the number of inducing inputs of the old posterior (0 for a first batch)."""
        return 0 if self.prior is None else self.prior.num_inducing

    def streaming_prior(self) -> StreamingPrior:
        """The posterior over f(Z) under the current hyperparameters, frozen, for the next batch."""
        return self.posterior.streaming_prior(self.Z.values)

    def _raw_predict(self, Xnew, full_cov=False, kern=None):
        """GPy's ``_raw_predict`` (behind ``predict``, ``predict_noiseless``, ``predict_quantiles``), with
        ``Xnew`` [N*, d] checked: finite, with the model's d columns."""
        Xnew = as_matrix(Xnew, "Xnew", columns=self.input_dim)
        return super()._raw_predict(Xnew, full_cov=full_cov, kern=kern)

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

    def save(self, file) -> None:
        """Write this model to ``file``, a path or a binary file object (see docs/file-format.md)."""
        from ..persistence import save

        save(self, file)

    @classmethod
    def load(cls, file) -> OSGPR:
        """The model saved in ``file`` (a path or a binary file object) by :meth:`save`.

        :raises ValueError: naming the file, if it is truncated, corrupted, of another format version
            or kind, or altered.
        """
        from ..persistence import load

        return load(file, cls)

    def inducing_posterior(self) -> tuple[np.ndarray, np.ndarray]:
        """``(m_b [M, R], S_b [M, M])``: q(f(Z)) of this model; for inspection and tests."""
        return self.streaming_prior().mean_and_covariance()


def checked_batch(
    X, Y, input_dim: int, Z, prior: StreamingPrior | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Copies of a streaming model's batch (X [N, d], Y [N, R]) and inducing inputs Z [M, d], checked.

    :param input_dim: d, the kernel's input dimension.
    :param prior: the old posterior (then the batch may be empty), or None.
    :raises ValueError: naming the argument, for bad shapes, values or a prior that does not match.
    """
    streaming = prior is not None
    X = as_matrix(X, "X", allow_empty=streaming).copy()  # GPy keeps a view: the caller may reuse X
    Y = as_matrix(Y, "Y", allow_empty=streaming).copy()
    matching_rows(X, Y)
    Z = as_matrix(Z, "Z", columns=X.shape[1]).copy()
    if input_dim != X.shape[1]:
        raise ValueError(f"kernel has input_dim {input_dim} but X has {X.shape[1]} columns")
    if streaming:
        if not isinstance(prior, StreamingPrior):
            raise ValueError(f"prior must be a StreamingPrior or None, got {type(prior).__name__}")
        if prior.input_dim != X.shape[1]:
            raise ValueError(f"prior has input dimension {prior.input_dim} but X has {X.shape[1]} columns")
        if prior.output_dim != Y.shape[1]:
            raise ValueError(f"prior has {prior.output_dim} output column(s) but Y has {Y.shape[1]}")
    return X, Y, Z
