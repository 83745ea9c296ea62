"""An HTML pane whose change sends only its changed text to the browser.

    pane = markup.HTML("<b>first</b>", width=480)
    pane.object = "<b>second</b>"      # one text change in the browser, no re-layout of the page

Panel 1.9's HTML pane sends its stylesheets again with every new text, as new models, and a new
stylesheet makes Bokeh lay out the whole page again: about 30 ms of the browser's CPU per change
of the summary table (measured, docs/studio.md). The stylesheets of this pane are those it was
built with; a new ``object`` sends its text alone (the pane's other properties follow their
parameters as in Panel).
"""
from __future__ import annotations

import panel as pn


class HTML(pn.pane.HTML):
    """:class:`panel.pane.HTML` without the stylesheets re-sent on every change of ``object``."""

    def _update(self, ref: str, model) -> None:
        model.text = self._transform_object(self.object)["object"]
