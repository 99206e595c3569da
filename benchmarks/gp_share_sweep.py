"""How many shared subtrees pay: ``Interpreter(share=...)`` on gp_throughput's trees.

The 1000 trees of ``benchmarks/gp_throughput.py`` (ramped half-and-half 2-6,
+ - * %, x0..x4), evaluated with ``Interpreter(arch, share=s)`` for each cap
``s`` at 100, 1,000 and 10,000 cases: CPU milliseconds of ``Interpreter.run``
(packing included), best of ``--repeats``, one thread. The caps are tried in
turn, twice over, and each keeps its best, so a burst of load on a shared
machine does not fall on one cap only. Sharing is forced at every case
count here (``SHARE_FROM`` set to 1), so the rows also show where the
interpreter's own threshold (no sharing below 256 cases) should lie. One row
per cap and case count goes to ``docs/results/gp_share_sweep.csv``, with the
load average and what the cap does to the tape (shared rows, instructions
left in the trees' tapes, and the protected divisions among them; the
population has ``function_nodes`` function nodes, ``divisions`` of them %).

    python benchmarks/gp_share_sweep.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from gp_throughput import CASES, best_time, make_trees

from evorob.evolve.gp import Interpreter, Kind, compiled
from evorob.evolve.gp.program import pack
from evorob.evolve.gp.tape import record

CAPS = (0, 256, 512, 1024, 4096)
OUT = Path(__file__).parent.parent / "docs" / "results" / "gp_share_sweep.csv"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    compiled.SHARE_FROM = 1  # share at every case count (see the docstring)
    arch, programs, prefix = make_trees(1000, args.seed)
    n_nodes = sum(map(len, prefix))
    best: dict[tuple[int, int], float] = {}
    for _ in range(2):
        for n_cases in CASES:
            X = np.random.default_rng(args.seed + n_cases).uniform(-1.0, 1.0, (n_cases, 5))
            for cap in CAPS:
                interp = Interpreter(arch, share=cap)
                interp.run(programs, X)  # compile (or load) and warm
                seconds = best_time(lambda i=interp, X=X: i.run(programs, X), args.repeats)
                key = (cap, n_cases)
                best[key] = min(best.get(key, np.inf), seconds)
    load = " ".join(f"{v:.1f}" for v in os.getloadavg())
    codes, vals, offsets = pack(programs, 1)
    tables = (arch.kind, arch.arity, arch.index, arch.source, arch.value, arch.pure)
    function_nodes = int((arch.arity[codes] > 0).sum())
    divisions = int((arch.kind[codes] == int(Kind.DIV)).sum())
    tape = {}
    for cap in CAPS:
        ins, _, _, _, shared, _ = record(
            codes, vals, offsets, *tables, 5, 0, 5, cap, np.empty(0, np.int32)
        )
        tape[cap] = (len(shared), len(ins), int((ins[:, 0] == int(Kind.DIV)).sum()))
    rows = [
        {
            "share": cap,
            "cases": n_cases,
            "cpu_ms": f"{seconds * 1e3:.3f}",
            "mnodes_per_s": f"{n_nodes * n_cases / seconds / 1e6:.1f}",
            "function_nodes": function_nodes,
            "divisions": divisions,
            "shared_rows": tape[cap][0],
            "tape_instructions": tape[cap][1],
            "tape_divisions": tape[cap][2],
            "load_average": load,
        }
        for (cap, n_cases), seconds in sorted(best.items(), key=lambda kv: (kv[0][1], kv[0][0]))
    ]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    tmp = OUT.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    tmp.replace(OUT)
    for row in rows:
        print(", ".join(f"{k}={v}" for k, v in row.items()))
    print(f"written: {OUT}")


if __name__ == "__main__":
    main()
