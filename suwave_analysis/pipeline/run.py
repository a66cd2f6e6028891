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

import base64
import io
import logging
import os
import platform
import secrets
import sys
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from fnmatch import fnmatch
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import pandas as pd

from .. import __version__
from ..data import sha256_file
from ..errors import PipelineError, SuwaveError
from ..report import catalogue as catalogue_mod
from ..report.html import render_report
from ..report.summary import param_rows, summarize
from .cache import Cache, atomic_write, dumps, hash_key, jsonable
from .fingerprint import code_fingerprint
from .schema import PipelineSpec, StepConfig, load_pipeline
from .steps import Step, registered_steps

__all__ = ["RunResult", "run_pipeline", "discover", "sidecars_of"]

def discover(inputs: Sequence[Path], exclude: Sequence[str] = ()) -> list[tuple[Path, Path]]:
    """Data files under ``inputs`` as ``(file, input_root)``, in sorted order per input.

    The rules are the campaign loader's (:func:`suwave_analysis.ingest.campaign.iter_data_files`):
    directories are recursed; sidecars, ``campaign.toml``, README/notes and hidden files are not data.
    ``exclude`` globs are matched against the path relative to its input and against the file name.
    """
    from ..ingest.campaign import iter_data_files

    out: list[tuple[Path, Path]] = []
    seen: set[Path] = set()
    for root in inputs:
        root = Path(root)
        base = root if root.is_dir() else root.parent
        for f in iter_data_files([root]):
            f = f.resolve()
            rel = str(f.relative_to(base)) if base in f.parents else f.name
            if f in seen or any(fnmatch(rel, pat) or fnmatch(f.name, pat) for pat in exclude):
                continue
            seen.add(f)
            out.append((f, base))
    return out


def _relname(path: Path, root: Path) -> str:
    try:
        return str(path.relative_to(root.parent).with_suffix("")).replace("\\", "/")
    except ValueError:
        return str(path.with_suffix("")).replace("\\", "/")


def sidecars_of(path: Path, root: Path) -> list[Path]:
    """The sidecar ``<stem>.toml`` of ``path`` and every ``campaign.toml`` from its directory up to ``/``.

    (The campaign loader takes the nearest ``campaign.toml`` at or above the file, so all are hashed.)
    """
    found = []
    side = path.with_suffix(".toml")
    if side.is_file():
        found.append(side)
    d = path.parent
    while True:
        camp = d / "campaign.toml"
        if camp.is_file():
            found.append(camp)
        if d == d.parent:
            break
        d = d.parent
    return found


def _campaign_of(path: Path, root: Path) -> Path:
    """The campaign a file belongs to: the nearest directory above it with a campaign.toml, else its input."""
    d = path.parent
    while d == root or root in d.parents:
        if (d / "campaign.toml").is_file():
            return d
        if d == root:
            break
        d = d.parent
    return root


# ------------------------------------------------------------------------------------------- worker tasks

def _error_dict(exc: BaseException) -> dict[str, Any]:
    out = {"type": type(exc).__name__, "message": str(exc) or type(exc).__name__}
    if not isinstance(exc, SuwaveError):  # an unexpected error: keep where it came from
        out["traceback"] = "".join(traceback.format_exception(exc)[-3:])
    return out


def load_task(path: str, overrides: Mapping[str, Any], name: str) -> dict[str, Any]:
    """Worker: read one data file into its trial (``{"status", "trials"|"error"}``).

    The file's sidecar and the nearest ``campaign.toml`` above it are resolved as by ``load_trials``.
    """
    t0 = time.perf_counter()
    try:
        from ..ingest.campaign import read_trial
        trial = read_trial(Path(path), dict(overrides) or None, name=name)
        return {"status": "ok", "trials": [trial], "elapsed_s": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001 - reported per trial, the run goes on
        return {"status": "failed", "error": _error_dict(exc), "elapsed_s": time.perf_counter() - t0}


def meta_task(load: Mapping[str, Any]) -> dict[str, Any]:
    """Worker: the small description of a loaded file that the scheduler needs (names, kinds, notes)."""
    if load["status"] != "ok":
        return {"status": "failed", "error": load["error"], "load_s": load.get("elapsed_s")}
    return {"status": "ok", "load_s": load.get("elapsed_s"), "trials": [
        {"name": str(t.name), "kind": str(t.kind), "notes": str(getattr(t, "notes", "") or ""),
         "config": jsonable(dict(getattr(t, "config", {}) or {}))} for t in load["trials"]]}


def trial_task(load: Mapping[str, Any], plan: Sequence[Mapping[str, Any]], figures: bool, dpi: int
               ) -> dict[str, Any]:
    """Worker: the planned per-trial steps of the loaded file's kind (``{"meta", "outcomes"}``)."""
    meta = meta_task(load)
    outcomes = []
    if meta["status"] == "ok":
        tm = meta["trials"][0]
        for p in plan:
            if p["kind"] == tm["kind"]:
                info = dict(p["info"], trials=[tm["name"]], cache_key=p["key"])
                outcomes.append(step_task(p["step"], "trial", [load], [(0, 0)], p["settings"], info, figures, dpi))
    return {"meta": meta, "outcomes": outcomes}


def _figure_png(fig: Any, dpi: int) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def step_task(step: Step, scope: str, loads: Sequence[Mapping[str, Any]], picks: Sequence[tuple[int, int]],
              settings: Mapping[str, Any], info: Mapping[str, Any], figures: bool, dpi: int,
              ) -> dict[str, Any]:
    """Worker: run one step on the picked trials ``[(load index, trial index)]``; never raises."""
    out = dict(info, status="ok", result=None, error=None, figures=[], elapsed_s=0.0, cpu_s=0.0, cached=False)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        trials = []
        for li, ti in picks:
            load = loads[li]
            if load["status"] != "ok":
                raise PipelineError(f"{info['files'][len(trials)]}: not loaded: {load['error']['message']}")
            trials.append(load["trials"][ti])
        fn = step.trial if scope == "trial" else step.pooled
        result = fn(trials, settings)
        out["result"] = jsonable(result.to_dict() if hasattr(result, "to_dict") else result)
        inner = _inner_failures(out["result"])
        if inner:  # the library went on past records it could not use (a batch): keep them visible
            out["inner_failures"] = inner
            if scope == "trial" and not any(r["quantity"] == "parameter" for r in param_rows(out)):
                more = f" (and {len(inner) - 1} more)" if len(inner) > 1 else ""
                raise PipelineError(f"{inner[0]['error']}{more}", inner=inner)
        if figures and step.figures is not None and settings.get("figures", True):
            import matplotlib
            matplotlib.use("Agg", force=False)
            for title, fig in step.figures(result, trials, scope, settings):
                out["figures"].append({"title": title, "png": None if fig is None else _figure_png(fig, dpi)})
    except Exception as exc:  # noqa: BLE001
        out.update(status="failed", error=_error_dict(exc))
    out["elapsed_s"], out["cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    return out


def _inner_failures(result: Any) -> list[dict[str, str]]:
    """The ``failures`` a library result lists itself (``[{"file", "error"}]``, the fit/compare contract)."""
    fails = result.get("failures") if isinstance(result, Mapping) else None
    if not isinstance(fails, list):
        return []
    out = []
    for f in fails:
        if isinstance(f, Mapping):
            err = f.get("error")
            msg = err.get("message") if isinstance(err, Mapping) else err
            out.append({"file": str(f.get("file", f.get("trial", ""))), "error": str(msg)})
        else:
            out.append({"file": "", "error": str(f)})
    return out


def validate_task(paths: Sequence[str], rules: str | None, baseline: str | None) -> dict[str, Any]:
    """Worker: run :func:`suwave_analysis.validate.validate` over the inputs."""
    info = {"kind": "all", "step": "validate", "scope": "pooled", "campaign": "", "trials": [], "files": []}
    out = dict(info, status="ok", result=None, error=None, figures=[], elapsed_s=0.0, cached=False)
    t0 = time.perf_counter()
    try:
        from ..validate import validate
        report = validate([Path(p) for p in paths], rules=rules, baseline=baseline)
        out["result"] = jsonable(report.to_dict())
        out["result"].setdefault("exit_code", getattr(report, "exit_code", None))
    except Exception as exc:  # noqa: BLE001
        out.update(status="failed", error=_error_dict(exc))
    out["elapsed_s"] = time.perf_counter() - t0
    return out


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
            self.task = self.bar.add_task("suwave run", total=0)

    def add(self, n: int = 1) -> None:
        if self.bar:
            self.bar.update(self.task, total=(self.bar.tasks[0].total or 0) + n)

    def done(self, what: str) -> None:
        if self.bar:
            self.bar.update(self.task, advance=1, description=what[:60])

    def stop(self) -> None:
        if self.bar:
            self.bar.stop()


def _default_out(spec: PipelineSpec) -> Path:
    return spec.out if spec.out is not None else Path.cwd() / "reports" / spec.name


def run_pipeline(pipeline: str | os.PathLike[str] | PipelineSpec, *, out: str | os.PathLike[str] | None = None,
                 workers: int | None = None, scheduler: str | None = None, client: Any = None,
                 force: bool = False, progress: bool | None = None,
                 catalogue: str | os.PathLike[str] | None = None) -> RunResult:
    """Run a pipeline and write its report.

    Parameters
    ----------
    pipeline : path or PipelineSpec
        A ``pipelines/*.toml`` file, or a spec from :func:`load_pipeline`.
    out : path, optional
        Output directory (default: the file's ``pipeline.out``, else ``reports/<name>/`` under the CWD).
    workers : int, optional
        Local worker processes (one thread each); default min(2, CPUs).
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:port``) instead of a local cluster.
    client : distributed.Client, optional
        Use this client (tests, notebooks).
    force : bool
        Recompute every step even when its cached result is still valid.
    progress : bool, optional
        Show a progress bar on stderr (default: when stderr is a terminal).
    catalogue : path, optional
        Results catalogue (Parquet dataset); default the pipeline's, else ``<out>/../catalogue.parquet``.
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

    units = []  # one per data file
    provenance_inputs = []
    for path, root in discover(spec.inputs, spec.exclude):
        sha = sha256_file(path)
        sides = [(s, sha256_file(s)) for s in sidecars_of(path, root)]
        campaign = _campaign_of(path, root)
        units.append({"path": path, "root": root, "campaign": campaign, "sha256": sha, "sidecars": sides})
        provenance_inputs.append({"path": str(path), "sha256": sha, "role": "data"})
        provenance_inputs.extend({"path": str(s), "sha256": h, "role": "sidecar"} for s, h in sides)
    stems: dict[str, int] = {}
    for u in units:  # trial names as load_trials gives them: the stem, or the path when stems repeat
        stems[u["path"].stem] = stems.get(u["path"].stem, 0) + 1
    for u in units:
        u["name"] = u["path"].stem if stems[u["path"].stem] == 1 else _relname(u["path"], u["root"])
        u["key"] = hash_key("trial", u["sha256"], [h for _, h in u["sidecars"]], overrides, u["name"],
                            code)
    if not units:
        raise PipelineError(f"{spec.path}: inputs {list(spec.input_patterns)}: found no data files, "
                            "expected trial files (sidecars, campaign.toml and README files are not data)")
    # a campaign.toml is shared by many files: list each input once
    seen_p: set[str] = set()
    provenance_inputs = [p for p in provenance_inputs if not (p["path"] in seen_p or seen_p.add(p["path"]))]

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
            for i, u in enumerate(units):
                cached_meta = None if force else cache.get("trials", u["key"])
                if cached_meta is not None:
                    metas[i] = cached_meta
                    u["cached_meta"] = True
                kinds = {t["kind"] for t in cached_meta["trials"]} if cached_meta else None
                plan, cands = [], []
                for cfg in spec.steps:
                    step = steps_reg[cfg.key]
                    if step.trial is None or (kinds is not None and cfg.kind not in kinds):
                        continue
                    key = hash_key("step", cfg.kind, cfg.name, dict(cfg.settings), u["key"], figs_on, dpi,
                                   code)
                    if step.unavailable() is not None:
                        cands.append((cfg, step, key, "unavailable"))
                    elif not force and cache.get("steps", key) is not None:
                        cands.append((cfg, step, key, "cached"))
                    else:
                        cands.append((cfg, step, key, "run"))
                        plan.append({"step": step, "kind": cfg.kind, "settings": dict(cfg.settings), "key": key,
                                     "info": _info(cfg, "trial", u, [], [str(u["path"])])})
                candidates[i] = cands
                if cached_meta is None or plan:
                    trial_futs[c.submit(trial_task, load_future(i), plan, figs_on, dpi, pure=False)] = i
                    bar.add()

            def settle(i: int) -> None:
                """Cached and unavailable per-trial outcomes of unit i, once its kind is known."""
                nonlocal hits
                meta = metas[i]
                if meta["status"] != "ok":
                    return
                kinds = {t["kind"] for t in meta["trials"]}
                for cfg, step, key, state in candidates[i]:
                    if cfg.kind not in kinds or state == "run":
                        continue
                    info = _info(cfg, "trial", units[i], [meta["trials"][0]["name"]], [str(units[i]["path"])])
                    if state == "unavailable":
                        _skip_unavailable(step, info, outcomes)
                        continue
                    cached = cache.get("steps", key)
                    if cached is not None:
                        hits += 1
                        outcomes.append(dict(cached, cached=True))

            for i in metas:
                if i not in trial_futs.values():
                    settle(i)
            for fut in as_completed(list(trial_futs)):
                i = trial_futs[fut]
                res = fut.result()
                metas[i] = res["meta"]
                if res["meta"]["status"] == "ok" and not units[i].get("cached_meta"):
                    cache.put("trials", units[i]["key"], res["meta"])
                for o in res["outcomes"]:
                    misses += 1
                    if o["status"] == "ok":
                        cache.put("steps", o["cache_key"], o)
                    outcomes.append(o)
                settle(i)
                bar.done(f"{units[i]['path'].name}")

            # 2. pooled steps, one per campaign and step, after the per-trial tasks
            pending: dict[Any, None] = {}
            groups: dict[tuple[str, str], list[int]] = {}
            for i in range(len(units)):
                if metas[i]["status"] == "ok":
                    groups.setdefault((metas[i]["trials"][0]["kind"], str(units[i]["campaign"])), []).append(i)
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
                                   sorted(units[i]["key"] for i in members), figs_on, dpi, code)
                    cached = None if force else cache.get("steps", key)
                    if cached is not None:
                        hits += 1
                        outcomes.append(dict(cached, cached=True))
                        continue
                    f = c.submit(step_task, step, "pooled", [load_future(i) for i in members],
                                 [(n, 0) for n in range(len(members))], dict(cfg.settings),
                                 dict(info, cache_key=key), figs_on, dpi, pure=False)
                    pending[f] = None
                    bar.add()
            if spec.validate is not None:
                v = spec.validate
                f = c.submit(validate_task, [str(p) for p in spec.inputs],
                             None if v["rules"] is None else str(v["rules"]),
                             None if v["baseline"] is None else str(v["baseline"]), pure=False)
                pending[f] = None
                bar.add()

            for fut in as_completed(list(pending)):
                res = fut.result()
                if res.get("cache_key"):
                    misses += 1
                    if res["status"] == "ok":
                        cache.put("steps", res["cache_key"], res)
                outcomes.append(res)
                bar.done(f"{res['kind']} {res['step']} {', '.join(res['trials'])[:40]}")
            for f in loads.values():
                f.release()
    finally:
        bar.stop()

    elapsed = time.perf_counter() - t_start
    finished = datetime.now(timezone.utc)
    trials = _trial_table(units, metas, outcomes)
    outcomes.sort(key=lambda o: (_KIND_ORDER.get(o["kind"], 9), o["scope"] != "pooled", o["step"], o["trials"]))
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
    results: dict[str, Any] = {
        "pipeline": {"name": spec.name, "title": spec.title, "description": spec.description,
                     "file": str(spec.path), "sha256": spec.sha256, "steps": spec.to_dict()["steps"]},
        "run": {"id": run_id, "started_utc": started.isoformat(timespec="seconds"),
                "finished_utc": finished.isoformat(timespec="seconds"), "elapsed_s": round(elapsed, 3),
                "package_version": __version__, "python": platform.python_version(),
                "workers": n_workers, "scheduler": scheduler or "local", "forced": force,
                "cache": {"hits": hits, "misses": misses}},
        "trials": trials,
        "steps": [{k: v for k, v in o.items() if k != "figures"}
                  | {"figures": [f["title"] for f in o.get("figures", [])]} for o in outcomes],
        "failures": failures,
        "provenance": {"inputs": provenance_inputs, "package_version": __version__, "code_fingerprint": code,
                       "pipeline_sha256": spec.sha256, "pipeline_file": str(spec.path),
                       "date_utc": started.isoformat(timespec="seconds")},
    }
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
               for o in outcomes for f in o.get("figures", []) if f.get("png")]
    atomic_write(index, render_report(results, figures))
    return RunResult(out_dir, results, index, results_json, params_csv, cat_path, params)


_KIND_ORDER = {"thrust": 0, "impact": 1, "takeoff": 2, "all": 3}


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
