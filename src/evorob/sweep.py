"""Independent runs of one experiment over many seeds, locally or on Dask.

A sweep directory holds ``sweep.json`` (what is swept, and which seeds are
done and which failed with what error), ``config.toml`` and one run directory
per seed (``seed<N>/``), plus ``sweep.csv``: one row per seed with its status
(``done`` or ``failed``), outcome and, for a failure, the error; ``.lock``
is held by the sweep running there (a second one is refused). Running
the same sweep again skips finished runs, resumes unfinished ones from their
checkpoints and retries failed ones; a failing run never stops the others. A
run is finished only when its completion marker, written last, is there with
every file it lists (:meth:`~evorob.evolve.runlog.RunDir.incomplete`): a run
killed while writing its final files is resumed, never skipped. Each run is
locked while it runs (:meth:`~evorob.evolve.runlog.RunDir.lock`), so two
sweeps over one directory never run the same seed at once: the second
records that seed as failed ("in use by another evorob process").

Ctrl-C (SIGINT) stops a sweep: no new run starts, the runs in progress stop
(each stays resumable from its last checkpoint), ``sweep.csv`` keeps every
run that finished, and :class:`SweepInterrupted` says so in one line.
Rerunning the same command continues.

On local processes (``workers > 1``) each run is a process of its own, in a
process group of its own, so a terminal's Ctrl-C reaches this process alone
and nothing else can pick up a queued run: this process asks every running
run to stop (SIGTERM to its group: the run unwinds, its executor closes,
its lock goes), waits up to :data:`STOP_GRACE_S` seconds, then kills the
group, so no process of the sweep outlives it. A run whose parent dies
(SIGKILL) stops itself the same way. (A pool of reused worker processes,
as before, let a worker that caught the stop take the next queued seed and
the pool's shutdown wait for it: the sweep hung after Ctrl-C.)

A sweep with a failed run has not succeeded: :attr:`SweepResult.failures`
names each failed run (system, seed, the error's line) and ``evorob sweep``
then exits with status 1 after the table (status 2 stays for bad input:
nothing ran). The finished runs are kept and the failed ones are retried by
the same command.

Each run is a task: in this process (``workers=1``), on local processes, or
on a Dask cluster. A run's result depends only on its seed and the config, so
the table is the same wherever the runs went.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_readable
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from evorob import registry
from evorob.errors import CheckpointError, ConfigError
from evorob.evolve.config import Config
from evorob.evolve.runlog import RunDir, read_csv_rows, write_csv_rows
from evorob.io import LockHeldError, atomic_write_text, exclusive_lock, remove_stale_temp_files

__all__ = [
    "STOP_GRACE_S",
    "FailedRun",
    "SweepInterrupted",
    "SweepResult",
    "failure_lines",
    "parse_seeds",
    "run_seed_task",
    "run_sweep",
]


def parse_seeds(text: str) -> list[int]:
    """``"20"`` (seeds 0..19), ``"0..19"`` (inclusive), ``"1,4,7"`` or a mix like ``"0..2,10"``.

    A bare number alone is a count, as in ``evorob soccer experiment
    --seeds 10``; in a comma list each number is a seed (one seed alone:
    ``"7..7"``).

    Raises:
        ConfigError: anything else.
    """
    seeds: list[int] = []
    stripped = text.strip()
    if stripped.isdigit():
        if int(stripped) < 1:
            raise ConfigError(f"--seeds {text!r}: a count of seeds must be >= 1")
        return list(range(int(stripped)))
    try:
        for part in text.split(","):
            part = part.strip()
            if ".." in part:
                lo, hi = (int(x) for x in part.split("..", 1))
                if hi < lo:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
    except ValueError:
        raise ConfigError(f"--seeds {text!r}: expected N, A..B or a comma list") from None
    if len(set(seeds)) != len(seeds) or any(s < 0 for s in seeds):
        raise ConfigError(f"--seeds {text!r}: seeds must be distinct and non-negative")
    return seeds


def _one_line(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500]


def run_seed_task(
    system: str, config_toml: str, seed: int, path: str, preset: str | None
) -> dict[str, Any]:
    """Run (or resume, or skip) one seed of a sweep; never raises.

    Returns:
        The row of ``sweep.csv`` for this seed.
    """
    t0 = time.perf_counter()
    row: dict[str, Any] = {"seed": seed, "run_dir": Path(path).name}
    try:
        import tomllib

        from evorob.evolve.runner import resume, run_experiment

        experiment = registry.load(system)
        config = experiment.config_class.from_dict(tomllib.loads(config_toml))
        run_dir = RunDir(path)
        if run_dir.path.exists() and not run_dir.path.is_dir():
            raise NotADirectoryError(f"{path}: in the way of the run directory (not a directory)")
        run_dir.path.mkdir(parents=True, exist_ok=True)
        with run_dir.lock():
            if run_dir.finished:
                row["action"] = "skipped"
            elif hasattr(experiment, "run_seed"):
                (run_dir.path / "figures").mkdir(parents=True, exist_ok=True)
                experiment.run_seed(config, seed, run_dir, preset=preset, progress=False)
                row["action"] = "ran"
            elif (run_dir.path / "run.json").is_file():
                resume(path, progress=False)
                row["action"] = "resumed"
            else:
                (run_dir.path / "figures").mkdir(parents=True, exist_ok=True)
                (run_dir.path / "checkpoint").mkdir(exist_ok=True)
                run_experiment(
                    experiment, config, seed, run_dir=run_dir, progress=False, preset=preset
                )
                row["action"] = "ran"
            if not run_dir.finished:
                raise RuntimeError(
                    f"{run_dir.path}: the run ended unfinished ({run_dir.incomplete()})"
                )
        summary = run_dir.summary or {}
        row.update(
            status="done",
            best_fitness=summary.get("best_fitness"),
            generations=summary.get("generations"),
            evaluations=summary.get("evaluations"),
            error="",
        )
        for key, value in (summary.get("best_measures") or {}).items():
            row[f"best_{key}"] = value
    except Exception as exc:  # a failed run is recorded, not fatal to the sweep
        row.update(status="failed", error=_one_line(exc))
        row["traceback"] = traceback.format_exc(limit=6)
    row["task_s"] = round(time.perf_counter() - t0, 3)
    return row


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C (SIGINT); the message is the one line to print.

    Attributes:
        result: what the sweep directory holds now (finished runs kept).
    """

    def __init__(self, message: str, result: SweepResult) -> None:
        super().__init__(message)
        self.result = result

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class FailedRun:
    """One run of a sweep that raised: which one, and the error's one line."""

    system: str
    seed: int
    error: str
    run_dir: Path

    def line(self) -> str:
        """``"vision seed 3: ValueError: ... (runs/sweeps/vision-quick/seed3)"``."""
        return f"{self.system} seed {self.seed}: {self.error} ({self.run_dir})"


def failure_lines(failures: list[FailedRun]) -> list[str]:
    """The summary of a command whose runs failed: a heading, then one line per run."""
    if not failures:
        return []
    return [
        f"{len(failures)} run(s) failed; the other runs are kept, and rerunning the same "
        "command retries the failed ones:",
        *(f"  {f.line()}" for f in failures),
    ]


@dataclass
class SweepResult:
    """The sweep directory, its system and its table (one row per seed, seed order).

    ``rows`` hold every seed of the directory (earlier invocations' too);
    ``seeds`` are the ones this invocation ran, and :attr:`failures` is about
    those.
    """

    path: Path
    rows: list[dict[str, Any]]
    system: str = ""
    seeds: tuple[int, ...] = ()

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The rows of the runs that did not finish."""
        return [r for r in self.rows if r["status"] != "done"]

    @property
    def failures(self) -> list[FailedRun]:
        """The failed runs, named: system, seed, error line and run directory."""
        return [
            FailedRun(
                self.system,
                int(r["seed"]),
                str(r.get("error") or "unknown error"),
                self.path / str(r.get("run_dir") or f"seed{r['seed']}"),
            )
            for r in self.failed
            if not self.seeds or int(r["seed"]) in self.seeds
        ]


def _write_table(path: Path, rows: dict[int, dict[str, Any]]) -> None:
    ordered = [{k: v for k, v in rows[s].items() if k != "traceback"} for s in sorted(rows)]
    write_csv_rows(path / "sweep.csv", ordered)
    sweep = RunDir(path)
    info = sweep.read_json("sweep.json")
    info["done"] = [s for s in sorted(rows) if rows[s]["status"] == "done"]
    info["failed"] = [
        {"seed": s, "error": rows[s].get("error", "")}
        for s in sorted(rows)
        if rows[s]["status"] != "done"
    ]
    sweep.write_json("sweep.json", info)


def _prepare(
    path: Path, system: str, config: Config, seeds: list[int], preset: str | None
) -> RunDir:
    sweep = RunDir(path)
    path.mkdir(parents=True, exist_ok=True)
    config_toml = config.to_toml()
    previous = path / "config.toml"
    if previous.is_file() and previous.read_text() != config_toml:
        raise ConfigError(
            f"{previous}: this sweep directory was made with another config; "
            "use a new --dir or the same settings"
        )
    atomic_write_text(previous, config_toml)
    info = sweep.read_json("sweep.json") if (path / "sweep.json").is_file() else {}
    all_seeds = sorted(set(info.get("seeds", [])) | set(seeds))
    info.update(system=system, preset=preset, seeds=all_seeds)
    sweep.write_json("sweep.json", info)
    return sweep


def run_sweep(
    system: str,
    config: Config,
    seeds: Iterable[int],
    path: str | Path,
    *,
    preset: str | None = None,
    workers: int = 1,
    cluster: str | None = None,
    local_cluster: int | None = None,
    progress: bool = True,
    console: Console | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    cluster_timeout: float | None = None,
) -> SweepResult:
    """Run ``system`` with ``config`` once per seed into the sweep directory ``path``.

    Args:
        workers: runs at once on local processes (1: one after another here).
        cluster: Dask scheduler address; each run is one task.
        local_cluster: start a Dask ``LocalCluster`` of this many workers.
        cluster_timeout: seconds to wait for the scheduler at ``cluster``
            (default: :func:`~evorob.evolve.executors.cluster_timeout`).

    Returns:
        The sweep directory and its rows, in seed order; a failed run is a
        row with ``status="failed"`` and its ``error`` (see
        :attr:`SweepResult.failures`), never an exception.

    Raises:
        ConfigError: bad options (checked before anything is written), or
            the cluster cannot be reached.
        CheckpointError: another sweep is running in ``path``.
        SweepInterrupted: Ctrl-C; the finished runs are in ``sweep.csv``
            and the others resume on the next call.
    """
    from evorob.evolve.executors import check_cluster_options

    path = Path(path)
    seeds = list(seeds)
    if workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {workers}")
    check_cluster_options(cluster, local_cluster, cluster_timeout)
    path.mkdir(parents=True, exist_ok=True)
    with contextlib.ExitStack() as held:
        try:
            held.enter_context(exclusive_lock(path / ".lock"))
        except LockHeldError as exc:
            raise CheckpointError(
                f"{path}: another evorob sweep is running in this directory ({exc.holder}); "
                "wait for it to end or stop it"
            ) from None
        # Only this process writes the sweep's own files now.
        remove_stale_temp_files(path, recursive=False)
        return _sweep(
            system,
            config,
            seeds,
            path,
            preset,
            workers,
            cluster,
            local_cluster,
            progress,
            console,
            on_row,
            cluster_timeout,
        )


def _sweep(
    system,
    config,
    seeds,
    path,
    preset,
    workers,
    cluster,
    local_cluster,
    progress,
    console,
    on_row,
    cluster_timeout,
) -> SweepResult:
    _prepare(path, system, config, seeds, preset)
    rows: dict[int, dict[str, Any]] = {}
    if (path / "sweep.csv").is_file():
        rows = {int(r["seed"]): r for r in read_csv_rows(path / "sweep.csv")}
    config_toml = config.to_toml()
    args = [(system, config_toml, s, str(path / f"seed{s}"), preset) for s in seeds]

    bar = Progress(
        TextColumn(f"[bold]sweep {system}"),
        BarColumn(),
        TextColumn(
            "{task.completed}/{task.total} done  {task.fields[running]} running  "
            "[red]{task.fields[failed]} failed"
        ),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        disable=not progress,
    )
    failed = 0

    def record(row: dict[str, Any], running: int) -> None:
        nonlocal failed
        rows[int(row["seed"])] = row
        failed += row["status"] != "done"
        _write_table(path, rows)
        if on_row:
            on_row(row)
        bar.update(task, advance=1, running=running, failed=failed)

    try:
        with bar:
            task = bar.add_task("sweep", total=len(args), running=0, failed=0)
            if cluster or local_cluster:
                _run_dask(args, cluster, local_cluster, cluster_timeout, record)
            elif workers > 1:
                _run_processes(args, workers, record, lambda n: bar.update(task, running=n))
            else:
                for i, a in enumerate(args):
                    bar.update(task, running=1)
                    record(run_seed_task(*a), int(i + 1 < len(args)))
    except KeyboardInterrupt:
        done = sum(1 for s in seeds if s in rows and rows[s]["status"] == "done")
        result = SweepResult(path, [rows[s] for s in sorted(rows)], system, tuple(seeds))
        raise SweepInterrupted(
            f"interrupted: {done} of {len(seeds)} run(s) finished and kept in "
            f"{path / 'sweep.csv'}; the others resume when the same command is run again",
            result,
        ) from None
    ordered = [rows[s] for s in sorted(rows)]
    return SweepResult(path, ordered, system, tuple(seeds))


#: Seconds a run in progress is given to stop after Ctrl-C (it unwinds: its
#: executor closes, its temp files go) before its processes are killed.
STOP_GRACE_S = 10.0

# A run's process: the task comes on stdin as JSON, its row goes back as JSON
# on the file descriptor argv[1]; sys.path is the sweep's (argv[2]), as a
# multiprocessing child would have it.
_CHILD = (
    "import json, sys; sys.path[:] = json.loads(sys.argv[2]); "
    "from evorob.sweep import _run_child; _run_child(int(sys.argv[1]))"
)


def _run_child(row_fd: int) -> None:
    """Run one seed of a sweep in this (child) process; see :func:`_run_processes`."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the sweep's to handle
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    os.set_inheritable(row_fd, False)  # the run's own processes must not hold the pipe open
    _stop_with_parent(os.getppid())
    task = json.loads(sys.stdin.read())
    row = run_seed_task(**task)
    with os.fdopen(row_fd, "w") as f:
        json.dump(row, f)


def _exit_on_sigterm(signum, frame) -> None:
    # SystemExit unwinds the run (its executor closes, its temp files go, its
    # lock is released); run_seed_task records only Exceptions, so it ends here.
    raise SystemExit(128 + signum)


def _stop_with_parent(parent: int) -> None:
    """Stop this run (SIGTERM to itself) if the sweep that started it dies."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="evorob-parent-watch", daemon=True).start()


@contextlib.contextmanager
def _sigint_held() -> Iterator[list[int]]:
    """Hold back Ctrl-C for the block (it is noted, not raised); outside the main thread, a no-op."""
    noted: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield noted
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: noted.append(signum))
    try:
        yield noted
    finally:
        signal.signal(signal.SIGINT, previous)


def _start_run(task: tuple) -> tuple[int, subprocess.Popen]:
    """Start the run of ``task`` in a process group of its own; returns (row pipe, process)."""
    system, config_toml, seed, path, preset = task
    read_fd, write_fd = os.pipe()
    try:
        proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD, str(write_fd), json.dumps(sys.path)],
            stdin=subprocess.PIPE,
            pass_fds=(write_fd,),
            process_group=0,
        )
    except BaseException:
        os.close(read_fd)
        raise
    finally:
        os.close(write_fd)
    fields = {"system": system, "config_toml": config_toml, "seed": seed, "path": path}
    try:
        proc.stdin.write(json.dumps({**fields, "preset": preset}).encode())
    except BrokenPipeError:  # it died at once: its row says so
        pass
    finally:
        with contextlib.suppress(BrokenPipeError):
            proc.stdin.close()
    return read_fd, proc


def _read_row(read_fd: int, proc: subprocess.Popen, task: tuple, started: float) -> dict:
    """The row a finished run's process sent (read to the end of the pipe); a failed
    row if it died without one."""
    chunks = []
    while chunk := os.read(read_fd, 1 << 16):
        chunks.append(chunk)
    try:
        code = proc.wait(timeout=STOP_GRACE_S)  # it has reported; it is ending
    except subprocess.TimeoutExpired:
        code = None
    with contextlib.suppress(ProcessLookupError):  # what is left of it and its processes
        os.killpg(proc.pid, signal.SIGKILL)
    code = proc.wait() if code is None else code
    try:
        return json.loads(b"".join(chunks))
    except ValueError:
        seed, path = task[2], task[3]
        return {
            "seed": seed,
            "run_dir": Path(path).name,
            "status": "failed",
            "error": f"the run's process ended with exit status {code} before it reported",
            "task_s": round(time.perf_counter() - started, 3),
        }


def _stop_runs(procs: list[subprocess.Popen], grace: float = STOP_GRACE_S) -> None:
    """Stop the runs in progress: SIGTERM to each group, ``grace`` seconds, then SIGKILL."""
    with _sigint_held():  # a second Ctrl-C does not cut the stop short
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
        deadline = time.monotonic() + grace
        for proc in procs:
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _run_processes(args, workers: int, record, running: Callable[[int], None]) -> None:
    """Each run in a process of its own, ``workers`` at once; Ctrl-C stops them all."""
    queue = list(args)
    live: dict[int, tuple[subprocess.Popen, tuple, float]] = {}  # row pipe -> run
    try:
        while queue or live:
            while queue and len(live) < workers:
                task = queue.pop(0)
                with _sigint_held() as noted:  # started and known, or not started
                    read_fd, proc = _start_run(task)
                    live[read_fd] = (proc, task, time.perf_counter())
                if noted:
                    raise KeyboardInterrupt
            running(len(live))
            for read_fd in wait_readable(list(live)):
                row = _read_row(read_fd, *live[read_fd])
                del live[read_fd]
                os.close(read_fd)
                record(row, len(live))
    except BaseException:
        # Ctrl-C: start nothing more, and stop the runs in progress (each
        # stays resumable from its last checkpoint) instead of waiting for them.
        _stop_runs([proc for proc, _, _ in live.values()])
        raise
    finally:
        for read_fd in live:
            os.close(read_fd)


def _run_dask(args, cluster, local_cluster, timeout, record) -> None:
    from distributed import as_completed

    from evorob.evolve.executors import (
        connect_client,
        local_client,
        quiet_dask,
        start_local_cluster,
    )

    own_cluster = None
    if cluster:
        client = connect_client(cluster, timeout)
    else:
        # Its workers ignore SIGINT: a Ctrl-C is this process's to handle.
        own_cluster = start_local_cluster(local_cluster)
        client = local_client(own_cluster)
    interrupted = False
    futures: list[Any] = []  # held until the finally: releasing one makes its worker talk
    try:
        for a in args:
            futures.append(client.submit(run_seed_task, *a, pure=False))
        remaining = len(futures)
        for fut in as_completed(futures):
            remaining -= 1
            record(fut.result(), remaining)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        # After a Ctrl-C the abandoned runs make Dask talk; that is no news.
        quiet = quiet_dask(client if own_cluster is not None else None)
        with quiet if interrupted else contextlib.nullcontext():
            client.close()
            if own_cluster is not None:
                own_cluster.close()
