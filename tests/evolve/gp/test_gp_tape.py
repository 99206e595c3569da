"""The tape kernel of pure populations equals the reference interpreter and the stack machine."""

from __future__ import annotations

from unittest.mock import patch

import numpy as np
from gp_helpers import arithmetic_architecture, inputs, programs, seeds
from hypothesis import given, settings
from hypothesis import strategies as st

from evorob.evolve.gp import (
    Interpreter,
    ReferenceInterpreter,
    compiled,
    generate_program,
    parse_program,
)
from evorob.evolve.gp.program import pack
from evorob.evolve.gp.tape import record, run_pure
from evorob.evolve.gp.vectorized import vector_branch

ARITH = arithmetic_architecture(transcendental=True)
NO_WORK = np.empty(0, dtype=np.int32)  # record allocates its own buffer


def tables(arch):
    return arch.kind, arch.arity, arch.index, arch.source, arch.value, arch.pure


def with_specials(rng: np.random.Generator, n_cases: int) -> np.ndarray:
    """Inputs with zeros, divisors under the protection threshold, inf, -inf and NaN."""
    X = inputs(rng, n_cases)
    specials = np.array([0.0, 5e-7, -5e-7, 1e-6, np.inf, -np.inf, np.nan, 1e300, -1e-300])
    mask = rng.random(X.shape) < 0.3
    X[mask] = rng.choice(specials, mask.sum())
    return X


@settings(max_examples=60, deadline=None)
@given(
    st.lists(programs(ARITH, max_depth=7), min_size=1, max_size=8),
    seeds,
    st.integers(1, 40),
    st.integers(1, 16),
    st.sampled_from([0, 1, 3, 256]),
)
def test_tape_equals_reference_with_nonfinite_inputs(progs, seed, n_cases, block, share):
    """Bit-equal values and the same non-finite flags, protected % and inf/NaN included,
    each tree alone or with subtrees shared (a cap of 1 or 3 leaves most unshared)."""
    X = with_specials(np.random.default_rng(seed), n_cases)
    with patch.object(compiled, "SHARE_FROM", 1):  # share at any number of cases
        fast = Interpreter(ARITH, block=block, share=share).run(progs, X)
    slow = ReferenceInterpreter(ARITH).run(progs, X)
    assert np.array_equal(fast.values.view(np.int64), slow.values.view(np.int64))
    assert np.array_equal(fast.nonfinite, slow.nonfinite)


@settings(max_examples=40, deadline=None)
@given(st.lists(programs(ARITH, max_depth=6), min_size=1, max_size=5), seeds)
def test_tape_rows_are_the_stack_machines(progs, seed):
    """Each branch's values equal those of ``vector_branch`` on the same workspace."""
    X = with_specials(np.random.default_rng(seed), 7)
    codes, vals, offsets = pack(progs, 1)
    out = np.empty((len(progs), 1, len(X)))
    bad = np.zeros((len(progs), len(X)), dtype=bool)
    XT = X.T.copy()
    assert run_pure(codes, vals, offsets, *tables(ARITH), XT, ARITH.n_regs, 4, out, bad, 2)
    W = np.zeros((2 + 2 * 64 + 2, len(X)))
    W[:2] = X.T
    slot = np.empty(65, dtype=np.int64)
    for p in range(len(progs)):
        t = tables(ARITH)[:5]
        row = vector_branch(codes, vals, offsets[p, 0], offsets[p, 1], *t, W, len(X), 2, 0, 2, slot)
        expect = np.where(np.isfinite(W[row]), W[row], 0.0)
        assert np.array_equal(out[p, 0].view(np.int64), expect.view(np.int64))
        assert np.array_equal(bad[p], ~np.isfinite(W[row]))


def test_record_skips_terminals_and_prog():
    """Variables and ``prog2`` make no instruction; a lone variable's root is its input row."""
    progs = [parse_program(ARITH, t) for t in ("x", "(prog2 x (% y x))", "(+ 1.5 y)")]
    codes, vals, offsets = pack(progs, 1)
    ins, fill, at, root, shared, n_rows = record(
        codes, vals, offsets, *tables(ARITH), 2, 0, 2, 0, NO_WORK
    )
    assert at.tolist() == [0, 0, 1, 3] and len(shared) == 0
    assert root[0, 0] == 0  # x is input row 0
    assert ins[0, 0] == int(ARITH.kind[codes[offsets[1, 0] + 2]])  # the % node
    assert ins[0, 2:4].tolist() == [1, 0]  # y / x, read where they lie
    assert fill[1] == 1.5 and n_rows == 2 + 2 * 2 + 2  # stack depth 2


def test_shared_subtrees_are_recorded_once_up_to_the_cap():
    """Repeated subtrees get a shared row each, ``(+ (% y x) x)`` on top of ``(% y x)``;
    subtrees that occur once, and those past the cap, stay in their trees' tapes."""
    texts = ["(% y x)", "(* (% y x) 2.0)", "(+ (% y x) x)", "(- (+ (% y x) x) y)", "(% x y)"]
    codes, vals, offsets = pack([parse_program(ARITH, t) for t in texts], 1)
    ins, _, _, root, shared, n_rows = record(
        codes, vals, offsets, *tables(ARITH), 2, 0, 2, 8, NO_WORK
    )
    assert len(shared) == 2  # y/x (4 times) and (y/x)+x (twice)
    assert len(ins) == 4  # the constant 2.0, the * that reads it, the -, and x/y
    first = n_rows - 2
    assert root[:, 0].tolist() == [first, ins[1, 1], first + 1, ins[2, 1], ins[3, 1]]
    assert shared[1, 2:4].tolist() == [first, 0]  # (+ (% y x) x) reads the shared row
    capped = record(codes, vals, offsets, *tables(ARITH), 2, 0, 2, 1, NO_WORK)
    assert len(capped[4]) == 1 and len(capped[0]) == len(ins) + 2  # and + twice


def test_impure_population_is_left_to_the_other_kernels():
    """A code that is not pure: False, and nothing written."""
    codes, vals, offsets = pack([parse_program(ARITH, "(+ x y)")], 1)
    out = np.full((1, 1, 3), 7.0)
    bad = np.zeros((1, 3), dtype=bool)
    t = (*tables(ARITH)[:5], np.zeros_like(ARITH.pure))
    assert not run_pure(codes, vals, offsets, *t, np.zeros((2, 3)), 0, 4, out, bad)
    assert (out == 7.0).all() and not bad.any()


def test_one_interpreter_reuses_its_buffers_across_populations():
    """Large, small, then large again: the kept buffers hold nothing over."""
    rng = np.random.default_rng(5)
    interp = Interpreter(ARITH, block=8)
    for n_progs, n_cases in ((30, 300), (2, 3), (40, 20), (1, 70), (30, 260)):
        progs = [
            generate_program(ARITH, rng, int(rng.integers(0, 7)), "grow", 300)
            for _ in range(n_progs)
        ]
        X = with_specials(rng, n_cases)
        fast = interp.run(progs, X)
        slow = ReferenceInterpreter(ARITH).run(progs, X)
        assert np.array_equal(fast.values.view(np.int64), slow.values.view(np.int64))
        assert np.array_equal(fast.nonfinite, slow.nonfinite)


def test_interpreter_pickles_without_its_buffers():
    import pickle

    interp = Interpreter(ARITH, share=7)
    X = with_specials(np.random.default_rng(1), 300)
    progs = [parse_program(ARITH, "(+ (% x y) (% x y))")]
    before = interp.run(progs, X).values
    copy = pickle.loads(pickle.dumps(interp))
    assert copy.share == 7 and np.array_equal(copy.run(progs, X).values, before)
