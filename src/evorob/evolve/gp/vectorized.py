"""The vectorised kernel: pure branches over blocks of fitness cases.

A branch made only of pure built-ins (:data:`~evorob.evolve.gp.primitives.PURE_KINDS`:
arithmetic, Boolean ops, ``if``/``if-le``, ``prog``, constants, variables,
register and ``mem`` reads) has no side effects, so a lazy conditional may
compute both arms and select: the values are the reference interpreter's.
Such a branch runs backwards over its prefix array as a stack machine whose
stack entries are *rows* of a workspace: every node is one tight loop over a
block of cases. Variables and ``mem`` reads push their input row without a
copy; each stack depth has two scratch rows so that a node never writes a
row it reads, which lets LLVM vectorise the loops.

Everything here is cached by numba and needs no domain. :func:`prepare`
also serves the per-case kernel of :mod:`evorob.evolve.gp.compiled`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from evorob.evolve.gp.primitives import Kind
from evorob.evolve.gp.reference import DIV_EPS

__all__ = ["apply_binary", "apply_unary", "prepare", "run_pure", "store_branch", "vector_branch"]

CONST, LITERAL, VAR = int(Kind.CONST), int(Kind.LITERAL), int(Kind.VAR)
READ_REG, READ_MEM, BREAK, TERMINAL = (
    int(Kind.READ_REG),
    int(Kind.READ_MEM),
    int(Kind.BREAK),
    int(Kind.TERMINAL),
)
ADD, SUB, MUL, DIV, SQR, NEG, ABS = (
    int(k) for k in (Kind.ADD, Kind.SUB, Kind.MUL, Kind.DIV, Kind.SQR, Kind.NEG, Kind.ABS)
)
SQRT, SIN, COS, EXP, RLOG, MIN, MAX = (
    int(k) for k in (Kind.SQRT, Kind.SIN, Kind.COS, Kind.EXP, Kind.RLOG, Kind.MIN, Kind.MAX)
)
LE, AND, OR, NOT, NAND, NOR, XOR = (
    int(k) for k in (Kind.LE, Kind.AND, Kind.OR, Kind.NOT, Kind.NAND, Kind.NOR, Kind.XOR)
)
IF, IFLE, PROGN = int(Kind.IF), int(Kind.IFLE), int(Kind.PROGN)
SET_REG, LOOP, FUNCTION = int(Kind.SET_REG), int(Kind.LOOP), int(Kind.FUNCTION)
COND = int(Kind.COND)


@nb.njit(cache=True)
def prepare(codes, offsets, arity, kind, pure_code):
    """Subtree ends, purity per branch, stack and loop-level needs of a packed population.

    Returns:
        ``(ends, pure, stack, levels, frames)``: ``(T,)`` int64 absolute
        subtree ends; ``(n, n_branches)`` bool, True where a branch is pure;
        the vector stack depth needed; the loop state rows needed per case;
        the frames the per-case interpreter may need (longest branch + 1).
    """
    n_prog, nb1 = offsets.shape
    ends = np.empty(codes.shape[0], dtype=np.int64)
    pure = np.ones((n_prog, nb1 - 1), dtype=np.bool_)
    stack = 1
    levels = 1
    frames = 1
    for p in range(n_prog):
        for b in range(nb1 - 1):
            start, stop = offsets[p, b], offsets[p, b + 1]
            if stop - start + 1 > frames:
                frames = stop - start + 1
            sp = 0
            loops = 0
            for i in range(stop - 1, start - 1, -1):
                c = codes[i]
                pos = i + 1
                for _ in range(arity[c]):
                    pos = ends[pos]
                ends[i] = pos
                sp += 1 - arity[c]
                if sp > stack:
                    stack = sp
                if not pure_code[c]:
                    pure[p, b] = False
                if kind[c] == LOOP:
                    loops += 1
            if loops + 1 > levels:
                levels = loops + 1
    return ends, pure, stack, levels, frames


@nb.njit(cache=True)
def apply_unary(k, a):
    """Built-in function ``k`` of one argument (as :data:`~evorob.evolve.gp.reference.UNARY`)."""
    if k == SQR:
        return a * a
    if k == NEG:
        return -a
    if k == ABS:
        return abs(a)
    if k == SQRT:
        return math.sqrt(abs(a))
    if k == SIN:
        return math.sin(a)
    if k == COS:
        return math.cos(a)
    if k == EXP:
        return math.exp(a)
    if k == RLOG:
        return 0.0 if a == 0.0 else math.log(abs(a))
    # NOT
    return 1.0 if a == 0.0 else 0.0


@nb.njit(cache=True)
def apply_binary(k, a, b):
    """Built-in function ``k`` of two arguments (as :data:`~evorob.evolve.gp.reference.BINARY`)."""
    if k == ADD:
        return a + b
    if k == SUB:
        return a - b
    if k == MUL:
        return a * b
    if k == DIV:
        return a / b if abs(b) >= DIV_EPS else 1.0
    if k == MIN:
        return a if a <= b else b
    if k == MAX:
        return a if a >= b else b
    if k == LE:
        return 1.0 if a <= b else 0.0
    if k == AND:
        return 1.0 if (a != 0.0 and b != 0.0) else 0.0
    if k == OR:
        return 1.0 if (a != 0.0 or b != 0.0) else 0.0
    if k == NAND:
        return 0.0 if (a != 0.0 and b != 0.0) else 1.0
    if k == NOR:
        return 0.0 if (a != 0.0 or b != 0.0) else 1.0
    # XOR
    return 1.0 if ((a != 0.0) != (b != 0.0)) else 0.0


@nb.njit(cache=True, inline="always")
def _free_row(base, depth, used):
    """The scratch row of stack ``depth`` that the argument row ``used`` is not.

    Each depth has two rows, so a node never writes the row it reads: the
    loops over cases then vectorise (LLVM's overlap check passes).
    """
    r = base + 2 * depth
    return r + 1 if r == used else r


@nb.njit(cache=True)
def vector_branch(
    codes, vals, start, stop, kind, arity, index, source, value, W, m, mem, n_regs, base, slot
):
    """Run the pure branch ``codes[start:stop]`` on ``m`` cases of the workspace.

    Args:
        W: ``(rows, block)`` workspace: inputs in rows ``0..``, registers left
            by branch ``b`` in rows ``mem + b * n_regs + r``, stack scratch
            from row ``base`` (two rows per stack depth).
        slot: ``(stack,)`` int64 scratch for the workspace rows on the stack.

    Returns:
        The workspace row that holds the branch's values.
    """
    sp = 0
    for pos in range(stop - 1, start - 1, -1):
        c = codes[pos]
        k = kind[c]
        if k == VAR:
            slot[sp] = index[c]
            sp += 1
        elif k == READ_MEM:
            slot[sp] = mem + source[c] * n_regs + index[c]
            sp += 1
        elif k == CONST or k == LITERAL or k == READ_REG:
            v = vals[pos] if k == CONST else (value[c] if k == LITERAL else 0.0)
            r = base + 2 * sp
            for i in range(m):
                W[r, i] = v
            slot[sp] = r
            sp += 1
        elif k == PROGN:
            sp -= arity[c] - 1  # the last argument's row is already on top
        elif arity[c] == 1:
            a = slot[sp - 1]
            r = _free_row(base, sp - 1, a)
            if k == SQR:
                for i in range(m):
                    W[r, i] = W[a, i] * W[a, i]
            elif k == NEG:
                for i in range(m):
                    W[r, i] = -W[a, i]
            else:
                for i in range(m):
                    W[r, i] = apply_unary(k, W[a, i])
            slot[sp - 1] = r
        elif arity[c] == 2:
            a = slot[sp - 1]
            b = slot[sp - 2]
            sp -= 1
            r = _free_row(base, sp - 1, b)
            if k == ADD:
                for i in range(m):
                    W[r, i] = W[a, i] + W[b, i]
            elif k == SUB:
                for i in range(m):
                    W[r, i] = W[a, i] - W[b, i]
            elif k == MUL:
                for i in range(m):
                    W[r, i] = W[a, i] * W[b, i]
            elif k == DIV:
                for i in range(m):
                    d = W[b, i]
                    W[r, i] = W[a, i] / d if abs(d) >= DIV_EPS else 1.0
            else:
                for i in range(m):
                    W[r, i] = apply_binary(k, W[a, i], W[b, i])
            slot[sp - 1] = r
        elif k == IF:
            t, x, y = slot[sp - 1], slot[sp - 2], slot[sp - 3]
            sp -= 2
            r = _free_row(base, sp - 1, y)
            for i in range(m):
                W[r, i] = W[x, i] if W[t, i] != 0.0 else W[y, i]
            slot[sp - 1] = r
        else:  # IFLE
            a, b, x, y = slot[sp - 1], slot[sp - 2], slot[sp - 3], slot[sp - 4]
            sp -= 3
            r = _free_row(base, sp - 1, y)
            for i in range(m):
                W[r, i] = W[x, i] if W[a, i] <= W[b, i] else W[y, i]
            slot[sp - 1] = r
    return slot[0]


_BIG = np.finfo(np.float64).max


@nb.njit(cache=True, inline="always")
def store_branch(W, row, m, out, bad, p, b, s):
    """Copy a branch's values to the output, recording non-finite ones as 0.

    The copy also checks (one vectorised pass) whether any value is
    non-finite; only then does a second pass replace and record them. The
    loops run on 1-D views: indexing the 3-D ``out`` in the loop made the
    copy half as fast.
    """
    dst = out[p, b, s : s + m]
    src = W[row, :m]
    nonfinite = 0
    for i in range(m):
        v = src[i]
        dst[i] = v
        nonfinite |= not (abs(v) <= _BIG)  # False for inf and NaN
    if nonfinite:
        for i in range(m):
            if not math.isfinite(dst[i]):
                dst[i] = 0.0
                bad[p, s + i] = True


@nb.njit(cache=True)
def run_pure(
    codes, vals, offsets, kind, arity, index, source, value, XT, n_regs, stack, block, out, bad
):
    """Evaluate a packed population whose branches are all pure (vectorised kernel).

    Args:
        codes, vals, offsets: from :func:`~evorob.evolve.gp.program.pack`.
        kind, arity, index, source, value: the architecture's tables.
        XT: ``(n_vars, n_cases)`` inputs.
        n_regs: registers per branch.
        stack: stack depth (from :func:`prepare`).
        block: cases per block.
        out: ``(n, n_branches, n_cases)`` output, written.
        bad: ``(n, n_cases)`` bool output, set where a value was not finite.
    """
    n_vars, n = XT.shape
    n_prog, nb1 = offsets.shape
    n_br = nb1 - 1
    mem = n_vars
    base = n_vars + n_br * n_regs
    W = np.zeros((base + 2 * stack + 2, block))
    slot = np.empty(stack + 1, dtype=np.int64)
    for s in range(0, n, block):
        m = min(block, n - s)
        for k in range(n_vars):
            for i in range(m):
                W[k, i] = XT[k, s + i]
        for p in range(n_prog):
            for b in range(n_br):
                row = vector_branch(
                    codes,
                    vals,
                    offsets[p, b],
                    offsets[p, b + 1],
                    kind,
                    arity,
                    index,
                    source,
                    value,
                    W,
                    m,
                    mem,
                    n_regs,
                    base,
                    slot,
                )
                store_branch(W, row, m, out, bad, p, b, s)
