"""Figures and reports, read from run directories only."""

from __future__ import annotations

from evorob.report.model import Figure, Section

__all__ = ["Figure", "Section"]
