"""How persistent the false near readings of a logged drive are, in time and on the floor.

usage: persist.py FILE.npz

FILE.npz is what ``driving-evolved-diag/drive_log.py`` writes. A reading is
*false near* when it puts an obstacle within 1 m of the camera where the
true row of the same column is beyond 1.5 m (or there is no obstacle). For
each false near reading: is the same column false near in the previous
frame (time), and did any column of the previous 1, 2, 3 frames have a
reading within 0.15 m of its floor point in the world frame (place)? The
same is counted for true near readings (within 1 m, truth within 1 m too).
"""

import sys

import numpy as np

from evorob.vision.drive.loop import DriveConfig
from evorob.vision.drive.navigate import floor_readings


def main(path: str) -> None:
    z = np.load(path)
    cam = DriveConfig().robot.camera
    cols = z["columns"]
    est = np.where(np.isfinite(z["est"]), z["est"], -1.0)
    tru = z["truth"]
    steps, world, seed = z["steps"], z["world"], z["seed"]
    n = len(est)

    def dist(rows):
        pts = floor_readings(rows, cols, cam)
        return np.where(np.isfinite(pts[:, 0]), np.hypot(pts[:, 0], pts[:, 1]), np.inf), pts

    d_est, world_pts = np.zeros(est.shape), np.zeros((*est.shape, 2))
    d_tru = np.zeros(tru.shape)
    for i in range(n):
        d_est[i], p = dist(est[i])
        d_tru[i], _ = dist(tru[i])
        x, y, yaw = steps[i, :3]
        c, s = np.cos(yaw), np.sin(yaw)
        p = p + np.array([0.3, 0.0])
        world_pts[i] = np.column_stack(
            [x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]]
        )
    false_near = (d_est < 1.0) & (d_tru > 1.5)
    true_near = (d_est < 1.0) & (d_tru < 1.0)
    same = np.r_[False, (world[1:] == world[:-1]) & (seed[1:] == seed[:-1])]
    for name, mask in (("false near", false_near), ("true near", true_near)):
        idx = np.argwhere(mask & same[:, None])
        prev_same_col = np.mean(mask[idx[:, 0] - 1, idx[:, 1]])
        out = [
            f"{name}: {mask.sum()} readings ({mask.mean():.1%}); same column {name} in the previous frame {prev_same_col:.0%}"
        ]
        for k in (1, 2, 3):
            hit = 0
            tot = 0
            for i, j in idx:
                if i - k < 0 or not np.all(same[i - k + 1 : i + 1]):
                    continue
                tot += 1
                q = world_pts[i - k : i].reshape(-1, 2)
                ok = np.isfinite(q[:, 0])
                d = np.hypot(*(q[ok] - world_pts[i, j]).T) if ok.any() else np.array([np.inf])
                hit += bool(d.min() <= 0.15)
            out.append(
                f"a reading within 0.15 m of it in any of the previous {k} frame(s): {hit / max(tot, 1):.0%}"
            )
        print("; ".join(out))


if __name__ == "__main__":
    main(sys.argv[1])
