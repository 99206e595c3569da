"""gait's part of the report: Parker's claims and numbers beside ours.

Registered in :data:`evorob.registry.REPORTS`; the report calls
:func:`report_extra` with the finished runs of a gait sweep.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from evorob.report.model import Section
from evorob.report.sections import judged
from evorob.stats import summarize

__all__ = ["PAPER", "report_extra"]

# Parker's claims (seeds file) and the runs they rest on: 5 gait populations.
PAPER: dict[str, Any] = {
    "title": "Parker, The Incremental Evolution of Gaits for Hexapod Robots",
    "claims": [
        ("free-length leg cycles", "optimal lengths 29-36 pulses across the six legs"),
        ("gait populations", "a near-optimal tripod gait in all 5 populations"),
        ("model vs robot", "the model overestimates fitness at high speeds (Figure 7)"),
    ],
    "seeds": 5,
}


def report_extra(sec: Section, records: list[dict[str, Any]], fig_dir: Path) -> None:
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
