"""Closed-loop driving: what a drive costs on each base, and the issue-13 goal for truth.

Two parts, both written to the "vision drive" section of ``RESULTS.md``:

1. **Cost.** Ground truth (ray casts, nothing rendered) and Horswill's
   detector (every frame rendered and read) through ``ours`` on the
   kinematic and the dynamic (MuJoCo) base, evaluation worlds 0..``--worlds``
   - 1, drive seed 0, ``--minutes`` simulated minutes each: CPU seconds per
   simulated minute and milliseconds per 10 Hz control period, one process.
2. **The goal** (``--goal``, about 2.5 CPU-minutes a base): ground truth
   through ``ours``, worlds 0-9 x drive seeds 0-2 x 2 minutes, on both bases,
   as ``evorob vision compare --program truth --worlds 10 --minutes 2`` drives
   it: mean distance between collisions (goal >= 20 m) and collision-free
   worlds (goal >= 8 of 10).

    python benchmarks/vision_drive.py [--worlds 2] [--minutes 0.5] [--goal]
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from _results import markdown_table, update_section

from evorob.vision.drive.loop import DriveConfig, drive
from evorob.vision.drive.perception import load_perception
from evorob.vision.drive.world import make_world


def cost(spec: str, base: str, worlds: int, minutes: float) -> tuple[float, float, float]:
    """CPU seconds per simulated minute, ms per control period, and metres driven."""
    config = DriveConfig(minutes=minutes, controller="ours", base=base)
    perception = load_perception(spec)
    cpu = periods = dist = 0.0
    for w in range(worlds):
        world = make_world(w, config.world, config.robot.camera)
        rng = np.random.default_rng(np.random.SeedSequence([w, 0]))
        t0 = time.process_time()
        m = drive(world, perception, config, rng).metrics
        cpu += time.process_time() - t0
        periods += m.time_s * config.control_hz
        dist += m.distance_m
    simulated = periods / config.control_hz / 60
    return cpu / simulated, 1000 * cpu / periods, dist


def goal(base: str) -> dict:
    """Truth through ``ours``, worlds 0-9 x seeds 0-2 x 2 minutes on ``base``."""
    config = DriveConfig(minutes=2.0, controller="ours", base=base)
    perception = load_perception("truth")
    dist = coll = 0.0
    free_worlds = 0
    t0 = time.process_time()
    for w in range(10):
        world = make_world(w, config.world, config.robot.camera)
        hits = 0
        for s in range(3):
            rng = np.random.default_rng(np.random.SeedSequence([w, s]))
            m = drive(world, perception, config, rng).metrics
            dist += m.distance_m
            hits += m.collisions
        coll += hits
        free_worlds += hits == 0
    return {
        "distance": dist,
        "collisions": int(coll),
        "mdbc": dist / coll if coll else float("inf"),
        "free": free_worlds,
        "cpu": time.process_time() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=2)
    ap.add_argument("--minutes", type=float, default=0.5)
    ap.add_argument(
        "--goal", action="store_true", help="also drive the truth goal (10 x 3 x 2 min)"
    )
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    rows = []
    for spec in ("truth", "horswill"):
        for base in ("kinematic", "dynamic"):
            per_min, per_step, dist = cost(spec, base, args.worlds, args.minutes)
            rows.append([spec, base, f"{per_min:.2f}", f"{per_step:.2f}", f"{dist:.1f}"])
            print(rows[-1], flush=True)
    body = (
        f"`ours` on worlds 0-{args.worlds - 1}, drive seed 0, {args.minutes:g} simulated "
        "minutes each, one process, numba on one thread.\n\n"
        + markdown_table(
            [
                "perception",
                "base",
                "CPU-s per simulated minute",
                "ms per control period",
                "metres driven",
            ],
            rows,
        )
    )
    if args.goal:
        grows = []
        for base in ("dynamic", "kinematic"):
            g = goal(base)
            mdbc = "no collision" if not g["collisions"] else f"{g['mdbc']:.1f}"
            grows.append(
                [base, f"{g['distance']:.1f}", g["collisions"], mdbc,
                 "yes" if g["mdbc"] >= 20 else "no", f"{g['free']}/10",
                 "yes" if g["free"] >= 8 else "no", f"{g['cpu']:.0f}"]
            )  # fmt: skip
            print(grows[-1], flush=True)
        body += (
            "\n\nIssue 13's goal for ground truth through `ours`: evaluation worlds 0-9 x "
            "drive seeds 0-2 x 2 minutes (as `evorob vision compare --program truth "
            "--worlds 10 --minutes 2` drives it).\n\n"
            + markdown_table(
                [
                    "base",
                    "distance (m)",
                    "collisions",
                    "mean distance between collisions (m)",
                    ">= 20 m",
                    "collision-free worlds",
                    ">= 8",
                    "CPU-s",
                ],
                grows,
            )
        )
    load1 = os.getloadavg()[0]
    body += (
        f"\n\nLoad average (1 min) at the start and the end: {load0:.1f}, {load1:.1f} on 2 cores."
    )
    print(body)
    if not args.no_write:
        update_section("vision drive", body)


if __name__ == "__main__":
    main()
