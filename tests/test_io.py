"""Atomic writes keep or derive the file mode; the file lock excludes other processes."""

from __future__ import annotations

import multiprocessing as mp
import os
import stat
import time

from evorob.io import atomic_write_text, file_lock


def test_new_files_honour_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o640


def test_a_rewrite_keeps_the_mode(tmp_path):
    path = tmp_path / "b.txt"
    atomic_write_text(path, "1")
    path.chmod(0o604)
    atomic_write_text(path, "2")
    assert path.read_text() == "2"
    assert stat.S_IMODE(path.stat().st_mode) == 0o604
    assert [p.name for p in tmp_path.iterdir()] == ["b.txt"]  # no temp file left


def _hold(lock, started, seconds):
    with file_lock(lock):
        started.set()
        time.sleep(seconds)


def test_file_lock_excludes_another_process(tmp_path):
    lock = tmp_path / "x.lock"
    ctx = mp.get_context("spawn")
    started = ctx.Event()
    child = ctx.Process(target=_hold, args=(lock, started, 1.0))
    child.start()
    assert started.wait(60)
    t0 = time.monotonic()
    with file_lock(lock):
        waited = time.monotonic() - t0
    child.join(60)
    assert waited > 0.3  # it waited for the child's lock to go
