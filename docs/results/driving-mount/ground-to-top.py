"""How often a column is ground to the top: in a run's training cases and in the driving camera.

usage: ground-to-top.py OUT.json RUN_DIR [RUN_DIR ...]

For each run: the share of its training fitness cases whose target is row 0
(DESIGN.md: a column that is ground to the top, label -1, becomes row 0, so
this share bounds the ground-to-top cases from above), and the share of rows
4 px or less from the top. For the driving camera (``robot.camera``, 39.5
degrees, 0.6 m): the exact rows (ray casts) of the twelve driving columns
from poses every 0.25 m along the run of tuning worlds 100-109, heading along
the run, and the share that are ground to the top (-1).
"""

import json
import math
import sys

import numpy as np

from evorob.io import atomic_write_text
from evorob.vision.config import VisionConfig
from evorob.vision.data.dataset import even_columns
from evorob.vision.drive.loop import DriveConfig
from evorob.vision.drive.rays import RayTruth
from evorob.vision.drive.world import make_world
from evorob.vision.experiment import run_data

out = {}
for run in sys.argv[2:]:
    cfg = VisionConfig.load(f"{run}/config.toml")
    t = np.asarray(run_data(cfg.data).train_cases.target, float)
    out[run] = {
        "train_cases": len(t),
        "row0": float(np.mean(t == 0)),
        "top5": float(np.mean(t <= 4)),
        "pitch_deg": list(cfg.data.scenes.randomisation.pitch_deg)
        if cfg.data.scenes.randomise
        else cfg.data.scenes.camera.pitch_deg,
    }
    print(run, out[run], flush=True)
drive = DriveConfig()
cam, robot = drive.robot.camera, drive.robot
cols = even_columns(cam.width, 12)
rows = []
for w in range(100, 110):
    world = make_world(w, drive.world, cam)
    rays = RayTruth(world)
    route = world.hallway.plan.route
    for s in np.arange(0.0, route.length, 0.25):
        x, y, yaw = route.poses(np.array([s]))[0]
        cx = x + robot.camera_forward * math.cos(yaw)
        cy = y + robot.camera_forward * math.sin(yaw)
        rows.append(rays.rows(cx, cy, yaw, cols))
rows = np.asarray(rows)
out["driving"] = {
    "worlds": "100-109",
    "readings": int(rows.size),
    "ground_to_top": float(np.mean(rows < 0)),
    "by_column": [round(float(v), 3) for v in np.mean(rows < 0, axis=0)],
}
print("driving", out["driving"])
atomic_write_text(sys.argv[1], json.dumps(out, indent=1) + "\n")
