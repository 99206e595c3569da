"""Martin's primitives: semantics on hand-made images, interpreters that agree, fitness."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evorob.evolve.executors import ProcessExecutor
from evorob.evolve.gp import (
    Interpreter,
    ReferenceInterpreter,
    Variation,
    parse_program,
    ramped_half_and_half,
)
from evorob.vision.data.dataset import Dataset
from evorob.vision.perception.baselines import Baseline
from evorob.vision.perception.features import precompute
from evorob.vision.perception.interpreter import BranchCache, LaidOutFeatures, VisionInterpreter
from evorob.vision.perception.primitives import (
    domain_data,
    horswill_program_text,
    seed_program_text,
    vision_architecture,
)
from evorob.vision.perception.windows import RECTANGLE_NAMES, STAT_NAMES
from evorob.vision.problem import VisionProblem

EMPTY = "(iterate-horizontal r22 0.0)"


def image_dataset(images: np.ndarray, targets: int = 5) -> Dataset:
    n, _, w = images.shape
    labels = np.full((n, w), targets, np.int16)
    return Dataset(Path("."), tuple(f"i{k}.png" for k in range(n)), images.astype(np.uint8), labels)


@pytest.fixture(scope="module")
def small():
    """Three random 24 x 16 images, three columns each."""
    rng = np.random.default_rng(7)
    imgs = rng.integers(0, 256, (3, 16, 24))
    imgs[1, 4:9, 5:15] = 230
    ds = image_dataset(imgs)
    feats = precompute(ds, np.array([0, 11, 23]))
    return ds, feats


def run_both(text: str, feats, width: int, height: int) -> np.ndarray:
    """Estimates from the lockstep interpreter, checked against the GP reference one."""
    arch = vision_architecture(width, height)
    prog = parse_program(arch, text)
    fast = VisionInterpreter(arch).estimates([prog], LaidOutFeatures(feats))[0]
    X = feats.cases.column[:, None].astype(np.float64)
    ref = ReferenceInterpreter(arch).run([prog], X, domain_data(feats)).result[0]
    np.testing.assert_array_equal(fast, ref)
    return fast


def program(wib0: str, rpb: str, wib1: str = EMPTY) -> str:
    return f"wib0: {wib0}\nwib1: {wib1}\nwib2: {EMPTY}\nrpb: {rpb}"


def test_table_one_and_two_primitive_sets():
    arch = vision_architecture()
    wib = set(arch.branches[0].primitives.names)
    assert {"iterate-vertical", "iterate-horizontal", *RECTANGLE_NAMES} <= wib
    assert {"*", "+", "%", "-", "sqr", "R", "prog2", "prog3", "break", "if-le"} <= wib
    assert {"x-obstacle", "area", "image-max-x", "image-max-y", "first-rect", "x", "y"} <= wib
    assert {f"set-{r}" for r in "abcde"} | {f"read-{r}" for r in "abcde"} <= wib
    assert set(STAT_NAMES) <= wib and len(STAT_NAMES) == 16
    rpb = set(arch.branches[3].primitives.names)
    mem = {f"mem{b}{r}" for b in range(3) for r in "abcde"}
    assert (
        rpb
        == {"+", "-", "*", "%", "sqr", "if-le", "R", "x-obstacle", "image-max-x", "image-max-y"}
        | mem
    )
    assert arch.primitives[arch.code_by_name[3]["image-max-x"]].value == 319.0
    assert arch.primitives[arch.code_by_name[3]["image-max-y"]].value == 239.0
    assert [b.name for b in arch.branches] == ["wib0", "wib1", "wib2", "rpb"]


def test_iterate_vertical_climbs_from_the_bottom_to_the_top(small):
    _, feats = small
    # The first window is at the bottom row, the last at the top; H steps.
    first = "(iterate-vertical r22 (if-le first-rect 0.5 0.0 (set-a y)))"
    np.testing.assert_array_equal(run_both(program(first, "mem0a"), feats, 24, 16), 15)
    last = "(iterate-vertical r22 (set-a y))"
    np.testing.assert_array_equal(run_both(program(last, "mem0a"), feats, 24, 16), 0)
    count = "(iterate-vertical r22 (set-a (+ read-a 1.0)))"
    np.testing.assert_array_equal(run_both(program(count, "mem0a"), feats, 24, 16), 16)
    column = "(iterate-vertical r22 (set-b x))"
    np.testing.assert_array_equal(
        run_both(program(column, "mem0b"), feats, 24, 16), [0, 11, 23] * 3
    )


def test_iterate_horizontal_moves_along_the_bottom_row(small):
    _, feats = small
    count = "(iterate-horizontal r33 (prog2 (set-a (+ read-a 1.0)) (set-b x)))"
    np.testing.assert_array_equal(
        run_both(program(count, "(+ (* mem0a 100.0) mem0b)"), feats, 24, 16), 2423
    )
    row = "(iterate-horizontal r33 (set-c y))"
    np.testing.assert_array_equal(run_both(program(row, "mem0c"), feats, 24, 16), 15)


def test_break_ends_the_loop_at_once(small):
    _, feats = small
    # Count steps until the window reaches row 10; the write after break never runs.
    body = "(prog3 (set-a (+ read-a 1.0)) (if-le y 10.0 break 0.0) (set-b y))"
    est = run_both(
        program(f"(iterate-vertical r22 {body})", "(+ (* mem0a 100.0) mem0b)"), feats, 24, 16
    )
    np.testing.assert_array_equal(est, 6 * 100 + 11)


def test_if_le_runs_only_the_arm_it_takes(small):
    _, feats = small
    body = "(if-le 1.0 0.0 (set-a 5.0) (set-b 7.0))"
    est = run_both(
        program(f"(iterate-vertical r22 {body})", "(+ (* mem0a 10.0) mem0b)"), feats, 24, 16
    )
    np.testing.assert_array_equal(est, 7)


def test_registers_start_at_zero_per_branch_and_case(small):
    _, feats = small
    # wib1 reads its own register a before writing it: 0 at its first step.
    wib1 = "(iterate-vertical r22 (if-le first-rect 0.5 0.0 (set-c (+ read-a read-c))))"
    est = run_both(
        program("(iterate-vertical r22 (set-a 9.0))", "(+ mem0a mem1c)", wib1), feats, 24, 16
    )
    np.testing.assert_array_equal(est, 9)


def test_area_is_the_clipped_rectangle(small):
    _, feats = small
    # r2020 at the bottom row of column 11 covers rows 5..15 (11 rows) and columns 1..20.
    body = "(if-le first-rect 0.5 0.0 (set-c area))"
    est = run_both(program(f"(iterate-vertical r2020 {body})", "mem0c"), feats, 24, 16)
    np.testing.assert_array_equal(est.reshape(3, 3)[:, 1], 220)
    # At column 0 only columns 0..9 remain.
    np.testing.assert_array_equal(est.reshape(3, 3)[:, 0], 110)


def test_statistics_terminals_read_the_window(small):
    _, feats = small
    ds, _ = small
    body = "(if-le first-rect 0.5 0.0 (prog2 (set-a avg-raw) (set-b sq-raw)))"
    est = run_both(
        program(f"(iterate-vertical r33 {body})", "(- mem0b (sqr mem0a))"), feats, 24, 16
    )
    # Variance of the clipped 3 x 2 window at the bottom of each column.
    for k, (i, x) in enumerate(zip(feats.cases.image, feats.cases.column, strict=True)):
        win = ds.images[i, 14:16, max(x - 1, 0) : x + 2].astype(float)
        assert est[k] == pytest.approx(win.var(), rel=1e-4, abs=1e-2)


def test_protected_division_and_image_size_literals(small):
    _, feats = small
    est = run_both(
        program(EMPTY, "(+ (% 5.0 0.0) (+ (* image-max-x 100.0) image-max-y))"), feats, 24, 16
    )
    np.testing.assert_array_equal(est, 1 + 2300 + 15)
    np.testing.assert_array_equal(
        run_both(program(EMPTY, "x-obstacle"), feats, 24, 16), [0, 11, 23] * 3
    )


def test_seed_individual_finds_the_bottom_edge_of_a_bright_square():
    img = np.full((1, 240, 320), 50)
    img[0, 80:150, 100:220] = 200  # bottom edge at row 149
    ds = image_dataset(img, targets=149)
    feats = precompute(ds, np.array([160]))
    est = run_both(seed_program_text(100.0), feats, 320, 240)
    # Figure 1 climbs with the r2020 window: it first differs from the bottom
    # window two rows after the window's top edge reaches the square.
    assert est[0] == 149 + 10 - 1
    assert est[0] == Baseline("seed", 100.0, "r2020").estimate(ds, feats)[0]


@pytest.mark.parametrize(("rect", "threshold"), [("r32", 40.0), ("r88", 120.0), ("r2020", 30.0)])
def test_horswill_program_gives_the_horswill_baseline_estimates(rect, threshold):
    rng = np.random.default_rng(3)
    imgs = np.full((2, 60, 80), 90) + rng.integers(0, 12, (2, 60, 80))
    imgs[0, 10:35, 20:60] = rng.integers(0, 256, (25, 40))  # a textured obstacle
    imgs[1, 25:40, 5:30] = 220  # a bright, flat one: edges only at its border
    ds = image_dataset(imgs)
    feats = precompute(ds, np.array([0, 10, 25, 40, 55, 79]))
    est = run_both(horswill_program_text(rect, threshold), feats, 80, 60)
    np.testing.assert_array_equal(est, Baseline("horswill", threshold, rect).estimate(ds, feats))
    assert len(set(est.tolist())) > 2  # the climb ends at different rows, not always at the top


def test_horswill_program_rejects_an_unknown_rectangle():
    with pytest.raises(ValueError, match="unknown rectangle 'r99'"):
        horswill_program_text("r99", 1.0)


def test_fitness_and_hits_of_a_known_program(small):
    _, feats = small
    problem = VisionProblem(feats)
    arch = vision_architecture(24, 16)
    # Every target is row 5: a constant 6.5 is 1.5 off (a hit), 30.0 is 25 off (capped at 20).
    progs = [parse_program(arch, program(EMPTY, c)) for c in ("6.5", "30.0", "5.0")]
    ev = problem.evaluate(progs, np.zeros(3, np.uint64))
    np.testing.assert_array_equal(ev.fitness, [9 * 1.5, 9 * 20.0, 0.0])
    np.testing.assert_array_equal(ev.measures["hits"], [9, 0, 9])
    np.testing.assert_array_equal(ev.measures["size"], [len(p) for p in progs])
    s = problem.scores(progs[0])
    _, err, hits, _ = s.per_image()
    np.testing.assert_array_equal(err, [1.5] * 3)
    np.testing.assert_array_equal(hits, [3] * 3)
    clone = pickle.loads(pickle.dumps(problem))
    np.testing.assert_array_equal(clone.evaluate(progs, np.zeros(3, np.uint64)).fitness, ev.fitness)


def test_overflow_counts_as_the_worst_error(small):
    _, feats = small
    arch = vision_architecture(24, 16)
    blow_up = "(sqr (sqr (sqr (sqr (sqr (sqr (sqr (sqr (sqr (sqr (+ 200.0 image-max-x)))))))))))"
    ev = VisionProblem(feats).evaluate(
        [parse_program(arch, program(EMPTY, blow_up))], np.zeros(1, np.uint64)
    )
    assert ev.fitness[0] == 9 * 20.0 and ev.measures["nonfinite"][0] == 9


@settings(max_examples=12)
@given(seed=st.integers(0, 2**31 - 1))
def test_lockstep_interpreter_equals_gp_interpreters_on_random_programs(small, seed):
    _, feats = small
    arch = vision_architecture(24, 16)
    progs = ramped_half_and_half(arch, 6, np.random.default_rng(seed), 2, 5, max_nodes=400)
    fast = VisionInterpreter(arch).estimates(progs, LaidOutFeatures(feats))
    X = feats.cases.column[:, None].astype(np.float64)
    data = domain_data(feats)
    for ref in (
        ReferenceInterpreter(arch).run(progs, X, data),
        Interpreter(arch).run(progs, X, data),
    ):
        bad = ref.nonfinite
        # Where a branch overflowed the GP interpreters record 0.0 and flag
        # the case; elsewhere the estimates are identical.
        same = np.where(bad, ~np.isfinite(fast) | (fast == ref.result), fast == ref.result)
        assert same.all()


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), threads=st.integers(1, 3))
def test_branch_cache_and_threads_leave_the_estimates_unchanged(small, seed, threads):
    """Generations of offspring through one small cache (it evicts) on several
    threads give, bit for bit, what a fresh interpreter gives program by program."""
    _, feats = small
    arch = vision_architecture(24, 16)
    rng = np.random.default_rng(seed)
    lf = LaidOutFeatures(feats)
    interp = VisionInterpreter(arch)
    cache = BranchCache(len(lf), max_bytes=40 * 5 * 8 * len(lf))  # room for 40 branches
    pop = ramped_half_and_half(arch, 30, rng, 2, 6, max_nodes=300)
    limits = Variation(max_nodes=300, subtree_mutation=0.1, point_mutation=0.1)
    for _ in range(4):
        warm = interp.estimates(pop, lf, cache, threads)
        cold = np.vstack([VisionInterpreter(arch).estimates([p], lf) for p in pop])
        np.testing.assert_array_equal(warm, cold)
        pop = limits.vary(arch, pop, rng)
    # Hits, and evictions (more branches run than the store holds).
    assert cache.hits > 0 and cache.misses > len(cache)


def test_problem_is_the_same_with_and_without_its_cache_and_threads(small):
    _, feats = small
    arch = vision_architecture(24, 16)
    pop = ramped_half_and_half(arch, 40, np.random.default_rng(3), 2, 6, max_nodes=300)
    kids = Variation(max_nodes=300).vary(arch, pop, np.random.default_rng(4))
    seeds = np.zeros(len(pop), np.uint64)
    plain = VisionProblem(feats, cache_bytes=0)
    cached = pickle.loads(pickle.dumps(VisionProblem(feats, threads=2)))
    for batch in (pop, kids, kids):
        a, b = plain.evaluate(batch, seeds), cached.evaluate(batch, seeds)
        np.testing.assert_array_equal(a.fitness, b.fitness)
        for name in a.measures:
            np.testing.assert_array_equal(a.measures[name], b.measures[name])
    assert cached.cache is not None and cached.cache.hits > 0


def test_process_executor_runs_the_vision_problem_on_threads(small):
    _, feats = small
    arch = vision_architecture(24, 16)
    pop = ramped_half_and_half(arch, 20, np.random.default_rng(5), 2, 6, max_nodes=300)
    seeds = np.zeros(len(pop), np.uint64)
    serial = VisionProblem(feats, cache_bytes=0).evaluate(pop, seeds)
    with ProcessExecutor(2) as ex:
        threaded = ex.evaluate(VisionProblem(feats), pop, seeds)
        assert ex._pool is None  # no worker processes were started
    np.testing.assert_array_equal(serial.fitness, threaded.fitness)


def test_precomputed_features_are_laid_out_without_a_copy(small):
    """precompute stores the statistics case-last, so the problem holds them once."""
    _, feats = small
    lf = LaidOutFeatures(feats)
    assert np.shares_memory(lf.vertical, feats.vertical)
    assert np.shares_memory(lf.horizontal, feats.horizontal)
    np.testing.assert_array_equal(np.moveaxis(lf.vertical, -1, 0), feats.vertical)
