"""Simplification keeps what programs compute, checked by evaluating before and after."""

from __future__ import annotations

import numpy as np
from gp_helpers import arithmetic_architecture, inputs, programs, seeds, typed_architecture
from hypothesis import given, settings
from scan_domain import scan_architecture, scan_data

from evorob.evolve.gp import (
    Architecture,
    Branch,
    PrimitiveSet,
    ReferenceInterpreter,
    format_program,
    parse_program,
    simplify,
)
from evorob.evolve.gp.simplify import live_branches

ARITH = arithmetic_architecture(transcendental=True)
SCAN = scan_architecture()
TYPED = typed_architecture()


def same_values(arch, a, b, X, data=None):
    """``b`` computes what ``a`` does: the values of the branches it reads, no new flags.

    The branches that are not live in ``b`` (see :func:`live_branches`) are
    replaced by small trees: nothing reads their values (at most registers
    they never write, which are 0), and a case flagged non-finite only by one
    of them is no longer flagged. Where every branch stays live, the flags are
    equal too.
    """
    ref = ReferenceInterpreter(arch)
    before, after = ref.run([a], X, data), ref.run([b], X, data)
    live = sorted(live_branches(arch, b))
    assert live[-1] == arch.n_branches - 1
    if not np.array_equal(before.values[:, live], after.values[:, live]):
        return False
    if len(live) == len(live_branches(arch, a)) == arch.n_branches:
        return np.array_equal(before.nonfinite, after.nonfinite)
    return not np.any(after.nonfinite & ~before.nonfinite)


@settings(max_examples=60)
@given(programs(SCAN, max_depth=5), seeds)
def test_simplified_loop_programs_compute_the_same(prog, seed):
    X, data = scan_data(np.random.default_rng(seed), 7)
    small = simplify(SCAN, prog)
    SCAN.validate(small)
    assert len(small) <= len(prog)
    assert same_values(SCAN, prog, small, X, data)


@settings(max_examples=60)
@given(programs(ARITH, max_depth=6), seeds)
def test_simplified_arithmetic_computes_the_same(prog, seed):
    X = inputs(np.random.default_rng(seed), 9)
    small = simplify(ARITH, prog)
    ARITH.validate(small)
    assert len(small) <= len(prog)
    assert same_values(ARITH, prog, small, X)


def test_rewrites():
    cases = {
        "(+ x 0)": "x",
        "(* 1 (- y 0))": "y",
        "(% x 1)": "x",
        "(* 2 (+ 1.5 1))": "5.0",
        "(if-le 1 2 x y)": "x",
        "(if-le x y (sqr x) (sqr x))": "(sqr x)",
        "(prog2 (+ x y) y)": "y",
        "(* x 0)": "(* x 0.0)",  # not 0 when x is infinite
        "(- x x)": "(- x x)",
    }
    for text, want in cases.items():
        assert format_program(ARITH, simplify(ARITH, parse_program(ARITH, text))) == want


def test_break_dead_writes_and_unreachable_code():
    text = """
        scan0: (scan-right w1 (prog2 (set-a window-mean) (+ (prog2 break (set-b 1)) read-c)))
        scan1: (scan-left w0 (prog3 (set-b 2) (set-c value) (+ read-c 0)))
        rpb: (+ mem0a mem1b)
    """
    prog = parse_program(SCAN, text)
    small = simplify(SCAN, prog)
    lines = format_program(SCAN, small).splitlines()
    # (+ (prog2 break ...) read-c) runs break first: it is just break.
    assert lines[0] == "scan0: (scan-right w1 (prog2 (set-a window-mean) break))"
    # set-c is read in its own branch; set-b is read by rpb through mem1b.
    assert lines[1] == "scan1: (scan-left w0 (prog3 (set-b 2.0) (set-c value) read-c))"
    X, data = scan_data(np.random.default_rng(0), 9)
    assert same_values(SCAN, prog, small, X, data)
    dead = parse_program(SCAN, "(scan-left w0 (set-c 1)) (scan-left w0 (set-a value)) (+ 1 mem0a)")
    # Branch 0 never writes a, so mem0a is 0; then nothing reads c of branch 0 or a of 1.
    assert format_program(SCAN, simplify(SCAN, dead, dead_branches=False)).splitlines() == [
        "scan0: (scan-left w0 1.0)",
        "scan1: (scan-left w0 value)",
        "rpb: 1.0",
    ]
    # Neither branch is read at all: both become the smallest tree of their root type.
    assert format_program(SCAN, simplify(SCAN, dead)).splitlines() == [
        "scan0: (scan-right w0 0.0)",
        "scan1: (scan-right w0 0.0)",
        "rpb: 1.0",
    ]
    assert live_branches(SCAN, dead) == {2}


def test_nothing_to_do_returns_the_same_object():
    prog = parse_program(ARITH, "(+ x y)")
    assert simplify(ARITH, prog) is prog


def chain_architecture():
    """Four branches: b1 reads b0, b2 reads b0 and b1, the result reads b1 and b2."""
    sets = []
    for b in range(4):
        ps = PrimitiveSet(f"b{b}" if b < 3 else "rpb")
        ps.add_builtins("+", "-", "*", "%", "exp", "if-le", "prog2", "prog3")
        ps.add_variable("x", 0)
        ps.add_ephemeral("R", -2.0, 2.0)
        if b < 3:
            ps.add_registers("ab")
        for src in range(max(0, b - 2), b):
            ps.add_memory(src, "ab", prefix=f"m{src}")
        sets.append(Branch(ps.name, ps))
    return Architecture(sets)


CHAIN = chain_architecture()


@settings(max_examples=80)
@given(programs(CHAIN, max_depth=5), seeds)
def test_simplified_branch_chains_compute_the_same(prog, seed):
    X = inputs(np.random.default_rng(seed), 9, n_vars=1)
    small = simplify(CHAIN, prog)
    CHAIN.validate(small)
    assert len(small) <= len(prog)
    assert same_values(CHAIN, prog, small, X)
    # Simplifying again finds nothing more to do.
    assert simplify(CHAIN, small) == small


def test_dead_branches_follow_the_reads_of_live_branches():
    def show(text):
        return format_program(CHAIN, simplify(CHAIN, parse_program(CHAIN, text))).splitlines()

    # rpb reads b2's a; b2 reads b1's a; b1 reads nothing: b0 is dead.
    prog = """
        b0: (set-a (* x 3))
        b1: (set-a (+ x 1))
        b2: (set-a (* m1a m1a))
        rpb: (- m2a x)
    """
    assert live_branches(CHAIN, parse_program(CHAIN, prog)) == {1, 2, 3}
    assert show(prog) == [
        "b0: 0.0",
        "b1: (set-a (+ x 1.0))",
        "b2: (set-a (* m1a m1a))",
        "rpb: (- m2a x)",
    ]
    # Now b1 reads b0, so b0 lives through b1; b2 is read by nobody.
    prog = """
        b0: (set-b (* x 3))
        b1: (set-a (+ m0b 1))
        b2: (set-a (* m1a m1a))
        rpb: (- m1a x)
    """
    assert live_branches(CHAIN, parse_program(CHAIN, prog)) == {0, 1, 3}
    assert show(prog)[:3] == ["b0: (set-b (* x 3.0))", "b1: (set-a (+ m0b 1.0))", "b2: 0.0"]
    # A register of b1 the result reads but b1 never writes is 0: b1 and then b0 go too.
    prog = """
        b0: (set-b (* x 3))
        b1: (set-a (+ m0b 1))
        b2: (set-a (* m1b m1a))
        rpb: (- m1b x)
    """
    assert show(prog) == ["b0: 0.0", "b1: 0.0", "b2: 0.0", "rpb: (- 0.0 x)"]


def test_progn_keeps_only_its_effects_and_last_argument():
    text = """
        scan0: (scan-right w1 (prog3 (set-a value) (+ value 1) pos))
        scan1: (scan-left w0 (prog3 (+ pos 1) (sqr value) (set-b (set-b pos))))
        rpb: (+ mem0a mem1b)
    """
    prog = parse_program(SCAN, text)
    small = simplify(SCAN, prog)
    assert format_program(SCAN, small).splitlines()[:2] == [
        "scan0: (scan-right w1 (prog2 (set-a value) pos))",
        "scan1: (scan-left w0 (set-b pos))",
    ]
    X, data = scan_data(np.random.default_rng(3), 9)
    assert same_values(SCAN, prog, small, X, data)


def test_registers_never_written_read_as_zero():
    prog = parse_program(
        TYPED, "typed: (set-b (+ read-a (* x 2)))\nroot: (choose (<= ma x) (+ mb x))"
    )
    small = simplify(TYPED, prog)
    # read-a is 0 (nothing writes a); ma stays: the root branch has no constants to write 0 with.
    assert format_program(TYPED, small).splitlines() == [
        "typed: (set-b (* x 2))",
        "root: (choose (<= ma x) (+ mb x))",
    ]
    X = np.column_stack([inputs(np.random.default_rng(1), 9, 1), np.ones(9)])
    assert same_values(TYPED, prog, small, X)
    # Nothing reads b any more: the typed branch is dead.
    prog = parse_program(TYPED, "typed: (set-b (+ read-a (* x 2)))\nroot: (choose (<= ma x) x)")
    assert format_program(TYPED, simplify(TYPED, prog)).splitlines()[0] == "typed: 0"


def test_without_dead_branch_removal_every_value_is_kept():
    prog = parse_program(CHAIN, "b0: (exp (* x 1000))\nb1: x\nb2: x\nrpb: (+ x 0)")
    kept = simplify(CHAIN, prog, dead_branches=False)
    assert format_program(CHAIN, kept).splitlines()[0] == "b0: (exp (* x 1000.0))"
    X = np.array([[1.0], [2.0]])
    ref = ReferenceInterpreter(CHAIN)
    before, after = ref.run([prog], X), ref.run([kept], X)
    assert np.array_equal(before.values, after.values)
    assert np.array_equal(before.nonfinite, after.nonfinite)
    assert before.nonfinite.all()  # exp overflows in b0: the flag comes from a dead branch
    # Removing b0 clears that flag; the result stays the same.
    small = simplify(CHAIN, prog)
    removed = ref.run([small], X)
    assert np.array_equal(removed.result, before.result)
    assert not removed.nonfinite.any()
