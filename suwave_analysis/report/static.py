"""Static figures: figure specs (:mod:`.specs`) drawn with matplotlib as PNG or SVG (papers, e-mail).

The paper's style: white background, serif text, thin lines, measured data as dots, models as lines
(the base model dashed), shaded failing windows, the noise band in grey. Full-resolution series are
drawn (no decimation). Each figure is a :class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot
state); :func:`write_static` writes every spec to ``<dir>/<id>.<fmt>``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .specs import display_scale

__all__ = ["static_figure", "write_static"]

_RC = {"font.family": "serif", "font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 7,
       "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.grid": True, "grid.alpha": 0.3}


def _unit(u: str) -> str:
    return "" if u in ("", "1") else f" [{u}]"


def static_figure(spec: Mapping[str, Any]) -> Any:
    """The spec as a matplotlib Figure (one row per panel, shared x axis)."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    panels = spec.get("panels", [])
    with matplotlib.rc_context(_RC):
        heights = [max(float(p.get("height", 220)) / 100.0, 1.2) for p in panels] or [2.0]
        fig = Figure(figsize=(7.0, 0.5 + sum(heights) * 0.8), layout="constrained")
        FigureCanvasAgg(fig)
        axes = np.atleast_1d(fig.subplots(len(panels) or 1, 1, sharex=True, squeeze=False,
                                          height_ratios=heights)[:, 0])
        fx, ux = display_scale(spec.get("x_unit", ""))
        for ax, p in zip(axes, panels):
            fy, uy = display_scale(p.get("unit", ""))
            for s in p.get("spans", []):
                ax.axvspan(s["x0"] * fx, s["x1"] * fx, color=s.get("color") or "tab:red",
                           alpha=float(s.get("alpha", 0.12)), lw=0)
                if s.get("label") and ax is axes[0]:  # labelled spans (a log's segments): named once, on top
                    ax.annotate(s["label"], (0.5 * (s["x0"] + s["x1"]) * fx, 1.0), xycoords=("data", "axes fraction"),
                                ha="center", va="bottom", fontsize=6, rotation=90 if len(p["spans"]) > 6 else 0,
                                color=s.get("color") or "tab:red")
            for b in p.get("bands", []):
                ax.axhspan(b["y0"] * fy, b["y1"] * fy, color="0.6", alpha=0.3, lw=0, label=b.get("label"))
            for v in p.get("vlines", []):
                ax.axvline(v["x"] * fx, color="0.5", lw=0.6, ls=":")
            for h in p.get("hlines", []):
                ax.axhline(h["y"] * fy, color=h.get("color") or "tab:red", lw=0.8, ls="--", label=h.get("label"))
            for s in p.get("series", []):
                x = np.array([np.nan if v is None else v for v in s["x"]], float) * fx
                y = np.array([np.nan if v is None else v for v in s["y"]], float) * fy
                if s["style"] == "dots":
                    ax.plot(x, y, ".", ms=2.5, color=s.get("color"), label=s["name"])
                else:
                    ax.plot(x, y, "--" if s["style"] == "dash" else "-", lw=min(s.get("width", 1.5), 1.5) * 0.7,
                            color=s.get("color"), label=s["name"])
            ax.set_ylabel(f"{p.get('y_label', '')}{_unit(uy)}")
            if p.get("title"):
                ax.set_title(p["title"])
            if p.get("series"):
                ax.legend(loc="best", frameon=False)
        axes[-1].set_xlabel(f"{spec.get('x_label', '')}{_unit(ux)}")
        fig.suptitle(spec.get("title", ""), fontsize=10)
    return fig


def write_static(specs: Sequence[Mapping[str, Any]], out_dir: str | Path, fmt: str = "png", dpi: int = 150
                 ) -> list[Path]:
    """Write every spec with panels as ``<out_dir>/<id>.<fmt>`` (``png`` or ``svg``); returns the paths."""
    if fmt not in ("png", "svg"):
        raise ValueError(f"static figure format {fmt!r}, expected png or svg")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for spec in specs:
        if not spec.get("panels"):
            continue
        path = out / f"{spec['id']}.{fmt}"
        static_figure(spec).savefig(path, dpi=dpi)
        paths.append(path)
    return paths
