"""The run directory: ``runs/<system>/<UTC-time>-seed<N>/``.

Layout (DESIGN.md, contracts):

- ``run.json``: what ran (system, seed, preset, engine options), for resume;
- ``config.toml``: the full config;
- ``generations.csv``: one row per generation;
- ``best.txt`` / ``best.json`` / ``best.pkl``: the best individual, readable
  and loadable;
- ``checkpoint/``: the latest checkpoint;
- ``figures/``: PNG figures;
- ``summary.json``: the outcome; its ``"complete": true`` is the run's
  completion marker, written last of all, with ``"files"``: every file the
  finished run holds (:meth:`RunDir.manifest`);
- ``.lock``: held by the process that runs or resumes the run
  (:meth:`RunDir.lock`).

Every file is written atomically (temp file + rename), so a run killed at any
moment leaves each file either in its old or its new form, and a run whose
``summary.json`` is not marked complete, or whose listed files are not all
there (:meth:`RunDir.incomplete`), is unfinished: a sweep resumes it, a
report names it incomplete.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from evorob.errors import CheckpointError
from evorob.io import (
    LockHeldError,
    atomic_write_pickle,
    atomic_write_text,
    exclusive_lock,
    remove_stale_temp_files,
)

__all__ = ["PAUSE_ENV", "RunDir", "pause_point", "read_csv_rows", "write_csv_rows"]

#: Test-only: a comma list of pause point names (``finish``, ``complete``,
#: ``checkpoint``); see :func:`pause_point`.
PAUSE_ENV = "EVOROB_TEST_PAUSE_AT"


def pause_point(name: str) -> None:
    """Sleep here when ``EVOROB_TEST_PAUSE_AT`` names ``name`` (tests only; else a no-op).

    It makes a narrow window of a run (between the summary and the system's
    files, inside a checkpoint) wide enough for a test to kill the process
    in it. Before sleeping ``EVOROB_TEST_PAUSE_S`` seconds (default 1) it
    appends ``"<name> <pid>"`` to the file ``EVOROB_TEST_PAUSE_FILE`` if set,
    so the test knows the process is there.
    """
    wanted = os.environ.get(PAUSE_ENV)
    if not wanted or name not in wanted.split(","):
        return
    signal_file = os.environ.get("EVOROB_TEST_PAUSE_FILE")
    if signal_file:
        with open(signal_file, "a", encoding="utf-8") as f:
            f.write(f"{name} {os.getpid()}\n")
    sys.stderr.flush()
    time.sleep(float(os.environ.get("EVOROB_TEST_PAUSE_S", "1")))


def _format(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value)
    return str(value)


def write_csv_rows(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write rows (dicts with the same keys) as CSV, atomically, floats exactly."""
    buf = io.StringIO()
    if rows:
        fields = list(rows[0])
        for row in rows[1:]:
            fields.extend(k for k in row if k not in fields)
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(fields)
        for row in rows:
            writer.writerow([_format(row.get(k, "")) for k in fields])
    atomic_write_text(path, buf.getvalue())


def _parse(text: str) -> Any:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_csv_rows(path: Path) -> list[dict[str, Any]]:
    """Rows of a CSV written by :func:`write_csv_rows`, numbers parsed."""
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: _parse(v) for k, v in row.items()} for row in csv.DictReader(f)]


class RunDir:
    """A run directory and the files in it."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @classmethod
    def create(cls, root: str | Path, system: str, seed: int) -> RunDir:
        """A new, empty run directory ``root/system/<UTC-time>-seed<N>``."""
        base = Path(root) / system
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        name = f"{stamp}-seed{seed}"
        path = base / name
        k = 1
        while path.exists():
            k += 1
            path = base / f"{name}-{k}"
        (path / "figures").mkdir(parents=True)
        (path / "checkpoint").mkdir()
        return cls(path)

    @classmethod
    def open(cls, path: str | Path) -> RunDir:
        """An existing run directory.

        Raises:
            CheckpointError: not a run directory (no ``run.json``).
        """
        run = cls(path)
        if not (run.path / "run.json").is_file():
            raise CheckpointError(f"{run.path}: not a run directory (no run.json)")
        return run

    # paths -------------------------------------------------------------------------

    @property
    def figures(self) -> Path:
        (self.path / "figures").mkdir(exist_ok=True)
        return self.path / "figures"

    @property
    def checkpoint_dir(self) -> Path:
        return self.path / "checkpoint"

    @property
    def csv_path(self) -> Path:
        return self.path / "generations.csv"

    # files -------------------------------------------------------------------------

    def write_json(self, name: str, data: Any) -> None:
        atomic_write_text(
            self.path / name, json.dumps(data, indent=2, default=_json_default) + "\n"
        )

    def read_json(self, name: str) -> Any:
        path = self.path / name
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError as exc:
            raise CheckpointError(f"{path}: missing") from exc
        except json.JSONDecodeError as exc:
            raise CheckpointError(f"{path}: line {exc.lineno}: {exc.msg}") from exc

    def write_text(self, name: str, text: str) -> None:
        atomic_write_text(self.path / name, text)

    def write_pickle(self, name: str, obj: Any) -> None:
        atomic_write_pickle(self.path / name, obj)

    def write_generations(
        self, rows: Sequence[Mapping[str, Any]], name: str = "generations.csv"
    ) -> None:
        write_csv_rows(self.path / name, rows)

    def generations(self, name: str = "generations.csv") -> list[dict[str, Any]]:
        path = self.path / name
        if not path.is_file():
            return []
        return read_csv_rows(path)

    # completion and exclusion -----------------------------------------------------

    def manifest(self) -> list[str]:
        """Every file of the run (relative POSIX paths, sorted), the checkpoint and dot-files aside.

        ``summary.json`` is listed too: the marker names itself.
        """
        files = {"summary.json"}
        for p in self.path.rglob("*"):
            rel = p.relative_to(self.path)
            if rel.parts[0] == "checkpoint" or any(part.startswith(".") for part in rel.parts):
                continue
            if p.is_file():
                files.add(rel.as_posix())
        return sorted(files)

    def incomplete(self) -> str | None:
        """Why this run does not count as finished, in a few words; None when it does.

        A run is finished when its ``summary.json`` is marked complete and
        every file that summary lists under ``"files"`` exists.

        Returns:
            None, or e.g. ``"no summary.json"``, ``"not marked complete
            (stopped by wall_time)"``, ``"missing program.json,
            figures/fitness.png"``.
        """
        try:
            summary = self.summary
        except CheckpointError as exc:
            return f"unreadable summary.json ({exc})"
        if summary is None:
            return "no summary.json"
        if summary.get("complete") is not True:
            stopped = summary.get("stopped_by")
            return "not marked complete" + (f" (stopped by {stopped})" if stopped else "")
        missing = [f for f in summary.get("files", ()) if not (self.path / f).is_file()]
        return f"missing {', '.join(missing)}" if missing else None

    @property
    def finished(self) -> bool:
        """True when the completion marker is there and every file it lists exists."""
        return self.incomplete() is None

    def lock(self):
        """A context manager that holds the run directory for this process.

        A second process (a concurrent ``evorob resume``, or a sweep's run)
        is refused at once. Inside it, temporary files that a killed writer
        left behind are removed.

        Raises:
            CheckpointError: another process holds the run directory.
        """
        return _RunLock(self)

    @property
    def info(self) -> dict[str, Any]:
        return self.read_json("run.json")

    @property
    def summary(self) -> dict[str, Any] | None:
        path = self.path / "summary.json"
        return self.read_json("summary.json") if path.is_file() else None


class _RunLock:
    def __init__(self, run: RunDir) -> None:
        self.run = run
        self._cm: Any = None

    def __enter__(self) -> RunDir:
        self._cm = exclusive_lock(self.run.path / ".lock")
        try:
            self._cm.__enter__()
        except LockHeldError as exc:
            raise CheckpointError(
                f"{self.run.path}: in use by another evorob process ({exc.holder or 'unknown'}); "
                "wait for it to end or stop it, then try again"
            ) from None
        # Nobody else writes here now, so any temp file is a killed writer's.
        remove_stale_temp_files(self.run.path)
        return self.run

    def __exit__(self, *exc: object) -> None:
        self._cm.__exit__(*exc)


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")
