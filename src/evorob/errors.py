"""The project's exception types for bad input.

Every error a user can cause (a bad file, label, config key or CLI argument)
is an :class:`EvorobError`. Its message names the file, line or key and what
is wrong with it; the CLI prints it as one line and exits with status 2.
"""

from __future__ import annotations

__all__ = [
    "EXTRAS",
    "CheckpointError",
    "ConfigError",
    "DataError",
    "EvorobError",
    "MissingExtraError",
    "missing_extra",
]

# The optional modules and the extra of pyproject.toml that installs each.
EXTRAS = {
    "mujoco": "sim",
    "gymnasium": "sim",
    "dask": "cluster",
    "distributed": "cluster",
    "fastapi": "label",
    "starlette": "label",
    "uvicorn": "label",
    "multipart": "label",
    "python_multipart": "label",
    "imageio_ffmpeg": "video",
    "cv2": "camera",
}


class EvorobError(Exception):
    """Base class for errors caused by bad input."""


class ConfigError(EvorobError, ValueError):
    """A config file, preset or ``key=value`` override is wrong (names the key)."""


class DataError(EvorobError, ValueError):
    """A data file (images, labels, calibration tables) is wrong (names file and line)."""


class CheckpointError(EvorobError):
    """A run directory or checkpoint cannot be resumed."""


class MissingExtraError(EvorobError, ImportError):
    """An optional dependency is not installed (names the extra that installs it)."""


def missing_extra(exc: ModuleNotFoundError) -> MissingExtraError | None:
    """The one-line error for a missing optional module, or None if it is not optional.

    Example message: ``the 'label' extra is not installed (no module named
    'fastapi'): pip install 'evorob[label]'``.
    """
    name = (exc.name or "").split(".")[0]
    extra = EXTRAS.get(name)
    if extra is None:
        return None
    return MissingExtraError(
        f"the '{extra}' extra is not installed (no module named '{name}'): "
        f"pip install 'evorob[{extra}]'"
    )
