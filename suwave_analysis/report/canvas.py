"""The one way the report's figure modules make a figure: a Matplotlib figure on an Agg canvas.

No pyplot state is touched (figures are made in worker processes and in tests), the layout is
constrained, and the size is given in inches.

>>> fig = new_figure(4.0, 3.0)
>>> tuple(fig.get_size_inches())
(4.0, 3.0)
"""

from __future__ import annotations

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["new_figure"]


def new_figure(w: float = 6.4, h: float = 3.6) -> Figure:
    """A ``w`` x ``h`` inch figure with a constrained layout, on its own Agg canvas."""
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig
