"""Interactive figures: figure specs (:mod:`.specs`) drawn with Bokeh for a self-contained offline page.

Why Bokeh (rather than Plotly): it is what PX4 Flight Review uses for the same job; its standalone
core script (``bokeh.min.js``, ~1.3 MB) is embedded once and drives every figure, with linked ranges,
wheel zoom, box zoom, pan, hover and legend toggling built in; figures are plain JSON documents
(``bokeh.embed.json_item``), so a page can embed each one lazily when it scrolls into view and stays
quick to open however many figures it holds. Plotly's bundle is ~3.5 MB and its offline HTML repeats
per figure unless hand-assembled.

* :func:`bokeh_layout` -- one spec as a Bokeh column of plots sharing one x range (linked time axes);
* :func:`figure_items` -- ``{id: json_item}`` for every spec;
* :func:`bokeh_js` -- the Bokeh core script, for one ``<script>`` on the page;
* :func:`embed_html` -- the placeholder ``<div>`` and the escaped JSON of one figure;
* :data:`EMBED_SCRIPT` -- embeds figures as they come near the viewport and records the outcome on
  ``<body>`` (``data-figures-total``, ``data-figures-ok``, ``data-figures-loaded``) for automated checks;
  ``window.suwaveEmbedAll()`` embeds every figure at once.
"""

from __future__ import annotations

import html
import json
from typing import Any, Mapping, Sequence

from .specs import display_scale, display_xy

__all__ = ["bokeh_layout", "figure_items", "bokeh_js", "embed_html", "EMBED_SCRIPT", "json_for_script"]

_PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
            "#7f7f7f", "#bcbd22"]
_TOOLS = "pan,wheel_zoom,box_zoom,reset,save"


def _fmt_unit(unit: str) -> str:
    return "" if unit in ("", "1") else f" [{unit}]"


def _plot(spec: Mapping[str, Any], p: Mapping[str, Any], x_range: Any, last: bool) -> Any:
    from bokeh.models import BoxAnnotation, ColumnDataSource, HoverTool, Label, Span
    from bokeh.plotting import figure

    fy, uy = display_scale(p.get("unit", ""))
    fx, ux = display_scale(spec.get("x_unit", ""))
    kw = {"x_range": x_range} if x_range is not None else {}
    fig = figure(height=int(p.get("height", 220)), sizing_mode="stretch_width", tools=_TOOLS,
                 active_scroll="wheel_zoom", title=p.get("title") or None, **kw)
    fig.yaxis.axis_label = f"{p.get('y_label', '')}{_fmt_unit(uy)}"
    if last:
        fig.xaxis.axis_label = f"{spec.get('x_label', '')}{_fmt_unit(ux)}"
    fig.axis.axis_label_text_font_size = "11pt"
    fig.axis.major_label_text_font_size = "10pt"
    fig.toolbar.logo = None
    for s in p.get("spans", []):
        fig.add_layout(BoxAnnotation(left=s["x0"] * fx, right=s["x1"] * fx, fill_color=s.get("color") or "#d62728",
                                     fill_alpha=float(s.get("alpha", 0.12)), line_alpha=0.0))
    _hover_spans(fig, p.get("spans", []), fx)
    for b in p.get("bands", []):
        fig.add_layout(BoxAnnotation(bottom=b["y0"] * fy, top=b["y1"] * fy, fill_color="#888888", fill_alpha=0.18,
                                     line_alpha=0.0))
    for v in p.get("vlines", []):
        fig.add_layout(Span(location=v["x"] * fx, dimension="height", line_color="#777777", line_dash="dotted",
                            line_width=1))
        if v.get("label"):
            fig.add_layout(Label(x=v["x"] * fx, y=4, y_units="screen", text=str(v["label"]), text_font_size="9pt",
                                 text_color="#555555", x_offset=3))
    for h in p.get("hlines", []):
        fig.add_layout(Span(location=h["y"] * fy, dimension="width", line_color=h.get("color") or "#c0392b",
                            line_dash="dashed", line_width=1))
    renderers = []
    for i, s in enumerate(p.get("series", [])):
        x, y = display_xy(s)
        src = ColumnDataSource({"x": x * fx, "y": y * fy})
        color = s.get("color") or _PALETTE[i % len(_PALETTE)]
        if s["style"] == "dots":
            r = fig.scatter("x", "y", source=src, size=4, color=color, alpha=0.7, legend_label=s["name"])
        else:
            r = fig.line("x", "y", source=src, line_width=s.get("width", 1.5), color=color,
                         line_dash="dashed" if s["style"] == "dash" else "solid", legend_label=s["name"])
        r.name = s["name"]
        renderers.append(r)
    if renderers:
        fig.add_tools(HoverTool(renderers=renderers, tooltips=[
            ("", "$name"), (spec.get("x_label", "x"), f"@x{{%0.5g}}{ux and ' ' + ux}"),
            (p.get("y_label", "y"), f"@y{{%0.5g}}{uy and ' ' + uy}")],
            formatters={"@x": "printf", "@y": "printf"}))
        fig.legend.click_policy = "hide"
        fig.legend.location = "top_left"
        if len(renderers) > 6:  # a long legend goes beside the plot, not over the data
            fig.add_layout(fig.legend[0], "right")
        fig.legend.label_text_font_size = "9pt"
        fig.legend.background_fill_alpha = 0.7
        fig.legend.spacing = 0
        fig.legend.padding = 4
    return fig


def _hover_spans(fig: Any, spans: Sequence[Mapping[str, Any]], fx: float) -> None:
    """Labelled spans (a log's segments): a label on top of each, and its ``hover`` text under the mouse."""
    from bokeh.models import ColumnDataSource, HoverTool, Label, Range1d

    spans = [s for s in spans if s.get("label")]
    if not spans:
        return
    fig.extra_y_ranges = {**fig.extra_y_ranges, "spans": Range1d(0, 1)}  # the full height, whatever the data
    for s in spans:  # on top of the span, whatever the data's range
        fig.add_layout(Label(x=0.5 * (s["x0"] + s["x1"]) * fx, y=0.98, y_range_name="spans", text=str(s["label"]),
                             text_font_size="8pt", text_align="center", text_baseline="top",
                             text_color=s.get("color") or "#555555"))
    src = ColumnDataSource({"left": [s["x0"] * fx for s in spans], "right": [s["x1"] * fx for s in spans],
                            "hover": [str(s.get("hover", s["label"])) for s in spans],
                            "color": [s.get("color") or "#d62728" for s in spans]})
    r = fig.quad(left="left", right="right", bottom=0, top=1, source=src, fill_alpha=0.0, line_alpha=0.0,
                 color="color", y_range_name="spans")
    fig.add_tools(HoverTool(renderers=[r], tooltips=[("segment", "@hover")]))


def bokeh_layout(spec: Mapping[str, Any]) -> Any:
    """A Bokeh ``column`` of the spec's panels, every one on the same x range (zoom one, all follow)."""
    from bokeh.layouts import column

    plots = []
    for i, p in enumerate(spec.get("panels", [])):
        fig = _plot(spec, p, plots[0].x_range if plots else None, i == len(spec["panels"]) - 1)
        plots.append(fig)
    return column(*plots, sizing_mode="stretch_width")


def figure_items(specs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``{spec id: bokeh json_item}`` of every spec with at least one panel."""
    from bokeh.embed import json_item

    return {s["id"]: json_item(bokeh_layout(s)) for s in specs if s.get("panels")}


def bokeh_js() -> str:
    """The Bokeh core script (inline, once per page)."""
    from bokeh.resources import Resources

    return "\n".join(Resources(mode="inline", components=["bokeh"]).js_raw)


def json_for_script(obj: Any) -> str:
    """JSON safe inside ``<script type="application/json">``: ``<``, ``>`` and ``&`` escaped as ``\\u00XX``."""
    text = json.dumps(obj, separators=(",", ":"), allow_nan=False)
    return text.replace("&", "\\u0026").replace("<", "\\u003c").replace(">", "\\u003e")


def embed_html(fid: str, item: Any, min_height: int) -> str:
    """The placeholder of one figure and its JSON document (embedded by :data:`EMBED_SCRIPT`)."""
    i = html.escape(fid, quote=True)
    return (f'<div class="bkfig" data-fig="{i}" style="min-height:{int(min_height)}px"><div id="fig-{i}"></div></div>'
            f'<script type="application/json" id="figdata-{i}">{json_for_script(item)}</script>')


EMBED_SCRIPT = r"""
(function(){
var figs=[].slice.call(document.querySelectorAll('.bkfig')),ok=0,done=0,b=document.body;
b.setAttribute('data-figures-total',String(figs.length));
function mark(){b.setAttribute('data-figures-ok',String(ok));
b.setAttribute('data-figures-loaded',done===figs.length?(ok===figs.length?'true':'false'):'pending');
b.setAttribute('data-script-errors',window.__suwaveErrors.join(' | '));}
function embed(el){if(el.getAttribute('data-embedded')){return;}el.setAttribute('data-embedded','1');
var id=el.getAttribute('data-fig');
try{var item=JSON.parse(document.getElementById('figdata-'+id).textContent);
Promise.resolve(Bokeh.embed.embed_item(item,'fig-'+id)).then(function(){ok++;done++;
el.setAttribute('data-rendered','true');el.style.minHeight='';mark();},
function(err){done++;window.__suwaveErrors.push(String(err));mark();});}
catch(err){done++;window.__suwaveErrors.push(String(err));mark();}}
window.suwaveEmbedAll=function(){figs.forEach(embed);};
if('IntersectionObserver' in window){var io=new IntersectionObserver(function(es){es.forEach(function(e){
if(e.isIntersecting){io.unobserve(e.target);embed(e.target);}});},{rootMargin:'800px 0px'});
figs.forEach(function(f){io.observe(f);});}else{window.suwaveEmbedAll();}
document.addEventListener('toggle',function(ev){if(ev.target.open){[].slice.call(
ev.target.querySelectorAll('.bkfig')).forEach(embed);}},true);
mark();
})();
"""
