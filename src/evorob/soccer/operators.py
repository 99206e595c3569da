"""Genetic operations of section 3 on :class:`~evorob.soccer.genome.SelectorGenome`.

- **Global crossover** (Figure 4 (b)): for each module m_i one parameter set
  ``(c_ij, W_ij)`` is drawn at random from each parent and the two are swapped.
  When p_i is learned it is swapped with probability 1/2 (our reading: p_i is
  part of the module's chromosome, Figure 4 (a), but not of a ``j`` pair).
- **Local crossover** (Figure 4 (c)): for each module the two centres closest
  to each other, ``(j*, k*) = argmin_jk ||c1_ij - c2_ik||``, are paired; their
  W's are crossed by two-point crossover on the packed upper triangle and
  their c's (and the p_i, when learned) by BLX-alpha.
- **Mutation**: one element of one c_ij or one W_ij (both triangle halves at
  once, so W stays symmetric) is replaced by a new random value drawn as at
  initialisation. p_i is not mutated (the paper names c and W only).

Every operator returns new genomes and leaves its parents untouched.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from evorob.evolve.genomes.operators import blx_alpha, two_point
from evorob.soccer.genome import DIAGONAL, N_TRIANGLE, SelectorGenome

if TYPE_CHECKING:
    from evorob.soccer.representation import SelectorRepresentation

__all__ = ["closest_centres", "global_crossover", "local_crossover", "replace_element"]


def _copies(a: SelectorGenome, b: SelectorGenome):
    return (
        a.sustain.copy(),
        a.centres.copy(),
        a.weights.copy(),
        b.sustain.copy(),
        b.centres.copy(),
        b.weights.copy(),
    )


def global_crossover(
    a: SelectorGenome, b: SelectorGenome, rng: np.random.Generator, *, learn_sustain: bool
) -> tuple[SelectorGenome, SelectorGenome]:
    """Swap one randomly chosen ``(c, W)`` per module between the parents.

    Args:
        a, b: the parents (same number of centres).
        rng: the generator.
        learn_sustain: also swap each p_i with probability 1/2.

    Returns:
        Two new children.
    """
    pa, ca, wa, pb, cb, wb = _copies(a, b)
    n_modules, n_centres = ca.shape[:2]
    modules = np.arange(n_modules)
    j = rng.integers(0, n_centres, n_modules)
    k = rng.integers(0, n_centres, n_modules)
    ca[modules, j], cb[modules, k] = b.centres[modules, k], a.centres[modules, j]
    wa[modules, j], wb[modules, k] = b.weights[modules, k], a.weights[modules, j]
    if learn_sustain:
        swap = rng.random(n_modules) < 0.5
        pa, pb = np.where(swap, b.sustain, a.sustain), np.where(swap, a.sustain, b.sustain)
    return SelectorGenome(pa, ca, wa), SelectorGenome(pb, cb, wb)


def closest_centres(ca: np.ndarray, cb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(j*, k*)`` per module: the pair of centres of least Euclidean distance.

    Args:
        ca, cb: ``(L, N, n)`` centres of the two parents.

    Returns:
        Two ``(L,)`` index arrays.
    """
    dist = np.linalg.norm(ca[:, :, None, :] - cb[:, None, :, :], axis=-1)  # (L, N, N)
    flat = dist.reshape(len(ca), -1).argmin(axis=1)
    return np.divmod(flat, ca.shape[1])


def local_crossover(
    a: SelectorGenome,
    b: SelectorGenome,
    rng: np.random.Generator,
    *,
    alpha: float = 0.5,
    learn_sustain: bool,
) -> tuple[SelectorGenome, SelectorGenome]:
    """Cross the nearest centres: two-point on W, BLX-alpha on c (and p).

    Args:
        a, b: the parents.
        rng: the generator.
        alpha: BLX-alpha's extension on each side of the parents' interval.
        learn_sustain: also cross p_i (BLX-alpha, clipped to [0, 1]).

    Returns:
        Two new children.
    """
    pa, ca, wa, pb, cb, wb = _copies(a, b)
    modules = np.arange(len(ca))
    j, k = closest_centres(a.centres, b.centres)
    w1, w2 = two_point(a.weights[modules, j], b.weights[modules, k], rng)
    wa[modules, j], wb[modules, k] = w1, w2
    c1, c2 = blx_alpha(a.centres[modules, j], b.centres[modules, k], rng, alpha=alpha)
    ca[modules, j], cb[modules, k] = c1, c2
    if learn_sustain:
        p1, p2 = blx_alpha(a.sustain[None], b.sustain[None], rng, alpha=alpha, low=0.0, high=1.0)
        pa, pb = p1[0], p2[0]
    return SelectorGenome(pa, ca, wa), SelectorGenome(pb, cb, wb)


def replace_element(
    genome: SelectorGenome, representation: SelectorRepresentation, rng: np.random.Generator
) -> SelectorGenome:
    """Mutation: one element of one c_ij or W_ij gets a new random value.

    The element is uniform over the 12 + 78 free numbers of a uniformly chosen
    (module, centre); its new value is drawn as at initialisation.
    """
    centres = genome.centres.copy()
    weights = genome.weights.copy()
    n_modules, n_centres, n = centres.shape
    i = rng.integers(n_modules)
    j = rng.integers(n_centres)
    e = rng.integers(n + N_TRIANGLE)
    if e < n:
        centres[i, j, e] = representation.random_value("c", (), rng)
    else:
        t = e - n
        kind = "diag" if t in DIAGONAL else "off"
        weights[i, j, t] = representation.random_value(kind, (), rng)
    return SelectorGenome(genome.sustain, centres, weights)
