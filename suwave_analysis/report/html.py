"""The pipeline report: one self-contained HTML page from a run's results.

The page has no external resource (figures are base64 PNG ``data:`` URIs, styles and the script are
inline, and a Content-Security-Policy forbids anything else). Every string that comes from data (file
names, notes, error messages, parameter names) goes through :func:`html.escape`.

Layout: a summary up front (what was fitted with uncertainty; which model fails where; which effect is
missing and how much it explains), then one section per trial kind (trials, step results and figures),
the failures, and a provenance block (input files with sha256, package version, pipeline hash, date).

A small inline script marks ``<body>`` for automated checks: ``data-figures-loaded="true"`` once every
``<img>`` is complete with a natural width, ``data-figures-total``/``data-figures-ok`` counts, and
``data-script-errors`` with any ``window.onerror`` message.
"""

from __future__ import annotations

import html
import math
from typing import Any, Iterable, Mapping, Sequence

from ..kinds.registry import report_order

__all__ = ["render_report"]

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:0 auto;max-width:1100px;
padding:1em 2em;color:#222;line-height:1.4}
h1{margin-bottom:.1em}h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:1.6em}
.sub{color:#666;margin-top:0}table{border-collapse:collapse;margin:.5em 0 1em;font-size:.9em}
th,td{border:1px solid #ddd;padding:.25em .5em;text-align:left;vertical-align:top}th{background:#f4f4f4}
td.num{text-align:right;font-variant-numeric:tabular-nums}.ok{color:#1e7b34}.failed{color:#b3261e}
.skipped{color:#8a6d00}.box{border:1px solid #ddd;border-radius:6px;padding:.6em 1em;margin:.8em 0}
.headline{background:#eef6ff;border-color:#b8d8f8}.err{background:#fff3f2;border-color:#f3c2bd}
figure{display:inline-block;margin:.5em 1em .5em 0;max-width:100%}figure img{max-width:100%;height:auto}
figcaption{font-size:.85em;color:#555}code,.mono{font-family:ui-monospace,Menlo,Consolas,monospace;
font-size:.85em}details{margin:.4em 0}.small{font-size:.85em;color:#555}
"""
_HEAD_SCRIPT = """
window.__suwaveErrors=[];
window.addEventListener('error',function(ev){window.__suwaveErrors.push(String(ev.message||ev));
if(document.body){document.body.setAttribute('data-script-errors',window.__suwaveErrors.join(' | '));}});
"""
_TAIL_SCRIPT = """
(function(){
function check(){var imgs=document.images,ok=0;
for(var i=0;i<imgs.length;i++){if(imgs[i].complete&&imgs[i].naturalWidth>0){ok++;}}
var b=document.body;b.setAttribute('data-figures-total',String(imgs.length));
b.setAttribute('data-figures-ok',String(ok));
b.setAttribute('data-figures-loaded',ok===imgs.length?'true':'false');
b.setAttribute('data-script-errors',window.__suwaveErrors.join(' | '));}
if(document.readyState==='complete'){check();}else{window.addEventListener('load',check);}
})();
"""
_CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'; "
        "base-uri 'none'; form-action 'none'")


def e(value: Any) -> str:
    """Escape any value for HTML text or attribute."""
    return html.escape("" if value is None else str(value), quote=True)


def _fmt(x: Any, digits: int = 4) -> str:
    if isinstance(x, bool) or x is None:
        return "" if x is None else str(x)
    if isinstance(x, (int, float)):
        if isinstance(x, float) and not math.isfinite(x):
            return ""
        return f"{x:.{digits}g}"
    return str(x)


def _table(headers: Sequence[str], rows: Iterable[Sequence[Any]], num: Sequence[bool] | None = None) -> str:
    num = num or [False] * len(headers)
    out = ["<table><thead><tr>", *(f"<th>{e(h)}</th>" for h in headers), "</tr></thead><tbody>"]
    n = 0
    for row in rows:
        n += 1
        out.append("<tr>")
        for cell, is_num in zip(row, num):
            if isinstance(cell, _Raw):
                out.append(f"<td>{cell.html}</td>")
            else:
                out.append(f'<td class="num">{e(_fmt(cell))}</td>' if is_num else f"<td>{e(_fmt(cell))}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out) if n else '<p class="small">(none)</p>'


class _Raw:
    """Already-escaped HTML for a table cell."""

    def __init__(self, html_text: str) -> None:
        self.html = html_text


def _status(s: str | None) -> _Raw:
    s = s or ""
    return _Raw(f'<span class="{e(s)}">{e(s)}</span>')


def _ci(lo: Any, hi: Any) -> str:
    return f"[{_fmt(lo)}, {_fmt(hi)}]" if lo is not None and hi is not None else ""


def _summary(results: Mapping[str, Any]) -> str:
    summ = results.get("summary", {})
    c = summ.get("counts", {})
    out = ['<h2 id="summary">Summary</h2>']
    lines = summ.get("headline") or []
    status = (f"{c.get('trials', 0)} trials ({c.get('trials_failed', 0)} failed); {c.get('steps', 0)} step results "
              f"({c.get('steps_failed', 0)} failed, {c.get('steps_skipped', 0)} skipped, "
              f"{c.get('steps_cached', 0)} from cache)")
    out.append('<div class="box headline"><p><b>' + e(status) + "</b></p>")
    if lines:
        out.append("<ul>" + "".join(f"<li>{e(s)}</li>" for s in lines) + "</ul>")
    out.append("</div>")

    out.append("<h3>What was fitted</h3>")
    fitted = summ.get("fitted", [])
    pooled = [r for r in fitted if r["scope"] == "pooled"]
    shown = pooled or fitted
    out.append(_table(["kind", "scope", "campaign", "trial", "parameter", "value", "stderr", "95 % interval"],
                      ([r["kind"], r["scope"], r["campaign"], "" if r["scope"] == "pooled" else r["trial"],
                        r["param"], r["value"], r["stderr"], _ci(r["ci95_lo"], r["ci95_hi"])] for r in shown),
                      [False] * 5 + [True, True, False]))
    if pooled and len(fitted) > len(pooled):
        per = [r for r in fitted if r["scope"] != "pooled"]
        out.append(f"<details><summary>Per-trial fits ({len(per)} values)</summary>")
        out.append(_table(["kind", "trial", "parameter", "value", "stderr", "95 % interval"],
                          ([r["kind"], r["trial"], r["param"], r["value"], r["stderr"],
                            _ci(r["ci95_lo"], r["ci95_hi"])] for r in per), [False] * 3 + [True, True, False]))
        out.append("</details>")

    out.append("<h3>Where the models fail</h3>")
    failing = summ.get("failing", [])
    if failing:
        n = summ.get("n_failing", len(failing))
        groups = summ.get("failing_by_phase", [])
        out.append(f'<p class="small">{n} significant finding(s): error well above the noise floor of its '
                   "channel. Per physical phase (the worst channels first; time in the file's clock):</p>")
        out.append(_table(["model", "phase", "trials", "worst channels", "max error / noise", "from [s]", "to [s]"],
                          ([g["kind"], g["phase"], f"{len(g['trials'])} of {g.get('n_trials_of_kind') or '?'}",
                            ", ".join(g["channels"]), g["max_ratio"], g["t_start_s"], g["t_end_s"]]
                           for g in groups), [False] * 4 + [True] * 3))
        out.append(f"<details><summary>The {min(n, 50)} largest findings</summary>")
        out.append(_table(["kind", "trial", "phase", "channel", "from [s]", "to [s]", "RMSE", "noise RMS",
                           "ratio"],
                          ([f["kind"], f["trial"], f["phase"], f["channel"], f["t_start_s"], f["t_end_s"],
                            f["rmse"], f["noise_rms"], f["ratio"]] for f in failing),
                          [False] * 4 + [True] * 5))
        out.append("</details>")
    else:
        ran = any(o.get("step") in ("compare", "diagnose") and o.get("status") == "ok"
                  for o in results.get("steps", []))
        out.append("<p>No significant finding: the models explain the data within the noise.</p>" if ran
                   else '<p class="small">No comparison ran.</p>')

    out.append("<h3>Missing effects</h3>")
    missing = summ.get("missing_effects", [])
    if not missing:
        out.append('<p class="small">No diagnosis ran.</p>')
    for v in missing:
        name = v.get("missing_effect")
        head = e(f"{v['kind']} ({v.get('campaign') or 'campaign'}, {len(v.get('trials', []))} trials): ")
        head += f"missing effect <code>{e(name)}</code>" if name else "no missing effect"
        out.append(f'<div class="box"><p><b>{head}</b></p>')
        if v.get("explanation"):
            out.append(f"<p>{e(v['explanation'])}</p>")
        bits = []
        unit = f" {v['unit']}" if v.get("unit") else ""
        if v.get("rmse_before") is not None:
            bits.append(f"RMSE without it {_fmt(v['rmse_before'])}{unit}")
        if v.get("rmse_after") is not None:
            bits.append(f"with it {_fmt(v['rmse_after'])}{unit}")
        if v.get("reduction_pct") is not None:
            bits.append(f"the error falls by {v['reduction_pct']:.0f} %")
        if v.get("delta_bic") is not None:
            bits.append(f"ΔBIC {_fmt(v['delta_bic'])}")
        if v.get("noise_rms") is not None:
            bits.append(f"noise floor {_fmt(v['noise_rms'])}{unit}")
        if v.get("confidence") is not None:
            bits.append(f"confidence {_fmt(v['confidence'])}")
        if bits:
            out.append(f"<p>{e('; '.join(bits))}.</p>")
        if v.get("params"):
            out.append(_table(["fitted parameter of the effect", "value", "stderr"],
                              ([k, p.get("value"), p.get("stderr")] for k, p in v["params"].items()),
                              [False, True, True]))
        if v.get("ladder"):
            out.append(_table(["ladder step", "RMSE", "BIC"],
                              ([s.get("model"), s.get("rmse"), s.get("bic")] for s in v["ladder"]),
                              [False, True, True]))
        if v.get("discovered"):
            out.append(_table(["discovered term", "depends on", "coefficient", "RMSE"],
                              ([d.get("term"), d.get("depends_on"), d.get("coefficient"), d.get("rmse")]
                               for d in v["discovered"]), [False, False, True, True]))
        out.append("</div>")
    return "".join(out)


def _figures_html(figs: Sequence[Mapping[str, Any]]) -> str:
    out = []
    for f in figs:
        alt = f"{f['title']} ({', '.join(f.get('trials', []))})"
        out.append(f'<figure><img alt="{e(alt)}" src="data:image/png;base64,{e(f["png"])}">'
                   f"<figcaption>{e(alt)}</figcaption></figure>")
    return "".join(out)


def _step_block(o: Mapping[str, Any], figs: Sequence[Mapping[str, Any]]) -> str:
    from .summary import param_rows

    who = "all trials of " + (o.get("campaign_name") or "the campaign") if o["scope"] == "pooled" \
        else ", ".join(o.get("trials", []))
    out = [f'<div class="box"><h4>{e(o["step"])} ({e(o["scope"])}): {e(who)} '
           f'<span class="{e(o["status"])}">[{e(o["status"])}{" (cached)" if o.get("cached") else ""}]</span></h4>']
    if o.get("error"):
        out.append(f'<p class="{e(o["status"])}">{e(o["error"].get("type"))}: {e(o["error"].get("message"))}</p>')
    rows = param_rows(o, ("logs",) if o["scope"] == "pooled" and o["kind"] == "thrust" else ())
    params = [r for r in rows if r["quantity"] == "parameter"]
    errors = [r for r in rows if r["quantity"] == "error"]
    if params:
        out.append(_table(["parameter", "where", "value", "stderr", "95 % interval"],
                          ([r["param"], r["path"], r["value"], r["stderr"], _ci(r["ci95_lo"], r["ci95_hi"])]
                           for r in params[:60]), [False, False, True, True, False]))
    if errors:
        out.append(f"<details><summary>Errors ({len(errors)})</summary>")
        out.append(_table(["error", "where", "value"], ([r["param"], r["path"], r["value"]] for r in errors[:200]),
                          [False, False, True]))
        out.append("</details>")
    out.append(_figures_html(figs))
    out.append("</div>")
    return "".join(out)


def _kind_section(kind: str, results: Mapping[str, Any], figures: Sequence[Mapping[str, Any]]) -> str:
    trials = [t for t in results.get("trials", []) if t.get("kind") == kind]
    steps = [o for o in results.get("steps", []) if o.get("kind") == kind]
    if not trials and not steps:
        return ""
    out = [f'<h2 id="{e(kind)}">{e(kind.capitalize())} trials</h2>']
    names = sorted({s for t in trials for s in t.get("steps", {})})
    out.append(_table(["trial", "file", "notes", *names],
                      ([t["name"], t["file"].rsplit("/", 1)[-1], t.get("notes", ""),
                        *(_status(t.get("steps", {}).get(n)) for n in names)] for t in trials)))
    order = {"fit": 0, "compare": 1, "diagnose": 2}
    steps = sorted(steps, key=lambda o: (order.get(o["step"], 9), o["scope"] != "pooled", o.get("trials", [])))
    for name in dict.fromkeys(o["step"] for o in steps):
        group = [o for o in steps if o["step"] == name]
        per_trial = [o for o in group if o["scope"] == "trial"]
        for o in group:
            if o["scope"] == "trial" and o is per_trial[0]:  # many trials: folded, open when few
                out.append(f"<details{' open' if len(per_trial) <= 6 else ''}><summary>{e(name)} per trial "
                           f"({len(per_trial)} trials)</summary>")
            mine = [f for f in figures if f.get("kind") == kind and f.get("step") == o["step"]
                    and f.get("scope") == o["scope"] and list(f.get("trials", [])) == list(o.get("trials", []))]
            out.append(_step_block(dict(o, campaign_name=str(o.get("campaign", "")).rsplit("/", 1)[-1]), mine))
            if o["scope"] == "trial" and o is per_trial[-1]:
                out.append("</details>")
    return "".join(out)


def _validation(results: Mapping[str, Any]) -> str:
    steps = [o for o in results.get("steps", []) if o.get("step") == "validate"]
    if not steps:
        return ""
    out = ['<h2 id="validation">Validation</h2>']
    v = (results.get("summary") or {}).get("validation")
    if v is None:
        err = steps[0].get("error") or {}
        out.append(f'<p class="failed">validation did not run: {e(err.get("type"))}: {e(err.get("message"))}</p>')
        return "".join(out)
    counts = ", ".join(f"{n} {k}" for k, n in (v.get("counts") or {}).items())
    verdict = "passed" if v.get("passed") else "failed"
    out.append(f'<p><span class="{"ok" if v.get("passed") else "failed"}">{e(verdict)}</span> '
               f"(exit code {e(v.get('exit_code'))}; {e(counts)}).</p>")
    if v.get("problems"):
        out.append(_table(["file", "check", "status", "message"],
                          ([str(f.get("file", "")).rsplit("/", 1)[-1], f.get("check"), _status(f.get("status")),
                            f.get("message")] for f in v["problems"])))
    return "".join(out)


def _failures(results: Mapping[str, Any]) -> str:
    fails = results.get("failures", [])
    out = ['<h2 id="failures">Failures</h2>']
    if not fails:
        out.append("<p>None: every trial and step completed.</p>")
        return "".join(out)
    out.append('<div class="box err">')
    out.append(_table(["kind", "step", "trial", "file", "error"],
                      ([f.get("kind"), f.get("step"), f.get("trial"), f.get("file"),
                        f"{(f.get('error') or {}).get('type')}: {(f.get('error') or {}).get('message')}"]
                       for f in fails)))
    out.append("</div>")
    return "".join(out)


def _provenance(results: Mapping[str, Any]) -> str:
    prov = results.get("provenance", {})
    run = results.get("run", {})
    pipe = results.get("pipeline", {})
    out = ['<h2 id="provenance">Provenance</h2>']
    out.append(_table(["", ""], [
        ["pipeline file", pipe.get("file")], ["pipeline sha256", prov.get("pipeline_sha256")],
        ["package version", prov.get("package_version")], ["python", run.get("python")],
        ["run id", run.get("id")], ["date (UTC)", prov.get("date_utc")],
        ["elapsed [s]", run.get("elapsed_s")],
        ["workers", f"{run.get('workers')} ({run.get('scheduler')})"],
        ["cache", f"{(run.get('cache') or {}).get('hits', 0)} hits, {(run.get('cache') or {}).get('misses', 0)} "
                  f"computed{' (--force)' if run.get('forced') else ''}"],
    ]))
    out.append(_table(["input file", "role", "sha256"],
                      ([p.get("path"), p.get("role"), _Raw(f'<span class="mono">{e(p.get("sha256"))}</span>')]
                       for p in prov.get("inputs", []))))
    return "".join(out)


def render_report(results: Mapping[str, Any], figures: Sequence[Mapping[str, Any]] = ()) -> str:
    """The HTML page of a run.

    Parameters
    ----------
    results : mapping
        The ``results.json`` document of the run (with its ``summary``).
    figures : sequence of mapping
        ``{"title", "png" (base64), "kind", "step", "scope", "trials"}`` per figure.
    """
    pipe = results.get("pipeline", {})
    run = results.get("run", {})
    title = pipe.get("title") or pipe.get("name") or "suwave report"
    nav = " · ".join(f'<a href="#{k}">{k}</a>' for k in ("summary", *report_order(), "validation", "failures",
                                                                "provenance"))
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{e(title)}</title><style>{_CSS}</style><script>{_HEAD_SCRIPT}</script></head>",
        '<body data-figures-loaded="pending" data-script-errors="">',
        f"<h1>{e(title)}</h1>",
        f'<p class="sub">pipeline <code>{e(pipe.get("name"))}</code> · run {e(run.get("id"))} · '
        f'{e(run.get("started_utc"))} · suwave-analysis {e(run.get("package_version"))}</p>',
        f"<p class=\"small\">{e(pipe.get('description', ''))}</p>" if pipe.get("description") else "",
        f"<nav>{nav}</nav>",
        _summary(results),
        *(_kind_section(k, results, figures) for k in report_order()),
        _validation(results),
        _failures(results), _provenance(results),
        f"<script>{_TAIL_SCRIPT}</script></body></html>",
    ]
    return "\n".join(p for p in parts if p)
