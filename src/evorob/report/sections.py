"""The report's sections: generic statistics over seeds, and each paper's claims.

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
number of seeds (``PAPERS[system]["seeds"]``); with fewer it says "too few
seeds to judge (n of N)".
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from evorob.evolve.runlog import read_csv_rows
from evorob.plotting import plt, save_figure
from evorob.report.html import Figure, Section
from evorob.stats import (
    MIN_SEEDS_FOR_CI,
    per_generation_band,
    per_generation_mean_sem,
    summarize,
)

__all__ = ["PAPERS", "collect_failures", "collect_runs", "section_for"]

# What each paper claims, in its own numbers (seeds file), and how many
# independent runs its claims rest on ("seeds"; soccer: per condition). The
# reproduction's paper scale runs exactly these counts.
PAPERS: dict[str, dict[str, Any]] = {
    "demo": {
        "title": "Engine demo: a GA on Rastrigin's function",
        "claims": [],
        "seeds": 0,
    },
    "vision": {
        "title": "Martin, Visual Obstacle Avoidance Using Genetic Programming",
        "claims": [
            ("seed individual (Figure 1)", "14 px mean error, 2 hits of 450"),
            ("best-of-run, mean of 20 runs", "7.43 px mean error, 111 hits of 450"),
            (
                "best of all runs",
                "2.42 px mean error, 272 hits of 450 (60.4%), 587 nodes, 228 simplified",
            ),
        ],
        "seeds": 20,  # Martin: 20 runs
    },
    "gait": {
        "title": "Parker, The Incremental Evolution of Gaits for Hexapod Robots",
        "claims": [
            ("free-length leg cycles", "optimal lengths 29-36 pulses across the six legs"),
            ("gait populations", "a near-optimal tripod gait in all 5 populations"),
            ("model vs robot", "the model overestimates fitness at high speeds (Figure 7)"),
        ],
        "seeds": 5,  # Parker: 5 gait populations
    },
    "soccer": {
        "title": "Uchibe, Yanase, Asada, Evolution for Behavior Selection Accelerated by "
        "Activation/Termination Constraints",
        "claims": [
            ("no constraints", "fails to learn shooting"),
            ("termination only", "learns shooting, slower than with both constraints"),
            ("activation + termination", "learns about as fast as the proposed method"),
            ("proposed (learned p)", "learns fastest and scores best (max 30 of 30 trials)"),
        ],
        "seeds": 10,  # Uchibe et al.: 10 runs per condition
    },
}


def judged(system: str, n: int, verdict: str, unit: str = "") -> str:
    """``verdict`` when ``n`` seeds reach the paper's count, else "too few seeds to judge".

    Args:
        n: the seeds the verdict rests on (soccer: the fewest of any condition).
        unit: how the paper counts, e.g. ``" per condition"``.
    """
    needed = PAPERS.get(system, {}).get("seeds", 0)
    if n >= needed:
        return verdict
    return (
        f"Too few seeds to judge ({n} of {needed}{unit}): the paper's claims rest on "
        f"{needed} runs{unit}, so these runs are not compared with it; their numbers "
        "are in the tables above (`evorob reproduce --scale paper` runs the paper's count)."
    )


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

    A run counts when its ``summary.json`` says it is complete and, in a
    sweep, ``sweep.csv`` does not record it as failed (a run can fail after
    writing its summary, e.g. while drawing its figures).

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
        summary_path = run / "summary.json"
        if not summary_path.is_file() or run.name in failed:
            continue
        summary = json.loads(summary_path.read_text())
        if summary.get("complete") is False:
            continue
        csv_path = run / "generations.csv"
        rows = read_csv_rows(csv_path) if csv_path.is_file() else []
        records.append({"path": run, "summary": summary, "rows": rows})
    return records


def _curve_figure(records, title: str, out: Path) -> Path | None:
    # Multi-stage runs (a "stage" column) draw their own per-stage figures.
    curves = [
        [r["best_so_far"] for r in rec["rows"]]
        for rec in records
        if rec["rows"] and "stage" not in rec["rows"][0] and "best_so_far" in rec["rows"][0]
    ]
    if not curves:
        return None
    return _band_figure(curves, "best-so-far fitness", title, out)


def _band_figure(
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
    paper = PAPERS.get(system, {"title": system, "claims": []})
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
    extra = _EXTRAS.get(system)
    if extra is not None:
        extra(sec, all_records, fig_dir)
    if system == "demo":
        sec.verdict = (
            "The engine demo has no paper; it checks the engine end to end "
            "(Rastrigin's optimum is 0)."
        )
    return sec


def _gait_extra(sec: Section, records: list[dict[str, Any]], fig_dir: Path) -> None:
    """Parker's numbers beside ours: free lengths, tripods, model vs physics."""
    summaries = [r["summary"] for r in records if "free_lengths" in r["summary"]]
    if not summaries:
        return
    legs = list(summaries[0]["free_lengths"])
    lengths = [[s["free_lengths"][leg] for leg in legs] for s in summaries]
    flat = [x for row in lengths for x in row]
    inside = sum(29 <= x <= 36 for x in flat)
    rows = [
        [f"seed {s['seed']}", *map(str, row), f"{s['tripods']} of {len(s['populations'])}"]
        for s, row in zip(summaries, lengths, strict=True)
    ]
    sec.tables.append((["run", *legs, "tripods"], rows))
    tripods = sum(s["tripods"] for s in summaries)
    pops = sum(len(s["populations"]) for s in summaries)
    finals = [p for s in summaries for p in s["populations"] if p["tripod"]]
    ratio = summarize(
        [p["physics"]["speed"] / p["model_speed"] for p in finals if p["model_speed"]]
    )
    sec.tables.append(
        (
            ["measure", "the paper", "ours"],
            [
                [
                    "free-length optima (pulses)",
                    "29-36",
                    f"{min(flat)}-{max(flat)}; {inside} of {len(flat)} legs in 29-36",
                ],
                ["populations ending in a tripod", "5 of 5", f"{tripods} of {pops}"],
                [
                    "physics / model speed of final tripods",
                    "model overestimates at high speed",
                    ratio.text(),
                ],
            ],
        )
    )
    slower = (
        f"on the physics hexapod the final tripods reach {ratio.mean:.0%} of the model's "
        "speed on average (the paper: the model overestimates, most at high speed)"
        if ratio.n
        else "no final tripod to compare on the physics hexapod"
    )
    sec.verdict = judged(
        "gait",
        len(summaries),
        f"Free-length optima fall in the paper's 29-36 pulses for {inside} of {len(flat)} legs "
        f"(range {min(flat)}-{max(flat)}); {tripods} of {pops} gait populations end in a tripod "
        f"(the paper: all 5); {slower}. Our leg model is Parker's kind of servo/leg model on "
        "a seeded robot rather than his ServoBot, so the exact lengths differ from his.",
    )


# Section 5's four conditions, in the paper's order (also the reproduction's sweeps).
SOCCER_CONDITIONS = ("none", "termination", "activation", "proposed")


def _run_config(run: Path) -> dict[str, Any]:
    path = run / "config.toml"
    return tomllib.loads(path.read_text()) if path.is_file() else {}


def _first_reaching(curve: list[float], level: float) -> int | None:
    return next((g for g, v in enumerate(curve) if v >= level), None)


def _soccer_extra(sec: Section, records: list[dict[str, Any]], fig_dir: Path) -> None:
    """Section 5's comparison: the four conditions side by side (Figure 9)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for rec in records:
        if rec["rows"] and "best_goals" in rec["rows"][0]:
            condition = _run_config(rec["path"]).get("condition", "?")
            groups.setdefault(condition, []).append(rec)
    if not groups:
        return
    order = [c for c in SOCCER_CONDITIONS if c in groups] + sorted(
        set(groups) - set(SOCCER_CONDITIONS)
    )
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


def _vision_paper(key: str, digits: int = 2) -> str:
    """The paper's mean error and hit rate for ``key`` of ``evorob.vision.results.PAPER``."""
    from evorob.vision.results import PAPER

    row = PAPER[key]
    return f"{row['mean_error']:.{digits}f} px, {100 * row['hits'] / PAPER['cases']:.1f}%"


def _vision_extra(sec: Section, records: list[dict[str, Any]], fig_dir: Path) -> None:
    """Martin's numbers beside ours: mean error (px) and hits per case set."""
    scores = []
    for rec in records:
        path = rec["path"] / "program.json"
        if path.is_file():
            scores.append(json.loads(path.read_text())["scores"])
    if not scores:
        return
    rows = []
    verdict = {}
    for split in ("train", "test"):
        if split not in scores[0]:
            continue
        cases = scores[0][split]["best"]["cases"]
        label = "training" if split == "train" else "new (test)"

        def cell(values: list[float], fmt: str = "{:.2f}") -> str:
            return summarize(values).text(fmt)

        best = [sc[split]["best"] for sc in scores]
        winner = min(best, key=lambda b: b["mean_error"])
        rows.append(
            [
                f"evolved, mean best-of-run ({label})",
                cell([b["mean_error"] for b in best]),
                cell([100 * b["hit_rate"] for b in best], "{:.1f}"),
                _vision_paper("evolved_mean"),
            ]
        )
        rows.append(
            [
                f"evolved, best run ({label})",
                f"{winner['mean_error']:.2f}",
                f"{100 * winner['hit_rate']:.1f}",
                _vision_paper("evolved_best"),
            ]
        )
        for baseline in ("seed", "horswill", "lorigo"):
            if baseline not in scores[0][split]:
                continue
            base = [sc[split][baseline] for sc in scores]
            paper = _vision_paper("seed", digits=0) if baseline == "seed" else "–"
            rows.append(
                [
                    f"{baseline} ({label})",
                    cell([b["mean_error"] for b in base]),
                    cell([100 * b["hit_rate"] for b in base], "{:.1f}"),
                    paper,
                ]
            )
        verdict[split] = (
            summarize([b["mean_error"] for b in best]).mean,
            summarize([sc[split]["seed"]["mean_error"] for sc in scores]).mean
            if "seed" in scores[0][split]
            else float("nan"),
            cases,
        )
    sec.tables.append(
        (["program (case set)", "mean error (px/case)", "hits (%)", "the paper"], rows)
    )
    curves = [[r["best_hits"] for r in rec["rows"]] for rec in records if rec["rows"]]
    if curves and "train" in verdict:
        cases = verdict["train"][2]
        hits_png = _band_figure(
            curves,
            f"hits of the best program (of {cases} cases)",
            "vision: hits per generation",
            fig_dir / "vision-hits.png",
            color="tab:green",
        )
        sec.figures.insert(
            0,
            Figure(
                hits_png,
                "Hits (|error| < 2 px) of each generation's best program, every run and their mean",
            ),
        )
    if "train" in verdict:
        evolved, seed, cases = verdict["train"]
        text = (
            f"On the training cases the evolved programs average {evolved:.2f} px per case "
            f"against the seed individual's {seed:.2f} px (the paper: 7.43 against 14, on its "
            f"450 cases; ours: {cases} cases)"
        )
        if "test" in verdict:
            text += (
                f"; on new scenes they average {verdict['test'][0]:.2f} px "
                f"(the seed: {verdict['test'][1]:.2f} px)"
            )
        sec.verdict = judged(
            "vision",
            len(scores),
            text + ". Our images are rendered hallways, not Martin's photographs, so the "
            "baselines and the evolved programs meet different difficulties than his; "
            "the comparison that carries over is evolved against seed on the same cases.",
        )


_EXTRAS = {"gait": _gait_extra, "soccer": _soccer_extra, "vision": _vision_extra}
