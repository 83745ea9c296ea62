"""The footsim studio: a local web page to design a foot with the mouse, re-simulated as you edit.

    footsim serve [--port 8050] [--params PRESET] [--host ADDRESS] [--scheduler tcp://...]
    from footsim.studio import server; server.serve(port=8050)

Each browser tab has its own :class:`~footsim.studio.session.Session` (the design, the case, the
baselines); the page (:mod:`footsim.studio.page`) is Panel and Bokeh. The modules: ``session``
(state, no web framework), ``knobs`` (the parameters' units and ranges), ``parameters_panel``,
``sole_drawing``, ``plots``, ``table`` and ``summary``, ``animation``, ``export``, ``uploads``,
``server``. docs/studio.md describes the page.
"""
