"""The gait pipeline as a :class:`~evorob.evolve.runner.Pipeline`: run, checkpoint, resume.

One seed runs the whole incremental pipeline (:class:`~evorob.gait.pipeline.GaitRun`)
in a run directory: ``run.json`` and ``config.toml`` first, checkpoints under
``checkpoint/`` while it runs, and the outputs of :func:`write_run` at the end
(``summary.json`` last). A run stopped by ``wall_time`` writes an incomplete
``summary.json`` (``complete: false``); a run killed at any moment resumes
from its last checkpoint (:meth:`GaitExperiment.resume`, ``evorob resume
RUN``) and ends exactly as the uninterrupted run would have, whatever the
executor and the number of workers.
"""

from __future__ import annotations

import multiprocessing
import platform
import time
from collections.abc import Callable
from typing import Any, ClassVar

from evorob import __version__
from evorob.errors import CheckpointError
from evorob.evolve.checkpoint import load_checkpoint
from evorob.evolve.executors import Executor, ProcessExecutor, SerialExecutor, make_executor
from evorob.evolve.loop import Result
from evorob.evolve.provenance import build_info
from evorob.evolve.runlog import RunDir
from evorob.evolve.runner import Pipeline, check_engine_options
from evorob.gait.config import GaitConfig
from evorob.gait.output import write_run
from evorob.gait.pipeline import GaitRun

__all__ = ["GaitExperiment"]

_SPEC = "evorob.gait.experiment:GaitExperiment"


def _executor(config: GaitConfig, workers, cluster, local_cluster, cluster_timeout) -> Executor:
    if not (workers or cluster or local_cluster):
        # A sweep's run inside a daemonic worker (Dask) cannot start processes;
        # the result does not depend on it, so it runs serially there.
        if multiprocessing.current_process().daemon:
            return SerialExecutor()
        workers = config.workers
    if not (cluster or local_cluster) and workers > 1:
        # A phase's genomes all cost about the same (same pulses), so one chunk
        # per worker balances; more chunks only add messages to every generation.
        return ProcessExecutor(workers, chunks_per_worker=1)
    return make_executor(workers, cluster, local_cluster, cluster_timeout)


class _Bar:
    """A rich progress bar over the pipeline's generations, labelled with the phase."""

    def __init__(self, title: str) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(
            TextColumn(f"[bold]{title}[/] {{task.description}}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            transient=True,
        )
        self.task: Any = None

    def __call__(self, phase: str, done: int, total: int) -> None:
        if self.task is None:
            self.task = self.progress.add_task(phase, total=total, completed=done)
        self.progress.update(self.task, description=phase, completed=done)

    def __enter__(self) -> _Bar:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()


class GaitExperiment(Pipeline):
    """Parker's legs -> length sweep -> gait populations -> physics check."""

    name = "gait"
    config_class = GaitConfig
    options: ClassVar[frozenset[str]] = frozenset(
        {
            "workers",
            "cluster",
            "local_cluster",
            "cluster_timeout",
            "executor",
            "checkpoint_every",
            "wall_time",
        }
    )

    def run_seed(
        self,
        config: GaitConfig,
        seed: int,
        run_dir: RunDir,
        *,
        preset: str | None = None,
        progress: bool = False,
        workers: int | None = None,
        cluster: str | None = None,
        local_cluster: int | None = None,
        executor: Executor | None = None,
        checkpoint_every: int = 1,
        wall_time: float | None = None,
        cluster_timeout: float | None = None,
    ) -> dict[str, Any]:
        """Run ``seed`` in ``run_dir``, or continue it from the checkpoint there.

        A run directory with a checkpoint of the same seed and config (a
        sweep's unfinished run) continues from it; one of another run is an
        error.

        Args:
            workers, cluster, local_cluster, cluster_timeout: where evaluations
                run (as for :func:`~evorob.evolve.executors.make_executor`;
                nothing given: ``config.workers`` local processes); or ``executor``.
            checkpoint_every: checkpoint every this many generations of a phase.
            wall_time: stop after this many seconds (``evorob resume`` continues).

        Returns:
            The content of ``summary.json`` (``complete`` false when stopped
            by ``wall_time``).

        Raises:
            ConfigError: an engine option out of range.
            CheckpointError: ``run_dir`` holds another run's checkpoint.
        """
        check_engine_options(
            workers,
            local_cluster,
            checkpoint_every,
            wall_time,
            cluster=cluster,
            cluster_timeout=cluster_timeout,
        )
        if load_checkpoint(run_dir.checkpoint_dir) is None:
            config.save(run_dir.path / "config.toml")
            run_dir.write_json(
                "run.json",
                {
                    "system": self.name,
                    "experiment": _SPEC,
                    "seed": seed,
                    "preset": preset,
                    "checkpoint_every": checkpoint_every,
                    "evorob": __version__,
                    "python": platform.python_version(),
                    "build": build_info(),
                },
            )
        run_dir.checkpoint_dir.mkdir(parents=True, exist_ok=True)
        _, summary = self._run(
            config,
            seed,
            run_dir,
            preset,
            progress,
            executor,
            (workers, cluster, local_cluster, cluster_timeout),
            checkpoint_every,
            wall_time,
        )
        return summary

    def resume(
        self,
        run_dir: RunDir,
        *,
        workers: int | None = 1,
        cluster: str | None = None,
        local_cluster: int | None = None,
        executor: Executor | None = None,
        progress: bool = True,
        wall_time: float | None = None,
        cluster_timeout: float | None = None,
    ) -> tuple[RunDir, Result]:
        """Continue a gait run from its checkpoint; it ends as the uninterrupted run would.

        Raises:
            CheckpointError: not a gait run, or its checkpoint does not match it.
        """
        info = run_dir.info
        if info.get("system") != self.name:
            raise CheckpointError(f"{run_dir.path}: not a gait run (system {info.get('system')!r})")
        check_engine_options(
            workers, local_cluster, 1, wall_time, cluster=cluster, cluster_timeout=cluster_timeout
        )
        config = GaitConfig.load(run_dir.path / "config.toml")
        run, _ = self._run(
            config,
            int(info["seed"]),
            run_dir,
            info.get("preset"),
            progress,
            executor,
            (workers, cluster, local_cluster, cluster_timeout),
            int(info.get("checkpoint_every", 1)),
            wall_time,
        )
        return run_dir, run.best()

    def _run(
        self,
        config: GaitConfig,
        seed: int,
        run_dir: RunDir,
        preset: str | None,
        progress: bool,
        executor: Executor | None,
        where: tuple[int | None, str | None, int | None, float | None],
        checkpoint_every: int,
        wall_time: float | None,
    ) -> tuple[GaitRun, dict[str, Any]]:
        t0 = time.perf_counter()
        own = executor is None
        executor = executor or _executor(config, *where)
        previous = run_dir.summary or {}
        try:
            bar = _Bar(f"gait seed {seed}") if progress else None
            report: Callable[[str, int, int], None] | None = bar
            run = GaitRun(
                config,
                seed,
                executor=executor,
                checkpoint_dir=run_dir.checkpoint_dir,
                checkpoint_every=checkpoint_every,
                progress=report,
            )
            run.resume()
            if bar is not None:
                with bar:
                    complete = run.run(wall_time)
            else:
                complete = run.run(wall_time)
        finally:
            if own:
                executor.close()
        wall = previous.get("wall_time_s", 0.0) + time.perf_counter() - t0
        if complete:
            return run, write_run(run_dir, run.result(), seed, preset, wall)
        phase = run.phases[run.phase]
        summary = {
            "system": self.name,
            "seed": seed,
            "preset": preset,
            "complete": False,
            "stopped_by": "wall_time",
            "maximize": True,
            "best_fitness": None,
            "generations": run.done,
            "total_generations": run.total,
            "phase": phase.name,
            "evaluations": run.best().evaluations,
            "wall_time_s": wall,
        }
        run_dir.write_json("summary.json", summary)
        return run, summary
