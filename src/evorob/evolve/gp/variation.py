"""Variation of typed multi-branch programs: crossover, mutation, reproduction.

All operators are pure: they return new programs (or the parent itself,
which is immutable) and never modify their arguments.

- **Subtree crossover** (Koza 1992, 6.4) picks one branch, the same in both
  parents, a point in the first parent (an internal node with probability
  ``internal_bias``, 0.9 as in Koza, else a leaf), then a point of the same
  return type in the second, and swaps the two subtrees. Restricting
  crossover to one branch and to matching types is Koza's "structure
  preserving crossover" for programs with several branches.
- **Subtree mutation** replaces a random subtree by a new grow tree of the
  same type (at most ``mutation_depth`` deep).
- **Point mutation** replaces one node by another primitive of the same
  signature (or draws a new constant).
- **Reproduction** copies the parent.

An offspring that breaks the depth limit (Koza: 17) or the node cap is
replaced by its parent, as in Koza; before that an operator retries new
points up to ``tries`` times.

The operators run as compiled code (numba) on the prefix arrays and draw
from the caller's ``numpy.random.Generator`` itself (see
:mod:`evorob.evolve.gp.generate`): a whole generation's offspring are made
in one call, with the draws, in the order, of the Python operators they
replaced, so a seed gives the offspring it gave before
(``tests/evolve/gp/test_gp_compiled_ops.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba as nb
import numpy as np

from evorob.errors import ConfigError
from evorob.evolve.gp.architecture import Architecture
from evorob.evolve.gp.generate import _grown, below, draw_value, grow_tree, operator_tables
from evorob.evolve.gp.program import Program, Tree, pack, subtree_ends, tree_depths

__all__ = ["Variation", "crossover", "point_mutation", "subtree_mutation"]


@dataclass(frozen=True)
class Variation:
    """Rates and limits of the variation operators (Koza's defaults).

    Attributes:
        crossover: share of offspring made by subtree crossover (0.9).
        reproduction: share copied unchanged (0.1).
        subtree_mutation: share made by subtree mutation (0).
        point_mutation: share made by point mutation (0).
        max_depth: depth limit of each branch (17; a lone terminal has depth 0).
        max_nodes: node cap of a whole program (None: none).
        internal_bias: probability that a crossover point is an internal node (0.9).
        mutation_depth: depth limit of the subtrees that mutation grows (4).
        tries: new points tried before an over-limit offspring is replaced
            by its parent.

    The four shares are normalised to sum to 1.
    """

    crossover: float = 0.9
    reproduction: float = 0.1
    subtree_mutation: float = 0.0
    point_mutation: float = 0.0
    max_depth: int = 17
    max_nodes: int | None = None
    internal_bias: float = 0.9
    mutation_depth: int = 4
    tries: int = 5

    def __post_init__(self) -> None:
        rates = self.rates
        if min(rates) < 0 or sum(rates) <= 0:
            raise ConfigError(f"variation rates must be >= 0 with a positive sum, got {rates}")
        if self.max_depth < 0 or (self.max_nodes is not None and self.max_nodes < 1):
            raise ConfigError("max_depth must be >= 0 and max_nodes >= 1")
        if not 0.0 <= self.internal_bias <= 1.0:
            raise ConfigError(f"internal_bias must be in [0, 1], got {self.internal_bias}")
        if self.mutation_depth < 0 or self.tries < 1:
            raise ConfigError("mutation_depth must be >= 0 and tries >= 1")

    @property
    def rates(self) -> tuple[float, float, float, float]:
        return (self.crossover, self.reproduction, self.subtree_mutation, self.point_mutation)

    def within_limits(self, arch: Architecture, program: Program) -> bool:
        """True when every branch is within ``max_depth`` and the program within ``max_nodes``."""
        if self.max_nodes is not None and len(program) > self.max_nodes:
            return False
        return all(t.depth(arch.arity) <= self.max_depth for t in program.branches)

    def _limits(self) -> tuple[int, int, float, int, int]:
        cap = -1 if self.max_nodes is None else int(self.max_nodes)
        return (
            int(self.max_depth),
            cap,
            float(self.internal_bias),
            int(self.mutation_depth),
            int(self.tries),
        )

    def vary(
        self, arch: Architecture, parents: Sequence[Program], rng: np.random.Generator
    ) -> list[Program]:
        """As many offspring as ``parents``.

        Parents are taken in pairs (0 and 1, 2 and 3, ...). A pair is crossed
        with probability ``crossover`` share; otherwise each of the two
        makes one offspring by reproduction or a mutation, drawn by their
        shares. An odd last parent is crossed with a random other parent.
        """
        parents = list(parents)
        if not parents:
            return []
        rates = np.asarray(self.rates, dtype=np.float64)
        p_cross = rates[0] / rates.sum()
        rest = rates[1:]
        rest = rest / rest.sum() if rest.sum() > 0 else np.array([1.0, 0.0, 0.0])
        # As Generator.choice(3, p=rest) draws: one uniform against the normalised cdf.
        cdf = rest.cumsum()
        cdf /= cdf[-1]
        codes, values, offsets = pack(parents, arch.n_branches)
        src, branch, starts, out_codes, out_values = _vary(
            rng, operator_tables(arch), codes, values, offsets, p_cross, cdf, self._limits()
        )
        return _offspring(parents, src, branch, starts, out_codes, out_values)


def _offspring(parents, src, branch, starts, codes, values) -> list[Program]:
    """Programs from :func:`_vary`'s output: a parent, or a parent with one new branch."""
    out: list[Program] = []
    for k in range(len(src)):
        parent = parents[src[k]]
        b = branch[k]
        if b < 0:
            out.append(parent)
        else:
            s, e = starts[k], starts[k + 1]
            tree = Tree.adopt(codes[s:e].copy(), values[s:e].copy())
            out.append(parent.replace(int(b), tree))
    return out


# Compiled operators --------------------------------------------------------------------
# Each works on one branch (``codes``, ``values``) of a parent whose other
# branches hold ``others`` nodes, and returns the new branch, or an empty one
# when the offspring is its parent. They draw exactly what the Python
# operators drew, in the same order.


@nb.njit(cache=True)
def choose_point(rng, codes, arity, ret, internal_bias, type_id):
    """A node (of return type ``type_id`` when ``>= 0``), or -1 when there is none.

    An internal node is taken with probability ``internal_bias`` when there is one.
    """
    n_int = 0
    n_leaf = 0
    for q in range(codes.shape[0]):
        c = codes[q]
        if type_id < 0 or ret[c] == type_id:
            if arity[c] > 0:
                n_int += 1
            else:
                n_leaf += 1
    internal = n_int > 0 and (n_leaf == 0 or rng.random() < internal_bias)
    count = n_int if internal else n_leaf
    if count == 0:
        return -1
    k = below(rng, count)
    for q in range(codes.shape[0]):
        c = codes[q]
        if (type_id < 0 or ret[c] == type_id) and (arity[c] > 0) == internal:
            if k == 0:
                return q
            k -= 1
    return -1


@nb.njit(cache=True)
def _splice(codes, values, i, end_i, d_codes, d_values, j, end_j):
    """``codes`` with its subtree ``[i, end_i)`` replaced by ``d_codes[j:end_j]``."""
    n = codes.shape[0] - (end_i - i) + (end_j - j)
    out_c = np.empty(n, np.int32)
    out_v = np.empty(n, np.float64)
    m = end_j - j
    out_c[:i] = codes[:i]
    out_v[:i] = values[:i]
    out_c[i : i + m] = d_codes[j:end_j]
    out_v[i : i + m] = d_values[j:end_j]
    out_c[i + m :] = codes[end_i:]
    out_v[i + m :] = values[end_i:]
    return out_c, out_v


@nb.njit(cache=True)
def _fits(codes, others, arity, limits):
    max_depth, max_nodes = limits[0], limits[1]
    if max_nodes >= 0 and others + codes.shape[0] > max_nodes:
        return False
    return tree_depths(codes, arity)[1][0] <= max_depth


@nb.njit(cache=True)
def _crossover(rng, tab, ca, va, others_a, cb, vb, others_b, limits):
    """Subtree crossover of two branches; empty arrays for a child that stays its parent."""
    internal_bias, tries = limits[2], limits[4]
    ends_a = subtree_ends(ca, tab.arity)
    ends_b = subtree_ends(cb, tab.arity)
    new_ca, new_va = ca[:0].copy(), va[:0].copy()
    new_cb, new_vb = cb[:0].copy(), vb[:0].copy()
    done_a = False
    done_b = False
    for _ in range(tries):
        i = choose_point(rng, ca, tab.arity, tab.ret, internal_bias, -1)
        j = choose_point(rng, cb, tab.arity, tab.ret, internal_bias, tab.ret[ca[i]])
        if j < 0:
            continue
        if not done_a:
            c, v = _splice(ca, va, i, ends_a[i], cb, vb, j, ends_b[j])
            if _fits(c, others_a, tab.arity, limits):
                new_ca, new_va, done_a = c, v, True
        if not done_b:
            c, v = _splice(cb, vb, j, ends_b[j], ca, va, i, ends_a[i])
            if _fits(c, others_b, tab.arity, limits):
                new_cb, new_vb, done_b = c, v, True
        if done_a and done_b:
            break
    return new_ca, new_va, new_cb, new_vb


@nb.njit(cache=True)
def _subtree_mutation(rng, tab, branch, ca, va, others, limits):
    """Replace a random subtree by a new grow tree of its type (empty: no offspring fits)."""
    max_nodes, mutation_depth, tries = limits[1], limits[3], limits[4]
    ends = subtree_ends(ca, tab.arity)
    n_all = others + ca.shape[0]
    for _ in range(tries):
        i = below(rng, ca.shape[0])
        room = -1
        if max_nodes >= 0:
            room = max_nodes - (n_all - (ends[i] - i))
            if room < 1:
                continue
        gc, gv = grow_tree(rng, tab, branch, tab.ret[ca[i]], mutation_depth, False, room)
        c, v = _splice(ca, va, i, ends[i], gc, gv, 0, gc.shape[0])
        if _fits(c, others, tab.arity, limits):
            return c, v
    return ca[:0].copy(), va[:0].copy()


@nb.njit(cache=True)
def _point_mutation(rng, tab, ca, va):
    """Swap one node for a primitive of the same signature (a constant gets a new value)."""
    i = below(rng, ca.shape[0])
    old = ca[i]
    code = tab.same_sig[old, below(rng, tab.n_sig[old])]
    c = ca.copy()
    v = va.copy()
    c[i] = code
    v[i] = draw_value(rng, tab.kind, tab.low, tab.high, tab.integer, code)
    return c, v


@nb.njit(cache=True)
def _vary(rng, tab, codes, values, offsets, p_cross, cdf, limits):
    """A generation's offspring from a packed population of parents.

    Returns:
        ``(src, branch, starts, codes, values)``: offspring ``k`` is parent
        ``src[k]`` with branch ``branch[k]`` replaced by
        ``codes[starts[k]:starts[k + 1]]`` (``branch[k] = -1``: the parent itself).
    """
    n = offsets.shape[0]
    n_b = offsets.shape[1] - 1
    src = np.empty(n, np.int64)
    branch = np.full(n, -1, np.int64)
    starts = np.zeros(n + 1, np.int64)
    out_c = np.empty(max(16, codes.shape[0]), np.int32)
    out_v = np.empty(max(16, codes.shape[0]), np.float64)
    k = 0
    for i in range(0, n, 2):
        a = i
        b = i + 1 if i + 1 < n else below(rng, n)
        n_kids = 2 if i + 1 < n else 1
        if rng.random() < p_cross:
            br = below(rng, n_b)
            sa, ea = offsets[a, br], offsets[a, br + 1]
            sb, eb = offsets[b, br], offsets[b, br + 1]
            others_a = offsets[a, n_b] - offsets[a, 0] - (ea - sa)
            others_b = offsets[b, n_b] - offsets[b, 0] - (eb - sb)
            c1, v1, c2, v2 = _crossover(
                rng, tab, codes[sa:ea], values[sa:ea], others_a,
                codes[sb:eb], values[sb:eb], others_b, limits,
            )  # fmt: skip
            for q in range(n_kids):
                c, v = (c1, v1) if q == 0 else (c2, v2)
                src[k] = a if q == 0 else b
                if c.shape[0] > 0:
                    branch[k] = br
                    m = starts[k]
                    out_c = _grown(out_c, m + c.shape[0])
                    out_v = _grown(out_v, m + c.shape[0])
                    out_c[m : m + c.shape[0]] = c
                    out_v[m : m + c.shape[0]] = v
                    starts[k + 1] = m + c.shape[0]
                else:
                    starts[k + 1] = starts[k]
                k += 1
            continue
        for q in range(n_kids):
            p = a if q == 0 else b
            src[k] = p
            u = rng.random()
            op = 0
            while op < 2 and cdf[op] <= u:  # searchsorted(cdf, u, side="right")
                op += 1
            c = codes[:0]
            v = values[:0]
            if op > 0:
                br = below(rng, n_b)
                s, e = offsets[p, br], offsets[p, br + 1]
                if op == 1:
                    others = offsets[p, n_b] - offsets[p, 0] - (e - s)
                    c, v = _subtree_mutation(rng, tab, br, codes[s:e], values[s:e], others, limits)
                else:
                    c, v = _point_mutation(rng, tab, codes[s:e], values[s:e])
                if c.shape[0] > 0:
                    branch[k] = br
            m = starts[k]
            out_c = _grown(out_c, m + c.shape[0])
            out_v = _grown(out_v, m + c.shape[0])
            out_c[m : m + c.shape[0]] = c
            out_v[m : m + c.shape[0]] = v
            starts[k + 1] = m + c.shape[0]
            k += 1
    return src, branch, starts, out_c[: starts[n]], out_v[: starts[n]]


def _branch_arrays(program: Program, branch: int) -> tuple[np.ndarray, np.ndarray, int]:
    tree = program.branches[branch]
    return tree.codes, tree.values, len(program) - len(tree)


def crossover(
    arch: Architecture,
    a: Program,
    b: Program,
    rng: np.random.Generator,
    limits: Variation = Variation(),
) -> tuple[Program, Program]:
    """Subtree crossover within one random branch, at points of the same type.

    Returns:
        Two offspring; one that breaks the limits is replaced by its parent.
    """
    branch = int(rng.integers(arch.n_branches))
    ca, va, oa = _branch_arrays(a, branch)
    cb, vb, ob = _branch_arrays(b, branch)
    c1, v1, c2, v2 = _crossover(
        rng, operator_tables(arch), ca, va, oa, cb, vb, ob, limits._limits()
    )
    return (
        a.replace(branch, Tree(c1, v1)) if len(c1) else a,
        b.replace(branch, Tree(c2, v2)) if len(c2) else b,
    )


def subtree_mutation(
    arch: Architecture,
    a: Program,
    rng: np.random.Generator,
    limits: Variation = Variation(),
) -> Program:
    """Replace a random subtree of a random branch by a new grow tree of its type."""
    branch = int(rng.integers(arch.n_branches))
    ca, va, others = _branch_arrays(a, branch)
    c, v = _subtree_mutation(rng, operator_tables(arch), branch, ca, va, others, limits._limits())
    return a.replace(branch, Tree(c, v)) if len(c) else a


def point_mutation(
    arch: Architecture,
    a: Program,
    rng: np.random.Generator,
    limits: Variation = Variation(),
) -> Program:
    """Swap one node for a primitive of the same signature (a constant gets a new value)."""
    branch = int(rng.integers(arch.n_branches))
    ca, va, _ = _branch_arrays(a, branch)
    c, v = _point_mutation(rng, operator_tables(arch), ca, va)
    return a.replace(branch, Tree(c, v))
