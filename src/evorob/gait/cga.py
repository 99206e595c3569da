"""The cyclic GA of the first increment: representation and problem for one leg.

:class:`LegCycleRepresentation` is the engine's
:class:`~evorob.evolve.genomes.base.Representation` for leg-cycle
chromosomes. Its :meth:`~LegCycleRepresentation.vary` does what section 3.2
describes, pair by pair: crossover (tail single-point plus circular two-point,
or gene-by-gene), then one of the two mutations chosen at random, then
gene-by-gene evaluation of one or two of the children. Gene-by-gene
evaluation runs the leg model, so the representation holds the leg (the
engine's variation step knows nothing of fitness).

:class:`LegCycleProblem` scores a batch of chromosomes on the leg model with
:func:`~evorob.gait.leg_fitness.leg_fitness_batch`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from evorob.evolve.genomes.base import Representation
from evorob.evolve.problem import Evaluation, Problem
from evorob.gait.calibration import LEG_NAMES, HexapodCalibration
from evorob.gait.chromosome import LegCycleLayout, describe_leg_cycle
from evorob.gait.gene_eval import gene_by_gene
from evorob.gait.leg_fitness import MEASURES, LegFitness, leg_fitness_batch
from evorob.gait.operators import gene_by_gene_crossover, random_genes

__all__ = ["CGARates", "LegCycleProblem", "LegCycleRepresentation", "LegModel"]


@dataclass(frozen=True)
class LegModel:
    """One leg's calibration as arrays for compiled code.

    Attributes:
        name: leg name (L1..R3).
        tables: ``(2, 13)`` positions (mm), horizontal then vertical servo.
        stops: ``(2, 2)`` end-stop pulses.
        rates: ``(2,)`` speed limits (pulse units per 25 ms).
        rest: ``(2,)`` rest pulses.
    """

    name: str
    tables: np.ndarray
    stops: np.ndarray
    rates: np.ndarray
    rest: np.ndarray

    @classmethod
    def from_calibration(cls, calibration: HexapodCalibration, leg: int | str) -> LegModel:
        """Leg ``leg`` (index or name) of a hexapod calibration.

        Raises:
            ValueError: unknown leg name.
        """
        i = LEG_NAMES.index(leg) if isinstance(leg, str) else int(leg)
        return cls(
            LEG_NAMES[i],
            np.ascontiguousarray(calibration.tables()[i]),
            np.ascontiguousarray(calibration.stops()[i]),
            np.ascontiguousarray(calibration.rates()[i]),
            np.ascontiguousarray(calibration.rest()[i]),
        )

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.tables, self.stops, self.rates, self.rest


@dataclass(frozen=True)
class CGARates:
    """Operator rates of the cyclic GA (the paper gives none; ours).

    Attributes:
        crossover: probability a pair is crossed at all.
        gene_crossover: of the crossed pairs, the fraction crossed gene by gene
            (the rest: tail single-point plus circular two-point).
        bit_level: in gene-by-gene crossover, probability a gene's cut falls
            inside a member's bits rather than between members.
        gene_replacement: per gene, in the gene-replacement mutation.
        bit_flip: per gene member, in the bit-flip mutation.
        gene_by_gene: gene-by-gene evaluation on one or two children per
            generation (section 3.2); False turns it off.
    """

    crossover: float = 0.9
    gene_crossover: float = 0.3
    bit_level: float = 0.5
    gene_replacement: float = 0.06
    bit_flip: float = 0.04
    gene_by_gene: bool = True

    def __post_init__(self) -> None:
        for name in ("crossover", "gene_crossover", "bit_level", "gene_replacement", "bit_flip"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {value}")


@numba.njit(cache=True)
def _vary_arithmetic(
    parents,
    n_tail,
    cut,
    arc_i,
    arc_j,
    g1,
    g2,
    u_cross,
    u_by_gene,
    rates,
    u_hit,
    u_fresh,
    u_flip,
    u_which,
    u_replace,
    bits,
):
    """The arithmetic of :meth:`LegCycleRepresentation.vary` once its draws are made.

    What :func:`~evorob.gait.operators.tail_one_point`,
    :func:`~evorob.gait.operators.circular_two_point`, the choice between
    them and the gene-by-gene children ``g1``/``g2``,
    :func:`~evorob.gait.operators.gene_replacement`,
    :func:`~evorob.gait.operators.bit_flip` and the choice between the two
    mutations compute from the same draws, in one pass (``rates``: crossover,
    gene crossover, gene replacement, bit flip). ``arc_j`` is the second
    gap's draw before it skips the first (empty: a cycle of under 2 genes).
    """
    n, genes, members = parents.shape
    m = n // 2
    cycle = genes - n_tail
    out = np.empty_like(parents)
    s1 = np.empty((genes, members), dtype=parents.dtype)
    s2 = np.empty((genes, members), dtype=parents.dtype)
    for p in range(m):
        a = parents[2 * p]
        b = parents[2 * p + 1]
        # Tail: genes cut..n_tail-1 swapped.
        for g in range(genes):
            swap = n_tail > 0 and g >= cut[p] and g < n_tail
            for k in range(members):
                s1[g, k] = b[g, k] if swap else a[g, k]
                s2[g, k] = a[g, k] if swap else b[g, k]
        # Cycle: the arc from gap i clockwise to gap j swapped.
        if len(arc_j):
            i = arc_i[p]
            j = arc_j[p] + (1 if arc_j[p] >= i else 0)
            # Non-negative remainders, as numpy's % gives.
            span = ((j - i) % cycle + cycle) % cycle
            for c in range(cycle):
                if ((c - i) % cycle + cycle) % cycle < span:
                    g = n_tail + c
                    for k in range(members):
                        x = s1[g, k]
                        s1[g, k] = s2[g, k]
                        s2[g, k] = x
        crossed = u_cross[p] < rates[0]
        by_gene = u_by_gene[p] < rates[1]
        for g in range(genes):
            for k in range(members):
                if not crossed:
                    out[2 * p, g, k] = a[g, k]
                    out[2 * p + 1, g, k] = b[g, k]
                elif by_gene:
                    out[2 * p, g, k] = g1[p, g, k]
                    out[2 * p + 1, g, k] = g2[p, g, k]
                else:
                    out[2 * p, g, k] = s1[g, k]
                    out[2 * p + 1, g, k] = s2[g, k]
    if n % 2:
        out[n - 1] = parents[n - 1]
    # Section 3.2: one of the two mutations, chosen at random after recombination.
    for c in range(n):
        replace = u_replace[c] < 0.5
        for g in range(genes):
            hit = u_hit[c, g] < rates[2]
            for k in range(members):
                x = out[c, g, k]
                w = bits[g, k]
                if replace:
                    if hit:
                        out[c, g, k] = np.int64(np.floor(u_fresh[c, g, k] * np.float64(1 << w)))
                elif u_flip[c, g, k] < rates[3] and w > 0:
                    q = np.int64(np.floor(u_which[c, g, k] * np.float64(max(w, 1))))
                    out[c, g, k] = x ^ (np.int64(1) << q)
    return out


class LegCycleRepresentation(Representation):
    """Leg-cycle chromosomes (``(n, genes, 3)`` int64) and the CGA's variation.

    Args:
        leg: the leg model, for gene-by-gene evaluation.
        fitness: the leg fitness (gene-by-gene evaluation keeps a change only
            if this fitness does not fall).
        layout: chromosome shape.
        rates: operator rates.
    """

    def __init__(
        self,
        leg: LegModel,
        fitness: LegFitness,
        layout: LegCycleLayout | None = None,
        rates: CGARates | None = None,
    ) -> None:
        self.leg = leg
        self.fitness = fitness
        self.layout = layout or LegCycleLayout()
        self.rates = rates or CGARates()
        self._bits = self.layout.bits
        self._params = fitness.params()

    def initial(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` random chromosomes."""
        return random_genes((n,), self._bits, rng)

    def vary(self, parents: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Crossover, mutation and gene-by-gene evaluation (section 3.2)."""
        parents = np.ascontiguousarray(parents, dtype=np.int64)
        n, genes, _ = parents.shape
        r = self.rates
        nt = self.layout.tail_genes
        m = n // 2
        cycle = genes - nt
        a, b = parents[0 : 2 * m : 2], parents[1 : 2 * m : 2]
        # The draws of the operators, in their order (see operators.py):
        # tail_one_point, circular_two_point, gene_by_gene_crossover, the
        # choice of crossover, gene_replacement, bit_flip, the choice of
        # mutation. The arithmetic on them is compiled (_vary_arithmetic).
        cut = rng.integers(0, nt + 1, size=(m, 1)).ravel() if nt else np.zeros(m, np.int64)
        if cycle >= 2:
            arc_i = rng.integers(0, cycle, size=m)
            arc_j = rng.integers(0, cycle - 1, size=m)
        else:
            arc_i = arc_j = np.zeros(0, np.int64)
        g1, g2 = gene_by_gene_crossover(a, b, self._bits, rng, r.bit_level)
        u_cross = rng.random(m)
        u_by_gene = rng.random(m)
        u_hit = rng.random((n, genes))
        u_fresh = rng.random((n, *self._bits.shape))
        u_flip = rng.random(parents.shape)
        u_which = rng.random(parents.shape)
        u_replace = rng.random(n)
        rates = np.array([r.crossover, r.gene_crossover, r.gene_replacement, r.bit_flip])
        children = _vary_arithmetic(
            parents,
            nt,
            cut,
            arc_i,
            arc_j,
            np.ascontiguousarray(g1),
            np.ascontiguousarray(g2),
            u_cross,
            u_by_gene,
            rates,
            u_hit,
            u_fresh,
            u_flip,
            u_which,
            u_replace,
            np.ascontiguousarray(self._bits, dtype=np.int64),
        )
        if r.gene_by_gene and n:
            tables, stops, rates, rest = self.leg.arrays()
            for i in rng.choice(n, size=min(n, int(rng.integers(1, 3))), replace=False):
                children[i] = gene_by_gene(
                    children[i], nt, tables, stops, rates, rest, self._params
                )
        return children

    def describe(self, genome: Any) -> str:
        return describe_leg_cycle(np.asarray(genome), self.layout)

    def to_json(self, genome: Any) -> Any:
        return np.asarray(genome, dtype=np.int64).tolist()

    def from_json(self, data: Any) -> np.ndarray:
        return self.layout.check(np.asarray(data))


class LegCycleProblem(Problem):
    """Leg fitness of leg-cycle chromosomes on one leg's model (maximised).

    Measures: ``forward`` (mm over the run), ``down`` (fraction of pulses on
    the ground), ``roughness`` (mm), ``length`` (pulses per cycle).
    """

    maximize = True

    def __init__(
        self, leg: LegModel, fitness: LegFitness, layout: LegCycleLayout | None = None
    ) -> None:
        self.leg = leg
        self.fitness = fitness
        self.layout = layout or LegCycleLayout()
        self._params = fitness.params()

    def evaluate(self, genomes, seeds) -> Evaluation:
        pop = np.ascontiguousarray(np.asarray(genomes, dtype=np.int64))
        pop = pop.reshape(-1, self.layout.genes, 3)
        out = leg_fitness_batch(pop, self.layout.tail_genes, *self.leg.arrays(), self._params)
        return Evaluation(out[:, 0], {name: out[:, k] for k, name in enumerate(MEASURES) if k})
