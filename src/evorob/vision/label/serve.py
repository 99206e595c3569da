"""Start the labelling server on a socket: loopback only unless asked otherwise."""

from __future__ import annotations

import ipaddress
import socket
import threading
import webbrowser
from collections.abc import Callable
from pathlib import Path

from evorob.errors import ConfigError
from evorob.vision.label.server import MAX_MASK_BYTES, create_app
from evorob.vision.label.store import LabelStore, display_path

__all__ = ["DEFAULT_PORT", "bind_socket", "is_loopback", "loopback_hosts", "serve"]

DEFAULT_PORT = 8765


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback IP addresses (``127.0.0.0/8``, ``::1``).

    Other host names count as not loopback: what they resolve to may change.
    """
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def bind_socket(host: str, port: int, *, allow_remote: bool = False) -> socket.socket:
    """Bind and listen on ``host:port`` (``port`` 0 picks a free one).

    Raises:
        ConfigError: If ``host`` is not loopback and ``allow_remote`` is false
            (key ``host``), or the address cannot be bound (key ``port``).
    """
    if not is_loopback(host) and not allow_remote:
        raise ConfigError(
            f"host: {host} is not a loopback address; anyone who reaches it can change the "
            "labels. Pass --allow-remote to bind it anyway"
        )
    if not 0 <= port <= 65535:
        raise ConfigError(f"port: {port} is not a TCP port (0..65535)")
    bind_host = "127.0.0.1" if host.lower() == "localhost" else host.strip("[]")
    try:
        infos = socket.getaddrinfo(
            bind_host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )
    except socket.gaierror as exc:
        raise ConfigError(f"host: cannot resolve {host}: {exc}") from None
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(64)
    except OSError as exc:
        sock.close()
        raise ConfigError(f"port: cannot listen on {host}:{port}: {exc.strerror}") from None
    sock.set_inheritable(True)
    return sock


def loopback_hosts(host: str, port: int) -> set[str]:
    """``Host`` headers a browser sends to a loopback server on ``port``.

    Anything else reaching a loopback server came through a name that resolves
    to this machine without being one of its own (DNS rebinding) and is refused.
    """
    own = host if ":" not in host else f"[{host.strip('[]')}]"
    names = {"127.0.0.1", "localhost", "[::1]", own}
    return names | {f"{name}:{port}" for name in names}


def _url(sock: socket.socket, host: str) -> str:
    port = sock.getsockname()[1]
    shown = host if ":" not in host or host.startswith("[") else f"[{host}]"
    return f"http://{shown}:{port}/"


def serve(
    folder: str | Path,
    host: str = "127.0.0.1",
    port: int = DEFAULT_PORT,
    *,
    allow_remote: bool = False,
    open_browser: bool = False,
    max_mask_bytes: int = MAX_MASK_BYTES,
    announce: Callable[[str], None] = print,
) -> None:
    """Serve the labelling page for ``folder`` until interrupted.

    Args:
        folder: The image folder; labels go to ``folder/labels.csv``.
        host: Address to bind; loopback unless ``allow_remote``.
        port: TCP port; 0 picks a free one.
        allow_remote: Permit a non-loopback ``host``.
        open_browser: Open the page in the default web browser.
        max_mask_bytes: Largest accepted floor-mask upload (bytes).
        announce: Receives the line that says where the page is.

    Raises:
        ConfigError: Bad ``host`` or ``port`` (see :func:`bind_socket`).
        DataError: The folder holds no images or a malformed label file.
    """
    import uvicorn

    store = LabelStore(folder)
    sock = bind_socket(host, port, allow_remote=allow_remote)
    real_port = sock.getsockname()[1]
    allowed = loopback_hosts(host, real_port) if is_loopback(host) else None
    app = create_app(store, allowed_hosts=allowed, max_mask_bytes=max_mask_bytes)
    url = _url(sock, host)
    complete, total = store.progress()
    announce(
        f"Labelling {total} images in {display_path(store.root)} ({complete} complete) at {url} "
        f"-> {store.labels_path.name}. Ctrl+C stops."
    )
    for name, reason in store.skipped:
        announce(f"  skipped {name}: {reason}")
    if allowed is None:
        announce("  warning: reachable from other machines; anyone there can change the labels")
    if open_browser:
        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off")
    try:
        uvicorn.Server(config).run(sockets=[sock])
    finally:
        sock.close()
