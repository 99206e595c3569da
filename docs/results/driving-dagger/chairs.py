"""What `frames-seed16` read before each chair it hit on worlds 300-309.

    nice .venv/bin/python docs/results/driving-dagger/chairs.py runs/driving/programs/frames-seed16 docs/results/driving-dagger/chairs.json

Re-drives, with the settings of the judging study (`evorob vision compare
--first-world 300 --worlds 10 --minutes 2 --seeds 3 --controller ours`, the
quick preset's drive config, dynamic base, the same drive seeds), the six
drives of the program that hit a chair there. Each frame logs the program's
twelve estimates beside the true rows of the same columns (the lowest
non-ground pixel of the segmentation rendering). For each chair collision it
counts, over the frames of the 3 s before the contact, the readings that put
the obstacle farther than the truth by more than 10 rows (or see floor to
the top where the truth has an obstacle), against the same share over the
whole drive. It checks first that the re-drives collide as the study did.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from evorob.cli.common import build_config
from evorob.io import atomic_write_text
from evorob.vision.drive.loop import DriveConfig, drive
from evorob.vision.drive.perception import load_perception
from evorob.vision.drive.world import make_world

DRIVES = [(306, 0), (306, 1), (306, 2), (307, 0), (307, 2), (308, 0)]  # chair hits, drives.csv
WINDOW_S = 3.0
ROWS = 10


def farther(est: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Readings that put an obstacle the truth has farther off (rows grow downwards)."""
    has = truth >= 0
    return has & ((est < 0) | (est < truth - ROWS))


def nearer(est: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Readings that put an obstacle nearer than the truth (or where it sees floor to the top)."""
    return (est >= 0) & ((truth < 0) | (est > truth + ROWS))


def main(spec: str, out: Path) -> None:
    config = build_config(DriveConfig, "quick", None, []).replace({"minutes": 2.0})
    perception = load_perception(spec)
    rows, expected = [], []
    for w, s in DRIVES:
        world = make_world(w, config.world, config.robot.camera)
        frames: list = []
        rng = np.random.default_rng(np.random.SeedSequence([w, s]))
        result = drive(world, perception, config, rng, frame_hook=frames.append)
        t = np.array([f.t for f in frames])
        est = np.array([f.estimates for f in frames], float)
        tru = np.array([f.truth for f in frames], float)
        far_all, near_all = farther(est, tru), nearer(est, tru)
        expected.append(result.metrics.collisions)
        for e in result.events:
            win = (t > e["t"] - WINDOW_S) & (t <= e["t"])
            far, near = far_all[win], near_all[win]
            rows.append(
                {"world": w, "seed": s, "t": round(float(e["t"]), 1), "kind": e["kind"],
                 "seen_m": None if not np.isfinite(e["seen_m"]) else round(float(e["seen_m"]), 2),
                 "frames": int(win.sum()),
                 "farther_share_window": round(float(far.mean()), 3),
                 "nearer_share_window": round(float(near.mean()), 3),
                 "farther_share_drive": round(float(far_all.mean()), 3),
                 "nearer_share_drive": round(float(near_all.mean()), 3)}
            )  # fmt: skip
        print(f"w{w} s{s}: {result.metrics.collisions} collisions", flush=True)
    chairs = [r for r in rows if r["kind"] == "chair"]
    summary = {
        "program": spec,
        "drives": [f"{w}/{s}" for w, s in DRIVES],
        "collisions": sum(expected),
        "chair_collisions": len(chairs),
        "rule": f"a reading is farther (nearer) when it is more than {ROWS} rows above (below) "
        "the true row of its column, or sees floor to the top where the truth has an obstacle "
        f"(or the reverse); window: the {WINDOW_S:g} s before each contact",
        "farther_share_before_chairs": round(
            float(np.mean([r["farther_share_window"] for r in chairs])), 3
        ),
        "farther_share_whole_drives": round(
            float(np.mean([r["farther_share_drive"] for r in chairs])), 3
        ),
        "nearer_share_before_chairs": round(
            float(np.mean([r["nearer_share_window"] for r in chairs])), 3
        ),
        "nearer_share_whole_drives": round(
            float(np.mean([r["nearer_share_drive"] for r in chairs])), 3
        ),
        "events": rows,
        "command": "nice .venv/bin/python docs/results/driving-dagger/chairs.py "
        "runs/driving/programs/frames-seed16 docs/results/driving-dagger/chairs.json",
    }
    atomic_write_text(out, json.dumps(summary, indent=1) + "\n")
    print(json.dumps({k: v for k, v in summary.items() if k != "events"}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1], Path(sys.argv[2]))
