"""Where evaluations run: serial, local processes, or a Dask cluster.

All executors share one method, ``evaluate(problem, genomes, seeds)``: they
split the batch into contiguous chunks, evaluate each chunk with
``problem.evaluate`` somewhere, and join the results in order. Since a
problem's result for a genome depends only on that genome and its seed (see
:mod:`evorob.evolve.problem`), every executor and worker count gives the same
:class:`~evorob.evolve.problem.Evaluation`.

A problem is shipped to the workers once (process-pool initializer, or
``Client.scatter``) and reused while the same object is evaluated; treat a
problem handed to an executor as immutable.

A problem that has ``evaluate_threaded(genomes, seeds, threads)`` (compiled
kernels that release the GIL, and a cache worth sharing, as the vision
problem's) is evaluated by :class:`ProcessExecutor` in this process on
``workers`` threads instead of worker processes: same result, and one cache
instead of one per process.

Waits are bounded: :func:`connect_client` asks the scheduler at an address
who it is and gives up after ``timeout`` seconds (``--cluster-timeout``,
default :data:`DEFAULT_CLUSTER_TIMEOUT`, or ``EVOROB_CLUSTER_TIMEOUT``) with
a message naming the address, since a port that accepts TCP but is no Dask
scheduler would otherwise hang the client for many minutes. Local worker
processes ignore SIGINT: a Ctrl-C reaches the main process, which stops
cleanly, instead of every worker printing a traceback.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import itertools
import logging
import multiprocessing
import multiprocessing.connection
import os
import pickle
import re
import signal
import threading
import warnings
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from evorob.errors import ConfigError
from evorob.evolve.problem import Evaluation, Problem

__all__ = [
    "DEFAULT_CLUSTER_TIMEOUT",
    "DaskExecutor",
    "Executor",
    "ProcessExecutor",
    "SerialExecutor",
    "check_cluster_address",
    "check_cluster_options",
    "cluster_timeout",
    "connect_client",
    "ignore_sigint",
    "local_client",
    "make_executor",
    "quiet_dask",
    "sigint_ignored",
    "split",
    "start_local_cluster",
]

#: Seconds to wait for a Dask scheduler to answer, unless told otherwise.
DEFAULT_CLUSTER_TIMEOUT = 30.0

_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")
_ADDRESS = re.compile(
    r"^(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+(?:/[0-9]+)*)"
    r"(?::(?P<port>[0-9]+))?$"
)


def check_cluster_address(address: str) -> None:
    """Refuse a scheduler address that is not ``[scheme://]host:port``.

    Raises:
        ConfigError: naming the address and the expected form.
    """
    m = _ADDRESS.match(address.strip())
    expected = "expected tcp://HOST:PORT, e.g. tcp://scheduler:8786"
    if m is None:
        raise ConfigError(f"--cluster {address!r}: not a scheduler address; {expected}")
    scheme = m["scheme"] or "tcp"
    if scheme not in _SCHEMES:
        raise ConfigError(
            f"--cluster {address!r}: unknown protocol {scheme!r} (known: {', '.join(_SCHEMES)})"
        )
    if scheme != "inproc":
        if m["port"] is None:
            raise ConfigError(f"--cluster {address!r}: no port; {expected}")
        if not 0 < int(m["port"]) < 65536:
            raise ConfigError(f"--cluster {address!r}: port {m['port']} is not in 1..65535")


def cluster_timeout(timeout: float | None = None) -> float:
    """``timeout``, else ``EVOROB_CLUSTER_TIMEOUT``, else :data:`DEFAULT_CLUSTER_TIMEOUT` seconds.

    Raises:
        ConfigError: not a positive number of seconds.
    """
    if timeout is None:
        text = os.environ.get("EVOROB_CLUSTER_TIMEOUT")
        if not text:
            return DEFAULT_CLUSTER_TIMEOUT
        try:
            timeout = float(text)
        except ValueError:
            raise ConfigError(
                f"EVOROB_CLUSTER_TIMEOUT={text!r}: expected seconds, e.g. 30"
            ) from None
    if not timeout > 0:
        raise ConfigError(f"--cluster-timeout: must be > 0 seconds, got {timeout}")
    return float(timeout)


def check_cluster_options(
    cluster: str | None = None, local_cluster: int | None = None, timeout: float | None = None
) -> None:
    """Refuse a malformed ``--cluster``, a ``--local-cluster`` below 1 or a bad timeout, at once.

    Raises:
        ConfigError: naming the option and the value.
    """
    if cluster is not None:
        check_cluster_address(cluster)
    if local_cluster is not None and local_cluster < 1:
        raise ConfigError(f"--local-cluster: must be >= 1 workers, got {local_cluster}")
    cluster_timeout(timeout)


async def _identity(address: str, timeout: float) -> dict[str, Any]:
    from distributed.comm import connect

    comm = await connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def connect_client(address: str, timeout: float | None = None) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, within ``timeout`` seconds.

    The scheduler is first asked who it is (Dask's ``identity`` call) under
    a hard deadline; only a scheduler that answers gets a client.

    Raises:
        ConfigError: a malformed address, nothing reachable there, no Dask
            scheduler answering within the timeout, or a Dask worker rather
            than a scheduler.
    """
    check_cluster_address(address)
    timeout = cluster_timeout(timeout)
    from distributed import Client

    where = f"--cluster {address}"

    def probe() -> dict[str, Any]:
        # Dask's own connect gives up (OSError: nothing there) a little before
        # the hard deadline that catches a server which never answers.
        return asyncio.run(asyncio.wait_for(_identity(address, 0.9 * timeout), timeout))

    # In a thread of its own: asyncio.run needs a thread without a running loop.
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        try:
            identity = pool.submit(probe).result()
        except TimeoutError:
            raise ConfigError(
                f"{where}: no Dask scheduler answered within {timeout:g} s (expected a "
                "Dask scheduler, e.g. `dask scheduler --port 8786`, listening there; "
                "--cluster-timeout sets the wait)"
            ) from None
        except OSError as exc:
            raise ConfigError(f"{where}: cannot reach the scheduler ({exc})") from None
        except Exception as exc:  # garbage from a server that is not Dask
            raise ConfigError(
                f"{where}: the server there is not a Dask scheduler ({type(exc).__name__}: {exc})"
            ) from None
    kind = identity.get("type") if isinstance(identity, dict) else None
    if kind != "Scheduler":
        raise ConfigError(f"{where}: that is a Dask {kind or 'server'}, not a scheduler")
    try:
        return Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"{where}: cannot connect to the scheduler ({exc})") from None


def ignore_sigint() -> None:
    """Make this (worker) process ignore SIGINT: the main process handles Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _quiet_distributed() -> None:
    for name in ("distributed", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


class _CancelledIsNoNews(logging.Filter):
    """Drops a worker's note that a task it ran was cancelled: we cancel only on Ctrl-C."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "ended with CancelledError" not in record.getMessage()


def _drop_cancel_notes() -> None:
    log = logging.getLogger("distributed.worker.state_machine")
    if not any(isinstance(f, _CancelledIsNoNews) for f in log.filters):
        log.addFilter(_CancelledIsNoNews())


def local_client(cluster: Any) -> Any:
    """A client of our own ``cluster``, whose workers keep quiet about cancelled tasks.

    Their only cancelled tasks are the chunks a Ctrl-C abandons, and those
    workers write to this terminal. Done at start, not at the Ctrl-C: a
    worker may hear of the cancellation before any later message reaches it.
    """
    from distributed import Client

    client = Client(cluster)
    with contextlib.suppress(Exception):
        client.run(_drop_cancel_notes, wait=True)
    return client


def _quiet_workers(client: Any) -> None:
    with contextlib.suppress(Exception):
        client.run(_quiet_distributed, wait=True)


@contextlib.contextmanager
def quiet_dask(own_client: Any = None) -> Iterator[None]:
    """Silence Dask's (and asyncio's) log for the block: the shutdown after a Ctrl-C.

    Args:
        own_client: the client of a cluster whose workers share this
            terminal (our own ``LocalCluster``); they are silenced too.
    """
    loggers = [logging.getLogger(name) for name in ("distributed", "asyncio")]
    levels = [log.level for log in loggers]
    _quiet_distributed()
    if own_client is not None:
        _quiet_workers(own_client)
    try:
        yield
    finally:
        for log, level in zip(loggers, levels, strict=True):
            log.setLevel(level)


def start_local_cluster(workers: int) -> Any:
    """A Dask ``LocalCluster`` of ``workers`` single-threaded processes that ignore SIGINT.

    Without a dashboard; its HTTP server takes another port, without a
    warning, when another cluster on the machine holds Dask's default one.
    """
    from distributed import LocalCluster

    with sigint_ignored(), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Port .* is already in use")
        return LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )


@contextlib.contextmanager
def sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT in this process for the block (a no-op outside the main thread).

    Processes started inside it (a Dask ``LocalCluster``'s workers) ignore
    SIGINT too, since an ignored signal stays ignored across fork and exec:
    a Ctrl-C then reaches the main process alone, which closes the cluster,
    instead of every worker dying with a traceback.
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread may change signal handlers
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def split(n: int, parts: int) -> list[slice]:
    """Contiguous slices covering ``range(n)`` in at most ``parts`` near-equal chunks."""
    parts = max(1, min(parts, n))
    edges = np.linspace(0, n, parts + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in itertools.pairwise(edges) if b > a]


def _chunk(genomes: Any, s: slice) -> Any:
    return genomes[s]


class Executor(ABC):
    """Evaluates batches of genomes; use as a context manager to free workers."""

    workers: int = 1

    @abstractmethod
    def evaluate(self, problem: Problem, genomes: Sequence[Any], seeds: np.ndarray) -> Evaluation:
        """The evaluation of ``genomes``, in order."""

    def close(self) -> None:
        """Release workers (no-op for serial)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SerialExecutor(Executor):
    """Evaluate in this process, the whole batch in one call."""

    def evaluate(self, problem, genomes, seeds):
        return problem.evaluate(genomes, np.asarray(seeds, dtype=np.uint64))


# Process pool ---------------------------------------------------------------------

_WORKER_PROBLEM: Problem | None = None


def _exit_with_parent(sentinel: int) -> None:
    multiprocessing.connection.wait([sentinel])
    os._exit(1)


def _init_worker(payload: bytes) -> None:
    global _WORKER_PROBLEM
    ignore_sigint()
    # A pool worker blocks on its task queue, whose write end it holds itself,
    # so it never sees the parent die: a SIGKILLed run (or sweep) would leave
    # its workers and the forkserver sleeping for ever. Leave with the parent.
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with_parent, args=(parent.sentinel,), daemon=True).start()
    _WORKER_PROBLEM = pickle.loads(payload)


def _evaluate_in_worker(genomes: Any, seeds: np.ndarray) -> Evaluation:
    assert _WORKER_PROBLEM is not None, "worker started without a problem"
    return _WORKER_PROBLEM.evaluate(genomes, seeds)


class ProcessExecutor(Executor):
    """Evaluate on ``workers`` local processes (``forkserver`` start method), or on
    ``workers`` threads of this process for a problem with ``evaluate_threaded``.

    Args:
        workers: number of processes (default: the machine's CPU count).
        chunks_per_worker: chunks sent per worker per batch; more chunks even
            out uneven evaluation times.
    """

    def __init__(self, workers: int | None = None, chunks_per_worker: int = 4) -> None:
        self.workers = workers or os.cpu_count() or 1
        if self.workers < 1:
            raise ConfigError(f"workers must be >= 1, got {self.workers}")
        self.chunks_per_worker = chunks_per_worker
        self._pool: ProcessPoolExecutor | None = None
        self._problem_ref: Problem | None = None

    def _pool_for(self, problem: Problem) -> ProcessPoolExecutor:
        if self._pool is None or self._problem_ref is not problem:
            self.close()
            ctx = multiprocessing.get_context("forkserver")
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=ctx,
                initializer=_init_worker,
                initargs=(pickle.dumps(problem, protocol=pickle.HIGHEST_PROTOCOL),),
            )
            self._problem_ref = problem
        return self._pool

    def evaluate(self, problem, genomes, seeds):
        seeds = np.asarray(seeds, dtype=np.uint64)
        if self.workers == 1:
            return problem.evaluate(genomes, seeds)
        threaded = getattr(problem, "evaluate_threaded", None)
        if threaded is not None:
            return threaded(genomes, seeds, self.workers)
        pool = self._pool_for(problem)
        slices = split(len(seeds), self.workers * self.chunks_per_worker)
        futures = [pool.submit(_evaluate_in_worker, _chunk(genomes, s), seeds[s]) for s in slices]
        return Evaluation.concatenate([f.result() for f in futures])

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None
        self._problem_ref = None


# Dask -----------------------------------------------------------------------------


def _evaluate_on_dask(problem: Problem, genomes: Any, seeds: np.ndarray) -> Evaluation:
    return problem.evaluate(genomes, seeds)


class DaskExecutor(Executor):
    """Evaluate on a Dask distributed cluster.

    Args:
        address: scheduler address such as ``tcp://host:8786``; or
        local_workers: start a ``LocalCluster`` of this many single-threaded
            worker processes (closed with the executor).
        client: an existing ``distributed.Client`` to use instead.
        connect_timeout: seconds to wait for the scheduler at ``address``
            (default: :func:`cluster_timeout`).

    Raises:
        ConfigError: Dask is not installed (the ``cluster`` extra) or the
            scheduler cannot be reached.
    """

    def __init__(
        self,
        address: str | None = None,
        *,
        local_workers: int | None = None,
        client: Any = None,
        chunks_per_worker: int = 4,
        connect_timeout: float | None = None,
    ) -> None:
        try:
            import distributed  # noqa: F401  (only: is the extra installed?)
        except ImportError as exc:  # pragma: no cover - depends on extras
            raise ConfigError(
                "the Dask executor needs the 'cluster' extra: pip install 'evorob[cluster]'"
            ) from exc
        self._cluster = None
        self._own_client = client is None
        if client is not None:
            self.client = client
        elif address is not None:
            self.client = connect_client(address, connect_timeout)
        else:
            if local_workers is not None and local_workers < 1:
                raise ConfigError(f"--local-cluster: must be >= 1 workers, got {local_workers}")
            self._cluster = start_local_cluster(local_workers or os.cpu_count() or 1)
            self.client = local_client(self._cluster)
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})) or 1)
        self.chunks_per_worker = chunks_per_worker
        self._problem_ref: Problem | None = None
        self._problem_future: Any = None
        self._interrupted = False

    def evaluate(self, problem, genomes, seeds):
        seeds = np.asarray(seeds, dtype=np.uint64)
        slices = split(len(seeds), self.workers * self.chunks_per_worker)
        # Built one by one inside the ``try``: a Ctrl-C that lands while the
        # chunks are still being submitted must find them held, too.
        futures: list[Any] = []
        try:
            if self._problem_ref is not problem:
                self._problem_future = self.client.scatter(problem, broadcast=True, hash=False)
                self._problem_ref = problem
            for s in slices:
                futures.append(
                    self.client.submit(
                        _evaluate_on_dask,
                        self._problem_future,
                        _chunk(genomes, s),
                        seeds[s],
                        pure=False,
                    )
                )
            return Evaluation.concatenate(self.client.gather(futures))
        except KeyboardInterrupt:
            self._interrupted = True
            if self._cluster is not None:
                # Now, while ``futures`` still hold the chunks: releasing them
                # makes each worker warn that its task was cancelled.
                _quiet_workers(self.client)
            raise

    def close(self) -> None:
        # After a Ctrl-C the abandoned chunks make Dask talk; that is no news.
        quiet = quiet_dask(self.client if self._cluster is not None else None)
        with quiet if self._interrupted else contextlib.nullcontext():
            if self._own_client:
                self.client.close()
            if self._cluster is not None:
                self._cluster.close()
                self._cluster = None


def make_executor(
    workers: int | None = None,
    cluster: str | None = None,
    local_cluster: int | None = None,
    cluster_timeout: float | None = None,
) -> Executor:
    """The executor the CLI options ask for.

    ``cluster`` (a scheduler address) wins over ``local_cluster`` (a worker
    count for a ``LocalCluster``), which wins over ``workers`` (local
    processes; 1 means serial).

    Raises:
        ConfigError: a malformed address or unreachable scheduler,
            ``local_cluster`` below 1.
    """
    check_cluster_options(cluster, local_cluster, cluster_timeout)
    if cluster:
        return DaskExecutor(cluster, connect_timeout=cluster_timeout)
    if local_cluster:
        return DaskExecutor(local_workers=local_cluster)
    if workers is not None and workers <= 1:
        return SerialExecutor()
    return ProcessExecutor(workers)
