"""Running the page: uvicorn on loopback unless another host is asked for, temp files removed."""

from __future__ import annotations

import contextlib
import ipaddress
import threading
import webbrowser

__all__ = ["is_loopback", "exposure_warning", "listen", "run", "serving"]


def is_loopback(host: str) -> bool:
    """Whether ``host`` binds only this machine (``127.0.0.0/8``, ``::1``, ``localhost``).

    Parameters
    ----------
    host : str
        A host name or IP address.
    """
    if host.strip().lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip().strip("[]")).is_loopback
    except ValueError:
        return False


def exposure_warning(host: str, port: int) -> str:
    """The warning printed when the page is served beyond this machine.

    Parameters
    ----------
    host : str
        The host asked for.
    port : int
        The port.
    """
    return (
        f"warning: serving on {host}:{port}, not loopback: anyone who can reach this machine "
        "on that port can use the page and upload files to it (the page has no login)"
    )


def _server(app, host: str, port: int):
    """A uvicorn server for ``app`` (warnings only in its log)."""
    import uvicorn

    config = uvicorn.Config(app, host=host, port=int(port), log_level="warning", lifespan="on")
    return uvicorn.Server(config)


def listen(host: str, port: int):
    """A TCP socket bound to ``host:port``, for the server to listen on.

    Binding before the server starts turns a taken port or an unknown host into an
    :class:`OSError` here, which the command reports as bad input, instead of uvicorn's exit.

    Parameters
    ----------
    host : str
        Interface: a name or an address.
    port : int
        TCP port (0: any free one).
    """
    import socket

    family, kind, proto, _, address = socket.getaddrinfo(
        host, int(port), type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
    )[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
    except OSError:
        sock.close()
        raise
    return sock


def _url(server, host: str, timeout: float | None = None) -> str | None:
    """The page's address once ``server`` listens (``None`` if it stopped or timed out)."""
    waited, step = 0.0, 0.05
    while not server.started and not server.should_exit:
        if timeout is not None and waited >= timeout:
            return None
        threading.Event().wait(step)
        waited += step
    if not server.started:
        return None
    port = server.servers[0].sockets[0].getsockname()[1]
    return f"http://{f'[{host}]' if ':' in host else host}:{port}/"


def run(
    app, host: str = "127.0.0.1", port: int = 8000, open_browser: bool = False, say=print
) -> None:
    """Serve ``app`` until interrupted; its uploads are removed on the way out.

    Parameters
    ----------
    app : fastapi.FastAPI
        From :func:`shapedesign.web.create_app`.
    host : str
        Interface to bind; loopback unless asked otherwise (then :func:`exposure_warning`).
    port : int
        TCP port (0: any free one).
    open_browser : bool
        Open the page in the default browser once the server listens.
    say : callable
        Where the address and the warning go.
    """
    if not is_loopback(host):
        say(exposure_warning(host, port))
    server = _server(app, host, port)

    def announce():
        url = _url(server, host)
        if url is not None:
            say(f"shapedesign tune page at {url} (Ctrl-C stops it)")
            if open_browser:
                webbrowser.open(url)

    try:
        sock = listen(host, port)
        threading.Thread(target=announce, daemon=True).start()
        server.run(sockets=[sock])
    finally:
        app.state.jobs.close()
        app.state.uploads.close()


@contextlib.contextmanager
def serving(app, host: str = "127.0.0.1", port: int = 0, timeout: float = 30.0):
    """Serve ``app`` on a background thread for the ``with`` block; yields the page's URL.

    For scripts and tests that drive the page (a browser, HTTP calls); the uploads are removed
    when the block ends.

    Parameters
    ----------
    app : fastapi.FastAPI
        From :func:`shapedesign.web.create_app`.
    host : str
        Interface to bind.
    port : int
        TCP port (0: any free one).
    timeout : float
        Seconds to wait for the server to listen.

    Yields
    ------
    str
        ``http://host:port/``.
    """
    server, thread = _server(app, host, port), None
    try:
        sock = listen(host, port)
        thread = threading.Thread(
            target=server.run, kwargs={"sockets": [sock]}, name="shapedesign-serve", daemon=True
        )
        thread.start()
        url = _url(server, host, timeout)
        if url is None:
            raise RuntimeError(f"the page's server did not start on {host}:{port}")
        yield url
    finally:
        server.should_exit = True
        if thread is not None:
            thread.join(timeout)
        app.state.jobs.close()
        app.state.uploads.close()
