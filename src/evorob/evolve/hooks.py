"""Hooks that observe a run: the per-generation table, a progress bar, checkpoints."""

from __future__ import annotations

import time
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from evorob.evolve.checkpoint import save_checkpoint
from evorob.evolve.loop import Evolution, GenerationRecord, Hook, Result
from evorob.evolve.runlog import RunDir

__all__ = ["CheckpointHook", "CsvLogHook", "ProgressHook"]


class CsvLogHook(Hook):
    """Rewrite ``generations.csv`` (atomically) after every generation."""

    def __init__(self, run_dir: RunDir, name: str = "generations.csv") -> None:
        self.run_dir = run_dir
        self.name = name

    def on_generation(self, evolution: Evolution, record: GenerationRecord) -> None:
        self.run_dir.write_generations(evolution.history, self.name)


class CheckpointHook(Hook):
    """Save a checkpoint every ``every`` generations and at the end of the run.

    Args:
        config_sha256: the run's config hash, kept beside each checkpoint so
            that a resume with an edited config is refused.
    """

    def __init__(self, directory, every: int = 1, config_sha256: str | None = None) -> None:
        if every < 1:
            raise ValueError(f"checkpoint interval must be >= 1, got {every}")
        self.directory = directory
        self.every = every
        self.config_sha256 = config_sha256

    def on_generation(self, evolution: Evolution, record: GenerationRecord) -> None:
        if (record.generation + 1) % self.every == 0:
            save_checkpoint(self.directory, evolution.state(), config_sha256=self.config_sha256)

    def on_end(self, evolution: Evolution, result: Result) -> None:
        save_checkpoint(self.directory, evolution.state(), config_sha256=self.config_sha256)


class ProgressHook(Hook):
    """A rich progress bar: generation, best, mean, evaluations/s, ETA."""

    def __init__(
        self,
        total: int,
        description: str = "evolving",
        console: Console | None = None,
        fmt: str = "{:.4g}",
    ) -> None:
        self.total = total
        self.description = description
        self.console = console
        self.fmt = fmt
        self._progress: Progress | None = None
        self._task: Any = None
        self._t0 = 0.0
        self._evals0 = 0

    def on_start(self, evolution: Evolution) -> None:
        self._progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("best {task.fields[best]}  mean {task.fields[mean]}"),
            TextColumn("{task.fields[rate]} eval/s"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=self.console,
            transient=False,
        )
        self._progress.start()
        self._task = self._progress.add_task(
            self.description,
            total=self.total,
            completed=evolution.generation + 1,
            best="-",
            mean="-",
            rate="-",
        )
        self._t0 = time.perf_counter()
        self._evals0 = evolution.evaluations

    def on_generation(self, evolution: Evolution, record: GenerationRecord) -> None:
        if self._progress is None:
            return
        elapsed = max(time.perf_counter() - self._t0, 1e-9)
        rate = (record.evaluations - self._evals0) / elapsed
        self._progress.update(
            self._task,
            completed=record.generation + 1,
            best=self.fmt.format(evolution.best_fitness),
            mean=self.fmt.format(record.row["mean"]),
            rate=f"{rate:,.0f}",
        )

    def on_end(self, evolution: Evolution, result: Result) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
