"""``PairReservoir``: a uniform sample of the pairs each local model has learned, of bounded size.

Each model keeps at most ``size`` of its pairs, drawn uniformly from all it has received by reservoir
sampling (Vitter's algorithm R): the t-th pair replaces a kept one, chosen uniformly, with probability
``size / t``. The samples are what the mixture's fallback share is scored on (see
:mod:`solar_gp.local.fallback_share`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class PairReservoir:
    """Kept pairs of every local model; immutable (read-only copies of the arrays given).

    :param inputs: the kept inputs, ``[S, d]``
    :param outputs: the kept outputs, ``[S, R]``
    :param owners: the local model each kept pair belongs to, ``[S]``
    :param seen: the number of pairs each model has offered to the reservoir, ``[K]``
    :param size: most pairs kept per model
    """

    inputs: np.ndarray
    outputs: np.ndarray
    owners: np.ndarray
    seen: np.ndarray
    size: int

    def __post_init__(self):
        inputs, outputs = np.array(self.inputs, dtype=float), np.array(self.outputs, dtype=float)
        owners, seen = np.array(self.owners, dtype=np.int64), np.array(self.seen, dtype=np.int64)
        if inputs.ndim != 2 or outputs.ndim != 2 or owners.ndim != 1 or seen.ndim != 1:
            raise ValueError("a reservoir's inputs and outputs must be 2-D, its owners and seen counts 1-D")
        if not inputs.shape[0] == outputs.shape[0] == owners.shape[0]:
            raise ValueError(
                f"{inputs.shape[0]} inputs, {outputs.shape[0]} outputs and {owners.shape[0]} owners "
                "in a reservoir"
            )
        if not (np.all(np.isfinite(inputs)) and np.all(np.isfinite(outputs))):
            raise ValueError("a reservoir's pairs must be finite")
        if np.any((owners < 0) | (owners >= seen.shape[0])):
            raise ValueError(f"a reservoir's owners must be model indices below {seen.shape[0]}")
        if int(self.size) != self.size or self.size < 1:
            raise ValueError(f"a reservoir's size must be a positive integer, got {self.size!r}")
        kept = np.bincount(owners, minlength=seen.shape[0])
        if np.any(kept > np.minimum(seen, self.size)):
            raise ValueError("a reservoir keeps more pairs of a model than it has seen, or than its size")
        for value in (inputs, outputs, owners, seen):
            value.flags.writeable = False
        object.__setattr__(self, "inputs", inputs)
        object.__setattr__(self, "outputs", outputs)
        object.__setattr__(self, "owners", owners)
        object.__setattr__(self, "seen", seen)
        object.__setattr__(self, "size", int(self.size))

    @classmethod
    def empty(cls, input_dim: int, output_dim: int, size: int, num_models: int = 0) -> PairReservoir:
        """A reservoir holding no pair, for pairs of ``input_dim`` inputs and ``output_dim`` outputs, of
        ``num_models`` models that have offered none yet."""
        return cls(
            np.empty((0, input_dim)),
            np.empty((0, output_dim)),
            np.empty(0, int),
            np.zeros(num_models, int),
            size,
        )

    @property
    def num_models(self) -> int:
        """The number of models the reservoir has counts for."""
        return self.seen.shape[0]

    def pairs(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``(X [S_k, d], Y [S_k, R])``: the kept pairs of model k (none for a model it has not seen)."""
        mine = self.owners == k
        return self.inputs[mine], self.outputs[mine]

    def offered(self, X: np.ndarray, Y: np.ndarray, k: int, rng: np.random.Generator) -> PairReservoir:
        """The reservoir once model k (an existing one or the next new one) has received the pairs
        ``(X [N, d], Y [N, R])`` in order; ``self`` is unchanged."""
        if not 0 <= k <= self.num_models:
            raise ValueError(f"model {k} is neither one of the reservoir's {self.num_models} nor the next")
        seen = np.append(self.seen, 0) if k == self.num_models else self.seen.copy()
        slots = list(np.flatnonzero(self.owners == k))
        inputs, outputs, owners = self.inputs.copy(), self.outputs.copy(), self.owners
        new_inputs, new_outputs = [], []
        for x, y in zip(X, Y):
            seen[k] += 1
            if len(slots) + len(new_inputs) < self.size:
                new_inputs.append(x)
                new_outputs.append(y)
                continue
            j = int(rng.integers(seen[k]))
            if j < self.size:
                kept = j - len(slots)
                if kept < 0:
                    inputs[slots[j]], outputs[slots[j]] = x, y
                else:
                    new_inputs[kept], new_outputs[kept] = x, y
        if new_inputs:
            inputs = np.vstack([inputs, new_inputs])
            outputs = np.vstack([outputs, new_outputs])
            owners = np.append(owners, np.full(len(new_inputs), k))
        return PairReservoir(inputs, outputs, owners, seen, self.size)
