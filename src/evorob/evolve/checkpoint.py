"""Atomic checkpoints and exact resume.

A checkpoint is :meth:`Evolution.state` pickled to ``checkpoint/state.pkl``
with a small ``checkpoint/meta.json`` beside it (generation, evaluations and
the SHA-256 of the config the run was made with), both written atomically.
Since every random draw of generation ``g`` is derived from ``(seed, g)``
(:mod:`evorob.evolve.rng`), restoring the state after generation ``g`` and
continuing draws exactly what the uninterrupted run drew, provided the
config is the same: :func:`config_sha256` is what resume compares.
"""

from __future__ import annotations

import hashlib
import json
import pickle
from pathlib import Path
from typing import Any

from evorob.errors import CheckpointError
from evorob.evolve.runlog import pause_point
from evorob.io import atomic_write_pickle, atomic_write_text

__all__ = ["config_sha256", "load_checkpoint", "read_meta", "save_checkpoint"]

_STATE = "state.pkl"
_META = "meta.json"


def config_sha256(config_toml: str) -> str:
    """The hash that identifies a config: SHA-256 of its canonical TOML (``Config.to_toml()``).

    The canonical text, not the file's bytes: a comment or a reordering in
    ``config.toml`` changes nothing the run does, so it changes no hash.
    """
    return hashlib.sha256(config_toml.encode("utf-8")).hexdigest()


def save_checkpoint(
    directory: str | Path, state: dict[str, Any], *, config_sha256: str | None = None
) -> None:
    """Write ``state`` to ``directory/state.pkl`` and its ``meta.json``, each atomically.

    Args:
        config_sha256: the run's config hash (:func:`config_sha256`), kept
            in ``meta.json`` for resume to check.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    atomic_write_pickle(directory / _STATE, state)
    pause_point("checkpoint")
    meta: dict[str, Any] = {
        "generation": int(state["generation"]),
        "evaluations": int(state["evaluations"]),
    }
    if config_sha256 is not None:
        meta["config_sha256"] = config_sha256
    atomic_write_text(directory / _META, json.dumps(meta) + "\n")


def read_meta(directory: str | Path) -> dict[str, Any]:
    """``meta.json`` of the checkpoint in ``directory``; empty when there is none or it is unreadable.

    The meta file only describes ``state.pkl`` (a kill between the two
    writes leaves it one checkpoint behind), so a missing one is not an error.
    """
    try:
        meta = json.loads((Path(directory) / _META).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


def load_checkpoint(directory: str | Path) -> dict[str, Any] | None:
    """The state saved in ``directory``, or None when there is no checkpoint yet.

    Raises:
        CheckpointError: the checkpoint exists but cannot be read.
    """
    path = Path(directory) / _STATE
    if not path.is_file():
        return None
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError) as exc:
        raise CheckpointError(f"{path}: cannot read checkpoint ({exc})") from exc
