"""Are `frames-seed16`'s misses of the chairs it hits sporadic or systematic?

    nice .venv/bin/python docs/results/driving-persist/chair_columns.py runs/driving/programs/frames-seed16 docs/results/driving-persist/chair-columns.json

The drives are the six drives of docs/results/driving-dagger/chairs.py: worlds
300-309, with the settings of that study (`ours`, k = 0, the quick preset's
drive config, the dynamic base, the same drive seeds). They are re-driven with
each frame logged.

For each chair collision, the window is the 3 s before the contact. The
readings looked at are the near ones: the (frame, column) pairs where the truth
has an obstacle's foot within 1.5 m of the camera. For each near reading the
script asks whether the program put it more than 10 rows farther (or saw floor
to the top).

- **Sporadic misses:** the same column is read right in the frames around.
  Memory can bridge them (a remembered point kept until floor is seen there,
  `ours.clear_frames`).
- **Systematic misses:** the column is read farther in nearly every frame that
  sees the obstacle near. Then no memory of the program's own readings helps.

Per event the script reports three things:
- the share of near readings read farther;
- the share of near columns read farther in every frame of the window;
- the longest run of consecutive frames in which some near column was read farther.

Nothing here selects a setting. It explains the tuning result of
docs/results/driving-persist/rule.md.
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

DRIVES = [(306, 0), (306, 1), (306, 2), (307, 0), (307, 2), (308, 0)]  # as chairs.py
WINDOW_S = 3.0
ROWS = 10
NEAR_M = 1.5


def main(spec: str, out: Path) -> None:
    config = build_config(DriveConfig, "quick", None, []).replace({"minutes": 2.0})
    camera = config.robot.camera
    near_row = float(camera.distance_to_row(NEAR_M))
    perception = load_perception(spec)
    events = []
    for w, s in DRIVES:
        world = make_world(w, config.world, config.robot.camera)
        frames: list = []
        rng = np.random.default_rng(np.random.SeedSequence([w, s]))
        result = drive(world, perception, config, rng, frame_hook=frames.append)
        t = np.array([f.t for f in frames])
        est = np.array([f.estimates for f in frames], float)
        tru = np.array([f.truth for f in frames], float)
        for e in result.events:
            if e["kind"] != "chair":
                continue
            win = (t > e["t"] - WINDOW_S) & (t <= e["t"])
            te, tt = est[win], tru[win]
            near = tt >= near_row
            far = near & ((te < 0) | (te < tt - ROWS))
            cols = near.any(axis=0)
            # A near column counts as systematic when every near frame of it was read farther.
            always = [bool(far[near[:, c], c].all()) for c in np.flatnonzero(cols)]
            run = best = 0
            for row in far.any(axis=1):
                run = run + 1 if row else 0
                best = max(best, run)
            events.append(
                {"world": w, "seed": s, "t": round(float(e["t"]), 1),
                 "near_readings": int(near.sum()),
                 "farther_share_of_near": round(float(far.sum() / max(near.sum(), 1)), 3),
                 "near_columns": int(cols.sum()),
                 "columns_always_farther": int(sum(always)),
                 "longest_farther_run_frames": int(best), "frames": int(win.sum())}
            )  # fmt: skip
        print(f"w{w} s{s}: {result.metrics.collisions} collisions", flush=True)
    near_total = sum(e["near_readings"] for e in events)
    far_total = sum(round(e["farther_share_of_near"] * e["near_readings"]) for e in events)
    summary = {
        "program": spec,
        "drives": [f"{w}/{s}" for w, s in DRIVES],
        "chair_collisions": len(events),
        "rule": f"near: the truth's row is at or below the row of {NEAR_M:g} m; farther: the "
        f"program's row is more than {ROWS} rows above it or it sees floor to the top; "
        f"window: the {WINDOW_S:g} s before each contact",
        "farther_share_of_near_readings": round(far_total / max(near_total, 1), 3),
        "near_columns": sum(e["near_columns"] for e in events),
        "near_columns_always_farther": sum(e["columns_always_farther"] for e in events),
        "events": events,
        "command": "nice .venv/bin/python docs/results/driving-persist/chair_columns.py "
        f"{spec} {out}",
    }
    atomic_write_text(out, json.dumps(summary, indent=1) + "\n")
    print(json.dumps({k: v for k, v in summary.items() if k != "events"}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1], Path(sys.argv[2]))
