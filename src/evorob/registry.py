"""What each system offers to ``sweep``, ``reproduce``, ``resume`` and the report.

Entries are ``"module:Class"`` strings, imported only when used, so that the
engine never imports a system.
"""

from __future__ import annotations

import importlib
import importlib.util

from evorob.errors import ConfigError

__all__ = ["EXPERIMENTS", "REPORTS", "available", "load", "load_report"]

EXPERIMENTS: dict[str, str] = {
    "demo": "evorob.evolve.testproblems:DemoExperiment",
    "vision": "evorob.vision.experiment:VisionExperiment",
    "gait": "evorob.gait.experiment:GaitExperiment",
    "soccer": "evorob.soccer.experiment:SoccerExperiment",
}


# Each system's report module: ``PAPER`` (the paper's claims and number of
# runs) and optionally ``report_extra(section, records, fig_dir)``.
REPORTS: dict[str, str] = {
    "demo": "evorob.evolve.testproblems",
    "vision": "evorob.vision.report",
    "gait": "evorob.gait.report",
    "soccer": "evorob.soccer.report",
}


def _present(spec: str) -> bool:
    module = spec.partition(":")[0]
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


def available() -> list[str]:
    """Names of the systems whose experiment module is installed."""
    return [name for name, spec in EXPERIMENTS.items() if _present(spec)]


def load(name: str):
    """An instance of the named system's experiment.

    Raises:
        ConfigError: unknown system name.
    """
    if name not in EXPERIMENTS or not _present(EXPERIMENTS[name]):
        known = ", ".join(available())
        raise ConfigError(f"unknown system {name!r} (available: {known})")
    module, _, attr = EXPERIMENTS[name].partition(":")
    return getattr(importlib.import_module(module), attr)()


def load_report(name: str):
    """The report module of system ``name``, or None for a system without one."""
    spec = REPORTS.get(name)
    if spec is None or not _present(spec):
        return None
    return importlib.import_module(spec)
