"""Figures of a diagnosis: the ladder (rmse per rung against the noise floor) and the candidates' delta BIC.

Each function takes a :class:`~suwave_analysis.compare.diagnose.DiagnosisReport` (or its ``to_dict()``)
and returns a :class:`matplotlib.figure.Figure` (Agg canvas, no pyplot state).
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["ladder_figure", "candidates_figure", "save_figures"]


def _dict(report: Any) -> dict[str, Any]:
    return report if isinstance(report, dict) else report.to_dict()


def ladder_figure(report: Any) -> Figure:
    """Bar chart of the ladder: rmse of base, base + best effect, ... with the noise floor as a line."""
    d = _dict(report)
    steps = d["ladder"]
    fig = Figure(figsize=(7.0, 3.6), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    labels = ["base"] + [textwrap.fill("+ " + s["effects"][-1], 24) for s in steps[1:]]
    vals = [s["rmse"] for s in steps]
    bars = ax.bar(range(len(vals)), vals, color=["0.6"] + ["tab:blue"] * (len(vals) - 1))
    ax.axhline(d["noise_rms"], color="tab:red", ls="--", lw=1, label="noise floor")
    for b, s in zip(bars, steps):
        ax.annotate(f"BIC {s['bic']:.0f}", (b.get_x() + b.get_width() / 2, b.get_height()),
                    ha="center", va="bottom", fontsize=8)
    ax.set_xticks(range(len(vals)), labels, rotation=15)
    ax.set_ylabel(f"rmse [{d.get('unit', '')}]")
    paid = [t for t in d.get("discovered", []) if t.get("significant")]
    verdict = d["verdict"]["missing_effect"] or (f"no catalogue effect; discovered {paid[0]['term']}" if paid
                                                  else "no missing effect")
    ax.set_title(textwrap.shorten(f"{d['model']}: the ladder (verdict: {verdict})", 90))
    ax.legend(loc="upper right", fontsize=8)
    return fig


def candidates_figure(report: Any) -> Figure:
    """Horizontal bars of each candidate's delta BIC (refitted; screened ones hatched), significant in colour."""
    d = _dict(report)
    cands = [c for c in d["candidates"] if c["delta_bic"] is not None and math.isfinite(c["delta_bic"])]
    fig = Figure(figsize=(7.0, 0.6 + 0.32 * max(len(cands), 1)), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    names = [c["effect"] for c in cands]
    vals = [c["delta_bic"] for c in cands]
    colors = ["tab:green" if c["significant"] else "0.65" for c in cands]
    bars = ax.barh(range(len(vals)), vals, color=colors)
    for b, c in zip(bars, cands):
        if not c["refitted"]:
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
