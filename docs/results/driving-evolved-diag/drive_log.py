"""Drive one perception through ``ours`` and log every frame's estimates beside the truth.

usage: drive_log.py PERCEPTION W0 W1 SEEDS MINUTES OUT.npz [ours.key=value ...]

The frame hook renders each frame's ground mask, so every frame carries the
perception's twelve estimates and the true rows of the same columns (the
lowest non-ground pixel; -1 where the column is all ground). One line per
drive is printed (distance, collisions, progress, seconds recovering) and
the frames go to OUT.npz for ``analyse.py``; OUT ``-`` logs nothing (no ground
mask is rendered, so the drive costs less).
"""

import sys
import time

import numpy as np

import evorob.vision.drive.loop as loop
from evorob.evolve.config import parse_overrides
from evorob.vision.drive.controllers import ALL_CASES, MODES
from evorob.vision.drive.freespace import arc_free_lengths
from evorob.vision.drive.loop import DriveConfig, drive
from evorob.vision.drive.perception import load_perception
from evorob.vision.drive.world import make_world

STEPS: list[tuple] = []


def logged(make):
    """``make_controller`` whose controller records each step's pose and best free length.

    The best free length is over every candidate arc with all the points the
    controller steered by (seen, remembered, bumped): what ends a turn in place.
    """

    def wrapped(*a, **k):
        ctrl = make(*a, **k)
        step = ctrl.step

        def logged_step(rows, pose, dt):
            out = step(rows, pose, dt)
            nav = ctrl.navigator
            c = nav.config
            pts = nav.last_points
            free = arc_free_lengths(
                pts, nav.curvatures, c.width / 2 + c.margin_m, c.length, c.horizon_m,
                c.width / 2 + 0.01,
            )  # fmt: skip
            STEPS.append((*np.asarray(pose, float), float(free.max()), len(pts)))
            return out

        ctrl.step = logged_step
        return ctrl

    return wrapped


loop.make_controller = logged(loop.make_controller)


def main(argv: list[str]) -> None:
    spec, w0, w1, seeds, minutes, out = argv[:6]
    over = parse_overrides(argv[6:])
    cfg = DriveConfig(minutes=float(minutes), controller="ours", base="kinematic")
    if over:
        cfg = cfg.replace(over)
    perception = load_perception(spec)
    rec = {k: [] for k in ("world", "seed", "t", "est", "truth", "mode", "case", "v", "w")}
    drives = []
    t0 = time.process_time()
    for w in range(int(w0), int(w1)):
        world = make_world(w, cfg.world, cfg.robot.camera)
        for s in range(int(seeds)):

            def hook(f, w=w, s=s):
                rec["world"].append(w)
                rec["seed"].append(s)
                rec["t"].append(f.t)
                rec["est"].append(np.asarray(f.estimates, np.float64))
                rec["truth"].append(np.asarray(f.truth, np.float64))
                rec["mode"].append(MODES.index(f.mode))
                rec["case"].append(ALL_CASES.index(f.decision.case))
                rec["v"].append(f.decision.speed)
                rec["w"].append(f.decision.turn)

            rng = np.random.default_rng(np.random.SeedSequence([w, s]))
            m = drive(world, perception, cfg, rng, frame_hook=None if out == "-" else hook).metrics
            drives.append(
                (w, s, m.distance_m, m.collisions, m.progress_m, m.route_m, m.recovering_s)
            )
            print(
                f"w{w} s{s} d={m.distance_m:.1f} c={m.collisions} "
                f"prog={m.progress_m:.1f}/{m.route_m:.1f} reached={int(m.reached)} "
                f"t={m.time_s:.0f} rec={m.recovering_s:.0f}",
                flush=True,
            )
    d = np.array(drives)
    print(
        f"TOTAL [{' '.join(argv[6:])}] dist {d[:, 2].sum():.1f} coll {int(d[:, 3].sum())} "
        f"progress {np.mean(d[:, 4] / d[:, 5]):.2f} recovering {d[:, 6].sum():.0f}s "
        f"cpu {time.process_time() - t0:.0f}s",
        flush=True,
    )
    if out == "-":
        return
    np.savez_compressed(
        out,
        columns=np.asarray(perception_columns(cfg)),
        drives=d,
        steps=np.array(STEPS),
        **{k: np.array(v) for k, v in rec.items()},
    )


def perception_columns(cfg: DriveConfig) -> np.ndarray:
    from evorob.vision.data.dataset import even_columns

    return even_columns(cfg.robot.camera.width, cfg.ours.columns)


if __name__ == "__main__":
    main(sys.argv[1:])
