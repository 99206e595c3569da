"""The chromosome of section 3: (p_i, c_ij, W_ij) for every module, and its representation.

A :class:`SelectorGenome` holds, for the L = 11 modules and N centres each:

- ``sustain``: ``(L,)`` p_i, the termination constraint's probability to go on;
- ``centres``: ``(L, N, n)`` c_ij, with n = 12 features;
- ``weights``: ``(L, N, n (n + 1) / 2)`` the upper triangles (row by row) of
  the symmetric W_ij, so that every stored number is one free parameter and
  crossover and mutation keep W_ij symmetric.

:class:`~evorob.soccer.representation.SelectorRepresentation` is the engine's
representation of it (random genomes, offspring by the operators of
:mod:`evorob.soccer.operators`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evorob.soccer.cameras import N_FEATURES
from evorob.soccer.modules import N_MODULES

__all__ = ["DIAGONAL", "N_TRIANGLE", "SelectorGenome", "pack", "stack", "unpack"]

N_TRIANGLE = N_FEATURES * (N_FEATURES + 1) // 2
_ROWS, _COLS = np.triu_indices(N_FEATURES)
DIAGONAL = np.flatnonzero(_ROWS == _COLS)


def unpack(weights: np.ndarray) -> np.ndarray:
    """Symmetric matrices from packed upper triangles: ``(..., 78) -> (..., 12, 12)``."""
    weights = np.asarray(weights, dtype=np.float64)
    full = np.zeros((*weights.shape[:-1], N_FEATURES, N_FEATURES))
    full[..., _ROWS, _COLS] = weights
    full[..., _COLS, _ROWS] = weights
    return full


def pack(matrices: np.ndarray) -> np.ndarray:
    """Upper triangles of symmetric matrices: ``(..., 12, 12) -> (..., 78)``."""
    return np.asarray(matrices, dtype=np.float64)[..., _ROWS, _COLS].copy()


@dataclass(frozen=True, eq=False)
class SelectorGenome:
    """One individual: the parameters of every module's value function and p_i.

    Attributes:
        sustain: ``(L,)`` p_i in [0, 1].
        centres: ``(L, N, 12)`` c_ij.
        weights: ``(L, N, 78)`` packed W_ij.
    """

    sustain: np.ndarray
    centres: np.ndarray
    weights: np.ndarray

    def __post_init__(self) -> None:
        for name in ("sustain", "centres", "weights"):
            value = np.array(getattr(self, name), dtype=np.float64)
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        n = self.centres.shape[1] if self.centres.ndim == 3 else -1
        if (
            self.sustain.shape != (N_MODULES,)
            or self.centres.shape != (N_MODULES, n, N_FEATURES)
            or self.weights.shape != (N_MODULES, n, N_TRIANGLE)
        ):
            raise ValueError(
                f"genome shapes must be ({N_MODULES},), ({N_MODULES}, N, {N_FEATURES}) and "
                f"({N_MODULES}, N, {N_TRIANGLE}); got {self.sustain.shape}, "
                f"{self.centres.shape}, {self.weights.shape}"
            )

    @property
    def n_centres(self) -> int:
        return self.centres.shape[1]

    def matrices(self) -> np.ndarray:
        """``(L, N, 12, 12)`` the symmetric W_ij."""
        return unpack(self.weights)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SelectorGenome):
            return NotImplemented
        return (
            np.array_equal(self.sustain, other.sustain)
            and np.array_equal(self.centres, other.centres)
            and np.array_equal(self.weights, other.weights)
        )

    __hash__ = None  # type: ignore[assignment]


def stack(genomes: list[SelectorGenome]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(G, L)``, ``(G, L, N, 12)``, ``(G, L, N, 78)`` arrays of a list of genomes."""
    return (
        np.stack([g.sustain for g in genomes]),
        np.stack([g.centres for g in genomes]),
        np.stack([g.weights for g in genomes]),
    )
