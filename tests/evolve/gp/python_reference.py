"""The Python generator and variation operators as they were before they were compiled.

Kept verbatim (only renamed) as the reference the compiled ones in
:mod:`evorob.evolve.gp.generate` and :mod:`evorob.evolve.gp.variation` must
match draw for draw: same programs from the same generator, and the
generator left in the same state (see ``test_gp_compiled_ops.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from evorob.evolve.gp.architecture import Architecture
from evorob.evolve.gp.primitives import Kind
from evorob.evolve.gp.program import Program, Tree, subtree_ends, tree_depths
from evorob.evolve.gp.variation import Variation

_NO_CAP = 1 << 40


def _candidates(arch: Architecture, branch: int) -> list[tuple[np.ndarray, ...]]:
    """Per type: (function codes, their min depth/size, terminal codes, min size)."""
    cache = arch.__dict__.setdefault("_ref_gen_tables", {})
    if branch not in cache:
        rows = []
        for t in range(len(arch.types)):
            f = np.asarray(arch.functions[branch][t], dtype=np.int64)
            m = np.asarray(arch.terminals[branch][t], dtype=np.int64)
            rows.append((f, arch.min_depth[f], arch.min_size[f], m))
        cache[branch] = rows
    return cache[branch]


def draw_constant(arch: Architecture, code: int, rng: np.random.Generator) -> float:
    """A fresh value for an ephemeral-constant node of primitive ``code``."""
    low, high = arch.low[code], arch.high[code]
    if arch.integer[code]:
        return float(rng.integers(int(np.ceil(low)), int(np.ceil(high))))
    return float(rng.uniform(low, high))


def generate_tree(
    arch: Architecture,
    branch: int,
    rng: np.random.Generator,
    max_depth: int,
    method: str = "grow",
    max_nodes: int | None = None,
    root_type: int | None = None,
) -> Tree:
    """A random tree for ``branch``.

    Args:
        arch: the architecture.
        branch: branch index.
        rng: the random generator.
        max_depth: depth limit (edges; a lone terminal has depth 0).
        method: ``"full"`` or ``"grow"``.
        max_nodes: node cap of this tree (None: none).
        root_type: type id of the root (default: the branch's root type);
            subtree mutation passes the type of the replaced node.

    Returns:
        A complete, type-correct :class:`Tree`.
    """
    rows = _candidates(arch, branch)
    ms_t = arch.type_min_size[branch]
    root = arch.root_type_id(branch) if root_type is None else int(root_type)
    budget = _NO_CAP if max_nodes is None else max(int(max_nodes), int(ms_t[root]))
    codes: list[int] = []
    values: list[float] = []
    slots = [(root, int(max_depth))]
    reserved = int(ms_t[root])
    while slots:
        t, d = slots.pop()
        reserved -= int(ms_t[t])
        room = budget - len(codes) - reserved
        funcs, f_depth, f_size, terms = rows[t]
        ok_f = funcs[(f_depth <= d) & (f_size <= room)]
        if method == "full" and ok_f.size:
            c = int(ok_f[rng.integers(ok_f.size)])
        else:
            pool = np.concatenate([ok_f, terms]) if terms.size and room >= 1 else ok_f
            if pool.size:
                c = int(pool[rng.integers(pool.size)])
            else:  # nothing fits: complete the slot as shallowly as possible
                makers = np.concatenate([funcs, terms])
                key = arch.min_depth[makers] * (1 << 20) + arch.min_size[makers]
                c = int(makers[np.argmin(key)])
        codes.append(c)
        values.append(draw_constant(arch, c, rng) if arch.kind[c] == Kind.CONST else 0.0)
        for j in range(arch.arity[c] - 1, -1, -1):
            a = int(arch.args[c, j])
            slots.append((a, d - 1))
            reserved += int(ms_t[a])
    return Tree(np.asarray(codes, dtype=np.int32), np.asarray(values, dtype=np.float64))


def branch_budget(arch: Architecture, max_nodes: int | None) -> int | None:
    """Node cap of each branch when a program is capped at ``max_nodes``."""
    if max_nodes is None:
        return None
    return max(1, int(max_nodes) // arch.n_branches)


def generate_program(
    arch: Architecture,
    rng: np.random.Generator,
    max_depth: int,
    method: str = "grow",
    max_nodes: int | None = None,
) -> Program:
    """A random program: one tree per branch, same depth limit and method."""
    cap = branch_budget(arch, max_nodes)
    return Program(
        tuple(generate_tree(arch, b, rng, max_depth, method, cap) for b in range(arch.n_branches))
    )


def ramped_half_and_half(
    arch: Architecture,
    n: int,
    rng: np.random.Generator,
    min_depth: int = 2,
    max_depth: int = 6,
    max_nodes: int | None = None,
    unique: bool = True,
) -> list[Program]:
    """Koza's ramped half-and-half: depths ``min_depth..max_depth`` in turn,
    alternately full and grow.

    Args:
        arch: the architecture.
        n: number of programs.
        rng: the random generator.
        min_depth, max_depth: the ramp (Koza: 2 to 6; Martin: 6 to 9).
        max_nodes: node cap per program.
        unique: redraw duplicates (up to 20 times each), as Koza does for
            generation 0.

    Raises:
        ValueError: ``min_depth > max_depth`` or a negative depth.
    """
    if not 0 <= min_depth <= max_depth:
        raise ValueError(f"need 0 <= min_depth <= max_depth, got {min_depth}, {max_depth}")
    depths = list(range(min_depth, max_depth + 1))
    seen: set[Program] = set()
    out: list[Program] = []
    for i in range(n):
        depth = depths[i % len(depths)]
        method: str = "full" if (i // len(depths)) % 2 == 0 else "grow"
        prog = generate_program(arch, rng, depth, method, max_nodes)
        tries = 0
        while unique and prog in seen and tries < 20:
            prog = generate_program(arch, rng, depth, method, max_nodes)
            tries += 1
        seen.add(prog)
        out.append(prog)
    return out


def vary(
    self: Variation, arch: Architecture, parents: Sequence[Program], rng: np.random.Generator
) -> list[Program]:
    """As many offspring as ``parents``.

    Parents are taken in pairs (0 and 1, 2 and 3, ...). A pair is crossed
    with probability ``crossover`` share; otherwise each of the two
    makes one offspring by reproduction or a mutation, drawn by their
    shares. An odd last parent is crossed with a random other parent.
    """
    rates = np.asarray(self.rates, dtype=np.float64)
    p_cross = rates[0] / rates.sum()
    rest = rates[1:]
    rest = rest / rest.sum() if rest.sum() > 0 else np.array([1.0, 0.0, 0.0])
    n = len(parents)
    out: list[Program] = []
    for i in range(0, n, 2):
        a = parents[i]
        b = parents[i + 1] if i + 1 < n else parents[int(rng.integers(n))]
        if rng.random() < p_cross:
            ca, cb = crossover(arch, a, b, rng, self)
            out.append(ca)
            if i + 1 < n:
                out.append(cb)
            continue
        for parent in (a, b) if i + 1 < n else (a,):
            op = int(rng.choice(3, p=rest))
            if op == 0:
                out.append(parent)
            elif op == 1:
                out.append(subtree_mutation(arch, parent, rng, self))
            else:
                out.append(point_mutation(arch, parent, rng, self))
    return out


def choose_point(
    arch: Architecture,
    tree: Tree,
    rng: np.random.Generator,
    internal_bias: float,
    type_id: int | None = None,
) -> int | None:
    """A node of ``tree`` (of return type ``type_id`` if given), or None if there is none.

    An internal node is taken with probability ``internal_bias`` when there is one.
    """
    codes = tree.codes
    ok = np.ones(codes.size, dtype=bool) if type_id is None else arch.ret[codes] == type_id
    internal = ok & (arch.arity[codes] > 0)
    leaves = ok & ~internal
    pick_internal = internal.any() and (not leaves.any() or rng.random() < internal_bias)
    pool = np.flatnonzero(internal if pick_internal else leaves)
    if pool.size == 0:
        return None
    return int(pool[rng.integers(pool.size)])


def _splice(tree: Tree, i: int, end_i: int, donor: Tree, j: int, end_j: int) -> Tree:
    """``tree`` with its subtree ``[i, end_i)`` replaced by ``donor[j:end_j]``."""
    codes = np.concatenate([tree.codes[:i], donor.codes[j:end_j], tree.codes[end_i:]])
    values = np.concatenate([tree.values[:i], donor.values[j:end_j], tree.values[end_i:]])
    return Tree(codes, values)


def _fits(arch: Architecture, program: Program, tree: Tree, limits: Variation) -> bool:
    if limits.max_nodes is not None and len(program) > limits.max_nodes:
        return False
    return int(tree_depths(tree.codes, arch.arity)[1][0]) <= limits.max_depth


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
    ta, tb = a.branches[branch], b.branches[branch]
    ends_a, ends_b = subtree_ends(ta.codes, arch.arity), subtree_ends(tb.codes, arch.arity)
    child_a: Program | None = None
    child_b: Program | None = None
    for _ in range(limits.tries):
        i = choose_point(arch, ta, rng, limits.internal_bias)
        j = choose_point(arch, tb, rng, limits.internal_bias, int(arch.ret[ta.codes[i]]))
        if j is None:
            continue
        if child_a is None:
            new_a = _splice(ta, i, int(ends_a[i]), tb, j, int(ends_b[j]))
            prog = a.replace(branch, new_a)
            if _fits(arch, prog, new_a, limits):
                child_a = prog
        if child_b is None:
            new_b = _splice(tb, j, int(ends_b[j]), ta, i, int(ends_a[i]))
            prog = b.replace(branch, new_b)
            if _fits(arch, prog, new_b, limits):
                child_b = prog
        if child_a is not None and child_b is not None:
            break
    return (a if child_a is None else child_a, b if child_b is None else child_b)


def subtree_mutation(
    arch: Architecture,
    a: Program,
    rng: np.random.Generator,
    limits: Variation = Variation(),
) -> Program:
    """Replace a random subtree of a random branch by a new grow tree of its type."""
    branch = int(rng.integers(arch.n_branches))
    tree = a.branches[branch]
    ends = subtree_ends(tree.codes, arch.arity)
    for _ in range(limits.tries):
        i = int(rng.integers(len(tree)))
        room = None
        if limits.max_nodes is not None:
            room = limits.max_nodes - (len(a) - int(ends[i] - i))
            if room < 1:
                continue
        new = generate_tree(
            arch,
            branch,
            rng,
            limits.mutation_depth,
            "grow",
            max_nodes=room,
            root_type=int(arch.ret[tree.codes[i]]),
        )
        child_tree = _splice(tree, i, int(ends[i]), new, 0, len(new))
        child = a.replace(branch, child_tree)
        if _fits(arch, child, child_tree, limits):
            return child
    return a


def point_mutation(
    arch: Architecture,
    a: Program,
    rng: np.random.Generator,
    limits: Variation = Variation(),
) -> Program:
    """Swap one node for a primitive of the same signature (a constant gets a new value)."""
    branch = int(rng.integers(arch.n_branches))
    tree = a.branches[branch]
    i = int(rng.integers(len(tree)))
    options = arch.same_signature[int(tree.codes[i])]
    code = int(options[int(rng.integers(len(options)))])
    codes = tree.codes.copy()
    values = tree.values.copy()
    codes[i] = code
    values[i] = draw_constant(arch, code, rng) if arch.kind[code] == Kind.CONST else 0.0
    return a.replace(branch, Tree(codes, values))
