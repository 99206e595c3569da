"""The pure kernel as a tape: a population's branches decoded once, then run block by block.

:func:`~evorob.evolve.gp.vectorized.vector_branch` decodes a branch (kind,
arity, stack bookkeeping) every time it runs, that is once per block of
cases. For a population of pure branches the decoding does not depend on
the cases, so :func:`record` does it once per call: each function node
becomes one instruction ``(op, dst, a, b, c, d)`` of workspace rows, with the
rows the stack machine would have chosen (two scratch rows per stack depth,
a node never writes a row it reads). Variables and ``mem`` reads become no
instruction at all (their rows are read where they lie), ``prog`` none
either. :func:`run_tape` then plays the tape on every block: the same
operations in the same order on the same values as the stack machine, so
the results are bit for bit those of
:class:`~evorob.evolve.gp.reference.ReferenceInterpreter`.

The saving is the decoding, which the stack machine repeats for every
block. :func:`record` can also share subtrees that repeat across the
population (see its docstring): each is then computed once per block.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from evorob.evolve.gp.reference import DIV_EPS
from evorob.evolve.gp.vectorized import (
    ADD,
    CONST,
    DIV,
    IF,
    IFLE,
    LITERAL,
    MUL,
    NEG,
    PROGN,
    READ_MEM,
    READ_REG,
    SQR,
    SUB,
    VAR,
    apply_binary,
    apply_unary,
    store_branch,
)

__all__ = ["record", "run_pure", "run_tape"]

FILL = -1  # op of an instruction that fills its row with a constant
_SHARED = 1 << 30  # rows from here on, while recording, are shared rows


@nb.njit(cache=True, inline="always")
def _find(table, keys, op, a, b, c, d):
    """Slot of the key ``(op, a, b, c, d)`` in the hash table: its own, or the free one it would take.

    ``table`` holds the number of each key (-1 where free); ``keys[number]``
    the key itself.
    """
    h = np.int64(op)
    for x in (a, b, c, d):
        h = (h ^ x) * 0x5851F42D4C957F2D
        h ^= h >> 29  # the product's low bits see only the inputs' low bits
    mask = table.shape[0] - 1
    r = h & mask
    while table[r] >= 0:
        u = table[r]
        if (
            keys[u, 0] == op
            and keys[u, 1] == a
            and keys[u, 2] == b
            and keys[u, 3] == c
            and keys[u, 4] == d
        ):
            return r
        r = (r + 1) & mask
    return r


@nb.njit(cache=True)
def int_work(n_nodes):
    """Size of the int32 buffer :func:`record` needs for ``n_nodes`` nodes."""
    size = 1
    while size < 2 * n_nodes:
        size *= 2
    return 14 * n_nodes + size


@nb.njit(cache=True)
def _count_common(codes, offsets, kind, arity, index, source, mem, n_regs, base, work):
    """Number every distinct common subtree of a population and count its occurrences.

    A function node is common when its arguments are input or ``mem`` rows
    or common subtrees; it is identified by its op and its arguments' rows
    or numbers (``_SHARED + number``), the keys :func:`record` looks up.

    ``work`` is an int32 buffer of at least ``7 * n_nodes`` + the table (fresh pages
    would cost more than the counting).

    Returns:
        ``(number, count)``: ``(n_nodes,)`` int32 number of the common subtree
        at each position (-1 elsewhere), and the occurrences of each number.
    """
    n_nodes = codes.shape[0]
    n_functions = 0
    for pos in range(n_nodes):
        n_functions += arity[codes[pos]] > 0
    size = 1  # open addressing, at most half full
    while size < 2 * n_functions:
        size *= 2
    table = work[:size]
    table[:] = -1
    keys = work[size : size + 5 * n_functions].reshape((n_functions, 5))
    o = size + 5 * n_functions
    count = work[o : o + n_functions]
    count[:] = 0
    number = work[o + n_functions : o + n_functions + n_nodes]
    number[:] = -1
    slot = np.empty(n_nodes + 1, dtype=np.int64)
    n_ids = 0
    n_prog, nb1 = offsets.shape
    for p in range(n_prog):
        for br in range(nb1 - 1):
            sp = 0
            for pos in range(offsets[p, br + 1] - 1, offsets[p, br] - 1, -1):
                c = codes[pos]
                k = kind[c]
                if k == VAR or k == READ_MEM:
                    slot[sp] = index[c] if k == VAR else mem + source[c] * n_regs + index[c]
                    sp += 1
                elif k == PROGN:
                    sp -= arity[c] - 1
                elif k == CONST or k == LITERAL or k == READ_REG:
                    slot[sp] = base  # a row of this branch only
                    sp += 1
                else:
                    n_args = arity[c]
                    # Arguments as (a, b, c, d), -1 where the node has fewer.
                    a = slot[sp - 1]
                    b = slot[sp - 2] if n_args > 1 else -1
                    cc = slot[sp - 3] if n_args > 2 else -1
                    d = slot[sp - 4] if n_args > 3 else -1
                    sp -= n_args - 1
                    common = True
                    for x in (a, b, cc, d):
                        common = common and (x < base or x >= _SHARED)
                    if not common:
                        slot[sp - 1] = base
                        continue
                    r = _find(table, keys, k, a, b, cc, d)
                    if table[r] < 0:
                        table[r] = n_ids
                        keys[n_ids, 0] = k
                        keys[n_ids, 1] = a
                        keys[n_ids, 2] = b
                        keys[n_ids, 3] = cc
                        keys[n_ids, 4] = d
                        n_ids += 1
                    u = table[r]
                    count[u] += 1
                    number[pos] = u
                    slot[sp - 1] = _SHARED + u
    return number, count


@nb.njit(cache=True)
def record(
    codes,
    vals,
    offsets,
    kind,
    arity,
    index,
    source,
    value,
    pure_code,
    mem,
    n_regs,
    base,
    share,
    work,
):
    """Decode a packed population of pure branches into a tape of row instructions.

    With ``share > 0``, a subtree that occurs more than once in the
    population and whose arguments are rows that every branch sees (inputs,
    ``mem`` rows, or such shared subtrees) is recorded once (up to ``share``
    of them, in order of first occurrence): ``(% x1 x3)`` in 300 trees is
    computed once per block, into its own row, by the prologue ``shared``.
    The same operation on the same values gives the same bits, so the
    results do not change.

    Args:
        codes, vals, offsets: from :func:`~evorob.evolve.gp.program.pack`.
        kind, arity, index, source, value, pure_code: the architecture's tables.
        mem: first workspace row of the registers earlier branches leave.
        n_regs: registers per branch.
        base: first scratch row (two per stack depth above it).
        share: most shared instructions (rows); 0 evaluates every tree alone.
        work: int32 buffer of at least :func:`int_work` of ``len(codes)``,
            kept between calls (the tape is a view of it).

    Returns:
        ``(ins, fill, at, root, shared, n_rows)``: ``(n_ins, 6)`` int32
        instructions ``(op, dst, a, b, c, d)`` (``op`` a
        :class:`~evorob.evolve.gp.primitives.Kind` value, or ``FILL``; unused
        arguments -1); ``(n_ins,)`` float64 values of ``FILL`` instructions;
        ``(n * n_branches + 1,)`` int64 first instruction of each branch
        (program-major); ``(n, n_branches)`` int64 row that holds each
        branch's values; ``(n_shared, 6)`` int32 prologue; the workspace rows
        needed (0, and an empty tape, when a code is not pure).
    """
    n_prog, nb1 = offsets.shape
    n_br = nb1 - 1
    n_nodes = codes.shape[0]
    if work.shape[0] < int_work(n_nodes):
        work = np.empty(int_work(n_nodes), dtype=np.int32)
    ins = work[: 6 * n_nodes].reshape((n_nodes, 6))
    row_of = work[6 * n_nodes : 7 * n_nodes]
    shared = np.empty((min(share, n_nodes), 6), dtype=np.int32)
    for pos in range(n_nodes):
        if not pure_code[codes[pos]]:
            return (
                ins[:0],
                np.empty(0),
                np.empty(0, np.int64),
                np.empty((0, 0), np.int64),
                shared[:0],
                0,
            )
    fill = np.zeros(n_nodes)
    at = np.empty(n_prog * n_br + 1, dtype=np.int64)
    root = np.empty((n_prog, n_br), dtype=np.int64)
    slot = np.empty(n_nodes + 1, dtype=np.int64)
    if share > 0:
        number, count = _count_common(
            codes, offsets, kind, arity, index, source, mem, n_regs, base, work[7 * n_nodes :]
        )
    else:
        number, count = row_of[:0], row_of[:0]
    row_of = row_of[: count.shape[0]]  # the shared row of each number, or -1
    row_of[:] = -1
    t = 0
    n_shared = 0
    stack = 1
    for p in range(n_prog):
        for br in range(n_br):
            at[p * n_br + br] = t
            sp = 0
            for pos in range(offsets[p, br + 1] - 1, offsets[p, br] - 1, -1):
                c = codes[pos]
                k = kind[c]
                if k == VAR:
                    slot[sp] = index[c]
                    sp += 1
                    stack = max(stack, sp)
                    continue
                if k == READ_MEM:
                    slot[sp] = mem + source[c] * n_regs + index[c]
                    sp += 1
                    stack = max(stack, sp)
                    continue
                if k == PROGN:
                    sp -= arity[c] - 1  # the last argument's row is already on top
                    continue
                ins[t, 0] = k
                for j in range(2, 6):
                    ins[t, j] = -1
                if k == CONST or k == LITERAL or k == READ_REG:
                    r = base + 2 * sp
                    ins[t, 0] = FILL
                    fill[t] = vals[pos] if k == CONST else (value[c] if k == LITERAL else 0.0)
                    sp += 1
                    stack = max(stack, sp)
                else:
                    n_args = arity[c]
                    common = share > 0
                    for j in range(n_args):
                        a = slot[sp - 1 - j]
                        ins[t, 2 + j] = a
                        common = common and (a < base or a >= _SHARED)
                    sp -= n_args - 1
                    if common:
                        # Common here means common in the first pass, which numbered it.
                        u = number[pos]
                        if row_of[u] < 0 and count[u] > 1 and n_shared < share:
                            row_of[u] = n_shared
                            shared[n_shared] = ins[t]
                            shared[n_shared, 1] = _SHARED + u
                            n_shared += 1
                        if row_of[u] >= 0:
                            slot[sp - 1] = _SHARED + u
                            continue
                    # The stack machine's rule: the scratch row of this depth that
                    # the last argument does not occupy.
                    r = base + 2 * (sp - 1)
                    if r == slot[sp - 1]:
                        r += 1
                ins[t, 1] = r
                slot[sp - 1] = r
                t += 1
            root[p, br] = slot[0]
    at[n_prog * n_br] = t
    # Shared rows go above the scratch rows, whose number is known only now.
    first = base + 2 * stack + 2
    ins, shared = ins[:t], shared[:n_shared]
    for tape in (ins, shared):
        for u in range(tape.shape[0]):
            for j in range(1, 6):
                if tape[u, j] >= _SHARED:
                    tape[u, j] = first + row_of[tape[u, j] - _SHARED]
    for p in range(n_prog):
        for br in range(n_br):
            if root[p, br] >= _SHARED:
                root[p, br] = first + row_of[root[p, br] - _SHARED]
    return ins, fill[:t], at, root, shared, first + n_shared


@nb.njit(cache=True, inline="always")
def _play(ins, fill, t0, t1, W, m):
    """Run instructions ``t0..t1`` of the tape on the first ``m`` cases of ``W``."""
    for t in range(t0, t1):
        op, r, a, b = ins[t, 0], ins[t, 1], ins[t, 2], ins[t, 3]
        if op == ADD:
            for i in range(m):
                W[r, i] = W[a, i] + W[b, i]
        elif op == MUL:
            for i in range(m):
                W[r, i] = W[a, i] * W[b, i]
        elif op == SUB:
            for i in range(m):
                W[r, i] = W[a, i] - W[b, i]
        elif op == DIV:
            for i in range(m):
                d = W[b, i]
                W[r, i] = W[a, i] / d if abs(d) >= DIV_EPS else 1.0
        elif op == FILL:
            v = fill[t]
            for i in range(m):
                W[r, i] = v
        elif op == SQR:
            for i in range(m):
                W[r, i] = W[a, i] * W[a, i]
        elif op == NEG:
            for i in range(m):
                W[r, i] = -W[a, i]
        elif op == IF:
            x, y = b, ins[t, 4]
            for i in range(m):
                W[r, i] = W[x, i] if W[a, i] != 0.0 else W[y, i]
        elif op == IFLE:
            x, y = ins[t, 4], ins[t, 5]
            for i in range(m):
                W[r, i] = W[x, i] if W[a, i] <= W[b, i] else W[y, i]
        elif b < 0:  # the other functions of one argument
            for i in range(m):
                W[r, i] = apply_unary(op, W[a, i])
        else:
            for i in range(m):
                W[r, i] = apply_binary(op, W[a, i], W[b, i])


@nb.njit(cache=True)
def run_tape(ins, fill, at, root, shared, XT, n_rows, block, out, bad, work):
    """Play a tape from :func:`record` over every block of cases.

    Args:
        ins, fill, at, root, shared: from :func:`record`.
        XT: ``(n_vars, n_cases)`` inputs (workspace rows ``0..n_vars``).
        n_rows: workspace rows the tape uses.
        block: cases per block.
        out: ``(n, n_branches, n_cases)`` output, written.
        bad: ``(n, n_cases)`` bool output, set where a value was not finite.
        work: float64 buffer of at least ``n_rows * block`` (the workspace).
    """
    n_vars, n = XT.shape
    n_prog, n_br = root.shape
    W = work[: n_rows * block].reshape((n_rows, block))
    W[:, :] = 0.0  # the mem rows read 0 (no register is set on this path)
    for s in range(0, n, block):
        m = min(block, n - s)
        for k in range(n_vars):
            for i in range(m):
                W[k, i] = XT[k, s + i]
        _play(shared, fill, 0, shared.shape[0], W, m)  # no FILL among them
        for p in range(n_prog):
            for br in range(n_br):
                j = p * n_br + br
                _play(ins, fill, at[j], at[j + 1], W, m)
                store_branch(W, root[p, br], m, out, bad, p, br, s)


def run_pure(
    codes,
    vals,
    offsets,
    kind,
    arity,
    index,
    source,
    value,
    pure_code,
    XT,
    n_regs,
    block,
    out,
    bad,
    share=0,
    scratch=None,
) -> bool:
    """Evaluate a packed population if all its branches are pure (see the module docstring).

    Args:
        codes, vals, offsets: from :func:`~evorob.evolve.gp.program.pack`.
        kind, arity, index, source, value, pure_code: the architecture's tables.
        XT: ``(n_vars, n_cases)`` inputs.
        n_regs: registers per branch.
        block: cases per block.
        out: ``(n, n_branches, n_cases)`` output, written.
        bad: ``(n, n_cases)`` bool output, set where a value was not finite.
        share: most instructions shared across the population (see :func:`record`).
        scratch: an object whose ``work`` and ``iwork`` attributes keep the
            workspace and tape buffers between calls (grown when too small),
            or None for new ones: a megabyte of fresh pages costs a fifth of
            a millisecond here.

    Returns:
        False, with nothing written, when a branch is not pure.
    """
    n_vars = XT.shape[0]
    mem = n_vars
    base = n_vars + (offsets.shape[1] - 1) * n_regs
    tables = (kind, arity, index, source, value, pure_code)
    iwork = getattr(scratch, "iwork", None)
    if iwork is None or iwork.size < int_work(codes.size):
        iwork = np.empty(int_work(codes.size), dtype=np.int32)
        if scratch is not None:
            scratch.iwork = iwork
    ins, fill, at, root, shared, n_rows = record(
        codes, vals, offsets, *tables, mem, n_regs, base, share, iwork
    )
    if not n_rows:
        return False
    work = getattr(scratch, "work", None)
    if work is None or work.size < n_rows * block:
        work = np.empty(n_rows * block)
        if scratch is not None:
            scratch.work = work
    run_tape(ins, fill, at, root, shared, XT, n_rows, block, out, bad, work)
    return True
