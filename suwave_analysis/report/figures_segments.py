"""The segments of a flight log on its timeline as a matplotlib figure (``suwave ingest --plot``).

:func:`segment_timeline_figure` draws the spec of :func:`~.specs_segments.segment_timeline_spec` (the same
figure the pipeline report shows with Bokeh) with :func:`~.static.static_figure`: one implementation for
both. It takes the recording with its standard tables (:func:`~suwave_analysis.ingest.channels.map_channels`)
and the segments (:func:`~suwave_analysis.ingest.segments.find_segments`) and returns a
:class:`matplotlib.figure.Figure` (Agg canvas, no pyplot state).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from matplotlib.figure import Figure

from .specs_segments import log_overview, segment_timeline_spec
from .static import static_figure

__all__ = ["segment_timeline_figure"]


def segment_timeline_figure(rec: Any, segments: Sequence[Any], *, title: str | None = None,
                            max_points: int = 20000, status: Mapping[str, str] | None = None) -> Figure:
    """The log's timeline with its segments shaded and labelled (time from the log's first sample) [s]."""
    log = segments[0].log if segments else rec.path.stem
    spec = segment_timeline_spec(log, log_overview(rec, max_points), [s.to_dict() for s in segments],
                                 status=status, title=title or f"{rec.path.name}: {len(segments)} segment(s)")
    return static_figure(spec)
