"""Figures of drives: the top view of a trajectory, and the comparison bars."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from evorob.vision.drive.controllers import ALL_CASES as CASES
from evorob.vision.drive.loop import DriveResult

__all__ = ["CASE_COLOURS", "plot_comparison", "plot_trajectory"]

#: Colours of the navigation cases on the trajectory.
CASE_COLOURS = {
    "near": "#d62728",
    "medium": "#ff7f0e",
    "far": "#9467bd",
    "far-sides": "#1f77b4",
    "clear": "#2ca02c",
    "halt": "#d62728",
    "slow": "#ff7f0e",
    "cruise": "#2ca02c",
    "backoff": "#8c564b",
    "turn": "#9467bd",
}


def _pyplot():
    # Imported when a figure is drawn: driving without figures needs no matplotlib.
    from evorob.plotting import plt

    return plt


def _save(fig, path: Path) -> Path:
    from evorob.plotting import save_figure

    return save_figure(fig, path, dpi=120)


def plot_trajectory(result: DriveResult, path: str | Path, title: str | None = None) -> Path:
    """Top view: walls, obstacles, the hallway's run, the path coloured by case, events.

    Args:
        result: a drive.
        path: PNG to write (atomically).
        title: figure title; default names the perception, the world and the metrics.

    Returns:
        The path written.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Polygon

    plt = _pyplot()
    world, m = result.world, result.metrics
    occ = world.occupancy
    x0, x1, y0, y1 = occ.extent()
    # Crop to the floor with a margin.
    free_y, free_x = np.nonzero(~occ.blocked)
    lo = np.array([x0 + free_x.min() * occ.cell, y0 + free_y.min() * occ.cell]) - 0.5
    hi = np.array([x0 + (free_x.max() + 1) * occ.cell, y0 + (free_y.max() + 1) * occ.cell]) + 0.5
    size = hi - lo
    scale = 9.0 / max(size)
    fig, ax = plt.subplots(figsize=(max(4.0, size[0] * scale), max(3.5, size[1] * scale + 0.8)))
    ax.imshow(
        occ.blocked,
        origin="lower",
        extent=(x0, x1, y0, y1),
        cmap="Greys",
        vmin=0,
        vmax=1.6,
        interpolation="nearest",
    )
    for poly in world.footprints:
        ax.add_patch(Polygon(poly, closed=True, fc="#8c564b", ec="#5a3a2f", lw=0.6, alpha=0.9))
    route = world.hallway.plan.route.points
    ax.plot(route[:, 0], route[:, 1], ls="--", lw=0.8, color="#7f7f7f", label="hallway run")
    for k, mover in enumerate(world.movers):
        # A walker's beat, and the disc it collides with at its starting spot.
        beat = np.array(
            [
                mover.place(w, world.hallway.plan.route)[:2]
                for w in np.linspace(0, 4 * mover.amplitude, 60)
            ]
        )
        ax.plot(beat[:, 0], beat[:, 1], ":", color="#e377c2", lw=2.0,
                label="walkers' beats" if k == 0 else None)  # fmt: skip
        ax.add_patch(plt.Circle(mover.centre, mover.radius, fc="none", ec="#e377c2", lw=0.8))
    xy = result.poses[:, :2]
    if len(result.cases):
        segs = np.stack([xy[:-1], xy[1:]], axis=1)
        colours = [CASE_COLOURS[CASES[c]] for c in result.cases]
        ax.add_collection(LineCollection(segs, colors=colours, linewidths=2.0))
        for case in CASES:
            if np.any(np.array(CASES)[result.cases] == case):
                ax.plot([], [], color=CASE_COLOURS[case], lw=2, label=case)
    ax.plot(*xy[0], marker="o", color="k", ms=6, label="start")
    ax.plot(*xy[-1], marker="s", color="k", ms=6, label="end")
    if len(result.halts):
        ax.plot(
            result.halts[:, 0], result.halts[:, 1], "o", mfc="none", mec="#ff7f0e", ms=8,
            label=f"halts ({m.halts})",
        )  # fmt: skip
    if len(result.collisions):
        ax.plot(
            result.collisions[:, 0], result.collisions[:, 1], "X", color="#d62728", ms=10,
            label=f"collisions ({m.collisions})",
        )  # fmt: skip
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    mdbc = m.mean_distance_between_collisions_m
    if title is None:
        world_name = f"world {world.seed}" if world.seed is not None else "hand-built world"
        title = (
            f"{result.perception} in {world_name}: {m.distance_m:.1f} m in {m.time_s:.0f} s, "
            f"{m.collisions} collisions (MDBC {'inf' if math.isinf(mdbc) else f'{mdbc:.1f}'} m), "
            f"{m.halts} halts"
        )
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    try:
        return _save(fig, Path(path))
    finally:
        plt.close(fig)


def plot_comparison(rows: list[dict], path: str | Path) -> Path:
    """Per (controller, perception): a dot per world and the mean with its 95% interval.

    Args:
        rows: one dict per drive with keys ``controller``, ``perception``,
            ``world``, ``distance_m``, ``collisions``, ``progress_m``,
            ``route_m``, ``halted_s``, ``time_s`` (rows with an ``error`` are
            left out). A world's dot is the mean over its drive seeds.
        path: PNG to write.

    Returns:
        The path written.
    """
    from evorob.vision.drive.metrics import _per_world, t_interval

    plt = _pyplot()
    ok = [r for r in rows if not r.get("error")]
    groups = list(dict.fromkeys((r.get("controller", "martin"), r["perception"]) for r in ok))
    metrics = [
        ("collisions_per_100m", "collisions per 100 m", 1.0),
        ("progress", "progress along the run (%)", 100.0),
        ("halted_share", "time halted (%)", 100.0),
        ("distance_m", "distance driven (m)", 1.0),
    ]
    fig, axes = plt.subplots(1, len(metrics), figsize=(3.4 * len(metrics), 3.8))
    colours = {"martin": "#ff7f0e", "ours": "#1f77b4"}
    rng = np.random.default_rng(0)
    per = {
        g: _per_world([r for r in ok if (r.get("controller", "martin"), r["perception"]) == g])
        for g in groups
    }
    for ax, (key, label, scale) in zip(axes, metrics, strict=True):
        for i, g in enumerate(groups):
            v = np.array([w[key] for w in per[g].values()], float) * scale
            jitter = rng.uniform(-0.15, 0.15, len(v))
            colour = colours.get(g[0], "#7f7f7f")
            ax.plot(i + jitter, v, ".", color=colour, alpha=0.5, ms=5)
            mean, lo, hi = t_interval(v)
            if math.isfinite(lo):
                ax.errorbar([i], [mean], yerr=[[mean - lo], [hi - mean]], fmt="o", color="k",
                            ms=5, capsize=4, lw=1.2)  # fmt: skip
            else:
                ax.plot([i], [mean], "o", color="k", ms=5)
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels([f"{c}\n{p}" for c, p in groups], rotation=35, ha="right", fontsize=7)
        ax.set_title(label, fontsize=9)
        ax.set_ylim(bottom=0)
    n_worlds = len({r["world"] for r in ok})
    n_seeds = len({r.get("seed", 0) for r in ok})
    fig.suptitle(
        f"closed-loop driving, {n_worlds} worlds x {n_seeds} drive seeds "
        "(dots: worlds, mean over seeds; black: mean and 95% t interval over worlds)",
        fontsize=9,
    )
    fig.tight_layout()
    try:
        return _save(fig, Path(path))
    finally:
        plt.close(fig)
