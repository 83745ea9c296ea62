"""An HTML pane whose change the browser applies in place: the table's numbers and the message.

    pane = markup.HTML("<b>first</b>", width=480)
    pane.object = "<b>second</b>"      # one text node changed in the browser

Panel's HTML pane replaces its whole content with every new text (and Panel 1.9 re-sends its
stylesheets, which makes Bokeh lay out the whole page again): for the summary table, on every
slider change, new elements to style and lay out. This pane (a Panel ``JSComponent``) parses the
new text in the browser and, where it has the elements of the one shown, sets only the texts,
classes and styles that differ (the numbers of the table); else it replaces the content. The
text is the page's own (escaped where it holds user input), as for Panel's HTML pane.
"""
from __future__ import annotations

import param

from footsim.studio import component

ESM = r"""
function same(a, b) {
  if (a.nodeType !== b.nodeType || a.nodeName !== b.nodeName || a.childNodes.length !== b.childNodes.length) return false;
  for (let i = 0; i < a.childNodes.length; i++) if (!same(a.childNodes[i], b.childNodes[i])) return false;
  return true;
}

function copy(a, b) {
  if (a.nodeType === Node.TEXT_NODE) { if (a.nodeValue !== b.nodeValue) a.nodeValue = b.nodeValue; return; }
  if (a.nodeType === Node.ELEMENT_NODE) {
    for (const name of ["id", "class", "style"]) {
      const v = b.getAttribute(name);
      if (v !== a.getAttribute(name)) { if (v === null) a.removeAttribute(name); else a.setAttribute(name, v); }
    }
  }
  for (let i = 0; i < a.childNodes.length; i++) copy(a.childNodes[i], b.childNodes[i]);
}

export function render({ model }) {
  const box = document.createElement("div");
  box.innerHTML = model.object;
  model.on("object", () => {
    const next = document.createElement("div");
    next.innerHTML = model.object;
    if (same(box, next)) copy(box, next); else box.replaceChildren(...next.childNodes);
  });
  return box;
}
"""
"""The browser's side of :class:`HTML`: the new text parsed, then the differences set in place."""


class HTML(component.Component):
    """An HTML pane (``object``, the HTML text) whose changes are set in place (module docstring)."""

    object = param.String(default="", doc="the HTML shown")

    _esm = ESM

    def __init__(self, object: str = "", **params) -> None:
        super().__init__(object=object, **params)
