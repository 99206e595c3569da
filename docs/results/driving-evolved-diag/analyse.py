"""Compare logged estimates with the truth of the same frames (``drive_log.py``'s npz files).

usage: analyse.py OUT.json NAME=FILE.npz [NAME=FILE.npz ...]

Rows grow downwards: an estimate below the true row (larger) reports the
obstacle nearer than it is. Per file: the bias (estimate - truth, pixels)
and the share reported nearer / farther by more than 10 px, by image column
and by the true distance; the share of estimates in the bottom rows (>= H - 3,
the floor point at the bottom of the view, about 0.6 m ahead of the
camera); and, with each frame's own points only (no filter, no memory),
how often some candidate arc of ``ours`` has ``resume_m`` (1 m) of free
length, which is what ends a turn in place.
"""

import json
import sys

import numpy as np

from evorob.vision.drive.freespace import FreeSpaceNavigator, arc_free_lengths
from evorob.vision.drive.loop import DriveConfig

# True rows by the floor distance they mean (at 39.5 degrees, 0.6 m: row 120 is 0.73 m
# ahead of the camera, row 0 5.7 m, the bottom row 0.18 m).
BANDS = [(-1.0, -1.0, "none (all floor)"), (3.0, np.inf, ">3 m"), (1.5, 3.0, "1.5-3 m"),
         (1.0, 1.5, "1-1.5 m"), (0.0, 1.0, "<1 m")]  # fmt: skip


def floor_m(cam, rows: np.ndarray) -> np.ndarray:
    """Floor distance ahead of the camera of image rows (inf: no obstacle, or above the horizon)."""
    rows = np.asarray(rows, np.float64)
    out = np.full(rows.shape, np.inf)
    ok = rows >= 0
    out[ok] = cam.row_to_distance(rows[ok])
    return np.where(np.isfinite(out) & (out > 0), out, np.inf)


def stats(est: np.ndarray, truth: np.ndarray, h: int, cam) -> dict:
    seen = truth >= 0
    d = (est - truth)[seen]
    de, dt = floor_m(cam, est), floor_m(cam, truth)
    out = {
        "n": int(est.size),
        # A false near obstacle: reported within 1 m where the truth is beyond 1.5 m.
        "false_near_1m_share": float(np.mean((de < 1.0) & (dt > 1.5))) if est.size else 0.0,
        "truth_near_1m_share": float(np.mean(dt < 1.0)) if est.size else 0.0,
        "bottom_share": float(np.mean(est >= h - 3)) if est.size else float("nan"),
        "truth_bottom_share": float(np.mean(truth >= h - 3)) if truth.size else float("nan"),
    }
    if d.size:
        out.update(
            mean_bias_px=float(d.mean()),
            median_bias_px=float(np.median(d)),
            mean_abs_error_px=float(np.abs(d).mean()),
            # As the fitness scores it (Table 2: errors capped at 20).
            mean_capped_error_px=float(np.minimum(np.abs(d), 20.0).mean()),
            nearer_share=float(np.mean(d > 10)),
            farther_share=float(np.mean(d < -10)),
        )
    return out


def free_share(nav: FreeSpaceNavigator, rows: np.ndarray) -> tuple[float, float]:
    """Share of frames whose own points leave an arc with resume_m free; median best free length."""
    c = nav.config
    best = []
    for r in rows:
        pts, _ = nav._points(np.where(r >= 0, r, -1.0))
        free = arc_free_lengths(
            pts, nav.curvatures, c.width / 2 + c.margin_m, c.length, c.horizon_m, c.width / 2 + 0.01
        )
        best.append(float(free.max()))
    best = np.array(best)
    return float(np.mean(best >= c.resume_m)), float(np.median(best))


def main(argv: list[str]) -> None:
    out_path, specs = argv[0], argv[1:]
    cfg = DriveConfig()
    cam = cfg.robot.camera
    h = cam.height
    nav = FreeSpaceNavigator(cam, cfg.ours)
    result = {}
    for spec in specs:
        name, path = spec.split("=", 1)
        z = np.load(path)
        est, truth, mode = z["est"], z["truth"], z["mode"]
        est = np.where(np.isfinite(est), est, -1.0)
        r = {"frames": int(len(est)), "all": stats(est, truth, h, cam)}
        r["turning_share"] = float(np.mean(mode != 0))
        r["by_column"] = {
            int(col): stats(est[:, i], truth[:, i], h, cam) for i, col in enumerate(z["columns"])
        }
        r["by_true_distance"] = {}
        dist = floor_m(cam, truth)
        for lo, hi, label in BANDS:
            sel = truth < 0 if lo < 0 else (truth >= 0) & (dist >= lo) & (dist < hi)
            r["by_true_distance"][label] = stats(est[sel], truth[sel], h, cam)
        fe, me = free_share(nav, est)
        ft, mt = free_share(nav, truth)
        r["frames_with_1m_free_arc"] = {"estimates": fe, "truth": ft}
        r["median_best_free_m"] = {"estimates": me, "truth": mt}
        d = z["drives"]
        r["drives"] = {
            "distance_m": float(d[:, 2].sum()),
            "collisions": int(d[:, 3].sum()),
            "progress": float(np.mean(d[:, 4] / d[:, 5])),
            "recovering_s": [float(v) for v in d[:, 6]],
        }
        result[name] = r
        a = r["all"]
        print(
            f"{name}: frames {len(est)} bias {a.get('mean_bias_px', float('nan')):+.1f} px "
            f"(median {a.get('median_bias_px', float('nan')):+.1f}), |err| "
            f"{a.get('mean_abs_error_px', float('nan')):.1f}, nearer>10px "
            f"{a.get('nearer_share', float('nan')):.0%}, farther>10px "
            f"{a.get('farther_share', float('nan')):.0%}, bottom {a['bottom_share']:.0%} "
            f"(truth {a['truth_bottom_share']:.0%}), false near (<1 m, truth >1.5 m) "
            f"{a['false_near_1m_share']:.0%} (truth <1 m {a['truth_near_1m_share']:.0%}); frames with a 1 m free arc: "
            f"estimates {fe:.0%}, truth {ft:.0%}; turning {r['turning_share']:.0%}"
        )
        for label, s in r["by_true_distance"].items():
            print(
                f"   true distance {label:>17}: n {s['n']:5d} bottom {s['bottom_share']:.0%} "
                f"false near {s['false_near_1m_share']:.0%} "
                f"bias {s.get('mean_bias_px', float('nan')):+.1f}"
            )
        for col, s in r["by_column"].items():
            print(
                f"   column {col:3d}: bottom {s['bottom_share']:.0%} (truth "
                f"{s['truth_bottom_share']:.0%}) false near {s['false_near_1m_share']:.0%} bias {s.get('mean_bias_px', float('nan')):+.1f}"
            )
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main(sys.argv[1:])
