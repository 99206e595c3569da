"""GP interpreter throughput: evorob vs DEAP, gplearn and pyoperon on the same trees.

1000 random trees (ramped half-and-half, depths 2 to 6, functions + - * and
protected %, terminals x0..x4) are drawn once with evorob's generator and
translated node for node into each library's own representation. Each
library then evaluates all of them over 100, 1000 and 10,000 random cases,
on one thread, and the table reports node evaluations per second
(nodes of all trees x cases / CPU seconds; best of ``--repeats``).

- evorob: ``Interpreter.run`` on the whole population (float64, packing
  included), with its default sharing of subtrees across the population
  (``share=512``: e.g. ``(% x1 x3)`` is computed once for every tree that has
  it; the values are the same bits). The row **evorob, each tree alone**
  (``share=0``) evaluates every tree on its own, as the other libraries do.
- DEAP: ``gp.compile`` of each tree to a lambda, then a Python loop over the
  cases (the way DEAP's examples evaluate); timed on an even subset of the
  trees when the full set would take long. A second row calls the compiled
  lambdas once on numpy columns instead.
- gplearn: ``_Program.execute`` (numpy per node; its % gives 1 when
  ``|b| <= 0.001``).
- pyoperon: ``EvaluateTrees(..., nthread=1)`` (float32; operon has no
  protected division, so % is its plain ``Div``).

A library that cannot be imported gets a row saying so.

Two more rows, same run: a **generation** of a population of 2000 on 1000
cases of a regression target (tournament 7 selection, 90% subtree crossover
with 90% internal points and 10% reproduction, depth limit 17, then the
evaluation of the offspring: sum of absolute errors) and building the
**initial population** of 2000 (ramped half-and-half, depths 2 to 6): evorob's
``Evolution.step`` and ``ramped_half_and_half`` against DEAP's
``selTournament`` + ``varAnd`` (``cxOnePointLeafBiased``, ``staticLimit``)
+ evaluation through ``gp.compile`` on numpy columns (DEAP's fastest way
here), and ``genHalfAndHalf``. CPU seconds, best of ``--repeats``.

The figures go into the ``gp`` section of ``benchmarks/RESULTS.md`` (other
sections are kept) with the command line and the load average.

    python benchmarks/gp_throughput.py [--trees 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import operator
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _results import markdown_table, update_section

from evorob.evolve.gp import Architecture, Interpreter, PrimitiveSet, ramped_half_and_half

CASES = (100, 1000, 10_000)
ALONE = "evorob, each tree alone"
NAMES = {"+": "add", "-": "sub", "*": "mul", "%": "div"}


def make_trees(n: int, seed: int) -> tuple[Architecture, list, list[list[str]]]:
    ps = PrimitiveSet("bench")
    ps.add_builtins("+", "-", "*", "%")
    for i in range(5):
        ps.add_variable(f"x{i}", i)
    arch = Architecture.single(ps)
    programs = ramped_half_and_half(arch, n, np.random.default_rng(seed), 2, 6)
    prefix = [[arch.primitives[c].name for c in p.branches[0].codes] for p in programs]
    return arch, programs, prefix


def best_time(fn, repeats: int) -> float:
    """Least CPU seconds of the process over ``repeats`` calls.

    Every library runs on one thread, so process CPU time is its run time
    and does not count the time other jobs on a shared machine take.
    """
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def bench_evorob(arch, programs, prefix, X, repeats, share=None):
    interp = Interpreter(arch) if share is None else Interpreter(arch, share=share)
    interp.run(programs[:2], X[:10])  # compile (or load from cache)
    seconds = best_time(lambda: interp.run(programs, X), repeats)
    return seconds, sum(map(len, prefix)), interp.run(programs, X).result


def protected_div(a, b):
    return a / b if abs(b) >= 1e-6 else 1.0


def numpy_protected_div(a, b):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(b) >= 1e-6, np.divide(a, b), 1.0)


def deap_set(div):
    from deap import gp

    pset = gp.PrimitiveSet("MAIN", 5)
    for name, fn in (("add", operator.add), ("sub", operator.sub), ("mul", operator.mul)):
        pset.addPrimitive(fn, 2, name=name)
    pset.addPrimitive(div, 2, name="div")
    pset.renameArguments(**{f"ARG{i}": f"x{i}" for i in range(5)})
    return pset


def deap_trees(pset, prefix):
    from deap import gp

    return [gp.PrimitiveTree([pset.mapping[NAMES.get(t, t)] for t in tree]) for tree in prefix]


def bench_deap_loop(prefix, X, repeats, budget):
    from deap import gp

    pset = deap_set(protected_div)
    # An even subset of the trees keeps the Python loop within the budget of node evaluations.
    step = max(1, int(np.ceil(sum(map(len, prefix)) * len(X) / budget)))
    subset = deap_trees(pset, prefix[::step])
    rows = X.tolist()

    def run():
        for tree in subset:
            f = gp.compile(tree, pset)
            for row in rows:
                f(*row)

    seconds = best_time(run, min(repeats, 2))
    f0 = gp.compile(subset[0], pset)
    return seconds, sum(len(t) for t in subset), np.array([[f0(*r) for r in rows]]), step


def bench_deap_numpy(prefix, X, repeats):
    from deap import gp

    pset = deap_set(numpy_protected_div)
    trees = deap_trees(pset, prefix)
    cols = [X[:, i] for i in range(5)]
    funcs = [gp.compile(t, pset) for t in trees]
    seconds = best_time(lambda: [f(*cols) for f in funcs], repeats)
    return (
        seconds,
        sum(map(len, prefix)),
        np.array([np.broadcast_to(f(*cols), len(X)) for f in funcs]),
    )


def bench_gplearn(prefix, X, repeats):
    from gplearn import functions
    from gplearn._program import _Program

    fs = {"+": functions.add2, "-": functions.sub2, "*": functions.mul2, "%": functions.div2}
    progs = []
    for tree in prefix:
        prog = [fs[t] if t in fs else int(t[1:]) for t in tree]
        progs.append(
            _Program(
                list(fs.values()),
                {2: list(fs.values())},
                (2, 6),
                "half and half",
                5,
                None,
                None,
                0.05,
                0.0,
                np.random.RandomState(0),
                program=prog,
            )
        )
    seconds = best_time(lambda: [p.execute(X) for p in progs], repeats)
    return seconds, sum(map(len, prefix)), np.array([p.execute(X) for p in progs])


def bench_operon(prefix, X, repeats):
    import pyoperon as op

    ds = op.Dataset(np.asfortranarray(X))
    hashes = [v.Hash for v in ds.Variables]
    make = {"+": op.Node.Add, "-": op.Node.Sub, "*": op.Node.Mul, "%": op.Node.Div}
    trees = []
    for tree in prefix:
        nodes = []
        for t in reversed(tree):  # operon is postfix, first argument right before its parent
            if t in make:
                nodes.append(make[t]())
            else:
                node = op.Node.Variable(1.0)
                node.HashValue = hashes[int(t[1:])]
                nodes.append(node)
        trees.append(op.Tree(nodes).UpdateNodes())
    rng = op.Range(0, len(X))
    out = np.zeros((len(trees), len(X)), dtype=np.float32)
    seconds = best_time(lambda: op.EvaluateTrees(trees, ds, rng, out, nthread=1), repeats)
    return seconds, sum(t.Length for t in trees), out.astype(np.float64)


GEN_POP, GEN_CASES = 2000, 1000


def regression_data(seed: int) -> tuple[np.ndarray, np.ndarray]:
    X = np.random.default_rng(seed).uniform(-1.0, 1.0, (GEN_CASES, 5))
    return X, X[:, 0] ** 2 + X[:, 1] * X[:, 2] - X[:, 3]


def bench_evorob_generation(arch, seed: int, repeats: int) -> tuple[float, float]:
    """CPU seconds of a generation (select + vary + evaluate) and of the initial population."""
    from evorob.evolve import Evolution, Tournament
    from evorob.evolve.gp import CaseErrorProblem, GPRepresentation

    ramped_half_and_half(arch, 10, np.random.default_rng(0), 2, 6)  # compile (or load)
    init = best_time(
        lambda: ramped_half_and_half(arch, GEN_POP, np.random.default_rng(seed), 2, 6), repeats
    )
    X, y = regression_data(seed)
    evo = Evolution(CaseErrorProblem(arch, X, y), GPRepresentation(arch), Tournament(7), GEN_POP,
                    seed=seed)  # fmt: skip
    evo.step()  # generation 0
    return best_time(evo.step, repeats), init


def bench_deap_generation(seed: int, repeats: int) -> tuple[float, float]:
    """DEAP's generation and initial population at the same settings (see the docstring)."""
    import random

    from deap import algorithms, base, creator, gp, tools

    pset = deap_set(numpy_protected_div)
    if not hasattr(creator, "BenchFitness"):
        creator.create("BenchFitness", base.Fitness, weights=(-1.0,))
        creator.create("BenchTree", gp.PrimitiveTree, fitness=creator.BenchFitness)
    tb = base.Toolbox()
    tb.register("expr", gp.genHalfAndHalf, pset=pset, min_=2, max_=6)
    tb.register("individual", tools.initIterate, creator.BenchTree, tb.expr)
    tb.register("population", tools.initRepeat, list, tb.individual)
    tb.register("select", tools.selTournament, tournsize=7)
    tb.register("mate", gp.cxOnePointLeafBiased, termpb=0.1)
    tb.decorate("mate", gp.staticLimit(key=operator.attrgetter("height"), max_value=17))
    X, y = regression_data(seed)
    cols = [X[:, i] for i in range(5)]

    def evaluate(ind):
        f = gp.compile(ind, pset)
        with np.errstate(all="ignore"):
            err = np.abs(np.broadcast_to(f(*cols), y.shape) - y)
        return (float(np.minimum(np.nan_to_num(err, nan=1e12), 1e12).sum()),)

    random.seed(seed)
    init = best_time(lambda: tb.population(n=GEN_POP), repeats)
    state = {"pop": tb.population(n=GEN_POP)}
    for ind in state["pop"]:
        ind.fitness.values = evaluate(ind)

    def generation():
        offspring = algorithms.varAnd(tb.select(state["pop"], GEN_POP), tb, 0.9, 0.0)
        for ind in offspring:
            if not ind.fitness.valid:
                ind.fitness.values = evaluate(ind)
        state["pop"] = offspring

    return best_time(generation, repeats), init


COMPILE_CHILD = """
import time
t0, c0 = time.perf_counter(), time.process_time()
from evorob.evolve.gp import Interpreter, parse_program
from evorob.evolve.gp.ant import KOZA_SOLUTION, ant_problem
problem = ant_problem()
arch = problem.interpreter.arch
t1, c1 = time.perf_counter(), time.process_time()
Interpreter(arch).run([parse_program(arch, KOZA_SOLUTION)], problem.X, problem.data)
print(time.process_time() - c1, time.perf_counter() - t1, c1 - c0)
"""


def bench_compile_cost() -> list[list[str]]:
    """CPU seconds of the ant's first evaluation in a new process: empty kernel cache, then warm."""
    import subprocess
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "EVOROB_KERNEL_DIR": tmp}
        env.pop("NUMBA_CACHE_DIR", None)
        for label in ("new process, empty cache", "new process, cached kernel"):
            out = subprocess.run(
                [sys.executable, "-c", COMPILE_CHILD], env=env, capture_output=True, text=True
            )
            if out.returncode:
                return [[label, "failed", out.stderr.strip().splitlines()[-1], ""]]
            cpu, wall, imports = (float(v) for v in out.stdout.split())
            rows.append([label, f"{cpu:.2f} s", f"{wall:.2f} s", f"{imports:.2f} s"])
    return rows


def agreement(values: np.ndarray, reference: np.ndarray) -> str:
    """Share of outputs within 1e-4 (relative) of evorob's."""
    ok = np.isclose(values, reference[: len(values)], rtol=1e-4, atol=1e-6)
    both_bad = ~np.isfinite(values)
    return f"{np.mean(ok | both_bad):.1%}"


def verdict(rates: dict[str, dict[int, float]], generation: dict[str, tuple]) -> str:
    """Whether the issues' goals are met, in words."""
    ev = rates["evorob"]
    lines = []
    op = rates.get("pyoperon", {})
    if 1000 in op:
        ratio = ev[1000] / op[1000]
        lines.append(
            f"- issue 19: evorob / pyoperon at 1,000 cases x{ratio:,.2f}, goal x3 "
            f"({'met' if ratio >= 3 else 'not met'}; subtrees shared across the population)"
        )
        if 1000 in rates.get(ALONE, {}):
            ratio = rates[ALONE][1000] / op[1000]
            lines.append(
                f"- issue 19, each tree alone (as pyoperon evaluates): x{ratio:,.2f}, goal x3 "
                f"({'met' if ratio >= 3 else 'not met'})"
            )
    if "DEAP" in generation:
        (eg, ei), (dg, di) = generation["evorob"], generation["DEAP"]
        for what, e, d in (("generation", eg, dg), ("initial population", ei, di)):
            lines.append(
                f"- issue 19: {what} of {GEN_POP}, DEAP / evorob CPU x{d / e:,.1f}, goal x3 "
                f"({'met' if d / e >= 3 else 'not met'})"
            )
    else:
        lines.append("- DEAP not measured: the generation goals are unchecked")
    op = rates.get("pyoperon", {})
    if 1000 in op:
        ratio = ev[1000] / op[1000]
        lines.append(
            f"- issue 3: evorob / pyoperon at 1,000 cases: x{ratio:,.2f} "
            f"({'met' if ratio >= 1 else 'not met'})"
        )
    else:
        lines.append("- pyoperon not measured: that part of the goal is unchecked")
    deap = rates.get("DEAP (compile + loop)", {})
    if deap:
        worst = min(ev[n] / deap[n] for n in deap)
        lines.append(
            f"- issue 3: evorob / DEAP, least over the case counts: x{worst:,.1f} "
            f"({'met' if worst >= 50 else 'not met'})"
        )
    else:
        lines.append("- DEAP not measured: that part of the goal is unchecked")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trees", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--deap-budget",
        type=float,
        default=3e6,
        help="node evaluations per timing of DEAP's Python loop",
    )
    args = parser.parse_args()

    arch, programs, prefix = make_trees(args.trees, args.seed)
    n_nodes = sum(map(len, prefix))
    rates: dict[str, dict[int, float]] = {}
    notes: dict[str, str] = {}
    agree: dict[str, str] = {}
    for n_cases in CASES:
        X = np.random.default_rng(args.seed + n_cases).uniform(-1.0, 1.0, (n_cases, 5))
        seconds, nodes, ref = bench_evorob(arch, programs, prefix, X, args.repeats)
        rates.setdefault("evorob", {})[n_cases] = nodes * n_cases / seconds
        benches = {
            ALONE: lambda X=X: bench_evorob(arch, programs, prefix, X, args.repeats, share=0),
            "DEAP (compile + loop)": lambda X=X: bench_deap_loop(
                prefix, X, args.repeats, args.deap_budget
            ),
            "DEAP (compile, numpy columns)": lambda X=X: bench_deap_numpy(prefix, X, args.repeats),
            "gplearn": lambda X=X: bench_gplearn(prefix, X, args.repeats),
            "pyoperon": lambda X=X: bench_operon(prefix, X, args.repeats),
        }
        for name, run in benches.items():
            if name in notes and notes[name].startswith("not available"):
                continue
            try:
                result = run()
            except ImportError as exc:
                notes[name] = f"not available ({exc})"
                continue
            seconds, nodes, values = result[:3]
            rates.setdefault(name, {})[n_cases] = nodes * n_cases / seconds
            if n_cases == CASES[0]:
                same = name == ALONE and np.array_equal(values, ref)
                agree[name] = "bit-equal" if same else agreement(values, ref)
            if name.startswith("DEAP (compile + loop)") and result[3] > 1:
                notes[name] = "timed on an even subset of the trees at the larger case counts"
        print(f"{n_cases} cases done", flush=True)

    generation = {"evorob": bench_evorob_generation(arch, args.seed, args.repeats)}
    try:
        generation["DEAP"] = bench_deap_generation(args.seed, args.repeats)
    except ImportError as exc:
        notes["DEAP generation"] = f"not available ({exc})"
    gen_rows = [
        [name, f"{g * 1e3:,.1f} ms", f"{i * 1e3:,.1f} ms"] for name, (g, i) in generation.items()
    ]
    gen_table = markdown_table(
        ["library", f"generation of {GEN_POP} ({GEN_CASES:,} cases)", f"initial {GEN_POP}"],
        gen_rows,
    )
    compile_table = markdown_table(
        ["Koza's ant, first evaluation", "CPU", "wall", "imports before it (CPU)"],
        bench_compile_cost(),
    )
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())

    header = ["library", *(f"{n:,} cases" for n in CASES), "agrees with evorob", "note"]
    rows = []
    for name in ["evorob", *benches]:
        r = rates.get(name, {})
        cells = [f"{r[n] / 1e6:,.1f} M/s" if n in r else "-" for n in CASES]
        rows.append(
            [
                name,
                *cells,
                agree.get(name, "-" if name != "evorob" else "100%"),
                notes.get(name, ""),
            ]
        )
    table = markdown_table(header, rows)
    ratios = []
    for n in CASES:
        ev = rates["evorob"][n]
        parts = [
            f"evorob / {name.split(' ')[0] if name.startswith('DEAP (compile +') else name} "
            f"x{ev / rates[name][n]:,.1f}"
            for name in ("DEAP (compile + loop)", "pyoperon")
            if n in rates.get(name, {})
        ]
        if n in rates.get("pyoperon", {}) and n in rates.get(ALONE, {}):
            alone = rates[ALONE][n] / rates["pyoperon"][n]
            parts.append(f"evorob each tree alone / pyoperon x{alone:,.1f}")
        ratios.append(f"- {n:,} cases: " + ", ".join(parts))
    body = (
        f"{args.trees} trees, {n_nodes:,} nodes (ramped half-and-half 2-6, + - * %, x0..x4); "
        f"node evaluations per CPU second, one thread, best of {args.repeats}.\n\n"
        f"{table}\n\nSpeed-ups of evorob:\n\n" + "\n".join(ratios) + "\n\n"
        f"Generation and initial population (CPU seconds, best of {args.repeats}; settings "
        "in the script's docstring):\n\n"
        f"{gen_table}\n\nCompilation of a domain's per-case interpreter per process "
        "(the ant domain of `evorob.evolve.gp.ant`, numba's cache of the generated kernel "
        "module; before this cache every process paid the first row):\n\n"
        f"{compile_table}\n\nLoad average (1, 5, 15 min) at the end of the run: {load} "
        "(a shared 2-core machine: CPU seconds, not wall time, are compared).\n\n"
        "Goals: issue 3, evorob at or above pyoperon at 1000 cases and at least 50x DEAP; "
        "issue 19, at least 3x pyoperon at 1000 cases and 3x DEAP for a generation and "
        "for the initial population.\n" + verdict(rates, generation)
    )
    update_section("gp", body)
    print(table)
    print("\n".join(ratios))
    print(gen_table)
    print(compile_table)
    print(f"load average: {load}")
    print(verdict(rates, generation))
    print("written: benchmarks/RESULTS.md (section gp)")


if __name__ == "__main__":
    main()
