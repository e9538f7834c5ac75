"""Running the page: uvicorn on loopback unless another host is asked for, temp files removed."""

from __future__ import annotations

import ipaddress
import threading
import webbrowser

__all__ = ["is_loopback", "exposure_warning", "run"]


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
    import uvicorn

    if not is_loopback(host):
        say(exposure_warning(host, port))
    config = uvicorn.Config(app, host=host, port=int(port), log_level="warning", lifespan="on")
    server = uvicorn.Server(config)
    shown = f"[{host}]" if ":" in host else host

    def announce():
        while not server.started and not server.should_exit:
            threading.Event().wait(0.05)
        if not server.started:
            return
        bound = server.servers[0].sockets[0].getsockname()[1] if server.servers else port
        url = f"http://{shown}:{bound}/"
        say(f"shapedesign tune page at {url} (Ctrl-C stops it)")
        if open_browser:
            webbrowser.open(url)

    threading.Thread(target=announce, daemon=True).start()
    try:
        server.run()
    finally:
        app.state.jobs.close()
        app.state.uploads.close()
