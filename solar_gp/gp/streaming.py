"""``StreamingPrior``: the frozen summary of an old posterior q(a) handed to the next streaming model.

Bui, Nguyen & Turner (2017) need the old approximate posterior ``q(a) = N(m_a, S_a)`` at the old
inducing inputs ``Z_a`` only through its natural parameters relative to the old prior ``Ka'``:

    Delta = S_a^-1 - Ka'^-1        [M_a, M_a], positive semi-definite
    eta   = S_a^-1 m_a             [M_a, R]

plus a constant of the bound. Carrying these (never ``S_a`` from a noisy prediction plus jitter, see
docs/maths.md) keeps ``Kba Delta Kab`` PSD under any new hyperparameters.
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

    def mean_and_covariance(self) -> tuple[np.ndarray, np.ndarray]:
        """``(m_a [M_a, R], S_a [M_a, M_a])`` of q(a); for inspection and tests, never the hot path."""
        La, LE = self._factors()
        B = linalg.solve_lower(LE, La.T)
        S = B.T @ B
        return S @ self.eta, S
