"""Serve the studio: a Panel (Bokeh) server with one :class:`~footsim.studio.page.Page` per tab.

    from footsim.studio import server
    server.serve(port=8050)                        # blocks; http://127.0.0.1:8050
    server.serve(host="0.0.0.0", preset=Path("my_foot.toml"))

The JavaScript comes from the installed Panel and Bokeh (nothing is fetched from the network).
"""
from __future__ import annotations

import threading
from pathlib import Path

from footsim.errors import InputError
from footsim.model import params
from footsim.studio.uploads import LIMIT_BYTES

TITLE = "footsim studio"


def serve(port: int = 8050, host: str = "127.0.0.1", preset: Path | None = None, scheduler: str | None = None,
          ready=None) -> None:
    """Serve the studio until interrupted.

    Parameters
    ----------
    port : int
        The TCP port.
    host : str
        The interface to bind (default the loopback: the page has no login).
    preset : Path, optional
        The preset every new tab starts from (default the embedded paper.toml); checked first.
    scheduler : str, optional
        A Dask scheduler's address for the studies' surveys.
    ready : callable, optional
        Called with the URL once the server listens.

    Raises
    ------
    footsim.errors.InputError
        A missing or malformed preset, a port in use or an address that is not this machine's.
    """
    params.load(preset)   # a bad preset is one line before the server starts
    import panel as pn

    from footsim.studio.page import Page

    pn.extension(notifications=False)
    origin = ["*"] if host not in ("127.0.0.1", "localhost") else [f"127.0.0.1:{port}", f"localhost:{port}"]
    try:
        server = pn.serve({"/": lambda: Page(preset, scheduler).layout}, port=port, address=host, show=False,
                          title=TITLE, websocket_origin=origin, start=False,
                          websocket_max_message_size=2 * LIMIT_BYTES, max_buffer_size=2 * LIMIT_BYTES)
    except OSError as exc:
        raise InputError(f"$host {host} $port {port}: cannot listen there: {exc.strerror or exc}") from None
    from footsim.studio import jobs
    threading.Thread(target=jobs.warm_up, daemon=True, name="footsim-jobs-warm-up").start()
    if ready is not None:
        ready(f"http://{host}:{port}/")
    server.io_loop.start()
