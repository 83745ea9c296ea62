"""Serve the studio: a Panel (Bokeh) server with one :class:`~footsim.studio.page.Page` per tab.

    from footsim.studio import server
    server.serve(port=8050)                        # blocks; http://127.0.0.1:8050
    server.serve(host="0.0.0.0", preset=Path("my_foot.toml"))

The JavaScript comes from the installed Panel and Bokeh (nothing is fetched from the network).
"""
from __future__ import annotations

import base64
import threading
from pathlib import Path

from footsim.errors import InputError
from footsim.model import params
from footsim.studio.uploads import LIMIT_BYTES

TITLE = "footsim studio"
FAST_PAINT = """(function () {
  try {
    Bokeh.require("core/visuals/visual").VisualProperties.prototype._get_css_value = function () { return ""; };
    const plot = Bokeh.require("models/plots/plot_canvas").PlotView.prototype;
    const font = Object.getOwnPropertyDescriptor(plot, "base_font_size").get;
    Object.defineProperty(plot, "base_font_size", {configurable: true, get() {
      if (this._footsim_font == null) { this._footsim_font = font.call(this); }
      return this._footsim_font;
    }});
  } catch (error) { console.warn("footsim studio: Bokeh's painting left as it is:", error); }
})();"""
"""Two lookups of Bokeh 3.9 answered at once, loaded after Bokeh and before the page's document.
Bokeh asks for a ``--bk-`` CSS variable (``getComputedStyle``) for every line, fill and text
property each time it draws one (about 1900 lookups per change of the page, a third of the
browser's time painting the plots): the studio defines no such variable, so the answer is the
empty string. And every text measured asks for the plot's font size: it is kept after the first
answer. Where Bokeh's modules differ, the page paints as Bokeh does (docs/studio.md)."""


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

    script = base64.b64encode(FAST_PAINT.encode()).decode()
    pn.extension(notifications=False, js_files={"footsim-fast-paint": f"data:text/javascript;base64,{script}"})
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
