"""The base of the studio's browser components: a Panel ``JSComponent`` whose module is plain
JavaScript, imported by the browser as it is.

    class Canvas(component.Component):
        _esm = "export function render({ model }) { ... }"    # plain JavaScript, no TypeScript or JSX

Panel's ``JSComponent`` translates its module in the browser with Sucrase (a TypeScript parser)
before importing it, in every new tab: about 100-120 ms of a tab's main thread for the studio's four
components, and more on a browser's first visit, when Sucrase itself is not compiled yet
(docs/studio.md). A module Panel holds for compiled (its ``bundle`` set, as for a ``panel compile``
bundle) is imported as it is. The studio's modules are plain JavaScript already, so each
component marks its own as compiled, named after its class (the browser keeps one module per
name).
"""
from __future__ import annotations

import panel as pn


class Component(pn.custom.JSComponent):
    """A ``JSComponent`` whose ``_esm`` is plain JavaScript, imported as it is (module docstring)."""

    def _get_model(self, doc, root=None, parent=None, comm=None):
        model = super()._get_model(doc, root, parent, comm)
        model.bundle = f"{type(self).__module__}.{type(self).__qualname__}"
        return model
