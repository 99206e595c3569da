"""Options and helpers shared by the CLI commands of every system."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, TypeVar

import typer
from rich.console import Console

from evorob.evolve.config import Config

__all__ = [
    "ClusterOpt",
    "ClusterTimeoutOpt",
    "ConfigFileOpt",
    "LocalClusterOpt",
    "OutOpt",
    "PresetOpt",
    "SeedOpt",
    "SetOpt",
    "WorkersOpt",
    "build_config",
    "console",
    "err_console",
]

console = Console()
err_console = Console(stderr=True)

C = TypeVar("C", bound=Config)

PresetOpt = Annotated[
    str, typer.Option("--preset", "-p", help="Config preset: paper, quick or smoke.")
]
ConfigFileOpt = Annotated[
    Path | None,
    typer.Option("--config", "-c", help="TOML config file (applied over the preset)."),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", "-s", help="Override a config key: --set key=value (repeatable)."),
]
SeedOpt = Annotated[int, typer.Option("--seed", help="Run seed.")]
WorkersOpt = Annotated[
    int, typer.Option("--workers", "-j", help="Local worker processes (1 = serial).")
]
ClusterOpt = Annotated[
    str | None, typer.Option("--cluster", help="Dask scheduler address, e.g. tcp://host:8786.")
]
ClusterTimeoutOpt = Annotated[
    float | None,
    typer.Option(
        "--cluster-timeout",
        help="Seconds to wait for the --cluster scheduler to answer "
        "(default 30, or EVOROB_CLUSTER_TIMEOUT).",
    ),
]
LocalClusterOpt = Annotated[
    int | None, typer.Option("--local-cluster", help="Start a Dask LocalCluster of N workers.")
]
OutOpt = Annotated[Path, typer.Option("--out", "-o", help="Root folder for run directories.")]


def build_config(
    config_class: type[C],
    preset: str,
    config_file: Path | None = None,
    overrides: list[str] | None = None,
) -> C:
    """``--preset``, then ``--config``, then ``--set`` (see :meth:`Config.build`).

    Raises:
        ConfigError: unknown preset, bad file, or a bad key/value (named).
    """
    return config_class.build(preset, config_file, overrides)
