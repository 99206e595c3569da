"""Run an :class:`Experiment` in a run directory; resume one.

An experiment turns a config into a :class:`Setup` (problem, representation,
selection, sizes) and, at the end, writes its own readable best individual
and figures. :func:`run_experiment` wires it to a run directory with the
table, progress and checkpoint hooks; :func:`resume` continues a run from its
checkpoint so that it ends exactly as the uninterrupted run would have.

The end of a run is written in this order: ``best.*``, a ``summary.json``
marked ``"complete": false``, the experiment's own files (:meth:`Experiment.finish`,
which may add keys to the summary), and last the same summary marked
complete with the list of the run's files. A run killed anywhere before that
last write is unfinished: a sweep resumes it (from its final checkpoint the
resume only writes the end again) and a report does not count it.

A run directory is held by one process at a time (:meth:`RunDir.lock`), and
resume refuses a run whose ``config.toml`` was edited since its checkpoint
(a continued run would be a hybrid of two configs) unless forced; a forced
resume records the change in ``run.json``.
"""

from __future__ import annotations

import importlib
import platform
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, ClassVar

from evorob import __version__
from evorob.errors import CheckpointError, ConfigError
from evorob.evolve.checkpoint import config_sha256, load_checkpoint, read_meta
from evorob.evolve.config import Config
from evorob.evolve.executors import Executor, check_cluster_options, make_executor
from evorob.evolve.genomes.base import Representation
from evorob.evolve.hooks import CheckpointHook, CsvLogHook, ProgressHook
from evorob.evolve.loop import Evolution, Hook, Result
from evorob.evolve.problem import Problem
from evorob.evolve.provenance import build_info
from evorob.evolve.runlog import RunDir, pause_point
from evorob.evolve.select import Selection
from evorob.io import atomic_write_text

__all__ = [
    "Experiment",
    "Pipeline",
    "Setup",
    "check_engine_options",
    "load_experiment",
    "resume",
    "run_experiment",
]


@dataclass
class Setup:
    """Everything :class:`Evolution` needs, built from a config."""

    problem: Problem
    representation: Representation
    selection: Selection
    population_size: int
    generations: int
    elitism: int = 0
    initial: Any = None
    target: float | None = None


class Experiment(ABC):
    """A system's evolutionary experiment: config -> setup, result -> files."""

    name: ClassVar[str]
    config_class: ClassVar[type[Config]]

    @abstractmethod
    def build(self, config: Config) -> Setup:
        """The problem, representation and sizes for ``config``."""

    def finish(self, run_dir: RunDir, config: Config, setup: Setup, result: Result) -> None:
        """Write the experiment's own outputs (readable best, figures).

        The default draws the fitness curve; override and call ``super()``.
        """
        from evorob.evolve.curves import plot_fitness

        plot_fitness(run_dir, title=f"{self.name}: fitness per generation")


class Pipeline(ABC):
    """A multi-stage experiment that runs several evolutions in one run directory.

    Unlike an :class:`Experiment` it writes its run directory itself. Its
    ``summary.json`` must hold at least ``complete``, ``best_fitness``,
    ``maximize`` and ``generations`` (for sweeps and reports); a run that did
    not complete is run again from the start by a sweep.
    """

    name: ClassVar[str]
    config_class: ClassVar[type[Config]]
    #: Keyword options of :meth:`run_seed` beyond the required ones that the
    #: pipeline honours (``workers``, ``cluster``, ``local_cluster``,
    #: ``executor``, ``checkpoint_every``, ``wall_time``); the CLI refuses the
    #: others.
    options: ClassVar[frozenset[str]] = frozenset()

    @abstractmethod
    def run_seed(
        self,
        config: Config,
        seed: int,
        run_dir: RunDir,
        *,
        preset: str | None = None,
        progress: bool = False,
    ) -> dict[str, Any]:
        """Run everything for ``seed`` into ``run_dir``; return the summary."""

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
        """Continue ``run_dir`` from its checkpoint (see :func:`resume`).

        Raises:
            CheckpointError: this pipeline cannot resume (the default).
        """
        raise CheckpointError(f"{run_dir.path}: {self.name} runs cannot be resumed")


def check_engine_options(
    workers: int | None = None,
    local_cluster: int | None = None,
    checkpoint_every: int = 1,
    wall_time: float | None = None,
    *,
    cluster: str | None = None,
    cluster_timeout: float | None = None,
) -> None:
    """Refuse engine options out of range, before a run writes anything.

    Raises:
        ConfigError: naming the option (as the CLI spells it) and the value.
    """
    check_cluster_options(cluster, local_cluster, cluster_timeout)
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {workers}")
    if checkpoint_every < 1:
        raise ConfigError(f"--checkpoint-every: must be >= 1, got {checkpoint_every}")
    if wall_time is not None and not wall_time > 0:
        raise ConfigError(f"--wall-time: must be > 0 seconds, got {wall_time}")


def load_experiment(spec: str) -> Experiment:
    """An experiment from ``"package.module:ClassName"``."""
    module, _, attr = spec.partition(":")
    return getattr(importlib.import_module(module), attr)()


def _spec(experiment: Experiment) -> str:
    cls = type(experiment)
    return f"{cls.__module__}:{cls.__qualname__}"


def _evolution(
    experiment: Experiment,
    config: Config,
    seed: int,
    run_dir: RunDir,
    executor: Executor,
    checkpoint_every: int,
    progress: bool,
) -> tuple[Evolution, Setup]:
    setup = experiment.build(config)
    hooks: list[Hook] = [
        CsvLogHook(run_dir),
        CheckpointHook(run_dir.checkpoint_dir, checkpoint_every, config_sha256(config.to_toml())),
    ]
    if progress:
        hooks.append(ProgressHook(setup.generations, f"{experiment.name} seed {seed}"))
    evo = Evolution(
        setup.problem,
        setup.representation,
        setup.selection,
        setup.population_size,
        seed=seed,
        elitism=setup.elitism,
        executor=executor,
        hooks=hooks,
        initial=setup.initial,
    )
    return evo, setup


def _complete(
    experiment: Experiment,
    config: Config,
    setup: Setup,
    evo: Evolution,
    run_dir: RunDir,
    wall_time: float | None,
) -> Result:
    t0 = time.perf_counter()
    result = evo.run(setup.generations, target=setup.target, wall_time=wall_time)
    elapsed = time.perf_counter() - t0
    rep = setup.representation
    run_dir.write_text("best.txt", rep.describe(result.best) + "\n")
    run_dir.write_json(
        "best.json",
        {
            "fitness": result.best_fitness,
            "generation": result.best_generation,
            "measures": result.best_measures,
            "genome": rep.to_json(result.best),
        },
    )
    run_dir.write_pickle("best.pkl", result.best)
    previous = run_dir.summary or {}
    run_dir.write_json(
        "summary.json",
        {
            "system": experiment.name,
            "seed": evo.seed,
            "generations": result.generations,
            "evaluations": result.evaluations,
            "best_fitness": result.best_fitness,
            "best_generation": result.best_generation,
            "best_measures": result.best_measures,
            "maximize": evo.maximize,
            "stopped_by": result.stopped_by,
            # Not yet: the experiment's own files come first (see the module docstring).
            "complete": False,
            "wall_time_s": previous.get("wall_time_s", 0.0) + elapsed,
            "evaluations_per_s": (result.evaluations / elapsed) if elapsed > 0 else None,
        },
    )
    pause_point("finish")
    experiment.finish(run_dir, config, setup, result)
    pause_point("complete")
    # The completion marker, last: the summary as finish() left it.
    summary = run_dir.summary or {}
    summary["complete"] = result.generations >= setup.generations or result.stopped_by == "target"
    if summary["complete"]:
        summary["files"] = run_dir.manifest()
    run_dir.write_json("summary.json", summary)
    return result


def run_experiment(
    experiment: Experiment,
    config: Config,
    seed: int,
    *,
    root: str | Path = "runs",
    run_dir: RunDir | None = None,
    workers: int | None = 1,
    cluster: str | None = None,
    local_cluster: int | None = None,
    executor: Executor | None = None,
    checkpoint_every: int = 1,
    progress: bool = True,
    wall_time: float | None = None,
    preset: str | None = None,
    cluster_timeout: float | None = None,
) -> tuple[RunDir, Result]:
    """Run ``experiment`` with ``config`` and ``seed`` in a new run directory.

    The run directory is locked while the run writes it (:meth:`RunDir.lock`).

    Returns:
        The run directory and the result.
    """
    # The executor first: an unreachable cluster is refused before a file is written.
    own = executor is None
    executor = executor or make_executor(workers, cluster, local_cluster, cluster_timeout)
    try:
        run_dir = run_dir or RunDir.create(root, experiment.name, seed)
        with run_dir.lock():
            config.save(run_dir.path / "config.toml")
            # The config as it started, for resume to name what an edit changed.
            atomic_write_text(run_dir.checkpoint_dir / "config.toml", config.to_toml())
            run_dir.write_json(
                "run.json",
                {
                    "system": experiment.name,
                    "experiment": _spec(experiment),
                    "seed": seed,
                    "preset": preset,
                    "checkpoint_every": checkpoint_every,
                    "config_sha256": config_sha256(config.to_toml()),
                    "evorob": __version__,
                    "python": platform.python_version(),
                    "build": build_info(),
                },
            )
            evo, setup = _evolution(
                experiment, config, seed, run_dir, executor, checkpoint_every, progress
            )
            result = _complete(experiment, config, setup, evo, run_dir, wall_time)
    finally:
        if own:
            executor.close()
    return run_dir, result


def resume(
    path: str | Path,
    *,
    workers: int | None = 1,
    cluster: str | None = None,
    local_cluster: int | None = None,
    executor: Executor | None = None,
    progress: bool = True,
    wall_time: float | None = None,
    force: bool = False,
    cluster_timeout: float | None = None,
) -> tuple[RunDir, Result]:
    """Continue a run from its latest checkpoint (or from the start if it has none).

    The run directory is locked for the whole resume; temporary files a
    killed writer left in it are removed first.

    Args:
        force: continue even though ``config.toml`` was edited since the
            checkpoint; the change (keys, old and new values, hashes) is
            recorded under ``"forced_resumes"`` in ``run.json``.

    Raises:
        CheckpointError: not a run directory, an unreadable checkpoint,
            another process holds the run, or ``config.toml`` was edited
            (without ``force``).
    """
    run_dir = RunDir.open(path)
    with run_dir.lock():
        info = run_dir.info
        try:
            experiment = load_experiment(info["experiment"])
        except (KeyError, ImportError, AttributeError) as exc:
            raise CheckpointError(
                f"{run_dir.path / 'run.json'}: unknown experiment ({exc})"
            ) from exc
        if isinstance(experiment, Pipeline):
            if force:
                # A pipeline checks its own checkpoint against its config.
                raise ConfigError(f"--force: {experiment.name} runs cannot be forced to resume")
            return experiment.resume(
                run_dir,
                workers=workers,
                cluster=cluster,
                local_cluster=local_cluster,
                executor=executor,
                progress=progress,
                wall_time=wall_time,
                cluster_timeout=cluster_timeout,
            )
        config = experiment.config_class.load(run_dir.path / "config.toml")
        _check_config(run_dir, experiment, config, force)
        own = executor is None
        executor = executor or make_executor(workers, cluster, local_cluster, cluster_timeout)
        try:
            evo, setup = _evolution(
                experiment,
                config,
                int(info["seed"]),
                run_dir,
                executor,
                int(info.get("checkpoint_every", 1)),
                progress,
            )
            state = load_checkpoint(run_dir.checkpoint_dir)
            if state is not None:
                evo.restore(state)
            # Rows written after the checkpoint are recomputed, identically.
            run_dir.write_generations(evo.history)
            result = _complete(experiment, config, setup, evo, run_dir, wall_time)
        finally:
            if own:
                executor.close()
    return run_dir, result


def _flat(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _changes(experiment: Experiment, before_toml: Path, config: Config) -> list[str]:
    """``["population_size: 40 -> 60", ...]``, or [] when the original is not known."""
    try:
        before = _flat(experiment.config_class.load(before_toml).to_dict())
    except (OSError, ConfigError):
        return []
    after = _flat(config.to_dict())
    return [
        f"{key}: {before.get(key, '(unset)')!r} -> {after.get(key, '(unset)')!r}"
        for key in sorted(set(before) | set(after))
        if before.get(key) != after.get(key)
    ]


def _check_config(run_dir: RunDir, experiment: Experiment, config: Config, force: bool) -> None:
    """Refuse (or, forced, record) a ``config.toml`` edited since the run's checkpoint.

    The checkpoint's ``meta.json`` holds the hash of the config its state was
    made with; before the first checkpoint ``run.json`` holds it. A run
    from before hashes were kept is not checked.
    """
    info = run_dir.info
    expected = read_meta(run_dir.checkpoint_dir).get("config_sha256") or info.get("config_sha256")
    current = config_sha256(config.to_toml())
    if expected is None or expected == current:
        return
    original = run_dir.checkpoint_dir / "config.toml"
    changes = _changes(experiment, original, config)
    what = "; ".join(changes) if changes else "its content differs from the checkpoint's"
    if not force:
        raise CheckpointError(
            f"{run_dir.path / 'config.toml'}: edited since the run's checkpoint ({what}); "
            "resuming would make a run of two configs. Restore the file, start a new run, "
            "or resume with --force to continue anyway (recorded in run.json)"
        )
    forced = list(info.get("forced_resumes", []))
    forced.append(
        {
            "at": datetime.now(UTC).isoformat(timespec="seconds"),
            "from_generation": read_meta(run_dir.checkpoint_dir).get("generation"),
            "changes": changes,
            "config_sha256_before": expected,
            "config_sha256_after": current,
        }
    )
    run_dir.write_json("run.json", {**info, "config_sha256": current, "forced_resumes": forced})
    atomic_write_text(original, config.to_toml())
