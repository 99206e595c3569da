from __future__ import annotations

import numpy as np
import pytest

from evorob.evolve import BitString, Evolution, Tournament
from evorob.evolve.executors import (
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    make_executor,
    split,
)
from evorob.evolve.testproblems import OneMax


def test_split_covers_range_in_order():
    for n in (1, 7, 100):
        for parts in (1, 3, 8, 200):
            slices = split(n, parts)
            idx = np.concatenate([np.arange(n)[s] for s in slices])
            np.testing.assert_array_equal(idx, np.arange(n))


def _run(executor):
    evo = Evolution(OneMax(noise=0.5), BitString(24), Tournament(3), 30, seed=11, executor=executor)
    return evo.run(4)


def test_serial_processes_and_dask_agree():
    serial = _run(SerialExecutor())
    with ProcessExecutor(2) as pool:
        procs = _run(pool)
    with DaskExecutor(local_workers=2) as dask:
        dasked = _run(dask)
    assert serial.history == procs.history == dasked.history
    np.testing.assert_array_equal(serial.best, procs.best)
    np.testing.assert_array_equal(serial.best, dasked.best)


def test_make_executor_choices():
    assert isinstance(make_executor(1), SerialExecutor)
    ex = make_executor(2)
    assert isinstance(ex, ProcessExecutor) and ex.workers == 2
    ex.close()


def test_unreachable_cluster_is_a_clear_error():
    from evorob.errors import ConfigError

    with pytest.raises(ConfigError, match="cannot reach the scheduler"):
        DaskExecutor("tcp://127.0.0.1:1", connect_timeout=2)


_KILLED_PARENT = """
import os, sys
import numpy as np
from evorob.evolve.executors import ProcessExecutor
from evorob.evolve.testproblems import OneMax

pool = ProcessExecutor(2)
genomes = np.zeros((8, 10), dtype=np.uint8)
pool.evaluate(OneMax(10), genomes, np.arange(8, dtype=np.uint64))
print(" ".join(str(p) for p in pool._pool._processes), flush=True)
os.kill(os.getpid(), 9)
"""


def test_workers_leave_when_their_parent_is_killed():
    # A SIGKILLed run must not leave its pool's workers sleeping for ever.
    import os
    import subprocess
    import sys
    import time

    out = subprocess.run(
        [sys.executable, "-c", _KILLED_PARENT], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == -9, out.stderr
    workers = [int(p) for p in out.stdout.split()]
    assert len(workers) == 2

    def alive(pid):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        with open(f"/proc/{pid}/stat") as f:  # a zombie is gone for our purpose
            return f.read().split(")")[-1].split()[0] != "Z"

    deadline = time.monotonic() + 20
    while any(alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(alive(p) for p in workers)


def test_own_cluster_workers_drop_only_the_cancelled_task_note():
    """A Ctrl-C cancels running chunks; the workers' note of it is no news, other warnings are."""
    import logging

    from evorob.evolve.executors import _drop_cancel_notes

    log = logging.getLogger("distributed.worker.state_machine")
    before = list(log.filters)
    try:
        _drop_cancel_notes()
        _drop_cancel_notes()  # idempotent: one filter, however often a worker is told
        assert len(log.filters) == len(before) + 1

        def kept(message: str) -> bool:
            return log.filter(log.makeRecord(log.name, logging.WARNING, "", 0, message, (), None))

        assert not kept("Async instruction for <Task cancelled> ended with CancelledError")
        assert kept("Worker is at 95% memory usage")
    finally:
        log.filters[:] = before
