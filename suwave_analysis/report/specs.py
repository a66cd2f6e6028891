"""Figure specifications: what a report figure shows, as plain JSON-able data, for every renderer.

A step's figure function (``pipeline/steps.py``) builds specs from its result objects in the worker;
the report draws them twice from the same data: interactively with Bokeh (:mod:`.interactive`) and, on
request, as static PNG/SVG with matplotlib (:mod:`.static`). Specs hold the *full-resolution* series
(written to ``figure_data.parquet`` beside the report); renderers decimate for display only
(:func:`display_xy`, MinMaxLTTB from tsdownsample, which keeps every extremum and the shape).

A spec::

    {"id": "takeoff-story-takeoff_01", "title": ..., "caption": ..., "x_label": "time", "x_unit": "s",
     "panels": [{"title", "y_label", "unit", "height",
                 "series": [{"name", "x", "y", "style": "line|dash|dots", "color", "width"}],
                 "spans": [{"x0", "x1", "color", "alpha"}],     # shaded time windows
                 "bands": [{"y0", "y1", "label"}],                # horizontal band (noise floor)
                 "vlines": [{"x", "label"}], "hlines": [{"y", "label", "color"}]}],
     "notes": ["one line for people", ...]}

Every panel of a spec shares the x axis (linked zoom and pan in the interactive page).
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["series", "panel", "figure_spec", "display_xy", "DISPLAY_POINTS", "display_scale", "slug",
           "figure_data_frame"]

#: points per series drawn in the interactive page (longer series are decimated with MinMaxLTTB)
DISPLAY_POINTS = 2000

#: SI unit -> (factor, display unit) for axes (data stay SI in results)
_DISPLAY = {"m": (1e3, "mm"), "rad": (180.0 / math.pi, "deg"), "rad/s": (180.0 / math.pi, "deg/s"),
            "m/s^2": (1.0, "m/s²"), "m^2": (1.0, "m²"), "kg/m^3": (1.0, "kg/m³")}


def display_scale(unit: str) -> tuple[float, str]:
    """``(factor, unit)`` to show a SI quantity in (mm for m, deg for rad); ``(1, unit)`` otherwise."""
    return _DISPLAY.get(unit, (1.0, unit))


def slug(text: str) -> str:
    """A string safe as an HTML id and a file name."""
    return re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-")[:80] or "figure"


def _floats(a: Any) -> list[float | None]:
    arr = np.asarray(a, dtype=float).ravel()
    return [float(v) if math.isfinite(v) else None for v in arr.tolist()]


def series(name: str, x: Any, y: Any, style: str = "line", color: str | None = None, width: float = 1.5
           ) -> dict[str, Any]:
    """One drawn series (``style`` ``line``, ``dash`` or ``dots``); NaN become gaps (``None``)."""
    if style not in ("line", "dash", "dots"):
        raise ValueError(f"series {name!r}: style {style!r}, expected line, dash or dots")
    xs, ys = _floats(x), _floats(y)
    if len(xs) != len(ys):
        raise ValueError(f"series {name!r}: {len(xs)} x values but {len(ys)} y values")
    return {"name": str(name), "x": xs, "y": ys, "style": style, "color": color, "width": float(width)}


def panel(y_label: str, unit: str, series_list: Sequence[Mapping[str, Any]], *, title: str = "",
          height: int = 220, spans: Iterable[Mapping[str, Any]] = (), bands: Iterable[Mapping[str, Any]] = (),
          vlines: Iterable[Mapping[str, Any]] = (), hlines: Iterable[Mapping[str, Any]] = ()) -> dict[str, Any]:
    """One plot of a figure (all panels of a figure share the x axis)."""
    return {"title": title, "y_label": y_label, "unit": unit, "height": int(height),
            "series": list(series_list), "spans": list(spans), "bands": list(bands),
            "vlines": list(vlines), "hlines": list(hlines)}


def figure_spec(fid: str, title: str, panels: Sequence[Mapping[str, Any]], *, x_label: str = "time",
                x_unit: str = "s", caption: str = "", notes: Sequence[str] = ()) -> dict[str, Any]:
    """A figure: its panels, the shared x axis and the words under it."""
    return {"id": slug(fid), "title": title, "caption": caption, "x_label": x_label, "x_unit": x_unit,
            "panels": list(panels), "notes": [str(n) for n in notes]}


def display_xy(s: Mapping[str, Any], n_out: int = DISPLAY_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """The series decimated for display: MinMaxLTTB (NaN-aware) when longer than ``2 n_out`` points.

    Gaps (NaN) are kept where they fall; x must be increasing for the decimation (otherwise, e.g. a
    scatter against speed, the series is drawn whole).
    """
    x = np.array([np.nan if v is None else v for v in s["x"]], float)
    y = np.array([np.nan if v is None else v for v in s["y"]], float)
    if x.size <= 2 * n_out or s.get("style") == "dots" and x.size <= 10 * n_out:
        return x, y
    ok = np.isfinite(x)
    if not ok.all() or np.any(np.diff(x) < 0):
        return x, y
    from tsdownsample import NaNMinMaxLTTBDownsampler

    idx = np.asarray(NaNMinMaxLTTBDownsampler().downsample(x, y, n_out=n_out), dtype=np.int64)
    return x[idx], y[idx]


def figure_data_frame(specs: Sequence[Mapping[str, Any]]) -> Any:
    """Every series of ``specs`` at full resolution, long format (figure, panel, series, x, y)."""
    import pandas as pd

    parts = []
    for f in specs:
        for i, p in enumerate(f.get("panels", [])):
            for s in p.get("series", []):
                n = len(s["x"])
                parts.append(pd.DataFrame({"figure": f["id"], "panel": i, "y_label": p.get("y_label", ""),
                                           "unit": p.get("unit", ""), "series": s["name"],
                                           "x": np.array([np.nan if v is None else v for v in s["x"]], float),
                                           "y": np.array([np.nan if v is None else v for v in s["y"]], float)},
                                          index=pd.RangeIndex(n)))
    if not parts:
        return pd.DataFrame(columns=["figure", "panel", "y_label", "unit", "series", "x", "y"])
    return pd.concat(parts, ignore_index=True)
