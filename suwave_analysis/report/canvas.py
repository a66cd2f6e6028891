"""The one way the report's figure modules make a figure: a Matplotlib figure on an Agg canvas.

No pyplot state is touched (figures are made in worker processes and in tests), the layout is
constrained, and the size is given in inches.

>>> fig = new_figure(4.0, 3.0)
>>> tuple(fig.get_size_inches())
(4.0, 3.0)
"""

from __future__ import annotations

from typing import Any, Mapping

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["new_figure", "outcome_sweep"]


def new_figure(w: float = 6.4, h: float = 3.6) -> Figure:
    """A ``w`` x ``h`` inch figure with a constrained layout, on its own Agg canvas."""
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def outcome_sweep(sweep: Mapping[str, Any], column: str, fill: float, colours: Mapping[str, str], size: float,
                  line: bool = False) -> tuple[Figure, Any, bool, Any]:
    """The axes of a sweep figure: ``column`` of the sweep's table against the swept parameter, by outcome.

    Parameters
    ----------
    sweep : mapping
        A sweep (``models.sweep.acceptable_range``, ``models.righting_sweep.righting_range``): ``table``,
        ``param`` and the acceptable range.
    column : str
        The table's column drawn (NaN drawn at ``fill``).
    fill : float
        Where a missing value is drawn.
    colours : mapping of str to str
        Colour per outcome (black otherwise).
    size : float
        Marker size.
    line : bool
        Also join every point with a grey line (drawn first).

    Returns
    -------
    (Figure, Axes, bool, sequence or None)
        The figure, its axes, whether the parameter is drawn in degrees, and the acceptable range in the
        drawn unit (None when there is none).
    """
    table = sweep["table"]
    name = sweep["param"]
    deg = f"{name}_deg" in table.columns
    xcol = f"{name}_deg" if deg else name
    fig = new_figure(7.0, 4.2)
    ax = fig.subplots()
    if line:
        ax.plot(table[xcol], table[column], color="0.5", lw=0.8)
    for outcome, grp in table.groupby("outcome"):
        ax.scatter(grp[xcol], grp[column].fillna(fill), s=size, color=colours.get(outcome, "k"), label=outcome,
                   zorder=3)
    return fig, ax, deg, sweep.get("acceptable_range_deg") if deg else sweep.get("acceptable_range")
