"""Run a pipeline: trials as Dask tasks, pooled steps after them, cache, then the report.

The same code path runs on a :class:`distributed.LocalCluster` (``workers`` processes with one thread
each) or on an existing scheduler (``scheduler="tcp://host:port"``): both go through a ``Client``.
For each data file a *load* task reads it (:func:`suwave_analysis.ingest.campaign.read_trial`, the
resolution of ``load_trials``) and one *trial* task runs every per-trial step of its kind on the worker
that holds it; pooled steps (one task per campaign and step) run after the per-trial tasks on the loaded
trials of their campaign. Tasks never raise: a failure becomes an outcome with its error, reported,
and the rest completes.

Outputs (``<out>/``): ``results.json``, ``params.csv``, then ``index.html`` last, each written atomically;
the previous ``index.html`` is removed when a run starts, so an interrupted run never leaves a report
that looks complete. Every run appends its parameters to the results catalogue.
"""

from __future__ import annotations

import logging
import os
import platform
import secrets
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterator, Mapping

import pandas as pd

from .. import progress as heartbeat
from .. import __version__
from ..data import sha256_file
from ..errors import PipelineError
from ..kinds.registry import report_order
from ..report import catalogue as catalogue_mod
from ..report.html import render_report
from ..report.summary import param_rows, summarize
from .cache import Cache, atomic_write, dumps, hash_key
from .fingerprint import code_fingerprint
from .inputs import campaign_of, companions_of, discover, relname, segment_units, sidecars_of
from ..ingest.campaign import split_selector
from .tasks import load_task, step_task, trial_task, validate_task
from .timeline import timeline_figures, timeline_results
from .schema import PipelineSpec, StepConfig, load_pipeline
from .steps import Step, registered_steps

__all__ = ["RunResult", "run_pipeline", "discover", "sidecars_of"]

# ---------------------------------------------------------------------------------------------- the run

@dataclass
class RunResult:
    """What a run wrote, and its results (the ``results.json`` document)."""

    out_dir: Path
    results: dict[str, Any]
    index_html: Path
    results_json: Path
    params_csv: Path
    catalogue: Path | None
    params: pd.DataFrame = field(repr=False, default_factory=pd.DataFrame)

    @property
    def failures(self) -> list[dict[str, Any]]:
        """The failed trials and steps of the run (``results.json``'s ``failures``)."""
        return self.results["failures"]

    @property
    def flags(self) -> list[dict[str, Any]]:
        """Step results that are not estimates (``summary["flags"]``: a parameter on its bound, ...)."""
        return list(self.results.get("summary", {}).get("flags") or [])

    @property
    def exit_code(self) -> int:
        """0: everything ran; 1: the run completed but some trial or step failed, or a result is flagged."""
        return 1 if self.failures or self.flags else 0


@contextmanager
def _client(workers: int | None, scheduler: str | None, client: Any) -> Iterator[Any]:
    if client is not None:
        yield client
        return
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            c = Client(scheduler, timeout="10s")
        except (OSError, ValueError) as exc:  # ValueError: not an address at all ("notaurl")
            raise PipelineError(f"scheduler {scheduler}: cannot connect ({exc}), expected a running "
                                "dask scheduler at tcp://host:port") from None
        with c:
            yield c
        return
    n = workers or min(2, os.cpu_count() or 1)
    if n < 1:
        raise PipelineError(f"--workers {n}: expected at least 1 worker")
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as c:
        yield c


class _Progress:
    def __init__(self, enabled: bool | None) -> None:
        enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        if enabled:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
            self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                TimeElapsedColumn(), console=Console(stderr=True), transient=False)
            self.bar.start()
            heartbeat.live()  # the bar shows the progress; the CLI's heartbeat stays quiet
            self.task = self.bar.add_task("suwave run", total=0)

    def add(self, n: int = 1) -> None:
        self.n_tasks = getattr(self, "n_tasks", 0) + n
        heartbeat.status(f"{self.n_tasks} step tasks submitted, waiting for results")
        if self.bar:
            self.bar.update(self.task, total=(self.bar.tasks[0].total or 0) + n)

    def done(self, what: str) -> None:
        self.n_done = getattr(self, "n_done", 0) + 1
        heartbeat.status(f"{self.n_done} step results done, last: {what[:60]}")
        if self.bar:
            self.bar.update(self.task, advance=1, description=what[:60])

    def stop(self) -> None:
        if self.bar:
            self.bar.stop()
            heartbeat.live(False)


def _default_out(spec: PipelineSpec) -> Path:
    return spec.out if spec.out is not None else Path.cwd() / "reports" / spec.name


def _units(spec: PipelineSpec, overrides: Mapping[str, Any], code: str
           ) -> tuple[list[dict[str, Any]], list[dict], dict[Path, dict[str, Any]]]:
    """One unit per data file (path, root, campaign, hashes, trial name, cache key), the inputs' provenance, and
    every flight log's timeline entry (:mod:`.timeline`)."""
    units = []  # one per data file
    logs: dict[Path, dict[str, Any]] = {}
    provenance_inputs = []
    for path, root in discover(spec.inputs, spec.exclude):
        base = split_selector(path)[0]
        sha = sha256_file(base)
        sides = [(s, sha256_file(s)) for s in (*sidecars_of(base, root), *companions_of(base))]
        campaign = campaign_of(base, root)
        for p, seg in segment_units(path, overrides, logs):  # a flight log: one unit per segment
            units.append({"path": p, "root": root, "campaign": campaign, "sha256": sha, "sidecars": sides,
                          "segment": seg})
        provenance_inputs.append({"path": str(base), "sha256": sha, "role": "data"})
        provenance_inputs.extend({"path": str(s), "sha256": h,
                                  "role": "sidecar" if s.suffix == ".toml" else "companion"} for s, h in sides)
    stems: dict[str, int] = {}
    for b in {split_selector(u["path"])[0] for u in units}:  # trial names as load_trials gives them: the stem,
        stems[b.stem] = stems.get(b.stem, 0) + 1  # or the path when stems repeat (a log's segments share one)
    for u in units:
        b = split_selector(u["path"])[0]
        u["name"] = b.stem if stems[b.stem] == 1 else relname(b, u["root"])
        if u["segment"] is not None:
            u["name"] = f"{u['name']}#{u['segment']}"
        u["key"] = hash_key("trial", u["sha256"], [h for _, h in u["sidecars"]], overrides, u["name"],
                            code)
    if not units:
        raise PipelineError(f"{spec.path}: inputs {list(spec.input_patterns)}: found no data files, "
                            "expected trial files (sidecars, campaign.toml and README files are not data)")
    # a campaign.toml is shared by many files: list each input once
    seen_p: set[str] = set()
    provenance_inputs = [p for p in provenance_inputs if not (p["path"] in seen_p or seen_p.add(p["path"]))]

    return units, provenance_inputs, logs


def run_pipeline(pipeline: str | os.PathLike[str] | PipelineSpec, *, out: str | os.PathLike[str] | None = None,
                 workers: int | None = None, scheduler: str | None = None, client: Any = None,
                 force: bool = False, progress: bool | None = None,
                 catalogue: str | os.PathLike[str] | None = None, static: bool | str | None = None) -> RunResult:
    """Run a pipeline and write its report.

    Parameters
    ----------
    pipeline : path or PipelineSpec
        A ``pipelines/*.toml`` file, or a spec from :func:`load_pipeline`.
    out : path, optional
        Output directory (default: the file's ``pipeline.out``, else ``reports/<name>/`` under the CWD).
    workers : int, optional
        Local worker processes (one thread each); default min(2, CPUs).
    scheduler : str, optional  Address of a running dask scheduler (``tcp://host:port``) instead of a local cluster.
    client : distributed.Client, optional  Use this client (tests, notebooks).
    force : bool  Recompute every step even when its cached result is still valid.
    progress : bool, optional  Show a progress bar on stderr (default: when stderr is a terminal).
    catalogue : path, optional
        Results catalogue (Parquet dataset); default the pipeline's, else ``<out>/../catalogue.parquet``.
    static : bool or {"png", "svg"}, optional
        Also write every figure under ``<out>/figures/`` (True: PNG); default the pipeline's ``report.static``.

    Returns
    -------
    RunResult  The run's outcomes and the paths of what it wrote.
    """
    steps_reg = registered_steps()
    spec = pipeline if isinstance(pipeline, PipelineSpec) else load_pipeline(pipeline, steps_reg)
    out_dir = Path(out).resolve() if out is not None else _default_out(spec)
    out_dir.mkdir(parents=True, exist_ok=True)
    index = out_dir / "index.html"
    index.unlink(missing_ok=True)  # from here on the directory does not look like a finished report
    cache = Cache(out_dir / ".cache")
    started = datetime.now(timezone.utc)
    run_id = f"{started:%Y%m%dT%H%M%SZ}-{spec.sha256[:8]}-{secrets.token_hex(3)}"
    t_start = time.perf_counter()
    overrides = dict(spec.overrides)
    figs_on, dpi = bool(spec.report.get("figures", True)), int(spec.report.get("dpi", 90))
    code = code_fingerprint()  # cache keys follow the code itself (an editable install keeps its version)
    units, provenance_inputs, logs = _units(spec, overrides, code)

    outcomes: list[dict[str, Any]] = []
    bar = _Progress(progress)
    hits = misses = 0
    try:
        with _client(workers, scheduler, client) as c:
            from distributed import as_completed

            n_workers = len(c.scheduler_info().get("workers", {}))
            loads: dict[int, Any] = {}

            def load_future(i: int) -> Any:
                if i not in loads:
                    loads[i] = c.submit(load_task, str(units[i]["path"]), overrides, units[i]["name"],
                                        pure=False, key=f"load-{i}-{secrets.token_hex(4)}")
                return loads[i]

            # 1. per-trial steps: one task per trial (on the worker holding the loaded trial); a trial
            #    whose kind is cached and whose steps are all cached is not even read
            metas: dict[int, dict[str, Any]] = {}
            candidates: dict[int, list[tuple[StepConfig, Step, str, str]]] = {}
            trial_futs = {}
            keys = (figs_on, dpi, code)
            for i, u in enumerate(units):
                cached_meta = None if force else cache.get("trials", u["key"])
                if cached_meta is not None:
                    metas[i] = cached_meta
                    u["cached_meta"] = True
                plan, candidates[i] = _plan_trial(u, cached_meta, spec, steps_reg, cache, force, keys)
                if cached_meta is None or plan:
                    trial_futs[c.submit(trial_task, load_future(i), plan, figs_on, dpi, pure=False)] = i
                    bar.add()

            def settle(i: int) -> None:
                nonlocal hits
                hits += _settle(metas[i], candidates[i], units[i], cache, outcomes)

            for i in metas:
                if i not in trial_futs.values():
                    settle(i)
            for fut in as_completed(list(trial_futs)):
                i = trial_futs[fut]
                res = fut.result()
                metas[i] = res["meta"]
                if res["meta"]["status"] == "ok" and not units[i].get("cached_meta"):
                    cache.put("trials", units[i]["key"], res["meta"])
                misses += sum(_store(o, cache, outcomes) for o in res["outcomes"])
                settle(i)
                bar.done(f"{units[i]['path'].name}")

            # 2. pooled steps, one per campaign and step, after the per-trial tasks
            pending: dict[Any, None] = {}
            jobs, cached_hits = _pooled_jobs(units, metas, spec, steps_reg, cache, force, keys, outcomes)
            hits += cached_hits
            for step, members, settings, info in jobs:
                f = c.submit(step_task, step, "pooled", [load_future(i) for i in members],
                             [(n, 0) for n in range(len(members))], settings, info, figs_on, dpi, pure=False)
                pending[f] = None
                bar.add()
            if spec.validate is not None:
                pending[c.submit(validate_task, *_validate_args(spec), pure=False)] = None
                bar.add()

            for fut in as_completed(list(pending)):
                res = fut.result()
                misses += _store(res, cache, outcomes)
                bar.done(f"{res['kind']} {res['step']} {', '.join(res['trials'])[:40]}")
            for f in loads.values():
                f.release()
    finally:
        bar.stop()

    elapsed, finished = time.perf_counter() - t_start, datetime.now(timezone.utc)
    trials = _trial_table(units, metas, outcomes)
    failures = _failures(trials, outcomes)  # outcomes sorted into report order first
    run = _run_info(run_id, started, finished, elapsed, n_workers, scheduler, force, hits, misses)
    results = _results(spec, run, trials, outcomes, failures, provenance_inputs, code, started)
    return _write_outputs(spec, out_dir, index, results, outcomes, steps_reg, catalogue, run_id, started, static, dpi,
                          _timelines(results, units, logs, trials, figs_on))


def _timelines(results: dict[str, Any], units: list[dict[str, Any]], logs: Mapping[Path, dict[str, Any]],
               trials: list[dict[str, Any]], figs_on: bool) -> list[dict[str, Any]]:
    """``results["logs"]`` (each segmented log's segments, used or refused) and its timeline figure specs."""
    named = {}
    for base, lg in logs.items():  # a log's name: the prefix of its trials' names (stem, or path if stems repeat)
        names = [str(u["name"]).split("#", 1)[0] for u in units if split_selector(u["path"])[0] == base]
        named[names[0] if names else base.stem] = lg
    results["logs"] = timeline_results(named, trials)
    return timeline_figures(named, results["logs"]) if figs_on else []


def _store(outcome: dict[str, Any], cache: Cache, outcomes: list[dict[str, Any]]) -> int:
    """Record a computed outcome (cached when it succeeded); 1 when it was a cache miss."""
    outcomes.append(outcome)
    if not outcome.get("cache_key"):
        return 0
    if outcome["status"] == "ok":
        cache.put("steps", outcome["cache_key"], outcome)
    return 1


def _validate_args(spec: PipelineSpec) -> tuple[list[str], str | None, str | None]:
    v = spec.validate
    return ([str(p) for p in spec.inputs], None if v["rules"] is None else str(v["rules"]),
            None if v["baseline"] is None else str(v["baseline"]))


def _plan_trial(u: Mapping[str, Any], cached_meta: Mapping[str, Any] | None, spec: PipelineSpec,
                steps_reg: Mapping[Any, Step], cache: Cache, force: bool, keys: tuple
                ) -> tuple[list[dict[str, Any]], list[tuple[StepConfig, Step, str, str]]]:
    """The per-trial steps of one unit to run (``plan``) and every candidate with its state.

    A candidate's state is ``"unavailable"`` (its optional dependency is missing), ``"cached"`` or ``"run"``;
    steps of another kind than the cached trial's are left out.
    """
    kinds = {t["kind"] for t in cached_meta["trials"]} if cached_meta else None
    plan, cands = [], []
    for cfg in spec.steps:
        step = steps_reg[cfg.key]
        if step.trial is None or (kinds is not None and cfg.kind not in kinds):
            continue
        key = hash_key("step", cfg.kind, cfg.name, dict(cfg.settings), u["key"], *keys)
        if step.unavailable() is not None:
            cands.append((cfg, step, key, "unavailable"))
        elif not force and cache.get("steps", key) is not None:
            cands.append((cfg, step, key, "cached"))
        else:
            cands.append((cfg, step, key, "run"))
            plan.append({"step": step, "kind": cfg.kind, "settings": dict(cfg.settings), "key": key,
                         "info": _info(cfg, "trial", u, [], [str(u["path"])])})
    return plan, cands


def _settle(meta: Mapping[str, Any], cands: list[tuple[StepConfig, Step, str, str]], unit: Mapping[str, Any],
            cache: Cache, outcomes: list[dict[str, Any]]) -> int:
    """Cached and unavailable per-trial outcomes of a unit once its kind is known; the cache hits."""
    if meta["status"] != "ok":
        return 0
    hits = 0
    kinds = {t["kind"] for t in meta["trials"]}
    for cfg, step, key, state in cands:
        if cfg.kind not in kinds or state == "run":
            continue
        info = _info(cfg, "trial", unit, [meta["trials"][0]["name"]], [str(unit["path"])])
        if state == "unavailable":
            _skip_unavailable(step, info, outcomes)
            continue
        cached = cache.get("steps", key)
        if cached is not None:
            hits += 1
            outcomes.append(dict(cached, cached=True))
    return hits


def _pooled_jobs(units: list[dict[str, Any]], metas: Mapping[int, Mapping[str, Any]], spec: PipelineSpec,
                 steps_reg: Mapping[Any, Step], cache: Cache, force: bool, keys: tuple,
                 outcomes: list[dict[str, Any]]) -> tuple[list[tuple[Step, list[int], dict, dict]], int]:
    """Pooled steps, one per campaign and step: ``(step, member units, settings, info)`` to run; cache hits.

    Cached and unavailable ones go straight to ``outcomes``.
    """
    groups: dict[tuple[str, str], list[int]] = {}
    for i in range(len(units)):
        if metas[i]["status"] == "ok":
            groups.setdefault((metas[i]["trials"][0]["kind"], str(units[i]["campaign"])), []).append(i)
    jobs, hits = [], 0
    for (kind, camp), members in sorted(groups.items()):
        for cfg in spec.steps_for(kind):
            step = steps_reg[cfg.key]
            if step.pooled is None:
                continue
            names = [metas[i]["trials"][0]["name"] for i in members]
            info = _info(cfg, "pooled", {"campaign": camp}, names, [str(units[i]["path"]) for i in members])
            if _skip_unavailable(step, info, outcomes):
                continue
            key = hash_key("pooled", cfg.kind, cfg.name, dict(cfg.settings),
                           sorted(units[i]["key"] for i in members), *keys)
            cached = None if force else cache.get("steps", key)
            if cached is not None:
                hits += 1
                outcomes.append(dict(cached, cached=True))
                continue
            jobs.append((step, members, dict(cfg.settings), dict(info, cache_key=key)))
    return jobs, hits


def _sort_outcomes(outcomes: list[dict[str, Any]]) -> None:
    """Report order: kinds in their declared order, pooled before per-trial, then step and trial names."""
    order = {k: i for i, k in enumerate((*report_order(), "all"))}
    outcomes.sort(key=lambda o: (order.get(o["kind"], len(order)), o["scope"] != "pooled", o["step"], o["trials"]))


def _write_outputs(spec: PipelineSpec, out_dir: Path, index: Path, results: dict[str, Any],
                   outcomes: list[dict[str, Any]], steps_reg: Mapping[Any, Step], catalogue: Any, run_id: str,
                   started: datetime, static: bool | str | None, dpi: int, timelines: list[dict[str, Any]] = ()
                   ) -> "RunResult":
    """``results.json``, ``params.csv``, the catalogue rows, then ``index.html`` (last, atomically)."""
    rows = []
    for o in outcomes:
        if o["status"] == "ok" and o["step"] != "validate":  # validation findings are checks, not parameters
            step = steps_reg.get((o["kind"], o["step"]))
            rows.extend(param_rows(o, exclude=step.param_exclude if step and o["scope"] == "pooled" else ()))
    params = pd.DataFrame(rows, columns=catalogue_mod.PARAM_COLUMNS)
    results["summary"] = summarize(results)

    results_json = atomic_write(out_dir / "results.json", dumps(results) + "\n")
    params_csv = atomic_write(out_dir / "params.csv", params.to_csv(index=False))
    cat_path = _catalogue_path(spec, out_dir, catalogue)
    if cat_path is not None and not params.empty:
        catalogue_mod.append(cat_path, params, run_id=run_id, pipeline=spec.name, date=started,
                             pipeline_sha256=spec.sha256, package_version=__version__)
    figures = [dict(f, kind=o["kind"], step=o["step"], scope=o["scope"], trials=o["trials"])
               for o in outcomes for f in o.get("figures", []) if f.get("panels")]
    figures += list(timelines)
    seen: dict[str, int] = {}
    for f in figures:  # one id per figure (two campaigns, two steps): file names and page anchors stay unique
        n = seen[f["id"]] = seen.get(f["id"], 0) + 1
        if n > 1:
            f["id"] = f"{f['id']}-{n}"
    _write_figures(out_dir, figures, spec.report.get("static") if static is None else static, dpi)
    atomic_write(index, render_report(results, figures))
    return RunResult(out_dir, results, index, results_json, params_csv, cat_path, params)


def _run_info(run_id: str, started: datetime, finished: datetime, elapsed: float, n_workers: int,
              scheduler: str | None, force: bool, hits: int, misses: int) -> dict[str, Any]:
    """The ``run`` record of ``results.json``."""
    return {"id": run_id, "started_utc": started.isoformat(timespec="seconds"),
            "finished_utc": finished.isoformat(timespec="seconds"), "elapsed_s": round(elapsed, 3),
            "package_version": __version__, "python": platform.python_version(),
            "workers": n_workers, "scheduler": scheduler or "local", "forced": force,
            "cache": {"hits": hits, "misses": misses}}


def _results(spec: PipelineSpec, run: dict[str, Any], trials: list[dict[str, Any]], outcomes: list[dict[str, Any]],
             failures: list[dict[str, Any]], provenance_inputs: list[dict], code: str, started: datetime
             ) -> dict[str, Any]:
    """The ``results.json`` document (without its summary)."""
    return {
        "pipeline": {"name": spec.name, "title": spec.title, "description": spec.description,
                     "file": str(spec.path), "sha256": spec.sha256, "steps": spec.to_dict()["steps"]},
        "run": run,
        "trials": trials,
        "steps": [{k: v for k, v in o.items() if k != "figures"}
                  | {"figures": [f["title"] for f in o.get("figures", [])]} for o in outcomes],
        "failures": failures,
        "provenance": {"inputs": provenance_inputs, "package_version": __version__, "code_fingerprint": code,
                       "pipeline_sha256": spec.sha256, "pipeline_file": str(spec.path),
                       "date_utc": started.isoformat(timespec="seconds")},
    }


def _failures(trials: list[dict[str, Any]], outcomes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The run's failures: trials that could not be loaded, failed steps, and partial results' skipped records
    (``outcomes`` is sorted into report order first, :func:`_sort_outcomes`)."""
    _sort_outcomes(outcomes)
    failures = [{"kind": t["kind"], "step": "load", "file": t["file"], "trial": t["name"], "error": t["error"]}
                for t in trials if t["status"] == "failed" and t.get("load_failed")]
    failures += [{"kind": o["kind"], "step": o["step"], "scope": o["scope"], "file": ", ".join(o["files"]),
                  "trial": ", ".join(o["trials"]), "error": o["error"]}
                 for o in outcomes if o["status"] == "failed"]
    # records a step skipped inside an otherwise successful result (a step of a multi-step stand log, ...);
    # a pooled result repeats its trials' ones, so it counts only for steps without per-trial tasks
    per_trial = {(o["kind"], o["step"]) for o in outcomes if o["scope"] == "trial"}
    failures += [{"kind": o["kind"], "step": o["step"], "scope": o["scope"], "file": f["file"],
                  "trial": ", ".join(o["trials"]), "partial": True,
                  "error": {"type": "partial", "message": f["error"]}}
                 for o in outcomes if o["status"] == "ok"
                 and (o["scope"] == "trial" or (o["kind"], o["step"]) not in per_trial)
                 for f in o.get("inner_failures", [])]
    return failures


def _write_figures(out_dir: Path, figures: list[dict[str, Any]], static: bool | str | None, dpi: int) -> None:
    """The data behind every figure (full resolution) as ``figure_data.parquet``; static files on request."""
    from ..report.specs import figure_data_frame

    frame = figure_data_frame(figures)
    tmp = out_dir / "figure_data.parquet.tmp"
    frame.to_parquet(tmp, index=False)
    os.replace(tmp, out_dir / "figure_data.parquet")
    if static:
        from ..report.static import write_static

        write_static(figures, out_dir / "figures", "svg" if static == "svg" else "png", dpi=max(dpi, 150))



def _info(cfg: StepConfig, scope: str, unit: Mapping[str, Any], names: list[str], files: list[str]
          ) -> dict[str, Any]:
    return {"kind": cfg.kind, "step": cfg.name, "scope": scope, "campaign": str(unit["campaign"]),
            "trials": names, "files": files, "settings": dict(cfg.settings)}


def _skip_unavailable(step: Step, info: dict[str, Any], outcomes: list[dict[str, Any]]) -> bool:
    why = step.unavailable()
    if why is None:
        return False
    outcomes.append(dict(info, status="skipped", result=None, figures=[], elapsed_s=0.0, cached=False,
                         error={"type": "Unavailable", "message": why}))
    return True


def _trial_table(units: list[dict[str, Any]], metas: Mapping[int, Mapping[str, Any]],
                 outcomes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    status: dict[tuple[str, str], dict[str, str]] = {}
    errors: dict[tuple[str, str], dict[str, Any]] = {}
    for o in outcomes:
        if o["scope"] == "trial":
            status.setdefault((o["files"][0], o["trials"][0]), {})[o["step"]] = o["status"]
            if o["status"] == "failed":
                errors.setdefault((o["files"][0], o["trials"][0]), dict(o["error"], step=o["step"]))
    rows = []
    for i, u in enumerate(units):
        meta = metas.get(i, {"status": "failed", "error": {"type": "PipelineError", "message": "not loaded"}})
        base = {"file": str(u["path"]), "campaign": str(u["campaign"]), "sha256": u["sha256"],
                "load_s": None if u.get("cached_meta") else meta.get("load_s")}
        if meta["status"] != "ok":
            rows.append(dict(base, name=u["path"].stem, kind=None, notes="", status="failed", load_failed=True,
                             error=meta["error"], steps={}))
            continue
        for tm in meta["trials"]:
            steps = status.get((str(u["path"]), tm["name"]), {})
            bad = [s for s, st in steps.items() if st == "failed"]
            rows.append(dict(base, name=tm["name"], kind=tm["kind"], notes=tm.get("notes", ""),
                             status="failed" if bad else "ok",
                             error=errors.get((str(u["path"]), tm["name"])), steps=steps))
    return rows


def _catalogue_path(spec: PipelineSpec, out_dir: Path, override: Any) -> Path | None:
    if override is not None:
        return None if str(override).lower() == "none" else Path(override).resolve()
    if spec.catalogue is False:
        return None
    if isinstance(spec.catalogue, Path):
        return spec.catalogue
    return out_dir.parent / "catalogue.parquet"
