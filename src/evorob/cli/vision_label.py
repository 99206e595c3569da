"""``evorob vision label DIR``: the labelling page for ground truth.

Registered by ``evorob.cli.vision`` as ``app.command("label")(label)``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

__all__ = ["label"]


def label(
    directory: Annotated[
        Path, typer.Argument(help="Folder of images; labels go to DIR/labels.csv.")
    ],
    host: Annotated[
        str, typer.Option(help="Address to bind. Loopback only unless --allow-remote.")
    ] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="TCP port (0 picks a free one).")] = 8765,
    allow_remote: Annotated[
        bool,
        typer.Option(
            "--allow-remote", help="Permit a non-loopback --host: anyone reaching it can edit."
        ),
    ] = False,
    open_browser: Annotated[
        bool, typer.Option("--open/--no-open", help="Open the page in the web browser.")
    ] = True,
    max_mask_mb: Annotated[
        float, typer.Option(help="Largest floor-mask PNG accepted, in MiB.")
    ] = 8.0,
) -> None:
    """Label images by hand in the browser: the lowest non-ground row of every column.

    Draw the ground boundary as a polyline or paint it column by column, mark
    columns that are ground to the top, or import a floor-mask PNG (non-zero =
    floor). Every change is saved to DIR/labels.csv at once, atomically, as a
    patch of the columns it changed: other tabs' work is never overwritten, and
    two tabs changing one column is shown as a conflict. Ctrl+C stops the server.
    """
    from evorob.cli.common import console
    from evorob.errors import ConfigError
    from evorob.vision.label.serve import serve

    if max_mask_mb <= 0:
        raise ConfigError(f"max-mask-mb: must be positive, got {max_mask_mb}")
    serve(
        directory,
        host=host,
        port=port,
        allow_remote=allow_remote,
        open_browser=open_browser,
        max_mask_bytes=int(max_mask_mb * 1024 * 1024),
        announce=lambda line: console.print(line, highlight=False, soft_wrap=True),
    )
