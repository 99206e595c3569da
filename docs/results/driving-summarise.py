"""Summarise (possibly stopped) `evorob vision compare` folders from their drives.csv.

    nice .venv/bin/python docs/results/driving-summarise.py FOLDER[:TAG][,FOLDER[:TAG]...] PREFIX [PERCEPTION,...]

reads every FOLDER/drives.csv (several folders: one study run in parts, e.g.
one controller each), keeps only the named perceptions if PERCEPTION,... is
given (e.g. ``truth``, to set one controller's truth drives beside another's
from a study that drove more perceptions), keeps the (world, seed) pairs that every (controller,
perception) finished, and writes
docs/results/PREFIX-{drives.csv,summary.csv,summary.json,summary.md,comparison.png}
with the paired comparisons over worlds (collisions per 100 m, and progress
along the run) of every two perceptions through each controller, and of the
first two controllers with each perception (collisions per 100 m).

A ``:TAG`` after a folder appends `` TAG`` to the perception names of its
drives: two studies of the same perceptions with different controller
settings (``--set``) are then compared drive for drive, e.g.
``runs/driving/persist-judge:k2,runs/driving/persist-judge-k0:k0``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from evorob.io import atomic_write_text
from evorob.vision.drive.compare import (
    _json_safe,
    _write_csv,
    paired,
    read_drives,
    summarise,
    summary_markdown,
)
from evorob.vision.drive.metrics import _per_world, t_interval
from evorob.vision.drive.plots import plot_comparison

specs, prefix = [f.partition(":") for f in sys.argv[1].split(",")], sys.argv[2]
folders = [Path(f) for f, _, _ in specs]
rows = []
for (_, _, tag), folder in zip(specs, folders, strict=True):
    for r in read_drives(folder / "drives.csv"):
        if tag:
            r["perception"] = f"{r['perception']} {tag}"
        rows.append(r)
if len(sys.argv) > 3:
    wanted = sys.argv[3].split(",")
    missing = sorted(set(wanted) - {r["perception"] for r in rows})
    if missing:
        sys.exit(f"error: {sys.argv[1]}: no drives of perception(s) {', '.join(missing)}")
    rows = [r for r in rows if r["perception"] in wanted]
# Only worlds x seeds that every (controller, perception) finished (a stopped
# study is cut to a common set).
keys = list(dict.fromkeys((r["controller"], r["perception"]) for r in rows))
names = list(dict.fromkeys(r["perception"] for r in rows))
controllers = list(dict.fromkeys(r["controller"] for r in rows))
done = {(r["world"], r["seed"]) for r in rows if not r["error"]}
common = {
    ws
    for ws in done
    if all(
        any((r["world"], r["seed"]) == ws and (r["controller"], r["perception"]) == k for r in rows)
        for k in keys
    )
}
rows = [r for r in rows if (r["world"], r["seed"]) in common]
summary = summarise(rows)
pairs = [
    {"controller": c, "a": n, "b": m, **paired(rows, n, m, c)}
    for c in controllers
    for i, m in enumerate(names)
    for n in names[i + 1 :]
]
# Progress along the run, every pair of perceptions (higher is better).
progress_pairs = [
    {"controller": c, "a": n, "b": m, **paired(rows, n, m, c, key="progress")}
    for c in controllers
    for i, m in enumerate(names)
    for n in names[i + 1 :]
]
if len(controllers) > 1:
    a, b = controllers[:2]
    for n in names:
        pw = {
            c: _per_world([r for r in rows if r["perception"] == n and r["controller"] == c])
            for c in (a, b)
        }
        both = sorted(set(pw[a]) & set(pw[b]))
        diff = [pw[a][w]["collisions_per_100m"] - pw[b][w]["collisions_per_100m"] for w in both]
        mean, lo, hi = t_interval(diff)
        verdict = "tie"
        if len(diff) >= 2 and math.isfinite(lo):
            verdict = f"{a} better" if hi < 0 else f"{b} better" if lo > 0 else "tie"
        pairs.append({"perception": n, "a": a, "b": b, "worlds": len(both),
                      "mean": mean, "lo": lo, "hi": hi, "verdict": verdict})  # fmt: skip
out = Path("docs/results")
_write_csv(out / f"{prefix}-drives.csv", rows, list(rows[0].keys()))
_write_csv(out / f"{prefix}-summary.csv", summary, list(summary[0]))
commands = []
for folder in folders:
    if (folder / "summary.json").exists():
        commands.append(json.loads((folder / "summary.json").read_text()).get("command", ""))
atomic_write_text(
    out / f"{prefix}-summary.json",
    json.dumps(_json_safe({"sources": [str(f) for f in folders], "commands": commands,
                           "summarised_by": " ".join(["docs/results/driving-summarise.py", *sys.argv[1:]]),
                           "worlds_seeds": sorted(common),
                           "summary": summary, "paired_collisions_per_100m": pairs,
                           "paired_progress": progress_pairs}), indent=1) + "\n",
)  # fmt: skip
minutes = max(r["time_s"] for r in rows if not r["error"]) / 60
atomic_write_text(out / f"{prefix}-summary.md", summary_markdown(summary, round(minutes, 2)) + "\n")
plot_comparison(rows, out / f"{prefix}-comparison.png")
print(open(out / f"{prefix}-summary.md").read())
for p in pairs + progress_pairs:
    print(p)
