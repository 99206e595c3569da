"""The report's sections: generic statistics over seeds, and each paper's claims.

The report knows no system by name. Each system registers a report module
(:data:`evorob.registry.REPORTS`) that holds its paper's claims (``PAPER``:
title, claims, the paper's number of runs, and optionally a fixed verdict)
and, if it has more to say than the generic table, ``report_extra(section,
records, fig_dir)``, which adds the paper's own comparisons to the section.

Every section starts from what all run directories have (``summary.json``
and ``generations.csv``): the best fitness and measures per seed, with mean,
spread and 95% confidence interval (from 3 seeds on; below that the range,
see :mod:`evorob.stats`), and the fitness curves of all seeds with
their mean and band. The paper's own numbers stand beside ours; a system may
add its own figures (found in its run directories' ``figures/``).

Failed runs are reported, never silently dropped: a sweep's ``sweep.csv``
names each failed seed and its error; a section whose runs all failed says
"failed" with those errors, which is not the same as "no runs yet". A
section states agreement with its paper only from at least the paper's own
number of seeds (its ``PAPER["seeds"]``); with fewer it says "too few
seeds to judge (n of N)".
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from evorob.errors import DataError
from evorob.evolve.runlog import RunDir, read_csv_rows
from evorob.plotting import plt, save_figure
from evorob.registry import load_report
from evorob.report.model import Figure, Section
from evorob.stats import (
    MIN_SEEDS_FOR_CI,
    per_generation_band,
    summarize,
)

__all__ = [
    "band_figure",
    "collect_failures",
    "collect_incomplete",
    "collect_runs",
    "judged",
    "paper_of",
    "section_for",
]


def paper_of(system: str) -> dict[str, Any]:
    """The paper's entry of ``system``'s report module (``PAPER``), or a bare one."""
    plugin = load_report(system)
    paper = getattr(plugin, "PAPER", None) if plugin is not None else None
    return paper or {"title": system, "claims": [], "seeds": 0}


def judged(system: str, n: int, verdict: str, unit: str = "") -> str:
    """``verdict`` when ``n`` seeds reach the paper's count, else "too few seeds to judge".

    Args:
        system: whose paper (its ``PAPER["seeds"]``).
        n: the seeds the verdict rests on (soccer: the fewest of any condition).
        unit: how the paper counts, e.g. ``" per condition"``.
    """
    needed = paper_of(system).get("seeds", 0)
    if n >= needed:
        return verdict
    return (
        f"Too few seeds to judge ({n} of {needed}{unit}): the paper's claims rest on "
        f"{needed} runs{unit}, so these runs are not compared with it; their numbers "
        "are in the tables above (`evorob reproduce --scale paper` runs the paper's count)."
    )


def read_json_file(path: Path, key: str | None = None) -> Any:
    """A JSON file of a run or sweep directory (``key``: a key it must have).

    Raises:
        DataError: unreadable, not JSON (e.g. truncated) or without ``key``;
            the message names the file.
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise DataError(f"{path}: cannot read it ({exc.strerror})") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: not valid JSON (truncated?): {exc}") from exc
    if key is not None and (not isinstance(data, dict) or key not in data):
        raise DataError(f"{path}: no {key!r} entry")
    return data


def _sweep_rows(path: Path) -> dict[str, dict[str, Any]]:
    """``sweep.csv``'s rows by run directory name (empty outside a sweep)."""
    table = Path(path) / "sweep.csv"
    if not table.is_file():
        return {}
    return {str(r.get("run_dir") or f"seed{r['seed']}"): r for r in read_csv_rows(table)}


def collect_failures(path: Path) -> list[dict[str, Any]]:
    """The failed runs of a sweep directory, from ``sweep.csv``: seed, error, run directory.

    A run directory outside a sweep has no record of a failure (its process
    raised); it counts as unfinished.
    """
    return [
        {"seed": row["seed"], "error": str(row.get("error") or "unknown error"), "run": name}
        for name, row in _sweep_rows(path).items()
        if row.get("status") != "done"
    ]


def collect_runs(path: Path) -> list[dict[str, Any]]:
    """Per-seed records of the finished runs under a sweep or run directory.

    A run counts when its completion marker is there with every file it
    lists (:meth:`RunDir.incomplete`) and, in a sweep, ``sweep.csv`` does not
    record it as failed; :func:`collect_incomplete` names the others.

    Returns:
        ``{"path", "summary", "rows"}`` per run, in directory order.
    """
    path = Path(path)
    run_dirs = (
        [path]
        if (path / "run.json").is_file()
        else sorted(p.parent for p in path.glob("*/run.json"))
    )
    failed = {f["run"] for f in collect_failures(path)}
    records = []
    for run in run_dirs:
        if (run / "summary.json").is_file():
            # A summary that is there but not JSON is damage, not an unfinished run.
            read_json_file(run / "summary.json")
        if run.name in failed or RunDir(run).incomplete() is not None:
            continue
        summary = read_json_file(run / "summary.json")
        csv_path = run / "generations.csv"
        rows = read_csv_rows(csv_path) if csv_path.is_file() else []
        records.append({"path": run, "summary": summary, "rows": rows})
    return records


def collect_incomplete(path: Path) -> list[dict[str, Any]]:
    """The runs under ``path`` that are neither finished nor recorded as failed: run, why.

    ``why`` names what is missing, e.g. ``"missing program.json"`` or
    ``"not marked complete"`` (interrupted, or still running).
    """
    path = Path(path)
    run_dirs = (
        [path]
        if (path / "run.json").is_file()
        else sorted(p.parent for p in path.glob("*/run.json"))
    )
    failed = {f["run"] for f in collect_failures(path)}
    out = []
    for run in run_dirs:
        why = RunDir(run).incomplete()
        if why is not None and run.name not in failed:
            out.append({"run": run.name, "why": why})
    return out


def _curve_figure(records, title: str, out: Path) -> Path | None:
    # Multi-stage runs (a "stage" column) draw their own per-stage figures.
    curves = [
        [r["best_so_far"] for r in rec["rows"]]
        for rec in records
        if rec["rows"] and "stage" not in rec["rows"][0] and "best_so_far" in rec["rows"][0]
    ]
    if not curves:
        return None
    return band_figure(curves, "best-so-far fitness", title, out)


def band_figure(
    curves: list[list[float]], ylabel: str, title: str, out: Path, color: str = "tab:blue"
) -> Path:
    """Every seed's curve in grey, their mean and 95% CI band in colour."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for c in curves:
        ax.plot(c, color="0.7", lw=0.8)
    mean, low, high = per_generation_band(curves)
    gens = np.arange(len(mean))
    if len(curves) >= MIN_SEEDS_FOR_CI:
        ax.fill_between(gens, low, high, color=color, alpha=0.25, label="95% CI of the mean")
    elif len(curves) > 1:
        # Two seeds give no useful interval: their range says what there is.
        padded = np.full((len(curves), len(mean)), np.nan)
        for i, c in enumerate(curves):
            padded[i, : len(c)] = c
        ax.fill_between(
            gens,
            np.nanmin(padded, axis=0),
            np.nanmax(padded, axis=0),
            color=color,
            alpha=0.25,
            label=f"range (n={len(curves)}: too few seeds for a CI)",
        )
    ax.plot(gens, mean, color=color, lw=2, label=f"mean of {len(curves)} seeds")
    ax.set_xlabel("generation")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return save_figure(fig, out)


def section_for(system: str, dirs: list[Path], fig_dir: Path) -> Section:
    """The report section of ``system`` from its sweep/run directories.

    The section counts its finished runs and lists its failed ones (seed,
    directory and the error's line), so that a system whose runs all failed
    reads "failed", not "no runs yet".
    """
    paper = paper_of(system)
    sec = Section(title=paper["title"])
    if paper["claims"]:
        sec.tables.append((["the paper", "claim"], [list(c) for c in paper["claims"]]))
    all_records: list[dict[str, Any]] = []
    for d in dirs:
        records = collect_runs(d)
        failures = collect_failures(d)
        all_records += records
        sec.finished += len(records)
        sec.failures += [
            f"{system} seed {f['seed']} ({Path(d).name}): {f['error']}" for f in failures
        ]
        incomplete = collect_incomplete(d)
        if incomplete:
            sec.paragraphs.append(
                f"{d}: {len(incomplete)} incomplete run(s), not counted: "
                + "; ".join(f"{i['run']} ({i['why']})" for i in incomplete)
                + " (rerun the sweep to finish them)."
            )
        if not records:
            sec.paragraphs.append(
                f"{d}: failed: all {len(failures)} run(s) failed, no results."
                if failures
                else f"{d}: no finished runs yet."
            )
            continue
        summaries = [r["summary"] for r in records]
        rows = [["best fitness", summarize([s["best_fitness"] for s in summaries]).text()]]
        measures = sorted({k for s in summaries for k in (s.get("best_measures") or {})})
        for m in measures:
            values = [(s.get("best_measures") or {}).get(m) for s in summaries]
            rows.append([f"best individual's {m}", summarize(values).text()])
        rows.append(
            ["generations", summarize([s["generations"] for s in summaries]).text("{:.0f}")]
        )
        rows.append(
            ["wall time per run (s)", summarize([s.get("wall_time_s") for s in summaries]).text()]
        )
        direction = "higher" if summaries[0].get("maximize", True) else "lower"
        failed = f", {len(failures)} failed (left out)" if failures else ""
        sec.paragraphs.append(
            f"{d}: {len(records)} finished run(s){failed}; fitness: {direction} is better. "
            f"Values are mean ± sd [95% CI of the mean] (n) over seeds; with fewer than "
            f"{MIN_SEEDS_FOR_CI} seeds, mean (range min–max, n)."
        )
        sec.tables.append((["ours", "value"], rows))
        fig = _curve_figure(
            records,
            f"{system}: best-so-far fitness",
            fig_dir / f"{system}-{Path(d).name}-curves.png",
        )
        if fig:
            sec.figures.append(
                Figure(
                    fig,
                    f"{system} ({Path(d).name}): best-so-far fitness per generation, every seed and their mean",
                )
            )
        for rec in records[:1]:
            for png in sorted((rec["path"] / "figures").glob("*.png")):
                sec.figures.append(
                    Figure(png, f"{system}, seed {rec['summary'].get('seed')}: {png.stem}")
                )
    if not all_records:
        return sec  # nothing finished: no extras, no verdict
    plugin = load_report(system)
    extra = getattr(plugin, "report_extra", None)
    if extra is not None:
        extra(sec, all_records, fig_dir)
    if not sec.verdict and paper.get("verdict"):
        sec.verdict = paper["verdict"]
    return sec
