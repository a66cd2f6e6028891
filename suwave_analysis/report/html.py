"""The pipeline report: one self-contained, offline HTML page from a run's results and figure specs.

The page needs no network and no server: the Bokeh core script is inline once, every figure is a Bokeh
JSON document embedded when it nears the viewport (:mod:`.interactive`), styles are inline and a
Content-Security-Policy forbids anything else. Every string that comes from data (file names, notes,
error messages, parameter names) goes through :func:`html.escape`; figure JSON is escaped for
``<script>`` (:func:`~.interactive.json_for_script`).

Layout: a summary (what was fitted, with units and uncertainty; where the *base* models fail; which
effect is missing), then one section per trial kind that opens with its story (the diagnosis before
and after, the effect's physics, equation and parameters), then its fits (the paper's figures with our
fit on top) and the per-trial comparisons; validation, failures and provenance last. Tables are
:mod:`.tables` rows for people; the findings table sorts by any column (click its header).

``<body>`` carries ``data-figures-total``, ``data-figures-ok``, ``data-figures-loaded`` and
``data-script-errors`` for automated checks (see :data:`~.interactive.EMBED_SCRIPT`).
"""

from __future__ import annotations

import html
from typing import Any, Mapping, Sequence

from ..kinds.registry import report_order
from . import tables as T
from .html_parts import (CSS, CSP, HEAD_SCRIPT, SORT_SCRIPT, equation_html, fmt, param_table, raw, sortable,
                         table, unit_text)

__all__ = ["render_report"]



def e(value: Any) -> str:
    """Escape any value for HTML text or attribute."""
    return html.escape("" if value is None else str(value), quote=True)


class _Figures:
    """The figure specs of a run, their Bokeh documents and the HTML that embeds them."""

    def __init__(self, specs: Sequence[Mapping[str, Any]]) -> None:
        from .interactive import bokeh_layout
        from bokeh.embed import json_item

        self.specs = [s for s in specs if s.get("panels")]
        self.items = {id(s): json_item(bokeh_layout(s)) for s in self.specs}  # two campaigns may share an id
        self.used: set[str] = set()

    def select(self, kind: str, step: str, scope: str | None = None, trials: Sequence[str] | None = None
               ) -> list[Mapping[str, Any]]:
        return [s for s in self.specs if s.get("kind") == kind and s.get("step") == step
                and (scope is None or s.get("scope") == scope)
                and (trials is None or list(s.get("trials", [])) == list(trials))]

    def html(self, spec: Mapping[str, Any]) -> str:
        from .interactive import embed_html

        uid = spec["id"]
        n = 2
        while uid in self.used:  # the same id twice (two campaigns): keep the page's ids unique
            uid, n = f"{spec['id']}-{n}", n + 1
        self.used.add(uid)
        height = sum(int(p.get("height", 220)) + 30 for p in spec["panels"])
        notes = "".join(f'<p class="note">{e(n)}</p>' for n in spec.get("notes", []))
        tab = spec.get("table")
        rows = table(tab["headers"], tab["rows"]) if tab else ""
        return (f'<figure class="ifig"><div class="ftitle">{e(spec["title"])}</div>'
                f"{embed_html(uid, self.items[id(spec)], height)}"
                f"<figcaption>{e(spec.get('caption', ''))}</figcaption>{notes}{rows}</figure>")


def _fitted_rows(results: Mapping[str, Any], pooled_only: bool) -> list[dict[str, Any]]:
    rows = []
    for o in results.get("steps", []):
        if o.get("status") == "ok" and o["step"] == "fit" and (o["scope"] == "pooled") == pooled_only:
            for r in T.step_params(o):
                rows.append(dict(r, kind=o["kind"]))
    return rows


def _summary(results: Mapping[str, Any]) -> str:
    summ = results.get("summary", {})
    c = summ.get("counts", {})
    out = ['<h2 id="summary">Summary</h2>']
    status = (f"{c.get('trials', 0)} trials ({c.get('trials_failed', 0)} failed); {c.get('steps', 0)} step results "
              f"({c.get('steps_failed', 0)} failed, {c.get('steps_skipped', 0)} skipped, "
              f"{c.get('steps_cached', 0)} from cache)")
    out.append('<div class="box headline"><p><b>' + e(status) + "</b></p>")
    if summ.get("headline"):
        out.append("<ul>" + "".join(f"<li>{e(s)}</li>" for s in summ["headline"]) + "</ul>")
    out.append("</div>")
    flags = summ.get("flags") or []
    if flags:  # results that are not estimates, before anything else
        out.append('<h3 id="flags">Flags</h3><div class="box err">')
        out.append(table(["kind", "step", "trial", "flag"], ([f["kind"], f["step"], f["trial"], f["flag"]]
                                                             for f in flags), [False] * 4))
        out.append("</div>")

    out.append("<h3>What was fitted</h3>")
    pooled = _fitted_rows(results, True)
    effects = [dict(r, kind=v["kind"]) for v in summ.get("missing_effects", []) if v.get("missing_effect")
               for r in T.effect_params(v["kind"], {"effect": v["missing_effect"], "params": v.get("params")})]
    out.append(param_table(pooled + effects, extra=("kind",)) if pooled or effects
               else '<p class="small">No fit ran.</p>')
    per = _fitted_rows(results, False)
    if per:
        out.append(f"<details><summary>Per-trial fits ({len(per)} values)</summary>"
                   f"{param_table(per, extra=('kind', 'trial'))}</details>")
    out.append(_failing(results))
    out.append("<h3>Missing effects</h3>")
    missing = summ.get("missing_effects", [])
    if not missing:
        out.append('<p class="small">No diagnosis ran.</p>')
    else:
        items = []
        for v in missing:
            name = v.get("missing_effect")
            what = (f'missing effect <a href="#story-{e(v["kind"])}"><code>{e(name)}</code></a>' if name
                    else "no missing effect found")
            bits = [] if v.get("reduction_pct") is None else [f"the error falls by {v['reduction_pct']:.0f} %"]
            items.append(f"<li><b>{e(v['kind'])}</b> ({len(v.get('trials', []))} trials): {what}"
                         f"{e(': ' + bits[0]) if bits else ''}</li>")
        out.append("<ul>" + "".join(items) + "</ul>")
    return "".join(out)


def _failing(results: Mapping[str, Any]) -> str:
    summ = results.get("summary", {})
    steps = results.get("steps", [])
    with_effects = sorted({k for o in steps if o.get("step") == "compare" and o.get("status") == "ok"
                           for k in [o["kind"]] if (o.get("result") or {}).get("effects")})
    out = ["<h3>Where the base models fail</h3>"]
    rows = T.finding_rows(steps)
    ran = any(o.get("step") in ("compare", "diagnose") and o.get("status") == "ok" for o in steps)
    if not rows:
        out.append("<p>No significant finding: the models explain the data within the noise.</p>" if ran
                   else '<p class="small">No comparison ran.</p>')
        return "".join(out)
    note = ("These findings are those of the <b>base model</b> (docs/model.md without added effects), as the "
            "compare step ran it" + (f" (with effects for {e(', '.join(with_effects))})" if with_effects else "")
            + "; each kind's section shows what the missing effect changes. A finding is a channel and phase "
            "whose error is well above the channel's noise floor.")
    out.append(f'<p class="small">{note}</p>')
    groups = summ.get("failing_by_phase", [])
    out.append(table(["model", "phase", "trials", "worst channels", "max error / noise", "from [s]", "to [s]"],
                     ([g["kind"], g["phase"], f"{len(g['trials'])} of {g.get('n_trials_of_kind') or '?'}",
                       ", ".join(g["channels"]), g["max_ratio"], g["t_start_s"], g["t_end_s"]] for g in groups),
                     [False] * 4 + [True] * 3))
    out.append(f"<details><summary>All {len(rows)} findings (sortable: click a column)</summary>")
    out.append(sortable(["kind", "trial", "channel", "phase", "window (file clock) [s]", "error / noise", "RMSE",
                         "unit"],
                        ([f["kind"], f["trial"], f["channel"], f["phase"],
                          (f"{fmt(f['t_start_s'])} – {fmt(f['t_end_s'])}", f["t_start_s"]), f["ratio"], f["rmse"],
                          unit_text(f["unit"])] for f in rows), [False] * 5 + [True, True, False]))
    out.append("</details>")
    return "".join(out)


def _verdict(kind: str, results: Mapping[str, Any]) -> Mapping[str, Any] | None:
    for v in (results.get("summary") or {}).get("missing_effects", []):
        if v.get("kind") == kind:
            return v
    return None


def _diagnosis_result(kind: str, results: Mapping[str, Any]) -> Mapping[str, Any]:
    for o in results.get("steps", []):
        if o.get("kind") == kind and o.get("step") == "diagnose" and o.get("status") == "ok":
            return o.get("result") or {}
    return {}


def _story(kind: str, results: Mapping[str, Any], figs: _Figures) -> str:
    v = _verdict(kind, results)
    if v is None:
        return ""
    res = _diagnosis_result(kind, results)
    name = v.get("missing_effect")
    out = [f'<div class="box story" id="story-{e(kind)}">']
    unit = unit_text(v.get("unit"))
    if name:
        cand = next((c for c in res.get("candidates", []) if c.get("effect") == name), {})
        out.append(f"<h3>The diagnosis: the {e(kind)} model is missing <code>{e(name)}</code></h3>")
        if cand.get("description"):
            out.append(f"<p><b>Physics:</b> {e(cand['description'])}</p>")
        eq = _equation(kind, name)
        if eq:
            out.append(f'<p class="eq"><b>Equation:</b> {eq}</p>')
        bits = []
        if v.get("rmse_before") is not None and v.get("rmse_after") is not None:
            bits.append(f"RMSE {fmt(v['rmse_before'])} {unit} with the base model, {fmt(v['rmse_after'])} {unit} "
                        f"with {name}")
        if v.get("noise_rms") is not None:
            bits.append(f"noise floor {fmt(v['noise_rms'])} {unit}")
        if v.get("reduction_pct") is not None:
            bits.append(f"the error falls by {v['reduction_pct']:.0f} %")
        if v.get("delta_bic") is not None:
            bits.append(f"ΔBIC {fmt(v['delta_bic'])}")
        out.append(f"<p>{e('; '.join(bits))}.</p>")
        params = param_table(T.effect_params(kind, cand or {"effect": name, "params": v.get("params")}))
    else:
        params = ""
        out.append(f"<h3>The diagnosis: no missing effect found for the {e(kind)} model</h3>")
        if v.get("explanation"):
            out.append(f"<p>{e(v['explanation'])}</p>")
    specs = figs.select(kind, "diagnose")
    stories = [s for s in specs if "-story-" in s["id"]]
    if stories:  # the picture first: before, after and the residuals, above the fold
        out.append(figs.html(stories[0]))
    out.append(params)
    if len(stories) > 1:
        out.append(f"<details><summary>The other {len(stories) - 1} trials, before and after</summary>"
                   + "".join(figs.html(s) for s in stories[1:]) + "</details>")
    out.extend(figs.html(s) for s in specs if "-story-" not in s["id"])
    ladder = [s for s in v.get("ladder") or [] if isinstance(s, Mapping)]
    if len(ladder) > 1:  # a one-rung ladder says nothing the sentence above does not
        out.append(table(["ladder rung", f"RMSE [{unit}]", "error / noise", "ΔBIC vs previous rung"],
                         ([s.get("model"), s.get("rmse"), s.get("rms_over_noise"), s.get("delta_bic")]
                          for s in ladder), [False, True, True, True]))
    cands = [c for c in res.get("candidates", []) if isinstance(c, Mapping)]
    if cands:
        out.append(f"<details><summary>All {len(cands)} candidate effects</summary>")
        out.append(sortable(["effect", "category", "ΔBIC", f"RMSE [{unit}]", "significant", "why not"],
                            ([c.get("effect"), c.get("kind"), c.get("delta_bic"), c.get("rmse"),
                              "yes" if c.get("significant") else "no", "; ".join(c.get("reasons") or [])]
                             for c in cands), [False, False, True, True, False, False]))
        out.append("</details>")
    out.append("</div>")
    return "".join(out)


def _equation(kind: str, effect: str) -> str:
    try:
        from ..models.effects import load_effect

        return equation_html(getattr(load_effect(effect, kind), "equation", "") or "")
    except Exception:  # noqa: BLE001 - not a catalogue effect: no equation to show
        return ""


def _trials_table(kind: str, results: Mapping[str, Any]) -> str:
    trials = [t for t in results.get("trials", []) if t.get("kind") == kind]
    names = sorted({s for t in trials for s in t.get("steps", {})})
    return table(["trial", "file", "notes", *names],
                 ([t["name"], t["file"].rsplit("/", 1)[-1], t.get("notes", ""),
                   *(raw(f'<span class="{e(t.get("steps", {}).get(n))}">{e(t.get("steps", {}).get(n))}</span>')
                     for n in names)] for t in trials))


def _step_error(o: Mapping[str, Any]) -> str:
    err = o.get("error") or {}
    return (f'<p class="{e(o["status"])}">{e(o["step"])} ({e(", ".join(o.get("trials", [])))}): '
            f'{e(err.get("type"))}: {e(err.get("message"))}</p>') if o.get("status") != "ok" else ""


def _kind_section(kind: str, results: Mapping[str, Any], figs: _Figures) -> str:
    trials = [t for t in results.get("trials", []) if t.get("kind") == kind]
    steps = [o for o in results.get("steps", []) if o.get("kind") == kind]
    if not trials and not steps:
        return ""
    out = [f'<h2 id="{e(kind)}">{e(kind.capitalize())} trials</h2>', _story(kind, results, figs)]
    out.append(f"<details><summary>The {len(trials)} trials and their steps</summary>"
               f"{_trials_table(kind, results)}</details>")
    out.extend(_step_error(o) for o in steps)
    fits = [o for o in steps if o["step"] == "fit" and o.get("status") == "ok"]
    pooled = [o for o in fits if o["scope"] == "pooled"]
    for o in pooled:
        out.append(f"<h3>Fit over {len(o.get('trials', []))} trials</h3>")
        out.append(param_table(T.step_params(o)))
        out.extend(figs.html(s) for s in figs.select(kind, "fit", "pooled", o.get("trials")))
    compares = [o for o in steps if o["step"] == "compare" and o.get("status") == "ok"]
    per_fit = {tuple(o["trials"]): o for o in fits if o["scope"] == "trial"}
    if compares or per_fit:
        out.append("<h3>Per trial: model vs measurement</h3>")
    for o in compares or per_fit.values():
        tname = ", ".join(o["trials"])
        body = []
        fo = per_fit.get(tuple(o["trials"]))
        body.extend(figs.html(s) for s in figs.select(kind, "fit", "trial", o["trials"]))
        if o["step"] == "compare":
            body.extend(figs.html(s) for s in figs.select(kind, "compare", "trial", o["trials"]))
            for t in (o.get("result") or {}).get("trials", []):
                body.append(table(["channel", "unit", "RMSE", "noise floor", "error / noise", "fit"],
                                  ([r["channel"], unit_text(r["unit"]), r["rmse"], r["noise"], r["ratio"], r["fit"]]
                                   for r in T.channel_rows(t)), [False, False, True, True, True, False]))
            rows = T.step_params(o) + (T.step_params(fo) if fo else [])
        else:
            rows = T.step_params(o)
        if rows:
            body.append(param_table(rows, extra=("role",)))
        out.append(f"<details><summary>{e(tname)}</summary>{''.join(body)}</details>")
    return "".join(out)


def _logs(results: Mapping[str, Any], figs: _Figures) -> str:
    """Every segmented flight log: its timeline with each segment, used or refused (with the reason)."""
    specs = [s for s in figs.specs if s.get("step") == "segments"]
    if not specs and not results.get("logs"):
        return ""
    out = ['<h2 id="logs">Flight logs</h2>']
    for lg in results.get("logs", []):
        n_used = sum(1 for s in lg.get("segments", []) if s.get("status") == "used")
        out.append(f"<p>{e(lg.get('log'))} ({e(str(lg.get('file', '')).rsplit('/', 1)[-1])}): "
                   f"{len(lg.get('segments', []))} segment(s), {n_used} used"
                   + (f"; refused: {e(lg['refusal'])}" if lg.get("refusal") else "") + "</p>")
    out.extend(figs.html(s) for s in specs)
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
        out.append(table(["file", "check", "status", "message"],
                         ([str(f.get("file", "")).rsplit("/", 1)[-1], f.get("check"),
                           raw(f'<span class="{e(f.get("status"))}">{e(f.get("status"))}</span>'), f.get("message")]
                          for f in v["problems"])))
    return "".join(out)


def _failures(results: Mapping[str, Any]) -> str:
    fails = results.get("failures", [])
    out = ['<h2 id="failures">Failures</h2>']
    if not fails:
        return "".join(out) + "<p>None: every trial and step completed.</p>"
    out.append('<div class="box err">')
    out.append(table(["kind", "step", "trial", "file", "error"],
                     ([f.get("kind"), f.get("step"), f.get("trial"), str(f.get("file") or "").rsplit("/", 1)[-1],
                       f"{(f.get('error') or {}).get('type')}: {(f.get('error') or {}).get('message')}"]
                      for f in fails)))
    return "".join(out) + "</div>"


def _provenance(results: Mapping[str, Any]) -> str:
    prov, run, pipe = results.get("provenance", {}), results.get("run", {}), results.get("pipeline", {})
    cache = run.get("cache") or {}
    out = ['<h2 id="provenance">Provenance</h2>', table(["", ""], [
        ["pipeline file", pipe.get("file")], ["pipeline sha256", prov.get("pipeline_sha256")],
        ["package version", prov.get("package_version")], ["python", run.get("python")],
        ["run id", run.get("id")], ["date (UTC)", prov.get("date_utc")], ["elapsed [s]", run.get("elapsed_s")],
        ["workers", f"{run.get('workers')} ({run.get('scheduler')})"],
        ["cache", f"{cache.get('hits', 0)} hits, {cache.get('misses', 0)} computed"
                  f"{' (--force)' if run.get('forced') else ''}"]])]
    out.append(table(["input file", "role", "sha256"],
                     ([p.get("path"), p.get("role"), raw(f'<span class="mono">{e(p.get("sha256"))}</span>')]
                      for p in prov.get("inputs", []))))
    return "".join(out)


def render_report(results: Mapping[str, Any], figures: Sequence[Mapping[str, Any]] = ()) -> str:
    """The HTML page of a run.

    Parameters
    ----------
    results : mapping
        The ``results.json`` document of the run (with its ``summary``).
    figures : sequence of mapping
        Figure specs (:mod:`.specs`) with the ``kind``, ``step``, ``scope`` and ``trials`` of their step.

    Returns
    -------
    str
        The page's HTML.
    """
    from .interactive import EMBED_SCRIPT, bokeh_js

    pipe, run = results.get("pipeline", {}), results.get("run", {})
    figs = _Figures(figures)
    title = pipe.get("title") or pipe.get("name") or "suwave report"
    sections = ("summary", *report_order(), *(("logs",) if results.get("logs") else ()), "validation", "failures",
                "provenance")
    nav = " · ".join(f'<a href="#{k}">{k}</a>' for k in sections)
    body = [_summary(results), *(_kind_section(k, results, figs) for k in report_order()), _logs(results, figs),
            _validation(results),
            _failures(results), _provenance(results)]
    js = bokeh_js() if figs.specs else ""
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{CSP}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{e(title)}</title><style>{CSS}</style><script>{HEAD_SCRIPT}</script></head>",
        '<body data-figures-loaded="pending" data-script-errors="">',
        f"<h1>{e(title)}</h1>",
        f'<p class="sub">pipeline <code>{e(pipe.get("name"))}</code> · run {e(run.get("id"))} · '
        f'{e(run.get("started_utc"))} · suwave-analysis {e(run.get("package_version"))}</p>',
        f"<p class=\"small\">{e(pipe.get('description', ''))}</p>" if pipe.get("description") else "",
        f"<nav>{nav}</nav>", *body,
        f"<script>{js}</script>" if js else "",
        f"<script>{SORT_SCRIPT}{EMBED_SCRIPT}</script></body></html>",
    ]
    return "\n".join(p for p in parts if p)
