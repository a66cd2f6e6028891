"""Building blocks of the HTML pages: styles, the policy, escaped tables, numbers and equations.

Shared by the pipeline report (:mod:`.html`) and the log quick look (:mod:`.quicklook`). Every cell is
escaped unless wrapped in :func:`raw` (HTML already escaped by the caller).
"""

from __future__ import annotations

import html
import math
import re
from typing import Any, Iterable, Mapping, Sequence

__all__ = ["CSS", "CSP", "HEAD_SCRIPT", "SORT_SCRIPT", "fmt", "raw", "table", "sortable", "param_table",
           "equation_html", "unit_text"]

_SUP = {"2": "²", "3": "³", "-1": "⁻¹", "-2": "⁻²", "-3": "⁻³", "4": "⁴"}


def unit_text(unit: Any) -> str:
    """A SI unit for people: ``m/s^2`` -> ``m/s²``, ``kg*m^2`` -> ``kg·m²``, ``1`` -> '' (dimensionless)."""
    u = "" if unit in (None, "1") else str(unit)
    u = re.sub(r"\^(-?\d)", lambda m: _SUP.get(m.group(1), "^" + m.group(1)), u)
    return u.replace("*", "·")

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:0 auto;max-width:1150px;
padding:1em 2em;color:#222;line-height:1.45;font-size:16px}
h1{margin-bottom:.1em;font-size:1.6em}h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:1.6em}
h3{margin:1.1em 0 .4em}.sub{color:#666;margin-top:0}
.tw{overflow-x:auto;max-width:100%;-webkit-overflow-scrolling:touch}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:.9em}
th,td{border:1px solid #ddd;padding:.25em .5em;text-align:left;vertical-align:top}th{background:#f4f4f4}
table.sortable th{cursor:pointer;user-select:none}table.sortable th:after{content:" \\2195";color:#aaa}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}.ok{color:#1e7b34}
.failed{color:#b3261e}.skipped{color:#8a6d00}.box{border:1px solid #ddd;border-radius:6px;padding:.6em 1em;
margin:.8em 0}.headline{background:#eef6ff;border-color:#b8d8f8}.err{background:#fff3f2;border-color:#f3c2bd}
.story{border-color:#9cc3e6;background:#fbfdff}.eq{font-family:"Cambria Math","STIX Two Math",Cambria,serif;
font-size:1.05em}.eq i{font-style:italic}
figure.ifig{display:block;margin:.8em 0;width:100%}.ftitle{font-weight:600;margin-bottom:.2em}
.bkfig{width:100%}figcaption{font-size:.85em;color:#555}.note{font-size:.9em;background:#fff8e1;
border-left:3px solid #f0b400;padding:.3em .6em;margin:.3em 0}
code,.mono{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.85em;word-break:break-all}
details{margin:.4em 0}summary{cursor:pointer}.small{font-size:.85em;color:#555}
@media (max-width:700px){body{padding:.5em .7em;font-size:15px}table{font-size:.8em}
th,td{padding:.2em .3em;min-width:4.5em;overflow-wrap:break-word}td:first-child{min-width:9em}
h1{font-size:1.3em;overflow-wrap:anywhere}}
"""

CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'; "
       "base-uri 'none'; form-action 'none'")

HEAD_SCRIPT = """
window.__suwaveErrors=[];
window.addEventListener('error',function(ev){window.__suwaveErrors.push(String(ev.message||ev));
if(document.body){document.body.setAttribute('data-script-errors',window.__suwaveErrors.join(' | '));}});
"""

SORT_SCRIPT = r"""
(function(){[].slice.call(document.querySelectorAll('table.sortable')).forEach(function(t){
[].slice.call(t.tHead.rows[0].cells).forEach(function(th,i){var asc=false;th.addEventListener('click',function(){
asc=!asc;var b=t.tBodies[0],rows=[].slice.call(b.rows);rows.sort(function(r1,r2){
var a=r1.cells[i],c=r2.cells[i],x=a.getAttribute('data-v'),y=c.getAttribute('data-v');
if(x!==null&&y!==null){return (parseFloat(x)-parseFloat(y))*(asc?1:-1);}
return a.textContent.localeCompare(c.textContent)*(asc?1:-1);});rows.forEach(function(r){b.appendChild(r);});});});});
})();
"""


class _Raw:
    """Already-escaped HTML for a table cell."""

    def __init__(self, html_text: str) -> None:
        self.html = html_text


def raw(html_text: str) -> _Raw:
    """Mark already-escaped HTML for a table cell."""
    return _Raw(html_text)


def _e(value: Any) -> str:
    return html.escape("" if value is None else str(value), quote=True)


def fmt(x: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits; '' for None and non-finite values."""
    if isinstance(x, bool) or x is None:
        return "" if x is None else str(x)
    if isinstance(x, (int, float)):
        if isinstance(x, float) and not math.isfinite(x):
            return ""
        return f"{x:.{digits}g}"
    return str(x)


def _cell(cell: Any, is_num: bool) -> str:
    if isinstance(cell, _Raw):
        return f"<td>{cell.html}</td>"
    sort_key = None
    if isinstance(cell, tuple) and len(cell) == 2:  # (shown text, sort value)
        cell, sort_key = cell
    if isinstance(cell, (int, float)) and not isinstance(cell, bool) and math.isfinite(cell):
        sort_key = cell if sort_key is None else sort_key
    attr = f' data-v="{float(sort_key)!r}"' if isinstance(sort_key, (int, float)) and math.isfinite(sort_key) else ""
    cls = ' class="num"' if is_num else ""
    return f"<td{cls}{attr}>{_e(fmt(cell))}</td>"


def table(headers: Sequence[str], rows: Iterable[Sequence[Any]], num: Sequence[bool] | None = None,
          cls: str = "") -> str:
    """An escaped HTML table in a horizontally scrolling wrapper (phones); '(none)' when empty."""
    num = num or [False] * len(headers)
    out = [f'<div class="tw"><table{f" class={chr(34)}{cls}{chr(34)}" if cls else ""}><thead><tr>',
           *(f"<th>{_e(h)}</th>" for h in headers), "</tr></thead><tbody>"]
    n = 0
    for r in rows:
        n += 1
        out.append("<tr>" + "".join(_cell(c, k) for c, k in zip(r, num)) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out) if n else '<p class="small">(none)</p>'


def sortable(headers: Sequence[str], rows: Iterable[Sequence[Any]], num: Sequence[bool] | None = None) -> str:
    """:func:`table` whose columns sort on a click of their header."""
    return table(headers, rows, num, cls="sortable")


def _interval(ci: Any) -> str:
    return f"[{fmt(ci[0])}, {fmt(ci[1])}]" if ci else ""


def param_table(rows: Sequence[Mapping[str, Any]], extra: Sequence[str] = ()) -> str:
    """Parameters for people: parameter, value, unit, stderr, 95 % interval, at bound, source (+ ``extra``)."""
    heads = [*extra, "parameter", "value", "unit", "stderr", "95 % interval", "at bound", "source"]
    return table(heads, ([*(r.get(k) or "" for k in extra), r["parameter"], r["value"], unit_text(r["unit"]) or "–",
                          r["stderr"],
                          _interval(r["ci95"]), r["at_bound"], r["source"]] for r in rows),
                 [False] * len(extra) + [False, True, False, True, False, False, False])


_GREEK = {"rho": "ρ", "tau": "τ", "theta": "θ", "phi": "φ", "omega": "ω", "mu": "μ", "alpha": "α", "beta": "β",
          "zeta": "ζ", "delta": "δ", "Delta": "Δ", "sigma": "σ", "lambda": "λ", "pi": "π", "eta": "η", "nu": "ν",
          "gamma": "γ", "epsilon": "ε", "kappa": "κ", "psi": "ψ", "xi": "ξ", "chi": "χ", "Omega": "Ω"}
_WORDS = {"at", "on", "in", "if", "for", "and", "or", "of", "to", "is", "ln"}
_TOKEN = re.compile(r"([A-Za-z]+)(?:_([A-Za-z0-9]+|\{[^}]*\}))?")


def equation_html(text: str) -> str:
    """A one-line ASCII equation (``rho_air A_W |v_A|^2``) as HTML with Unicode symbols, sub- and superscripts.

    Greek names become letters, ``x_ab`` a subscript, ``^n`` a superscript, ``*`` and a product ``.`` a
    middle dot, ``-`` a minus sign; the result is escaped and needs no script or font download.
    """
    s = _e(text)
    s = re.sub(r"\^\(([^)]*)\)", r"<sup>\1</sup>", s)
    s = re.sub(r"\^(-?[A-Za-z0-9.]+)", r"<sup>\1</sup>", s)

    def tok(m: re.Match[str]) -> str:
        name, sub = m.group(1), m.group(2)
        base = _GREEK.get(name, name)
        base = base if base != name or len(name) > 2 or name in _WORDS else f"<i>{name}</i>"
        if sub:
            sub = _GREEK.get(sub.strip("{}"), sub.strip("{}"))
            return f"{base}<sub>{sub}</sub>"
        return base

    parts = re.split(r"(<[^>]+>|&[a-z#0-9]+;)", s)  # leave tags and entities alone
    s = "".join(p if p.startswith(("<", "&")) else _TOKEN.sub(tok, p) for p in parts)
    s = re.sub(r"(?<=[A-Za-z)>|])\.(?=[A-Za-z(<|])", "·", s).replace("*", "·")
    return s.replace(" - ", " − ").replace("(-", "(−").replace("= -", "= −")
