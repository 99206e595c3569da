"""CPU seconds of the gait pipeline in the main process and in the workers (issue 16).

Runs seed 0 of each preset on 2 local worker processes, without checkpoints
and with a checkpoint every generation (the CLI's default), and adds one row
per run to ``gait_block_timing.json`` beside this file (rows of the same label,
preset and checkpoint setting are replaced). CPU seconds come from psutil:
this process, plus its worker processes read before they stop (start-up
included). On a shared machine the wall time counts other jobs; the CPU
seconds do not, and ``bound`` = max(main, all / workers) is the wall time the
run could take on idle cores. ``digest`` hashes every history row of the run
(legs, sweep, gaits) and the physics walks: equal digests, equal runs.

    # the code as it is (blocks of generations in the workers)
    PYTHONPATH=src nice -n 10 .venv/bin/python docs/results/gait_block_timing.py --label blocks
    # the lockstep pipeline before it (variation in the main process)
    mkdir -p /tmp/gait_lockstep && git archive 669b27c src | tar -x -C /tmp/gait_lockstep
    PYTHONPATH=/tmp/gait_lockstep/src nice -n 10 .venv/bin/python \\
        docs/results/gait_block_timing.py --label lockstep
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import psutil

from evorob.evolve.executors import ProcessExecutor
from evorob.gait.config import GaitConfig
from evorob.gait.pipeline import GaitRun
from evorob.io import atomic_write_text

OUT = Path(__file__).with_suffix(".json")


def _cpu(p: psutil.Process) -> float:
    t = p.cpu_times()
    return t.user + t.system


def digest(result) -> str:
    """sha256 over the run's history rows and physics walks (floats exactly, as JSON)."""
    h = hashlib.sha256()
    for leg in result.legs:
        h.update(json.dumps([leg.free, leg.desired, leg.sweep], sort_keys=True).encode())
    for gp in result.gaits:
        h.update(json.dumps(gp.history, sort_keys=True).encode())
    h.update(json.dumps([result.physics_final, result.tripods], sort_keys=True).encode())
    return h.hexdigest()


def measure(preset: str, every: int, workers: int) -> dict[str, float | int | str]:
    """One run of seed 0; ``every`` 0: no checkpoints."""
    cfg = GaitConfig.from_preset(preset)
    me = psutil.Process()
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        executor = ProcessExecutor(workers)
        try:
            m0 = _cpu(me)
            t0 = time.perf_counter()
            run = GaitRun(
                cfg,
                0,
                executor=executor,
                checkpoint_dir=tmp if every else None,
                checkpoint_every=max(every, 1),
            )
            run.run()
            wall = time.perf_counter() - t0
            main = _cpu(me) - m0
            worker = 0.0
            for child in me.children(recursive=True):
                try:
                    worker += _cpu(child)
                except psutil.Error:
                    pass
        finally:
            executor.close()
    result = run.result()
    return {
        "preset": preset,
        "checkpoint_every": every,
        "workers": workers,
        "wall_s": round(wall, 1),
        "main_cpu_s": round(main, 1),
        "worker_cpu_s": round(worker, 1),
        "all_cpu_s": round(main + worker, 1),
        "bound_s": round(max(main, (main + worker) / workers), 1),
        "load_start": round(load0, 1),
        "load_end": round(os.getloadavg()[0], 1),
        "best_gait_fitness": max(gp.fitness for gp in result.gaits),
        "digest": digest(result),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", required=True, help="names the code measured")
    parser.add_argument("--presets", nargs="+", default=["quick", "paper"])
    parser.add_argument("--every", nargs="+", type=int, default=[0, 1])
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    rows = json.loads(OUT.read_text())["rows"] if OUT.exists() else []
    command = "python " + " ".join(["docs/results/" + Path(sys.argv[0]).name, *sys.argv[1:]])
    for preset in args.presets:
        for every in args.every:
            row = {"label": args.label, **measure(preset, every, args.workers)}
            row["command"] = command
            print(json.dumps(row))
            key = (row["label"], row["preset"], row["checkpoint_every"], row["workers"])
            rows = [
                r
                for r in rows
                if (r["label"], r["preset"], r["checkpoint_every"], r["workers"]) != key
            ]
            rows.append(row)
            atomic_write_text(OUT, json.dumps({"rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
