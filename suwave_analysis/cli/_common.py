"""Helpers shared by the CLI modules: JSON output, option types."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import click
import numpy as np

from ..errors import ParameterError
from ..units import Quantity, UnitError, read_quantity

__all__ = ["write_json", "json_option", "parse_set", "QuantityType", "plot_formats", "check_plot_path", "set_option",
           "effect_option", "figure_option", "save_figure",
           "plot_option", "MAX_OUTPUT_SAMPLES", "check_output_samples", "DataPath", "segment_option",
           "with_segment"]


class DataPath(click.Path):
    """An existing file or directory, or a flight log with a segment selector: ``LOG#impact2``."""

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        text = str(value)
        if "#" in text and not Path(text).exists():
            base, _, sel = text.rpartition("#")
            if base and sel and Path(base).is_file():
                return Path(text) if self.type is Path else text
        return super().convert(value, param, ctx)


def _check_selector(ctx: Any, param: Any, value: str | None) -> str | None:
    """Click callback of ``--segment``: a selector of the ``LOG#SELECTOR`` grammar, checked before any file."""
    if value is None:
        return None
    from ..errors import SchemaError
    from ..ingest.segments import parse_selector

    try:
        parse_selector(value)
    except SchemaError as exc:
        raise click.BadParameter(str(exc), ctx=ctx, param=param) from None
    return value


SEGMENT_HELP = ("Flight logs: analyse only these segments, e.g. impact2, impact1-4,thrust, takeoff, all (the "
                "grammar of LOG#SELECTOR; a path's own #SELECTOR wins for that path). Other files are unaffected.")


def segment_option(extra_help: str = "") -> Any:
    """The one ``--segment SELECTOR`` option of the commands that take flight logs (default None).

    The value is checked by :func:`~suwave_analysis.ingest.segments.parse_selector` (a bad selector is a usage
    error, exit 2); :func:`with_segment` hands it to the loader.
    """
    return click.option("--segment", "segment", metavar="SELECTOR", default=None, callback=_check_selector,
                        help=SEGMENT_HELP + (" " + extra_help if extra_help else ""))


def with_segment(overrides: dict[str, Any] | None, segment: str | None) -> dict[str, Any] | None:
    """``overrides`` with a ``--segment`` selector as the sidecar key ``segment`` (a command-line key wins over
    sidecars and campaign.toml; ``LOG#SELECTOR`` on a path wins over it, see
    :func:`~suwave_analysis.ingest.campaign.segment_trials`)."""
    if segment is None:
        return overrides
    return {**(overrides or {}), "segment": segment}


def _default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _clean(obj: Any) -> Any:
    """NaN/inf become null: JSON has no such numbers."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def write_json(data: Any, target: str | None) -> None:
    """Write ``data`` as JSON to ``target`` (a path, or ``-`` for stdout); nothing when None."""
    if target is None:
        return
    text = json.dumps(_clean(json.loads(json.dumps(data, default=_default))), indent=2, allow_nan=False)
    if target == "-":
        sys.stdout.write(text + "\n")
    else:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(str(target) + ".tmp")
        tmp.write_text(text + "\n", encoding="utf-8")
        tmp.replace(target)


json_option = click.option("--json", "json_path", metavar="PATH|-", default=None,
                           help="Write machine-readable results to PATH, or '-' for stdout.")


def parse_set(values: tuple[str, ...]) -> dict[str, Quantity]:
    """``('qC=-5.12deg', 'L_WS=340mm')`` -> ``{'qC': Quantity(-5.12, 'deg'), 'L_WS': Quantity(340, 'mm')}``.

    Each value keeps its unit; the model converts it to the parameter's SI unit after checking the
    dimension (``qC=0.05m`` is refused there, naming the parameter and both units).
    """
    out: dict[str, float] = {}
    for item in values:
        name, sep, raw = item.partition("=")
        if not sep or not name.strip():
            raise click.BadParameter(f"{item!r}: expected NAME=VALUE, e.g. qC=-5.12deg", param_hint="--set")
        try:
            out[name.strip()] = read_quantity(raw)
        except UnitError as exc:
            raise click.BadParameter(str(exc), param_hint="--set") from None
    return out


def set_overrides(items: tuple[str, ...], kind: str) -> dict[str, Any]:
    """``--set KEY=VALUE`` items of compare/diagnose as sidecar overrides, checked once, before any file.

    The schema is checked (:func:`~suwave_analysis.ingest.sidecar.validate`), and every ``vehicle.NAME``
    value with a unit against the dimension of the ``kind`` model's parameter NAME, so that a bad item is one
    error (exit 2) instead of one failure per file.
    """
    from ..ingest.campaign import parse_overrides
    from ..ingest.sidecar import validate

    overrides = parse_overrides(items)
    checked = validate(overrides, "--set")
    vehicle = checked.get("vehicle") or {}
    if any(isinstance(v, Quantity) for v in vehicle.values()):
        from ..kinds.registry import make_model

        spec = make_model(kind).params()
        for name, value in vehicle.items():
            if name in spec:
                spec[name].coerce(value)
    return overrides


class QuantityType(click.ParamType):
    """A number with an optional unit suffix, converted to SI (``-12deg`` -> -0.2094).

    With ``unit`` (the option's SI unit, e.g. ``"s"``, ``"m/s"``) the dimension is checked: ``--t-end 3m``
    is refused in one line. Without it the value stays a :class:`~suwave_analysis.units.Quantity`, for the
    caller to convert once it knows the parameter (``sweep --from``).
    """

    name = "quantity"

    def __init__(self, unit: str | None = None) -> None:
        self.unit = unit

    def convert(self, value: Any, param: Any, ctx: Any) -> float:
        try:
            q = read_quantity(value)
            return q if self.unit is None else q.to(self.unit, name=param.opts[0] if param else "value")
        except UnitError as exc:
            self.fail(str(exc), param, ctx)


def plot_formats() -> tuple[str, ...]:
    """File suffixes (without the dot) that matplotlib's ``savefig`` can write: png, pdf, svg, eps, ..."""
    from matplotlib.backend_bases import FigureCanvasBase  # imported only when a --plot path is given

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


def check_plot_path(ctx: Any, param: Any, value: Any) -> Any:
    """Click callback: reject a figure path whose suffix matplotlib cannot write (``click.BadParameter``).

    ``None`` (option not given) passes through; so does a path with a supported suffix (case-insensitive).
    A path without a suffix is rejected too: matplotlib would silently write ``PATH.png`` instead.
    """
    if value is None:
        return None
    suffix = Path(str(value)).suffix.lower().lstrip(".")
    formats = plot_formats()
    if suffix not in formats:
        found = f"format {suffix!r}" if suffix else "no file extension"
        raise click.BadParameter(f"{str(value)!r}: {found}; expected a figure file ending in one of "
                                 f"{', '.join('.' + f for f in formats)}", ctx=ctx, param=param)
    return value


def plot_option(*param_decls: str, help: str = "Save a figure of the result.", metavar: str = "PNG",
                **attrs: Any) -> Any:
    """A ``--plot PATH`` option (default None) whose suffix is checked by :func:`check_plot_path`.

    ``param_decls`` default to ``("--plot", "plot")``; other keyword arguments go to ``click.option``.
    """
    attrs.setdefault("type", click.Path(dir_okay=False))
    attrs.setdefault("default", None)
    return click.option(*(param_decls or ("--plot", "plot")), callback=check_plot_path, metavar=metavar,
                        help=help, **attrs)


MAX_OUTPUT_SAMPLES = 1_000_000  #: most samples a command's output grid may have (1000 s at 1 ms)


def check_output_samples(option: str, span_s: float, step_s: float, limit: int = MAX_OUTPUT_SAMPLES) -> int:
    """The sample count of a grid from 0 to ``span_s`` every ``step_s``; ParameterError when too many.

    Parameters
    ----------
    option : str
        The command-line option the span came from (``"--t-end"``), named in the error.
    span_s, step_s : float
        Grid end and step [s]; ``span_s`` must be > 0.
    limit : int
        Largest accepted number of samples.

    Raises
    ------
    ParameterError
        ``span_s`` is not > 0, or the grid would have more than ``limit`` samples (it is checked before
        anything is allocated: ``--t-end 1e9`` would otherwise ask for terabytes).
    """
    if not span_s > 0:
        raise ParameterError(f"{option} {span_s:g} s: expected a duration > 0 s", option=option, found=span_s)
    n = int(round(span_s / step_s)) + 1
    if n > limit:
        t_max = (limit - 1) * step_s
        raise ParameterError(
            f"{option} {span_s:g} s asks for {n:,} output samples (every {step_s * 1e3:g} ms); the limit is "
            f"{limit:,} samples ({option} <= {t_max:g} s)", option=option, found=span_s, expected=f"<= {t_max:g} s")
    return n


#: ``--set NAME=VALUE`` (repeatable): a parameter override
set_option = click.option("--set", "sets", multiple=True, metavar="NAME=VALUE",
                    help="Override a parameter (SI, or with a unit: qC=-5.12deg, L_WS=340mm). Repeatable.")
#: ``--effect SPEC`` (repeatable): an effect to add
effect_option = click.option("--effect", "effects", multiple=True, metavar="SPEC",
                       help="Add an effect: a catalogue name (wing_aero) or path/to/file.py:ClassName. Repeatable.")
#: ``--plot PATH``: a figure of the result
figure_option = plot_option(help="Save a figure of the result (.png, .pdf, .svg, ...).")


def save_figure(fig: Any, path: str | None) -> None:
    """Save ``fig`` to ``path`` (its directory created), when a path is given."""
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
