"""The collapsed streaming VFE bound of Bui, Nguyen & Turner (2017), as a stateless inference function.

``streaming_vfe(kern, X, Y, Z, likelihood, prior)`` returns GPy's triple (posterior, log marginal
likelihood bound, gradient dict) plus the pieces needed to hand the posterior on. Notation (MATHS.md):
``a`` old inducing inputs (from ``prior``), ``b`` the new inducing inputs ``Z``, ``f`` the batch ``X``.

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


class Handoff(NamedTuple):
    """What the finished model passes on: its posterior as natural parameters at Z (MATHS.md)."""

    Kbb: np.ndarray  # [M_b, M_b]  K(Z, Z) + jitter I, the next model's Kaa
    Delta: np.ndarray  # [M_b, M_b]  Kbb^-1 Phi Kbb^-1, PSD by construction
    eta: np.ndarray  # [M_b, R]  Kbb^-1 c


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


def streaming_vfe(
    kern, X: np.ndarray, Y: np.ndarray, Z: np.ndarray, likelihood, prior: StreamingPrior | None = None
):
    """The streaming VFE bound, its posterior and its gradients.

    :param kern: a GPy kernel (current hyperparameters).
    :param X: [N, d] new inputs (N may be 0 when ``prior`` is given).
    :param Y: [N, R] new outputs.
    :param Z: [M_b, d] new inducing inputs.
    :param likelihood: a ``GPy.likelihoods.Gaussian``.
    :param prior: the old posterior summary, or None for the first batch.
    :returns: ``(posterior, log_marginal, grad_dict, handoff)``; ``grad_dict`` holds ``dL_dKuu`` (for
        ``K(U)``, ``U = [Z; Z_a]``, or ``U = Z`` with no old inducing inputs), ``dL_dKbf``, ``dL_dKdiag``,
        ``dL_dthetaL`` and the ``layout`` (:class:`KernelLayout`) the kernel was evaluated with, which
        routes the gradients back.
    """
    N, R = Y.shape
    s2 = likelihood.variance.item()
    has_old = prior is not None and prior.num_inducing > 0

    M = Z.shape[0]
    layout = KernelLayout.of(X, Z, prior)
    Kuu, Kbf, Kff_diag = layout.blocks(kern, X)  # [M_b + M_a]^2, [M_b, N], [N]
    Kbb = linalg.add_jitter(Kuu[:M, :M])  # [M_b, M_b]
    Lb = linalg.cholesky(Kbb, "Kbb = K(Z, Z) + jitter I")
    A = linalg.solve_lower(Lb, Kbf)  # [M_b, N]
    Phi_w = A @ A.T / s2  # [M_b, M_b]  Lb^-1 Phi Lb^-T
    c = Kbf @ Y / s2  # [M_b, R]
    if has_old:
        Kba = Kuu[:M, M:]  # [M_b, M_a]
        Kaa = linalg.add_jitter(Kuu[M:, M:])  # [M_a, M_a]  current hyperparameters
        P = linalg.solve_lower(Lb, Kba)  # [M_b, M_a]
        PDP = P @ prior.Delta @ P.T  # [M_b, M_b]  Lb^-1 Kba Delta Kab Lb^-T
        Phi_w = Phi_w + PDP
        c = c + Kba @ prior.eta
    Phi_w = linalg.symmetrize(Phi_w)
    LD = linalg.cholesky(np.eye(M) + Phi_w, "D = I + Lb^-1 Phi Lb^-T")
    v = linalg.solve_lower(LD, linalg.solve_lower(Lb, c))  # [M_b, R]
    alpha = linalg.solve_lower_transpose(Lb, linalg.solve_lower_transpose(LD, v))  # [M_b, R]  T^-1 c

    trace_Kff_minus_Qff = float(np.sum(Kff_diag) - np.sum(A**2))
    log_marginal = (
        -0.5 * N * R * (_LOG_2PI + np.log(s2))
        - 0.5 * float(np.sum(Y**2)) / s2
        - 0.5 * R * linalg.logdet_from_cholesky(LD)
        + 0.5 * float(np.sum(v**2))
        - 0.5 * R * trace_Kff_minus_Qff / s2
    )
    if has_old:
        log_marginal += -0.5 * R * (float(np.sum(prior.Delta * Kaa)) - float(np.trace(PDP)))
        log_marginal += prior.constant

    Kbb_inv = linalg.cho_inverse(Lb)  # [M_b, M_b]
    T_inv = linalg.cho_inverse(Lb @ LD)  # [M_b, M_b]  Lb LD is the Cholesky factor of T
    Delta_next = linalg.symmetrize(
        linalg.solve_lower_transpose(Lb, linalg.solve_lower_transpose(Lb, Phi_w).T)
    )  # [M_b, M_b]  Kbb^-1 Phi Kbb^-1

    G = -0.5 * R * T_inv - 0.5 * alpha @ alpha.T  # dL/dT
    H = 2.0 * G + R * Kbb_inv
    residual = Y - Kbf.T @ alpha  # [N, R]
    trace_Tinv_KbfKfb = float(np.sum(linalg.solve_lower(LD, A) ** 2))
    dL_dKuu = np.zeros_like(Kuu)
    dL_dKuu[:M, :M] = linalg.symmetrize(G + 0.5 * R * Kbb_inv - 0.5 * R * Delta_next)
    if has_old:
        dL_dKuu[:M, M:] = H @ Kba @ prior.Delta + alpha @ prior.eta.T  # dL/dKba
        dL_dKuu[M:, M:] = -0.5 * R * prior.Delta  # dL/dKaa
    grad_dict = {
        "dL_dKuu": dL_dKuu,
        "dL_dKbf": (H @ Kbf + alpha @ Y.T) / s2,
        "dL_dKdiag": np.full(N, -0.5 * R / s2),
        "dL_dthetaL": -0.5 * N * R / s2
        + (float(np.sum(residual**2)) + R * trace_Tinv_KbfKfb + R * trace_Kff_minus_Qff) / (2.0 * s2**2),
        "layout": layout,
    }

    posterior = Posterior(
        woodbury_inv=linalg.symmetrize(Kbb_inv - T_inv), woodbury_vector=alpha, K=Kbb, K_chol=Lb
    )
    handoff = Handoff(Kbb=Kbb, Delta=Delta_next, eta=linalg.cho_solve(Lb, c))
    return posterior, log_marginal, grad_dict, handoff


class StreamingVFE(LatentFunctionInference):
    """GPy inference object for :class:`~solar_gp.OSGPR`: calls :func:`streaming_vfe`."""

    def inference(self, kern, X, Y, Z, likelihood, prior=None):
        """See :func:`streaming_vfe`."""
        return streaming_vfe(kern, X, Y, Z, likelihood, prior)
