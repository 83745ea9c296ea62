"""Serve the studio: a Panel (Bokeh) server with one :class:`~footsim.studio.page.Page` per tab.

    from footsim.studio import server
    server.serve(port=8050)                        # blocks; http://127.0.0.1:8050
    server.serve(host="0.0.0.0", preset=Path("my_foot.toml"))

The JavaScript comes from the installed Panel and Bokeh (nothing is fetched from the network).
The page of the next tab is built ahead, in the background (:class:`Pages`): a new tab gets one
at once.
"""
from __future__ import annotations

import base64
import threading
from concurrent.futures import Future, ThreadPoolExecutor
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
property each time it draws one (the sole's figure and the studies' plots; when the plots against
time were Bokeh figures, about 1900 lookups per change of the page, a third of the browser's time
painting them): the studio defines no such variable, so the answer is the empty string. And every text measured asks for the plot's font size: it is kept after the first
answer. Where Bokeh's modules differ, the page paints as Bokeh does (docs/studio.md)."""


class Pages:
    """The page of each new tab, built one tab ahead in a background thread once the last tab
    showed its page (building one takes the server about half a second; a tab opened before it is
    ready gets one built at once)."""

    def __init__(self, preset: Path | None, scheduler: str | None) -> None:
        self.preset, self.scheduler = preset, scheduler
        self._builder = ThreadPoolExecutor(1, thread_name_prefix="footsim-next-page")
        self._next: Future | None = None
        self._prepare()

    def _build(self):
        from footsim.studio.page import Page
        return Page(self.preset, self.scheduler)

    def _prepare(self) -> None:
        if self._next is None:
            self._next = self._builder.submit(self._build)

    def tab(self):
        """The layout of a new tab (Panel calls this once per session)."""
        import panel as pn
        ahead, self._next = self._next, None
        page = ahead.result() if ahead is not None else self._build()
        pn.state.onload(self._prepare)
        return page.serve(pn.state.curdoc)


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

    script = base64.b64encode(FAST_PAINT.encode()).decode()
    pn.extension(notifications=False, js_files={"footsim-fast-paint": f"data:text/javascript;base64,{script}"})
    origin = ["*"] if host not in ("127.0.0.1", "localhost") else [f"127.0.0.1:{port}", f"localhost:{port}"]
    try:
        server = pn.serve({"/": Pages(preset, scheduler).tab}, port=port, address=host, show=False,
                          title=TITLE, websocket_origin=origin, start=False,
                          websocket_max_message_size=2 * LIMIT_BYTES, max_buffer_size=2 * LIMIT_BYTES)
    except OSError as exc:
        raise InputError(f"$host {host} $port {port}: cannot listen there: {exc.strerror or exc}") from None
    from footsim.studio import jobs
    threading.Thread(target=jobs.warm_up, daemon=True, name="footsim-jobs-warm-up").start()
    if ready is not None:
        ready(f"http://{host}:{port}/")
    server.io_loop.start()
