"""The labelling page: a local web server to draw per-column ground truth.

``evorob vision label DIR`` serves the images of ``DIR`` one at a time; the user
draws the boundary between ground and the rest (polyline or paint per column)
or imports a floor mask, and every change is saved to ``DIR/labels.csv`` as a
patch of the columns it changed (other tabs' columns are never written; two
changes of one column from the same value are a conflict shown to the user).
"""

from __future__ import annotations

from evorob.vision.label.mask import decode_mask_png, rows_from_mask
from evorob.vision.label.serve import (
    DEFAULT_PORT,
    bind_socket,
    is_loopback,
    loopback_hosts,
    serve,
)
from evorob.vision.label.server import MAX_JSON_BYTES, MAX_MASK_BYTES, create_app
from evorob.vision.label.store import (
    IMAGE_SUFFIXES,
    Conflict,
    ImageInfo,
    LabelStore,
    SaveResult,
    display_path,
)

__all__ = [
    "DEFAULT_PORT",
    "IMAGE_SUFFIXES",
    "MAX_JSON_BYTES",
    "MAX_MASK_BYTES",
    "Conflict",
    "ImageInfo",
    "LabelStore",
    "SaveResult",
    "bind_socket",
    "create_app",
    "decode_mask_png",
    "display_path",
    "is_loopback",
    "loopback_hosts",
    "rows_from_mask",
    "serve",
]
