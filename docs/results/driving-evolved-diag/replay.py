"""Replay logged frames through ``ours`` open loop: what holds the turn in place.

usage: replay.py FILE.npz [ours.key=value ...]

Each drive's logged estimates (or, with ``--truth`` first, the true rows of
the same frames) are fed to a fresh navigator at the logged poses (the robot
moves as it did in the drive, whatever the replayed navigator decides), and
each step's best free length over all arcs is taken twice: with every point
the navigator steered by (seen, remembered, bumped), and with this frame's
seen points alone (both without the wider band around moved-in points).
Printed: the share of steps whose best arc has ``resume_m`` (1 m, which ends
a turn in place) free, and the share of steps the replayed navigator spends
turning in place (its decisions do not move the robot: open loop).
"""

import sys

import numpy as np

from evorob.evolve.config import parse_overrides
from evorob.vision.drive.freespace import FreeSpaceNavigator, arc_free_lengths
from evorob.vision.drive.loop import DriveConfig


def main(argv: list[str]) -> None:
    truth = argv[0] == "--truth"
    argv = argv[1:] if truth else argv
    z = np.load(argv[0])
    cfg = DriveConfig()
    over = parse_overrides(argv[1:])
    if over:
        cfg = cfg.replace(over)
    c = cfg.ours
    rows = z["truth"] if truth else np.where(np.isfinite(z["est"]), z["est"], -1.0)
    steps, world = z["steps"], z["world"]
    with_mem, alone, cases = [], [], []
    nav = None
    for i in range(len(rows)):
        if i == 0 or world[i] != world[i - 1]:
            nav = FreeSpaceNavigator(cfg.robot.camera, c)
        d = nav.step(rows[i], steps[i, :3], 0.1)
        cases.append(d.case)
        for pts, out in ((nav.last_points, with_mem), (nav._points(d.rows)[0], alone)):
            free = arc_free_lengths(
                pts, nav.curvatures, c.width / 2 + c.margin_m, c.length, c.horizon_m,
                c.width / 2 + 0.01,
            )  # fmt: skip
            out.append(float(free.max()))
    wm, al = np.array(with_mem), np.array(alone)
    print(
        f"{'truth' if truth else 'estimates'} [{' '.join(argv[1:])}] steps {len(wm)}: best arc "
        f">= {c.resume_m} m free: all points {np.mean(wm >= c.resume_m):.0%}, this frame's "
        f"{np.mean(al >= c.resume_m):.0%}; turning in place "
        f"{np.mean(np.array(cases) == 'turn'):.0%} of the steps"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
