"""soccer's part of the report: section 5's four conditions side by side (Figure 9).

Registered in :data:`evorob.registry.REPORTS`; the report calls
:func:`report_extra` with the finished runs of the soccer sweeps.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from evorob.plotting import plt, save_figure
from evorob.report.model import Figure, Section
from evorob.report.sections import judged
from evorob.soccer.config import CONDITIONS
from evorob.stats import MIN_SEEDS_FOR_CI, per_generation_mean_sem, summarize

__all__ = ["PAPER", "report_extra"]

# Uchibe et al.'s claims (seeds file) and their runs: 10 per condition.
PAPER: dict[str, Any] = {
    "title": "Uchibe, Yanase, Asada, Evolution for Behavior Selection Accelerated by "
    "Activation/Termination Constraints",
    "claims": [
        ("no constraints", "fails to learn shooting"),
        ("termination only", "learns shooting, slower than with both constraints"),
        ("activation + termination", "learns about as fast as the proposed method"),
        ("proposed (learned p)", "learns fastest and scores best (max 30 of 30 trials)"),
    ],
    "seeds": 10,
}


def _run_config(run: Path) -> dict[str, Any]:
    path = run / "config.toml"
    return tomllib.loads(path.read_text()) if path.is_file() else {}


def _first_reaching(curve: list[float], level: float) -> int | None:
    return next((g for g, v in enumerate(curve) if v >= level), None)


def report_extra(sec: Section, records: list[dict[str, Any]], fig_dir: Path) -> None:
    """Section 5's comparison: the four conditions side by side (Figure 9)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for rec in records:
        if rec["rows"] and "best_goals" in rec["rows"][0]:
            condition = _run_config(rec["path"]).get("condition", "?")
            groups.setdefault(condition, []).append(rec)
    if not groups:
        return
    order = [c for c in CONDITIONS if c in groups] + sorted(set(groups) - set(CONDITIONS))
    trials = int(_run_config(groups[order[0]][0]["path"]).get("trial", {}).get("trials", 30))
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    rows, finals, speeds = [], {}, {}
    for condition in order:
        recs = groups[condition]
        # Figure 9 plots the population's average score; the table adds the best.
        curves = [[r["mean_goals"] for r in rec["rows"]] for rec in recs]
        mean, sem = per_generation_mean_sem(curves)
        gens = np.arange(len(mean))
        (line,) = ax.plot(gens, mean, lw=2, label=f"{condition} (n={len(curves)})")
        if len(curves) >= MIN_SEEDS_FOR_CI:
            low, high = mean - sem, mean + sem
        else:  # a standard error from two seeds says little: draw their range
            low = np.array([min(c[g] for c in curves if len(c) > g) for g in gens])
            high = np.array([max(c[g] for c in curves if len(c) > g) for g in gens])
        ax.fill_between(gens, low, high, color=line.get_color(), alpha=0.2)
        final = summarize([c[-1] for c in curves])
        half = [_first_reaching(c, trials / 2) for c in curves]
        reached = [h for h in half if h is not None]
        finals[condition] = final.mean
        speeds[condition] = (len(reached), summarize(reached).mean if reached else np.inf)
        best = summarize([rec["rows"][-1]["best_goals"] for rec in recs])
        rows.append(
            [
                condition,
                final.text("{:.1f}"),
                best.text("{:.1f}"),
                f"{len(reached)} of {len(curves)}"
                + (f", generation {summarize(reached).text('{:.0f}')}" if reached else ""),
            ]
        )
    ax.set_xlabel("generation")
    ax.set_ylabel(f"population's mean goals (of {trials} trials)")
    ax.set_ylim(0, trials)
    ax.set_title("soccer: the four conditions of section 5 (cf. Figure 9)")
    ax.grid(alpha=0.3)
    ax.legend()
    path = save_figure(fig, fig_dir / "soccer-conditions.png")
    sec.figures.insert(
        0,
        Figure(
            path,
            "Average score (goals per individual) of each generation per condition: "
            "mean over seeds, band ± one standard error (the paper's Figure 9; the range "
            f"where a condition has fewer than {MIN_SEEDS_FOR_CI} seeds); the table gives "
            "95% confidence intervals",
        ),
    )
    sec.tables.append(
        (
            [
                "condition",
                f"population mean goals at the end (of {trials})",
                "best individual's goals at the end",
                f"seeds whose mean reaches {trials // 2} goals, and when",
            ],
            rows,
        )
    )
    fewest = min(len(groups[c]) for c in order)
    sec.verdict = judged(
        "soccer", fewest, _soccer_verdict(finals, speeds, trials), " per condition"
    )


def _soccer_verdict(
    finals: dict[str, float], speeds: dict[str, tuple[int, float]], trials: int
) -> str:
    """Does section 5's ordering hold? ``speeds``: (seeds reaching half, mean generation)."""
    parts = []
    if "none" in finals:
        fails = finals["none"] < trials / 4
        parts.append(
            f"without constraints the population ends at {finals['none']:.1f} goals of "
            f"{trials} on average: "
            + (
                "it does not learn to shoot, as in the paper"
                if fails
                else "unlike the paper, it learns to shoot"
            )
        )
    if "proposed" in finals and len(finals) > 1:
        top = max(finals.values())
        others = [c for c in finals if c != "proposed" and finals[c] >= top - 1e-9]
        if finals["proposed"] < top - 1e-9:
            score = f"does not score best ({max(finals, key=finals.get)} does)"
        elif others:
            score = f"ties for the best score with {', '.join(others)}"
        else:
            score = "scores best"
        reached = {c: v for c, v in speeds.items() if v[0]}
        if not reached:
            speed = f"no condition's mean reaches {trials // 2} goals in this run length"
        else:
            fastest = min(reached, key=lambda c: (-reached[c][0], reached[c][1]))
            speed = (
                "learns fastest"
                if fastest == "proposed"
                else f"is not the fastest learner ({fastest} is)"
            )
        parts.append(f"the proposed method {score}; {speed} (the paper: best and fastest)")
    if not parts:
        return ""
    text = "; ".join(parts) + "."
    return text[0].upper() + text[1:]
