"""The compiled variation of the CGA gives the children of the operators composed one by one."""

from __future__ import annotations

import numpy as np
import pytest

from evorob.gait.calibration import HexapodCalibration
from evorob.gait.cga import CGARates, LegCycleRepresentation, LegModel
from evorob.gait.chromosome import LegCycleLayout
from evorob.gait.gene_eval import gene_by_gene
from evorob.gait.leg_fitness import LegFitness
from evorob.gait.operators import (
    bit_flip,
    circular_two_point,
    gene_by_gene_crossover,
    gene_replacement,
    tail_one_point,
)


def reference_vary(rep: LegCycleRepresentation, parents: np.ndarray, rng) -> np.ndarray:
    """Section 3.2 with the operators of operators.py, one after another."""
    parents = np.asarray(parents, dtype=np.int64)
    n = len(parents)
    r = rep.rates
    nt = rep.layout.tail_genes
    bits = rep.layout.bits
    m = n // 2
    a, b = parents[0 : 2 * m : 2], parents[1 : 2 * m : 2]
    s1, s2 = tail_one_point(a, b, nt, rng)
    s1, s2 = circular_two_point(s1, s2, nt, rng)
    g1, g2 = gene_by_gene_crossover(a, b, bits, rng, r.bit_level)
    cross = (rng.random(m) < r.crossover)[:, None, None]
    by_gene = (rng.random(m) < r.gene_crossover)[:, None, None]
    c1 = np.where(cross, np.where(by_gene, g1, s1), a)
    c2 = np.where(cross, np.where(by_gene, g2, s2), b)
    children = np.empty((2 * m, *parents.shape[1:]), dtype=np.int64)
    children[0::2], children[1::2] = c1, c2
    if n % 2:
        children = np.concatenate([children, parents[-1:]], axis=0)
    replaced = gene_replacement(children, bits, r.gene_replacement, rng)
    flipped = bit_flip(children, bits, r.bit_flip, rng)
    use_replace = (rng.random(n) < 0.5)[:, None, None]
    children = np.where(use_replace, replaced, flipped)
    if r.gene_by_gene and n:
        tables, stops, rates, rest = rep.leg.arrays()
        for i in rng.choice(n, size=min(n, int(rng.integers(1, 3))), replace=False):
            children[i] = gene_by_gene(
                children[i], nt, tables, stops, rates, rest, rep.fitness.params()
            )
    return children


LAYOUTS = [LegCycleLayout(), LegCycleLayout(tail_genes=0), LegCycleLayout(cycle_genes=1)]
RATES = [
    CGARates(),
    CGARates(crossover=1.0, gene_crossover=0.0, gene_replacement=0.5, bit_flip=0.5),
    CGARates(crossover=1.0, gene_crossover=1.0, bit_level=1.0, gene_by_gene=False),
    CGARates(crossover=0.0, gene_replacement=0.0, bit_flip=1.0),
]


@pytest.mark.parametrize("layout", LAYOUTS, ids=["default", "no-tail", "one-cycle-gene"])
@pytest.mark.parametrize("rates", RATES, ids=["paper", "tail-cross", "gene-cross", "flip-all"])
def test_compiled_vary_gives_the_composed_operators_children(layout, rates):
    cal = HexapodCalibration.generate(np.random.default_rng(4))
    rep = LegCycleRepresentation(LegModel.from_calibration(cal, 2), LegFitness(), layout, rates)
    for seed, n in enumerate([1, 2, 5, 63, 64]):
        parents = rep.initial(n, np.random.default_rng(100 + seed))
        fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
        assert np.array_equal(rep.vary(parents, fast), reference_vary(rep, parents, slow))
        # Both consumed the same draws.
        assert fast.random() == slow.random()
