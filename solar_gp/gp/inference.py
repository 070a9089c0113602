"""The collapsed streaming VFE bound of Bui, Nguyen & Turner (2017): its algebra and GPy's inference.

:func:`evaluate_bound` is the bound as a function of the kernel matrices and the noise variance, with
its gradients with respect to each; :class:`StreamingVFE` is GPy's inference object around it, with
GPy's contract: ``inference(kern, X, Z, likelihood, Y, ...)`` returns the posterior, the bound and a
dict of gradients. Notation (docs/maths.md): ``a`` old inducing inputs (from ``prior``), ``b`` the new
inducing inputs ``Z``, ``f`` the batch ``X``.

    Phi = Kbf Kfb / s2 + Kba Delta Kab      T = Kbb + Phi      c = Kbf Y / s2 + Kba eta
    alpha = T^-1 c                          D = Lb^-1 T Lb^-T = I + Lb^-1 Phi Lb^-T

With no prior (or ``M_a = 0``) the bound is Titsias' SGPR bound. Only Cholesky factors and triangular
solves enter the bound; explicit inverses appear only in the gradients. Cost O(N M_b^2 + M_b^3 + M_a^3).

A GPy kernel call costs far more than its arithmetic at these sizes, so :class:`KernelLayout` makes as
few as it can: one symmetric call on the stacked inputs ``[Z; Z_a]`` gives Kbb, Kba and Kaa, and for a
batch no larger than ``M_b + M_a`` the batch is stacked too, so one call gives Kbf and diag(Kff) as
well; the gradients go back the same way, as one matrix over the stacked inputs (each block's gradient
in its upper-right place, zeros below the diagonal blocks). The stacked inputs are a paramz ``ObsAr``,
as a GPy model's own X is: GPy's kernels cache their intermediate results (scaled distances) for
observable inputs only, and with a plain array each kernel call recomputed them several times (the
kernel calls of one evaluation took 0.46 ms instead of 0.16 ms).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from GPy.inference.latent_function_inference import LatentFunctionInference
from GPy.inference.latent_function_inference.posterior import Posterior
from paramz import ObsAr

from . import linalg
from .streaming import StreamingPrior

_LOG_2PI = np.log(2.0 * np.pi)


class KernelLayout(NamedTuple):
    """Where the blocks of one bound evaluation sit in the stacked kernel inputs ``U``.

    ``U = [Z; Z_a]`` ([M_b + M_a, d]), followed by the batch X when ``data_stacked`` (N <= M_b + M_a);
    a larger batch is evaluated against Z separately so that memory stays O(N M).
    """

    U: ObsAr  # [M_b + M_a (+ N), d]
    num_new: int  # M_b
    num_inducing: int  # M_b + M_a
    data_stacked: bool

    @classmethod
    def of(cls, X: np.ndarray, Z: np.ndarray, prior: StreamingPrior | None) -> KernelLayout:
        """The layout for batch X [N, d], new inducing inputs Z [M_b, d] and the old posterior."""
        rows = [Z] if prior is None or prior.num_inducing == 0 else [Z, prior.Z]
        num_inducing = sum(block.shape[0] for block in rows)
        data_stacked = 0 < X.shape[0] <= num_inducing
        if data_stacked:
            rows.append(X)
        return cls(ObsAr(np.vstack(rows)), Z.shape[0], num_inducing, data_stacked)

    def blocks(self, kern, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Kuu, Kbf, Kff_diag)``: K([Z; Z_a]) [M, M], K(Z, X) [M_b, N] and diag K(X, X) [N]."""
        M, Mb = self.num_inducing, self.num_new
        if not self.data_stacked:
            return kern.K(self.U), kern.K(self.U[:Mb], X), kern.Kdiag(X)
        K = kern.K(self.U)
        return K[:M, :M], K[:Mb, M:], np.diagonal(K[M:, M:]).copy()

    def inducing_gradient(self, dL_dKbb: np.ndarray, dL_dKba: np.ndarray, dL_dKaa: np.ndarray) -> np.ndarray:
        """The blocks' gradients as one [M_b + M_a, M_b + M_a] gradient of ``K(U)``, Kab's place zero."""
        M, Mb = self.num_inducing, self.num_new
        dL_dKuu = np.zeros((M, M))
        dL_dKuu[:Mb, :Mb] = dL_dKbb
        dL_dKuu[:Mb, Mb:] = dL_dKba
        dL_dKuu[Mb:, Mb:] = dL_dKaa
        return dL_dKuu

    def gradients(
        self, kern, X: np.ndarray, dL_dKuu: np.ndarray, dL_dKbf: np.ndarray, dL_dKdiag: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(dL/dtheta, dL/dZ)`` from the blocks' gradients (the kernel's own gradient is overwritten)."""
        M, Mb = self.num_inducing, self.num_new
        if self.data_stacked:
            N = X.shape[0]
            dL_dK = np.zeros((M + N, M + N))
            dL_dK[:M, :M] = dL_dKuu
            dL_dK[:Mb, M:] = dL_dKbf
            dL_dK[M:, M:][np.diag_indices(N)] = dL_dKdiag
            kern.update_gradients_full(dL_dK, self.U)
            return kern.gradient.copy(), kern.gradients_X(dL_dK, self.U)[:Mb]
        kern.update_gradients_full(dL_dKuu, self.U)
        kern_gradient = kern.gradient.copy()
        Z_gradient = kern.gradients_X(dL_dKuu, self.U)[:Mb]
        if X.shape[0] > 0:
            Z = self.U[:Mb]
            kern.update_gradients_diag(dL_dKdiag, X)
            kern_gradient += kern.gradient
            kern.update_gradients_full(dL_dKbf, Z, X)
            kern_gradient += kern.gradient
            Z_gradient += kern.gradients_X(dL_dKbf, Z, X)
        return kern_gradient, Z_gradient


class StreamingPosterior(Posterior):
    """GPy's posterior over f(Z) (Woodbury form), with the same posterior as natural parameters at Z.

    ``Delta = Kbb^-1 Phi Kbb^-1`` [M_b, M_b] (PSD by construction) and ``eta = Kbb^-1 c`` [M_b, R] are
    what the next streaming model needs (docs/maths.md, handing the posterior on).
    """

    def __init__(self, *, woodbury_inv, woodbury_vector, K, K_chol, Delta, eta):
        super().__init__(woodbury_inv=woodbury_inv, woodbury_vector=woodbury_vector, K=K, K_chol=K_chol)
        self.Delta = Delta
        self.eta = eta

    def streaming_prior(self, Z: np.ndarray) -> StreamingPrior:
        """This posterior at the inducing inputs Z [M_b, d], frozen for the next batch."""
        return StreamingPrior(Z=Z, Kaa=self._K, Delta=self.Delta, eta=self.eta)


class Bound:
    """The bound at given kernel matrices: its value, its gradients and the posterior it implies.

    The posterior is assembled from the bound's factors when first asked for: an optimiser evaluates
    the bound a dozen times per model and keeps the posterior of one point only. Assembling it is
    elementwise arithmetic only (every product and solve is made with the bound), so its values do
    not depend on where it is asked for (BLAS's threading, which can change a product's rounding).
    """

    __slots__ = (
        "log_marginal",
        "dL_dKbb",
        "dL_dKbf",
        "dL_dKba",
        "dL_dKaa",
        "dL_dKdiag",
        "dL_ds2",
        "_factors",
        "_posterior",
    )

    def __init__(self, log_marginal, dL_dKbb, dL_dKbf, dL_dKba, dL_dKaa, dL_dKdiag, dL_ds2, factors):
        self.log_marginal: float = log_marginal
        self.dL_dKbb: np.ndarray = dL_dKbb  # [M_b, M_b]  symmetric
        self.dL_dKbf: np.ndarray = dL_dKbf  # [M_b, N]
        self.dL_dKba: np.ndarray = dL_dKba  # [M_b, M_a]
        self.dL_dKaa: np.ndarray = dL_dKaa  # [M_a, M_a]  current hyperparameters
        self.dL_dKdiag: np.ndarray = dL_dKdiag  # [N]  diag K(X, X)
        self.dL_ds2: float = dL_ds2  # the noise variance
        self._factors = factors
        self._posterior: StreamingPosterior | None = None

    @property
    def posterior(self) -> StreamingPosterior:
        """The posterior over f(Z) this bound implies (built once, when first asked for)."""
        if self._posterior is None:
            Kbb, Lb, Kbb_inv, T_inv, alpha, Delta, eta = self._factors
            self._posterior = StreamingPosterior(
                woodbury_inv=linalg.symmetrize(Kbb_inv - T_inv),
                woodbury_vector=alpha,
                K=Kbb,
                K_chol=Lb,
                Delta=Delta,
                eta=eta,
            )
            self._factors = None
        return self._posterior


def evaluate_bound(
    Y: np.ndarray,
    noise_variance: float,
    Kbb: np.ndarray,
    Kbf: np.ndarray,
    Kff_diag: np.ndarray,
    *,
    prior: StreamingPrior | None = None,
    Kba: np.ndarray | None = None,
    Kaa: np.ndarray | None = None,
) -> Bound:
    """The streaming VFE bound and its gradients with respect to each kernel matrix and the noise.

    The one implementation of the bound's algebra: :class:`StreamingVFE` (GPy's kernels) and
    :mod:`solar_gp.gp.lean` (kernels in numpy) both call it.

    :param Y: [N, R] new outputs (N may be 0 when ``prior`` is given).
    :param noise_variance: s2, the Gaussian noise variance.
    :param Kbb: [M_b, M_b] K(Z, Z), without jitter (added here).
    :param Kbf: [M_b, N] K(Z, X).
    :param Kff_diag: [N] diag K(X, X).
    :param prior: the old posterior, or None for the first batch (Titsias' bound).
    :param Kba: [M_b, M_a] K(Z, Z_a), with a prior that has inducing inputs.
    :param Kaa: [M_a, M_a] K(Z_a, Z_a) under the current hyperparameters, without jitter.
    """
    N, R = Y.shape
    s2 = noise_variance
    has_old = prior is not None and prior.num_inducing > 0
    M = Kbb.shape[0]

    Kbb = linalg.add_jitter(Kbb)
    Lb = linalg.cholesky(Kbb, "Kbb = K(Z, Z) + jitter I")
    A = linalg.solve_lower(Lb, Kbf)  # [M_b, N]
    Phi_whitened = A @ A.T / s2  # [M_b, M_b]  Lb^-1 Phi Lb^-T
    c = Kbf @ Y / s2  # [M_b, R]
    if has_old:
        Kaa = linalg.add_jitter(Kaa)
        P = linalg.solve_lower(Lb, Kba)  # [M_b, M_a]
        old_whitened = P @ prior.Delta @ P.T  # [M_b, M_b]  Lb^-1 Kba Delta Kab Lb^-T
        Phi_whitened = Phi_whitened + old_whitened
        c = c + Kba @ prior.eta
    Phi_whitened = linalg.symmetrize(Phi_whitened)
    D = Phi_whitened.copy()
    D.flat[:: M + 1] += 1.0
    LD = linalg.cholesky(D, "D = I + Lb^-1 Phi Lb^-T")
    c_whitened = linalg.solve_lower(Lb, c)  # [M_b, R]  Lb^-1 c
    v = linalg.solve_lower(LD, c_whitened)  # [M_b, R]
    alpha = linalg.solve_lower_transpose(Lb, linalg.solve_lower_transpose(LD, v))  # [M_b, R]  T^-1 c

    trace_Kff_minus_Qff = float(Kff_diag.sum() - (A**2).sum())
    log_marginal = (
        -0.5 * N * R * (_LOG_2PI + np.log(s2))
        - 0.5 * float((Y**2).sum()) / s2
        - 0.5 * R * linalg.logdet_from_cholesky(LD)
        + 0.5 * float((v**2).sum())
        - 0.5 * R * trace_Kff_minus_Qff / s2
    )
    if has_old:
        log_marginal += -0.5 * R * (float((prior.Delta * Kaa).sum()) - float(old_whitened.trace()))
        log_marginal += prior.constant

    Lb_inv = linalg.inverse_lower(Lb)  # [M_b, M_b]
    T_chol_inv = linalg.solve_lower(LD, Lb_inv)  # [M_b, M_b]  (Lb LD)^-1: Lb LD is the Cholesky factor of T
    Kbb_inv = Lb_inv.T @ Lb_inv  # [M_b, M_b]
    T_inv = T_chol_inv.T @ T_chol_inv  # [M_b, M_b]
    Delta_next = linalg.symmetrize(
        linalg.solve_lower_transpose(Lb, linalg.solve_lower_transpose(Lb, Phi_whitened).T)
    )  # [M_b, M_b]  Kbb^-1 Phi Kbb^-1
    eta_next = linalg.solve_lower_transpose(Lb, c_whitened)  # [M_b, R]  Kbb^-1 c

    G = -0.5 * R * T_inv - 0.5 * alpha @ alpha.T  # dL/dT
    H = 2.0 * G + R * Kbb_inv
    residual = Y - Kbf.T @ alpha  # [N, R]
    trace_Tinv_KbfKfb = float((linalg.solve_lower(LD, A) ** 2).sum())
    if has_old:
        dL_dKba = H @ Kba @ prior.Delta + alpha @ prior.eta.T
        dL_dKaa = -0.5 * R * prior.Delta
    else:
        dL_dKba, dL_dKaa = np.zeros((M, 0)), np.zeros((0, 0))
    return Bound(
        log_marginal=log_marginal,
        dL_dKbb=linalg.symmetrize(G + 0.5 * R * Kbb_inv - 0.5 * R * Delta_next),
        dL_dKbf=(H @ Kbf + alpha @ Y.T) / s2,
        dL_dKba=dL_dKba,
        dL_dKaa=dL_dKaa,
        dL_dKdiag=np.full(N, -0.5 * R / s2),
        dL_ds2=-0.5 * N * R / s2
        + (float((residual**2).sum()) + R * trace_Tinv_KbfKfb + R * trace_Kff_minus_Qff) / (2.0 * s2**2),
        factors=(Kbb, Lb, Kbb_inv, T_inv, alpha, Delta_next, eta_next),
    )


class StreamingVFE(LatentFunctionInference):
    """GPy inference for :class:`~solar_gp.OSGPR`: the streaming VFE bound with GPy's kernel calls."""

    def inference(self, kern, X, Z, likelihood, Y, Y_metadata=None, *, prior=None, layout=None):
        """The posterior, the bound and its gradients, as GPy's inference methods return them.

        :param kern: a GPy kernel (current hyperparameters).
        :param X: [N, d] new inputs (N may be 0 when ``prior`` is given).
        :param Z: [M_b, d] new inducing inputs.
        :param likelihood: a ``GPy.likelihoods.Gaussian``.
        :param Y: [N, R] new outputs.
        :param Y_metadata: unused (GPy's signature).
        :param prior: the old posterior summary, or None for the first batch.
        :param layout: the :class:`KernelLayout` to evaluate the kernel with; ``KernelLayout.of(X, Z,
            prior)`` by default. The model keeps it to route the gradients back.
        :returns: ``(posterior, log_marginal, grad_dict)``: a :class:`StreamingPosterior`, the bound, and
            the bound's gradients ``dL_dKbb``, ``dL_dKbf``, ``dL_dKba``, ``dL_dKaa``, ``dL_dKdiag``
            (see :class:`Bound`) and ``dL_dthetaL`` (the noise variance).
        """
        layout = KernelLayout.of(X, Z, prior) if layout is None else layout
        Kuu, Kbf, Kff_diag = layout.blocks(kern, X)
        M = layout.num_new
        bound = evaluate_bound(
            Y,
            likelihood.variance.item(),
            Kuu[:M, :M],
            Kbf,
            Kff_diag,
            prior=prior,
            Kba=Kuu[:M, M:],
            Kaa=Kuu[M:, M:],
        )
        return bound.posterior, bound.log_marginal, gradient_dict(bound)


def gradient_dict(bound: Bound) -> dict[str, np.ndarray | float]:
    """The bound's gradients under GPy's ``grad_dict`` names (the noise variance's is ``dL_dthetaL``)."""
    return {
        "dL_dKbb": bound.dL_dKbb,
        "dL_dKbf": bound.dL_dKbf,
        "dL_dKba": bound.dL_dKba,
        "dL_dKaa": bound.dL_dKaa,
        "dL_dKdiag": bound.dL_dKdiag,
        "dL_dthetaL": bound.dL_ds2,
    }
