"""Drive perceptions and controllers through the same worlds and tabulate the metrics.

One drive per (controller, perception, world, drive seed), each in a fresh
process-local renderer; the sensor noise of a drive depends only on the world
seed and the drive seed, so every perception sees the same worlds under the
same noise stream (the frames themselves differ as soon as the paths do). A
drive that fails is recorded in its row with the error, and the others go on
(a benchmark is a table, not a crash).

Statistics are over **worlds**: a world's value is the mean over its drive
seeds, and the interval is Student's t 95% interval of the world values
(:func:`scipy.stats.t.interval`); the worlds, not the seeds, are the
independent draws of the hallway population. The pooled mean distance between
collisions (total distance over total collisions) gets a percentile bootstrap
interval over worlds (:func:`scipy.stats.bootstrap`). Two perceptions
through the same controller are compared by the paired t interval of their
per-world difference in collisions per 100 m (:func:`paired`): "better" or
"worse" when it excludes 0, "tie" otherwise.

Written to the output folder: ``drives.csv`` (one row per drive),
``summary.csv`` and ``summary.json`` (per controller and perception),
``summary.md``, ``comparison.png`` (per-world dots and the intervals) and,
with ``trajectories=True``, one top-view plot per drive.
"""

from __future__ import annotations

import csv
import io
import json
import math
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

import numpy as np
from scipy import stats

from evorob.errors import ConfigError
from evorob.io import atomic_write_text
from evorob.vision.drive.loop import UNSEEN_M, DriveConfig, drive
from evorob.vision.drive.metrics import _WORLD_METRICS, _per_world, t_interval
from evorob.vision.drive.perception import load_perception
from evorob.vision.drive.plots import plot_comparison, plot_trajectory
from evorob.vision.drive.world import make_world

__all__ = [
    "COLUMNS",
    "compare",
    "drive_one",
    "paired",
    "read_drives",
    "summarise",
    "summary_markdown",
    "t_interval",
]

#: Columns of ``drives.csv``.
COLUMNS = (
    "controller",
    "base",
    "perception",
    "world",
    "seed",
    "distance_m",
    "collisions",
    "collisions_per_100m",
    "mdbc_m",
    "halts",
    "time_s",
    "halted_s",
    "recovering_s",
    "progress_m",
    "route_m",
    "reached",
    "time_to_goal_s",
    "touched",
    "chair_collisions",
    "unseen_collisions",
    "perception_ms",
    "wall_s",
    "error",
)


#: Integer and float columns of ``drives.csv`` (the rest are text).
INT_COLUMNS = (
    "world", "seed", "collisions", "halts", "reached", "chair_collisions", "unseen_collisions",
)  # fmt: skip
FLOAT_COLUMNS = (
    "distance_m", "collisions_per_100m", "mdbc_m", "time_s", "halted_s", "recovering_s",
    "progress_m", "route_m", "perception_ms", "wall_s",
)  # fmt: skip


def read_drives(path: str | Path) -> list[dict]:
    """The rows of a ``drives.csv``, numbers parsed (a failed drive's row as it is).

    Raises:
        ConfigError: a row's number does not parse (the file and line named).
    """
    path = Path(path)
    rows = []
    with path.open(newline="") as fh:
        for line, r in enumerate(csv.DictReader(fh), start=2):
            if r.get("error"):
                rows.append(r)
                continue
            try:
                for k in INT_COLUMNS:
                    r[k] = int(r.get(k) or 0)
                for k in FLOAT_COLUMNS:
                    r[k] = float(r[k])
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"{path}, line {line}: {exc}") from None
            if r.get("time_to_goal_s"):
                r["time_to_goal_s"] = float(r["time_to_goal_s"])
            rows.append(r)
    return rows


def _name_of(spec: str) -> str | None:
    """A perception's name as ``drives.csv`` records it (``None``: it does not load)."""
    try:
        return load_perception(spec).name
    except Exception:  # its drives fail and record why
        return None


def _resumed(
    out: Path, study: dict, names: dict[str, str | None], fresh: bool
) -> dict[tuple, dict]:
    """The finished drives of the same study in ``out``, keyed by job.

    ``out/study.json`` names the study (config, perceptions, worlds, seeds,
    controllers); a folder holding another study is an error rather than
    overwritten, unless ``fresh``.
    """
    path = out / "study.json"
    text = json.dumps(_json_safe(study), indent=1, sort_keys=True) + "\n"
    if fresh or not path.exists():
        atomic_write_text(path, text)
        return {}
    try:
        old = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: not JSON ({exc}); pass --fresh to start over") from None
    new = json.loads(text)
    if old != new:
        keys = [k for k in new if old.get(k) != new[k]] or ["(its keys)"]
        raise ConfigError(
            f"{path}: this folder holds another study ({', '.join(keys)} differ); "
            "choose another --out, or pass --fresh to start it over"
        )
    if not (out / "drives.csv").exists():
        return {}
    return {
        (r["controller"], spec, r["world"], r["seed"]): r
        for r in read_drives(out / "drives.csv")
        if not r.get("error")
        for spec, name in names.items()
        if name is not None and r["perception"] == name
    }


#: Per-world metrics summarised with a t interval: (key, how a drive gives it).
def drive_one(
    spec: str,
    world_seed: int,
    config: DriveConfig,
    seed: int,
    plot_dir: str | None = None,
) -> dict:
    """One drive as a table row (errors are caught into the row).

    Args:
        spec: perception name or run directory.
        world_seed: the world.
        config: the drive (its controller and base).
        seed: the drive seed (sensor noise, with the world seed).
        plot_dir: folder for the trajectory plot, or ``None``.

    Returns:
        A dict with the keys of :data:`COLUMNS`.
    """
    row: dict = {
        "controller": config.controller,
        "base": config.base,
        "perception": str(spec),
        "world": int(world_seed),
        "seed": int(seed),
        "error": "",
    }
    try:
        perception = load_perception(spec)
        row["perception"] = perception.name
        world = make_world(world_seed, config.world, config.robot.camera)
        rng = np.random.default_rng(np.random.SeedSequence([world_seed, seed]))
        result = drive(world, perception, config, rng)
        m = result.metrics
        row.update(
            distance_m=round(m.distance_m, 3),
            collisions=m.collisions,
            collisions_per_100m=round(m.collisions_per_100m, 3),
            mdbc_m=round(m.mean_distance_between_collisions_m, 3),
            halts=m.halts,
            time_s=round(m.time_s, 1),
            halted_s=round(m.halted_s, 1),
            recovering_s=round(m.recovering_s, 1),
            progress_m=round(m.progress_m, 3),
            route_m=round(m.route_m, 3),
            reached=int(m.reached),
            time_to_goal_s="" if m.time_to_goal_s is None else round(m.time_to_goal_s, 1),
            touched=json.dumps(m.touched, sort_keys=True),
            chair_collisions=m.touched.get("chair", 0),
            unseen_collisions=m.unseen_collisions,
            perception_ms=round(m.perception_ms, 3),
            wall_s=round(m.wall_s, 1),
        )
        if plot_dir is not None:
            name = f"{config.controller}-{_slug(perception.name)}-world{world_seed}-seed{seed}.png"
            plot_trajectory(result, Path(plot_dir) / name)
    except Exception as exc:  # recorded in the row; the sweep goes on
        row["error"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc()
    return row


def _slug(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)


def _mdbc_interval(dist: np.ndarray, coll: np.ndarray) -> tuple[float, float, float]:
    """Pooled distance / collisions and its percentile bootstrap interval over worlds."""
    total = float(coll.sum())
    pooled = float(dist.sum()) / total if total else math.inf
    if len(dist) < 2:
        return pooled, math.nan, math.nan

    def ratio(d, c, axis=-1):
        cs = np.sum(c, axis=axis)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(cs > 0, np.sum(d, axis=axis) / np.maximum(cs, 1e-12), np.inf)

    res = stats.bootstrap(
        (dist, coll),
        ratio,
        paired=True,
        vectorized=True,
        n_resamples=2000,
        method="percentile",
        random_state=np.random.default_rng(0),
    )
    return pooled, float(res.confidence_interval.low), float(res.confidence_interval.high)


def summarise(rows: Sequence[dict]) -> list[dict]:
    """Per (controller, perception): means over worlds with 95% intervals.

    Each metric ``m`` of :data:`_WORLD_METRICS` gives ``m`` (mean of the
    world values), ``m_lo`` and ``m_hi``. The mean distance between collisions
    is the total distance over the total number of collisions (inf without any),
    as a mean distance between failures is, with a bootstrap interval.
    """
    out = []
    keys = dict.fromkeys((r.get("controller", "martin"), r["perception"]) for r in rows)
    for controller, name in keys:
        mine = [
            r
            for r in rows
            if r.get("controller", "martin") == controller and r["perception"] == name
        ]
        ok = [r for r in mine if not r.get("error")]
        worlds = _per_world(ok)
        entry: dict = {
            "controller": controller,
            "perception": name,
            "worlds": len(worlds),
            "drives": len(ok),
            "failed": len(mine) - len(ok),
            "seeds": len({r["seed"] for r in ok}) if ok else 0,
        }
        for key, _ in _WORLD_METRICS:
            mean, lo, hi = t_interval([w[key] for w in worlds.values()])
            entry[key], entry[f"{key}_lo"], entry[f"{key}_hi"] = mean, lo, hi
        dist = np.array([w["distance_sum"] for w in worlds.values()])
        coll = np.array([w["collision_sum"] for w in worlds.values()])
        entry["mdbc_m"], entry["mdbc_m_lo"], entry["mdbc_m_hi"] = (
            _mdbc_interval(dist, coll) if len(dist) else (math.nan, math.nan, math.nan)
        )
        entry["collisions_total"] = int(coll.sum()) if len(coll) else 0
        entry["distance_total_m"] = float(dist.sum()) if len(dist) else 0.0
        entry["collision_free_worlds"] = sum(1 for w in worlds.values() if w["collision_free"])
        entry["collision_free_drives"] = sum(1 for r in ok if r["collisions"] == 0)
        entry["chair_collisions"] = int(sum(w["chair_collisions"] for w in worlds.values()))
        entry["unseen_collisions"] = int(sum(int(r.get("unseen_collisions") or 0) for r in ok))
        goals = [w["time_to_goal_s"] for w in worlds.values() if math.isfinite(w["time_to_goal_s"])]
        entry["time_to_goal_s"] = float(np.mean(goals)) if goals else math.nan
        entry["perception_ms"] = (
            float(np.mean([r["perception_ms"] for r in ok])) if ok else math.nan
        )
        out.append(entry)
    return out


def paired(
    rows: Sequence[dict], a: str, b: str, controller: str, key: str = "collisions_per_100m"
) -> dict:
    """Paired comparison of perceptions ``a`` and ``b`` through one controller, over worlds.

    Args:
        rows: drive rows.
        a, b: perception names.
        controller: the controller both drove with.
        key: a metric of :data:`_WORLD_METRICS` (lower is better for collisions).

    Returns:
        ``{"worlds", "mean", "lo", "hi", "verdict"}``: the mean difference
        ``a - b`` over the worlds both completed, its t interval, and ``"a
        better"``, ``"b better"`` or ``"tie"`` (for collision metrics lower
        is better, otherwise higher).
    """
    pick = {
        n: _per_world(
            [
                r
                for r in rows
                if not r.get("error")
                and r["perception"] == n
                and r.get("controller", "martin") == controller
            ]
        )
        for n in (a, b)
    }
    common = sorted(set(pick[a]) & set(pick[b]))
    diff = [pick[a][w][key] - pick[b][w][key] for w in common]
    mean, lo, hi = t_interval(diff)
    lower_better = key.startswith("collisions") or key == "halted_share"
    verdict = "tie"
    if len(diff) >= 2 and math.isfinite(lo):
        if hi < 0:
            verdict = f"{a} better" if lower_better else f"{b} better"
        elif lo > 0:
            verdict = f"{b} better" if lower_better else f"{a} better"
    return {"worlds": len(common), "mean": mean, "lo": lo, "hi": hi, "verdict": verdict}


def _ci(mean: float, lo: float, hi: float, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
    if not math.isfinite(mean):
        return "inf" if mean == math.inf else "-"
    text = fmt.format(mean * scale)
    if math.isfinite(lo) and math.isfinite(hi):
        text += f" [{fmt.format(lo * scale)}, {fmt.format(hi * scale)}]"
    elif math.isfinite(lo):
        text += f" [{fmt.format(lo * scale)}, inf]"
    return text


def summary_markdown(summary: Sequence[dict], minutes: float) -> str:
    """The per-controller, per-perception table as Markdown (95% intervals over worlds)."""
    lines = [
        "| controller | perception | worlds x seeds | collisions / 100 m | "
        "mean distance between collisions (m) | collision-free worlds | "
        "progress along run | reached the end | time halted | time to goal (s) | "
        "chair collisions | unseen collisions | perception (ms / frame) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        worlds = f"{s['worlds']} x {s['seeds']}" + (
            f" ({s['failed']} failed)" if s["failed"] else ""
        )
        mdbc = (
            f"inf (no collision in {s['distance_total_m']:.0f} m)"
            if math.isinf(s["mdbc_m"])
            else _ci(s["mdbc_m"], s["mdbc_m_lo"], s["mdbc_m_hi"], "{:.1f}")
        )
        ttg = "-" if not math.isfinite(s["time_to_goal_s"]) else f"{s['time_to_goal_s']:.0f}"
        lines.append(
            f"| {s['controller']} | {s['perception']} | {worlds} | "
            f"{_ci(s['collisions_per_100m'], s['collisions_per_100m_lo'], s['collisions_per_100m_hi'], '{:.1f}')} | "
            f"{mdbc} | {s['collision_free_worlds']}/{s['worlds']} | "
            f"{_ci(s['progress'], s['progress_lo'], s['progress_hi'], '{:.0f}%', 100)} | "
            f"{_ci(s['reached'], s['reached_lo'], s['reached_hi'], '{:.0f}%', 100)} | "
            f"{_ci(s['halted_share'], s['halted_share_lo'], s['halted_share_hi'], '{:.0f}%', 100)} | "
            f"{ttg} | {s['chair_collisions']} | {s.get('unseen_collisions', 0)} | "
            f"{s['perception_ms']:.1f} |"
        )
    lines.append("")
    lines.append(
        f"{minutes:g} simulated minutes at most per drive (a drive ends at the end of the run), "
        "10 Hz perception and control; [95% interval over worlds: Student's t of the "
        "world means; bootstrap for the pooled mean distance between collisions]. A world is "
        "collision-free when none of its drives collided. A collision is unseen when no "
        f"point the controller decided by lay within {UNSEEN_M:g} m of the contact."
    )
    return "\n".join(lines)


def _write_csv(path: Path, rows: Sequence[dict], columns: Sequence[str]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: r.get(k, "") for k in columns})
    atomic_write_text(path, buf.getvalue())


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    return value


def compare(
    perceptions: Sequence[str],
    worlds: Sequence[int],
    config: DriveConfig,
    out: str | Path,
    *,
    seed: int = 0,
    seeds: Sequence[int] | None = None,
    controllers: Sequence[str] | None = None,
    workers: int = 1,
    trajectories: bool = True,
    progress: Callable[[dict], None] | None = None,
    command: str = "",
    fresh: bool = False,
) -> tuple[list[dict], list[dict]]:
    """Drive every perception through every world, with every controller and drive seed.

    Args:
        perceptions: perception names or run directories.
        worlds: world seeds.
        config: the drive (minutes, robot, navigation, world generator, base).
        out: output folder (created).
        seed: the drive seed when ``seeds`` is not given.
        seeds: drive seeds (sensor noise); each world is driven once per seed.
        controllers: controller names (default: ``config.controller``).
        workers: processes (1 = in this process).
        trajectories: also write one trajectory plot per drive.
        progress: called with each finished row.
        command: the command line that made the study (recorded in ``summary.json``).
        fresh: start over even when ``out`` holds this study's finished drives
            (by default they are kept and only the missing drives run: a study
            stopped midway resumes; drives are seeded, so the result is the same).

    Returns:
        ``(rows, summary)``: one row per drive (in controller, perception,
        world, seed order) and one per (controller, perception).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plot_dir = None
    if trajectories:
        (out / "trajectories").mkdir(exist_ok=True)
        plot_dir = str(out / "trajectories")
    seeds = [int(seed)] if seeds is None else [int(s) for s in seeds]
    controllers = list(controllers or [config.controller])
    configs = {c: config.replace({"controller": c}) for c in controllers}
    jobs = [
        (c, str(p), int(w), s)
        for c in controllers
        for p in perceptions
        for w in worlds
        for s in seeds
    ]
    # Run seed by seed, world by world, so that a study stopped early has every
    # (controller, perception) on the same worlds; drives.csv grows as drives finish.
    run_order = sorted(jobs, key=lambda j: (seeds.index(j[3]), list(worlds).index(j[2])))
    study = {
        "config": config.to_dict(),
        "perceptions": [str(p) for p in perceptions],
        "worlds": [int(w) for w in worlds],
        "seeds": seeds,
        "controllers": controllers,
    }
    names = {p: _name_of(p) for p in dict.fromkeys(str(p) for p in perceptions)}
    rows: dict[tuple, dict] = {
        j: r for j, r in _resumed(out, study, names, fresh).items() if j in jobs
    }
    run_order = [j for j in run_order if j not in rows]
    if progress is not None:
        for j in jobs:
            if j in rows:
                progress(rows[j])

    def finished(job: tuple, row: dict) -> None:
        rows[job] = row
        _write_csv(out / "drives.csv", [rows[j] for j in jobs if j in rows], COLUMNS)
        if progress is not None:
            progress(row)

    if workers <= 1:
        for job in run_order:
            finished(job, drive_one(job[1], job[2], configs[job[0]], job[3], plot_dir))
    else:
        # Spawned, not forked: a fork of a process that has rendered (an EGL
        # context) or run numba's threads can hang in the child.
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            futures = {
                pool.submit(drive_one, j[1], j[2], configs[j[0]], j[3], plot_dir): j
                for j in run_order
            }
            for fut in as_completed(futures):
                finished(futures[fut], fut.result())
    ordered = [rows[j] for j in jobs]
    summary = summarise(ordered)
    _write_csv(out / "drives.csv", ordered, COLUMNS)
    summary_cols = list(summary[0]) if summary else ["controller", "perception"]
    _write_csv(out / "summary.csv", summary, summary_cols)
    comparisons = []
    names = list(dict.fromkeys(r["perception"] for r in ordered if not r.get("error")))
    for c in controllers:
        for n in names:
            if n != names[0]:
                comparisons.append(
                    {"controller": c, "a": n, "b": names[0], **paired(ordered, n, names[0], c)}
                )
    if len(controllers) > 1:
        for n in names:
            pw = {
                c: _per_world(
                    [
                        r
                        for r in ordered
                        if not r.get("error") and r["perception"] == n and r["controller"] == c
                    ]
                )
                for c in controllers[:2]
            }
            common = sorted(set(pw[controllers[0]]) & set(pw[controllers[1]]))
            diff = [
                pw[controllers[0]][w]["collisions_per_100m"]
                - pw[controllers[1]][w]["collisions_per_100m"]
                for w in common
            ]
            mean, lo, hi = t_interval(diff)
            verdict = "tie"
            if len(diff) >= 2 and math.isfinite(lo):
                verdict = (
                    f"{controllers[0]} better"
                    if hi < 0
                    else f"{controllers[1]} better"
                    if lo > 0
                    else "tie"
                )
            comparisons.append(
                {"perception": n, "a": controllers[0], "b": controllers[1], "worlds": len(common),
                 "mean": mean, "lo": lo, "hi": hi, "verdict": verdict}
            )  # fmt: skip
    atomic_write_text(
        out / "summary.json",
        json.dumps(
            _json_safe(
                {
                    "command": command,
                    "minutes": config.minutes,
                    "base": config.base,
                    "controllers": controllers,
                    "worlds": [int(w) for w in worlds],
                    "seeds": seeds,
                    "summary": summary,
                    "paired_collisions_per_100m": comparisons,
                }
            ),
            indent=1,
        )
        + "\n",
    )
    config.save(out / "drive.toml")
    atomic_write_text(out / "summary.md", summary_markdown(summary, config.minutes) + "\n")
    if any(not r.get("error") for r in ordered):
        plot_comparison(ordered, out / "comparison.png")
    return ordered, summary
