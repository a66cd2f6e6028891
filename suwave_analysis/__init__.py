"""suwave-analysis: test data of aquatic UAVs in, validated physical models out.

Architecture
------------
Data flows one way, and imports point only downward (``tests/test_architecture.py`` keeps it so)::

    errors, units, data          foundation: error hierarchy, SI units, Recording/Table records
    ingest                       one module per file format, a registry, sidecars and campaigns
    signals                      zero-phase filters, resampling, alignment, derivatives, events
    models (+ models.effects)    pure rhs(t, x, u, params) models of docs/model.md and composable effects
    fit                          fit problems, least-squares backends, results with uncertainty
    compare                      model vs measurement, where it fails, diagnosis of missing effects
    report, validate             HTML/JSON/figures; CI data and model checks
    pipeline, cli                declarative runs of pipelines/*.toml; the ``suwave`` command

``fit`` sits below ``compare`` (a plain data-flow order would list it after): diagnosis refits every candidate effect,
so it needs the fitting machinery, never the other way round.

Internal values are SI (m, kg, s, N, rad); units are converted once, at ingest.
"""

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    """``__version__`` is looked up on first use (importlib.metadata costs tens of ms at start-up)."""
    if name != "__version__":
        raise AttributeError(f"module 'suwave_analysis' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("suwave-analysis")
    except PackageNotFoundError:  # running from a source tree that was not installed
        value = "0.0.0+unknown"
    globals()["__version__"] = value
    return value
