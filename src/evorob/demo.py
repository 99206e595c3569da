"""``evorob demo`` / ``make demo``: the quick reproduction of all three papers.

The demo is ``evorob reproduce --scale quick``: the engine's own check (a GA
on Rastrigin's function), Martin's vision GP, Parker's gaits and Uchibe's four
soccer conditions, each over a few seeds with its ``quick`` preset, then the
report. It prints where the report is. ``scale="smoke"`` runs the same path
in seconds (tests).

A failed run does not stop the demo (the other runs finish, the report is
written and marks it), but the demo has then not succeeded: the result's
``failures`` name the failed runs and ``evorob demo`` (so ``make demo``)
exits with status 1 after printing them.
"""

from __future__ import annotations

import time
from pathlib import Path

from rich.console import Console

from evorob.reproduce import Reproduction, reproduce

__all__ = ["run_demo"]


def run_demo(
    out: Path,
    *,
    scale: str = "quick",
    workers: int = 2,
    progress: bool = True,
    systems: list[str] | None = None,
    console: Console | None = None,
) -> Reproduction:
    """Run the reproduction of ``scale`` under ``out``.

    Returns:
        The report's paths and every sweep's result (``.failures``).
    """
    console = console or Console()
    start = time.perf_counter()
    result = reproduce(
        scale,
        out,
        workers=workers,
        progress=progress,
        console=console,
        systems=systems,
    )
    minutes = (time.perf_counter() - start) / 60
    failed = len(result.failures)
    ended = (
        f"[bold red]demo ended with {failed} failed run(s)[/]" if failed else "[bold]demo done[/]"
    )
    console.print(f"{ended} in {minutes:.1f} min: runs under {out / 'sweeps'}")
    console.print(f"report: {result.html}  (open it in a browser)")
    console.print(f"summary: {result.markdown}")
    return result
