"""``evorob reproduce``: every paper's experiments over their seeds, then the report.

The plan below says, per scale, which sweeps make up a reproduction: the
system, the preset, the config overrides (e.g. one sweep per soccer
condition) and the seeds (the papers' own counts at ``paper`` scale: 20
vision runs, 5 gait populations, 10 seeds per soccer condition, taken from
each system's report ``PAPER`` (:func:`evorob.report.sections.paper_of`), the same counts the report asks for before
it judges agreement with a paper). Systems not installed are left out, with a
note.

A failed run does not stop the reproduction: every other run still
finishes and is written, the report is still built (it marks the failed runs
and systems), and :attr:`Reproduction.failures` names each failed run, so
that ``evorob reproduce`` and ``evorob demo`` exit with status 1 after
printing them (status 2 is for bad input, when nothing ran).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rich.console import Console

from evorob import registry
from evorob.errors import ConfigError
from evorob.report.html import build_report
from evorob.report.sections import paper_of
from evorob.soccer.config import CONDITIONS as SOCCER_CONDITIONS
from evorob.sweep import FailedRun, SweepResult, run_sweep

__all__ = ["PLANS", "Reproduction", "SweepPlan", "reproduce"]


@dataclass(frozen=True)
class SweepPlan:
    """One sweep of a reproduction."""

    system: str
    name: str
    seeds: tuple[int, ...]
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class Reproduction:
    """What a reproduction wrote: the report's two files and every sweep's result."""

    html: Path
    markdown: Path
    sweeps: tuple[SweepResult, ...]

    @property
    def failures(self) -> list[FailedRun]:
        """Every failed run of every sweep, in plan order."""
        return [f for sweep in self.sweeps for f in sweep.failures]


def _plan(seeds: dict[str, int]) -> list[SweepPlan]:
    return [
        SweepPlan("demo", "demo", tuple(range(seeds["demo"]))),
        SweepPlan("vision", "vision", tuple(range(seeds["vision"]))),
        SweepPlan("gait", "gait", tuple(range(seeds["gait"]))),
        *(
            SweepPlan("soccer", f"soccer-{c}", tuple(range(seeds["soccer"])), (f"condition={c!r}",))
            for c in SOCCER_CONDITIONS
        ),
    ]


# The scale names are also the presets each sweep runs with. ``quick`` is
# ``make demo`` (under 10 minutes on two cores); ``paper`` has the papers'
# own seed counts; ``smoke`` checks the whole path in seconds.
PLANS: dict[str, list[SweepPlan]] = {
    "smoke": _plan({"demo": 1, "vision": 1, "gait": 1, "soccer": 1}),
    "quick": _plan({"demo": 2, "vision": 2, "gait": 2, "soccer": 2}),
    "paper": _plan(
        {
            "demo": 5,
            "vision": paper_of("vision")["seeds"],
            "gait": paper_of("gait")["seeds"],
            "soccer": paper_of("soccer")["seeds"],
        }
    ),
}


def reproduce(
    scale: str,
    out: Path,
    *,
    workers: int = 1,
    cluster: str | None = None,
    local_cluster: int | None = None,
    progress: bool = True,
    console: Console | None = None,
    systems: list[str] | None = None,
) -> Reproduction:
    """Run the plan of ``scale`` under ``out``, then write the report.

    A failed run is recorded in its sweep and in the report; the other runs
    and sweeps go on.

    Returns:
        The report's paths and the sweeps' results (``.failures`` names the
        failed runs).

    Raises:
        ConfigError: an unknown scale or system (before anything runs).
    """
    console = console or Console()
    if scale not in PLANS:
        raise ConfigError(f"--scale {scale!r}: expected one of {', '.join(PLANS)}")
    known = {plan.system for plan in PLANS[scale]}
    unknown = sorted(set(systems or ()) - known)
    if unknown:
        raise ConfigError(
            f"--only {', '.join(unknown)}: expected some of {', '.join(sorted(known))}"
        )
    available = set(registry.available())
    sweep_dirs = []
    results = []
    for plan in PLANS[scale]:
        if systems and plan.system not in systems:
            continue
        if plan.system not in available:
            console.print(f"[yellow]{plan.system}: not installed, left out[/]")
            continue
        experiment = registry.load(plan.system)
        config = experiment.config_class.build(scale, None, plan.overrides)
        path = out / "sweeps" / f"{plan.name}-{scale}"
        result = run_sweep(
            plan.system,
            config,
            plan.seeds,
            path,
            preset=scale,
            workers=workers,
            cluster=cluster,
            local_cluster=local_cluster,
            progress=progress,
            console=console,
        )
        bad = len(result.failures)
        line = f"{plan.name}: {len(plan.seeds) - bad} runs done, {bad} failed -> {result.path}"
        console.print(f"[red]{line}[/]" if bad else line, highlight=False)
        sweep_dirs.append(path)
        results.append(result)
    html_path, md_path = build_report(sweep_dirs, out / "report")
    return Reproduction(html_path, md_path, tuple(results))
