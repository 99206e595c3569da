"""What a report is made of: sections of paragraphs, tables, figures and a verdict.

Each system fills its own :class:`Section` (see :mod:`evorob.report.sections`
and the system's ``report`` module); :mod:`evorob.report.html` renders them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Figure", "Section"]


@dataclass
class Figure:
    """A PNG on disk and its caption."""

    path: Path
    caption: str


@dataclass
class Section:
    """One system's part of the report."""

    title: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[tuple[list[str], list[list[str]]]] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    verdict: str = ""
    finished: int = 0
    failures: list[str] = field(default_factory=list)

    @property
    def status(self) -> str:
        """``ok``, ``failed`` (every run failed), ``some runs failed`` or ``no runs yet``."""
        if self.failures:
            return "some runs failed" if self.finished else "failed"
        return "ok" if self.finished else "no runs yet"

    def status_line(self) -> str:
        """One sentence on how the runs ended ("" when all finished)."""
        n_failed = len(self.failures)
        total = self.finished + n_failed
        if self.status == "failed":
            return f"Failed: all {n_failed} run(s) failed, so there are no results."
        if self.status == "some runs failed":
            return (
                f"{n_failed} of {total} runs failed; the numbers below are from the "
                f"{self.finished} that finished."
            )
        if self.status == "no runs yet":
            return "No finished runs yet."
        return ""
