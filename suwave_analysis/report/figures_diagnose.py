"""Figures of a diagnosis: the ladder (rmse per rung against the noise floor) and the candidates' delta BIC.

Each function takes a :class:`~suwave_analysis.compare.diagnose.DiagnosisReport` (or its ``to_dict()``)
and returns a :class:`matplotlib.figure.Figure` (Agg canvas, no pyplot state).
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any, Mapping

from matplotlib.figure import Figure

from .canvas import new_figure

__all__ = ["ladder_figure", "candidates_figure", "save_figures"]


def _dict(report: Any) -> dict[str, Any]:
    return report if isinstance(report, dict) else report.to_dict()


def ladder_figure(report: Any) -> Figure | None:
    """Bar chart of the ladder: the RMSE of base, base + best effect, ... with the noise floor as a line.

    ``report`` is a :class:`~suwave_analysis.compare.diagnose.DiagnosisReport` or its ``to_dict()`` (the
    ``suwave diagnose --json`` contract: ``ladder`` rungs with ``rmse``, ``bic`` and ``effects`` or
    ``model``; ``noise_rms``, ``unit``, ``verdict``). Rungs without a finite RMSE are left out; None when
    none is left.
    """
    d = _dict(report)
    steps = [s for s in d.get("ladder") or [] if isinstance(s, Mapping) and isinstance(s.get("rmse"), (int, float))
             and math.isfinite(s["rmse"])]
    if not steps:
        return None
    fig = new_figure(7.0, 3.6)
    ax = fig.add_subplot(1, 1, 1)
    labels = [textwrap.fill("base" if i == 0 else ("+ " + s["effects"][-1]) if s.get("effects")
                            else str(s.get("model", i)), 24) for i, s in enumerate(steps)]
    vals = [float(s["rmse"]) for s in steps]
    bars = ax.bar(range(len(vals)), vals, color=["0.6"] + ["tab:blue"] * (len(vals) - 1))
    noise = d.get("noise_rms")
    if isinstance(noise, (int, float)) and math.isfinite(noise) and noise > 0:
        ax.axhline(noise, color="tab:red", ls="--", lw=1, label="noise floor")
        ax.legend(loc="upper right", fontsize=8)
    for b, s in zip(bars, steps):
        if isinstance(s.get("bic"), (int, float)) and math.isfinite(s["bic"]):
            ax.annotate(f"BIC {s['bic']:.0f}", (b.get_x() + b.get_width() / 2, b.get_height()),
                        ha="center", va="bottom", fontsize=8)
    ax.set_xticks(range(len(vals)), labels, rotation=15)
    ax.set_ylabel(f"rmse [{d.get('unit') or 'SI unit of the channel'}]")
    paid = [t for t in d.get("discovered") or [] if t.get("significant")]
    v = (d.get("verdict") or {}).get("missing_effect")
    verdict = v or (f"no catalogue effect; discovered {paid[0]['term']}" if paid else "no missing effect")
    ax.set_title(textwrap.shorten(f"{d.get('model', '')}: the ladder (verdict: {verdict})", 90))
    return fig


def candidates_figure(report: Any) -> Figure:
    """Horizontal bars of each candidate's delta BIC (refitted; screened ones hatched), significant in colour."""
    d = _dict(report)
    cands = [c for c in d["candidates"] if c["delta_bic"] is not None and math.isfinite(c["delta_bic"])]
    fig = new_figure(7.0, 0.6 + 0.32 * max(len(cands), 1))
    ax = fig.add_subplot(1, 1, 1)
    names = [c["effect"] for c in cands]
    vals = [c["delta_bic"] for c in cands]
    colors = ["tab:green" if c["significant"] else "0.65" for c in cands]
    bars = ax.barh(range(len(vals)), vals, color=colors)
    for b, c in zip(bars, cands):
        if not c.get("refitted", True):
            b.set_hatch("//")
            b.set_alpha(0.6)
    ax.axvline(-10.0, color="tab:red", ls="--", lw=1, label="threshold -10")
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_yticks(range(len(vals)), names)
    ax.invert_yaxis()
    ax.set_xscale("symlog", linthresh=10.0)
    ax.set_xlabel("delta BIC vs base (n_eff; < -10 and significant = green; hatched = screened only)")
    ax.legend(loc="lower right", fontsize=8)
    return fig


def save_figures(report: Any, out_dir: str | Path) -> list[Path]:
    """Write ``ladder.png`` and ``candidates.png`` to ``out_dir``; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in (("ladder", ladder_figure), ("candidates", candidates_figure)):
        p = out / f"diagnose_{name}.png"
        make(report).savefig(p, dpi=110)
        paths.append(p)
    return paths
