"""``StreamingPrior``: the frozen summary of an old posterior q(a) handed to the next streaming model.

Bui, Nguyen & Turner (2017) need the old approximate posterior ``q(a) = N(m_a, S_a)`` at the old
inducing inputs ``Z_a`` only through its natural parameters relative to the old prior ``Ka'``:

    Delta = S_a^-1 - Ka'^-1        [M_a, M_a], positive semi-definite
    eta   = S_a^-1 m_a             [M_a, R]

plus a constant of the bound. Carrying these (never ``S_a`` from a noisy prediction plus jitter, see
docs/maths.md) keeps ``Kba Delta Kab`` PSD under any new hyperparameters.

:meth:`StreamingPrior.marginal` restricts q(a) to a subset ``s`` of the old inducing inputs: the exact
marginal ``q(a_s) = N(m_s, S_ss)``, again as natural parameters relative to ``K_ss``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import linalg


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float, copy=True)
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class StreamingPrior:
    """The old posterior q(a), frozen: plain read-only arrays, picklable, cheap to send between processes.

    :param Z: [M_a, d] old inducing inputs.
    :param Kaa: [M_a, M_a] old prior covariance ``K_old(Z_a, Z_a) + jitter I`` (old hyperparameters).
    :param Delta: [M_a, M_a] ``S_a^-1 - Kaa^-1``, symmetric PSD.
    :param eta: [M_a, R] ``S_a^-1 m_a``.
    """

    Z: np.ndarray
    Kaa: np.ndarray
    Delta: np.ndarray
    eta: np.ndarray
    constant: float = field(init=False)

    def __post_init__(self):
        Z, Kaa, Delta, eta = (_frozen(a) for a in (self.Z, self.Kaa, self.Delta, self.eta))
        M = Z.shape[0] if Z.ndim == 2 else -1
        if Z.ndim != 2:
            raise ValueError(f"StreamingPrior.Z must be 2-D [M_a, d], got shape {Z.shape}")
        for name, array, shape in (("Kaa", Kaa, (M, M)), ("Delta", Delta, (M, M))):
            if array.shape != shape:
                raise ValueError(f"StreamingPrior.{name} must have shape {shape}, got {array.shape}")
        if eta.ndim != 2 or eta.shape[0] != M:
            raise ValueError(f"StreamingPrior.eta must have shape ({M}, R), got {eta.shape}")
        for name, array in (("Z", Z), ("Kaa", Kaa), ("Delta", Delta), ("eta", eta)):
            if not np.all(np.isfinite(array)):
                raise ValueError(f"StreamingPrior.{name} contains NaN or infinite values")
            object.__setattr__(self, name, array)
        object.__setattr__(self, "constant", self._bound_constant())

    def __reduce__(self):
        """Pickle as the constructor call, so a loaded prior is validated and read-only again."""
        return (StreamingPrior, (self.Z, self.Kaa, self.Delta, self.eta))

    @classmethod
    def uninformative(cls, Z: np.ndarray, Kaa: np.ndarray, output_dim: int) -> StreamingPrior:
        """q(a) equal to the old prior (Delta = 0, eta = 0): the next bound is Titsias' bound."""
        M = np.shape(Z)[0]
        return cls(Z=Z, Kaa=Kaa, Delta=np.zeros((M, M)), eta=np.zeros((M, output_dim)))

    @property
    def num_inducing(self) -> int:
        """M_a, the number of old inducing inputs."""
        return self.Z.shape[0]

    @property
    def input_dim(self) -> int:
        """d, the input dimension."""
        return self.Z.shape[1]

    @property
    def output_dim(self) -> int:
        """R, the number of output columns."""
        return self.eta.shape[1]

    def _factors(self) -> tuple[np.ndarray, np.ndarray]:
        """La = chol(Kaa) and LE = chol(I + La' Delta La), so that S_a = La E^-1 La'."""
        La = linalg.cholesky(self.Kaa, "old prior covariance Kaa")
        E = np.eye(self.num_inducing) + linalg.symmetrize(La.T @ self.Delta @ La)
        return La, linalg.cholesky(E, "I + La' Delta La")

    def _bound_constant(self) -> float:
        """The frozen term of the next bound: ``-1/2 tr(eta' S_a eta) + R/2 log|I + Kaa Delta|``."""
        if self.num_inducing == 0:
            return 0.0
        La, LE = self._factors()
        v = linalg.solve_lower(LE, La.T @ self.eta)
        return -0.5 * float(np.sum(v**2)) + 0.5 * self.output_dim * linalg.logdet_from_cholesky(LE)

    def marginal(self, indices) -> StreamingPrior:
        """The exact marginal of q(a) on the old inducing inputs ``Z[indices]``, as a prior of its own.

        With ``a = [a_s; a_r]``, ``q(a) ∝ p(a) t(a)``, ``t(a) = exp(-a' Delta a / 2 + eta' a)``, the
        marginal is ``q(a_s) ∝ p(a_s) t_s(a_s)`` where ``t_s`` integrates ``t`` over the prior conditional
        ``a_r | a_s ~ N(A a_s, C)``, ``A = K_rs K_ss^-1``, ``C = K_rr - K_rs K_ss^-1 K_sr``. With
        ``H = [I; A]`` (rows in the order s, r), ``Q = C^-1 + Delta_rr`` and ``J`` selecting the r rows::

            Delta_s = H' (Delta - Delta J Q^-1 J' Delta) H        eta_s = H' (eta - Delta J Q^-1 J' eta)

        ``Delta - Delta J Q^-1 J' Delta = (Delta^-1 + J C J')^-1`` is PSD, so ``Delta_s`` is PSD and
        equals ``S_ss^-1 - K_ss^-1`` without either inverse being formed. ``Q^-1 = Lc (I + Lc' Delta_rr
        Lc)^-1 Lc'`` with ``Lc = chol(C)``, so only Cholesky factors of PD matrices are taken.

        :param indices: [M_s] distinct indices into the rows of :attr:`Z` (at least one).
        :returns: a StreamingPrior on ``Z[indices]`` with ``Kaa[indices][:, indices]``.
        """
        s = np.asarray(indices, dtype=np.intp).reshape(-1)
        if s.size == 0 or np.unique(s).size != s.size or s.min() < 0 or s.max() >= self.num_inducing:
            raise ValueError(
                f"indices must be distinct row indices in [0, {self.num_inducing}), at least one; got {s!r}"
            )
        r = np.setdiff1d(np.arange(self.num_inducing), s)
        Kss = self.Kaa[np.ix_(s, s)]
        if r.size == 0:
            return StreamingPrior(Z=self.Z[s], Kaa=Kss, Delta=self.Delta[np.ix_(s, s)], eta=self.eta[s])
        Ls = linalg.cholesky(Kss, "Kss, the old prior covariance on the kept inducing inputs")
        A = linalg.cho_solve(Ls, self.Kaa[np.ix_(s, r)]).T  # [M_r, M_s]  K_rs K_ss^-1
        C = linalg.symmetrize(self.Kaa[np.ix_(r, r)] - A @ self.Kaa[np.ix_(s, r)])
        Lc = linalg.cholesky(C, "C, the prior covariance of the dropped inducing inputs given the kept")
        order = np.concatenate([s, r])
        Delta = self.Delta[np.ix_(order, order)]
        eta = self.eta[order]
        Delta_r = Delta[:, s.size :]  # [M_a, M_r]  Delta J
        LF = linalg.cholesky(
            np.eye(r.size) + linalg.symmetrize(Lc.T @ Delta[s.size :, s.size :] @ Lc),
            "I + Lc' Delta_rr Lc",
        )
        B = linalg.solve_lower(LF, Lc.T @ Delta_r.T)  # [M_r, M_a], B' B = Delta J Q^-1 J' Delta
        Delta_t = linalg.symmetrize(Delta - B.T @ B)
        eta_t = eta - B.T @ linalg.solve_lower(LF, Lc.T @ eta[s.size :])
        H = np.vstack([np.eye(s.size), A])  # [M_a, M_s]
        return StreamingPrior(
            Z=self.Z[s], Kaa=Kss, Delta=linalg.symmetrize(H.T @ Delta_t @ H), eta=H.T @ eta_t
        )

    def mean_and_covariance(self) -> tuple[np.ndarray, np.ndarray]:
        """``(m_a [M_a, R], S_a [M_a, M_a])`` of q(a); for inspection and tests, never the hot path."""
        La, LE = self._factors()
        B = linalg.solve_lower(LE, La.T)
        S = B.T @ B
        return S @ self.eta, S
