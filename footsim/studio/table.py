"""The summary table as HTML: the stance's numbers for the design and each baseline, then, for the
paper's cases, the paper's values and bands with ours green (within) or red (outside).

    html = table.html(session)      # cells of the design have ids: design-peak_contact_force_N, ...
"""
from __future__ import annotations

from html import escape

from footsim.model.simulation import SUMMARY_ROWS
from footsim.studio import summary
from footsim.studio.plots import COLORS
from footsim.studio.session import Session

STYLE = """<style>
table.summary {border-collapse: collapse; font-size: 13px; font-family: sans-serif}
table.summary td, table.summary th {padding: 2px 8px; border-bottom: 1px solid #ddd; text-align: right}
table.summary td:first-child, table.summary th:first-child {text-align: left}
td.ok {background: #d8f3d8; color: #125c12} td.bad {background: #f8d6d6; color: #8a1010}
</style>"""


def _head(session: Session, first: list[str]) -> str:
    cells = [f"<th>{c}</th>" for c in first]
    cells.append(f'<th style="color:{COLORS[0]}">design</th>')
    cells += [f'<th style="color:{COLORS[(i + 1) % 10]}">{escape(b.label)} (dashed)</th>'
              for i, b in enumerate(session.baselines)]
    return "<tr>" + "".join(cells) + "</tr>"


def html(session: Session) -> str:
    """The table of the session's last good result and its baselines."""
    results = [session.result] + [b.result for b in session.baselines]
    keys = [key for key, *_ in SUMMARY_ROWS]
    out = [STYLE, '<table class="summary">', _head(session, ["quantity", "unit"])]
    for key, (label, unit, values) in zip(keys, summary.rows(results)):
        cells = [f'<td id="design-{key}">{values[0]}</td>'] + [f"<td>{v}</td>" for v in values[1:]]
        out.append(f"<tr><td>{label}</td><td>{unit}</td>{''.join(cells)}</tr>")
    checks = summary.checks(session.case, [(session.result, session.walk)] +
                            [(b.result, b.walk) for b in session.baselines])
    if checks:
        out += ["</table>", '<table class="summary paper">', _head(session, ["the paper's", "unit", "paper", "band"])]
        for c in checks:
            band = "" if c.band is None else f"&plusmn;{c.band:g}"
            cells = []
            for v in c.values:
                within = None if v is None else c.within(v)
                cls = "" if within is None else ' class="ok"' if within else ' class="bad"'
                cells.append(f"<td{cls}>{'' if v is None else format(v, '.2f')}</td>")
            out.append(f"<tr><td>{c.label}</td><td>{c.unit}</td><td>{c.paper:g}</td><td>{band}</td>{''.join(cells)}</tr>")
    out.append("</table>")
    return "\n".join(out)
