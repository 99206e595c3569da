"""Gait benchmark: the whole paper pipeline's wall time, and physics steps per second.

Run from the repository root::

    PYTHONPATH=src .venv/bin/python benchmarks/gait.py            # paper preset, 2 workers
    PYTHONPATH=src .venv/bin/python benchmarks/gait.py --preset quick
    PYTHONPATH=src .venv/bin/python benchmarks/gait.py --no-write   # print only

Goals (issues 6 and 16): the paper pipeline (6 legs x 500 generations free and at
desired length 36, the sweep 36 -> 21 and 36 -> 52 at 200 generations per
step, 5 gait populations x 500 generations, plus the physics check) in at most
60 s on 2 cores; at least 20,000 MuJoCo steps per second per core.

Prints one row per measurement; a failed measurement is printed in its row
and does not stop the others. The rows go into the ``gait`` section of
``benchmarks/RESULTS.md`` (other sections are kept) with the command line,
unless ``--no-write`` (a run on a loaded machine should not replace the
figures of an idle one).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _results import markdown_table, update_section


def _pipeline(preset: str, workers: int, seed: int) -> dict[str, float]:
    import psutil

    from evorob.evolve.executors import make_executor
    from evorob.gait.config import GaitConfig
    from evorob.gait.pipeline import run_pipeline

    cfg = GaitConfig.from_preset(preset).replace({"workers": workers})
    legs = 6 * (
        2 * (cfg.legs.generations + 1) + len(cfg.lengths[:-1]) * (cfg.sweep.generations + 1)
    )
    gaits = cfg.gaits.populations * (cfg.gaits.generations + 1)
    me = psutil.Process()

    def cpu(p) -> float:
        t = p.cpu_times()
        return t.user + t.system

    executor = make_executor(workers)
    try:
        m0 = cpu(me)
        t0 = time.perf_counter()
        result = run_pipeline(cfg, seed, executor=executor)
        wall = time.perf_counter() - t0
        main_cpu = cpu(me) - m0
        # The worker processes (children of the forkserver): their CPU since
        # they started, read before the executor stops them.
        worker_cpu = 0.0
        for child in me.children(recursive=True):
            try:
                worker_cpu += cpu(child)
            except psutil.Error:
                pass
    finally:
        executor.close()
    return {
        "wall_s": wall,
        "cpu_s": main_cpu + worker_cpu,
        "main_cpu_s": main_cpu,
        "worker_cpu_s": worker_cpu,
        "leg_generations": legs,
        "gait_generations": gaits,
        "tripods": sum(t["tripod"] for t in result.tripods),
    }


def _physics(seconds: float) -> dict[str, float]:
    import mujoco

    from evorob.gait.calibration import HexapodCalibration
    from evorob.gait.library import LegCycleLibrary
    from evorob.gait.physics import PhysicsHexapod
    from evorob.gait.robot_model import GaitModel
    from evorob.gait.tripod import tripod_gait

    cal = HexapodCalibration.generate(np.random.default_rng(1))
    robot = PhysicsHexapod(cal)
    robot.reset()
    # Rates per CPU second of this (single-threaded) process, so that other
    # jobs on a shared machine do not count.
    # Raw stepping with the servos holding the rest posture.
    n = 0
    t0 = time.process_time()
    while time.process_time() - t0 < seconds:
        mujoco.mj_step(robot.model, robot.data, nstep=200)
        n += 200
    raw = n / (time.process_time() - t0)
    # Whole runs: servo reference, interpolation, contacts, stability, slip.
    model = GaitModel(cal, LegCycleLibrary.hand_made(cal, [36]))
    commands = model.commands(tripod_gait(model, 36), 500)
    t0 = time.process_time()
    runs = 0
    while time.process_time() - t0 < seconds:
        result = robot.run(commands)
        runs += 1
    el = time.process_time() - t0
    steps = runs * (len(commands) * robot.steps_per_pulse + int(0.25 / robot.config.timestep))
    return {"raw_steps_per_s": raw, "run_steps_per_s": steps / el, "tripod_speed": result.speed}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--physics-seconds", type=float, default=3.0)
    parser.add_argument(
        "--no-write", action="store_true", help="print the rows only (RESULTS.md unchanged)"
    )
    args = parser.parse_args()
    load0 = os.getloadavg()[0]
    print(f"cores {os.cpu_count()}, load average {load0:.1f} at start")
    rows: list[list[object]] = []

    def row(name: str, value: str, goal: str = "") -> None:
        rows.append([name, value, goal])
        print(f"{name:<44} {value:>12}  {goal}")

    try:
        p = _physics(args.physics_seconds)
        row("physics: raw mj_step per CPU s (1 core)", f"{p['raw_steps_per_s']:,.0f}", ">= 20,000")
        row(
            "physics: whole-run steps per CPU s (1 core)",
            f"{p['run_steps_per_s']:,.0f}",
            ">= 20,000",
        )
    except Exception as exc:
        row("physics", "FAILED", str(exc))
    try:
        r = _pipeline(args.preset, args.workers, args.seed)
        row(
            f"pipeline {args.preset} ({args.workers} workers): wall s",
            f"{r['wall_s']:.1f}",
            "<= 60",
        )
        row("CPU s, all processes", f"{r['cpu_s']:.1f}")
        row("CPU s, main process (hands states around)", f"{r['main_cpu_s']:.1f}")
        row(
            "CPU s, workers (selection, variation, evaluations)",
            f"{r['worker_cpu_s']:.1f}",
        )
        # On idle cores the wall is at least the busier of: the main process's
        # serial work, and all the work spread over the cores.
        bound = max(r["main_cpu_s"], r["cpu_s"] / args.workers)
        row("wall on idle cores, lower bound (max of main, all / workers)", f"{bound:.1f}", "<= 60")
        row("leg generations (64 each)", f"{r['leg_generations']:,}")
        row("gait generations (64 each)", f"{r['gait_generations']:,}")
        row("tripods found", f"{r['tripods']}")
    except Exception as exc:
        row("pipeline", "FAILED", str(exc))
    load1 = os.getloadavg()[0]
    print(f"load average {load1:.1f} at end (other work on the machine slows it)")
    body = (
        f"Preset `{args.preset}`, seed {args.seed}, {args.workers} worker processes; "
        f"physics timed for {args.physics_seconds:g} CPU s per measurement. "
        f"Load average {load0:.1f} at start, {load1:.1f} at end: other jobs on the "
        "machine slow the wall time; the CPU seconds do not count them.\n\n"
        + markdown_table(["measurement", "value", "goal (issues 6, 16)"], rows)
    )
    if args.no_write:
        print("not written (--no-write): benchmarks/RESULTS.md unchanged")
        return
    update_section("gait", body)
    print("written: benchmarks/RESULTS.md (section gait)")


if __name__ == "__main__":
    main()
