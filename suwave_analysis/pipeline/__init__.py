"""Pipelines: declarative runs of ``pipelines/*.toml`` over campaigns, as Dask tasks, with a cache.

* :mod:`.schema`: the pipeline file, validated into a :class:`PipelineSpec`;
* :mod:`.steps`: the task interface, a registry ``(kind, step) -> Step`` of per-trial and pooled callables;
* :mod:`.cache`: content-hash keys, cached results and atomic output writes;
* :mod:`.inputs`: the data files of the inputs, their sidecars and campaigns;
* :mod:`.run`: :func:`run_pipeline`, which writes ``results.json``, ``params.csv``, ``index.html`` and
  appends to the results catalogue.
"""

from .inputs import discover
from .run import RunResult, run_pipeline
from .schema import PipelineSpec, StepConfig, load_pipeline
from .steps import Step, get_step, register_step, registered_steps, unregister_step

__all__ = ["run_pipeline", "RunResult", "discover", "load_pipeline", "PipelineSpec", "StepConfig", "Step",
           "register_step", "get_step", "registered_steps", "unregister_step"]
