"""The code fingerprint in the cache keys: stable, follows code edits, recorded in the provenance."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

import suwave_analysis
from pipeline_fakes import FakeSteps, make_campaign, write_pipeline
from suwave_analysis import __version__
from suwave_analysis.pipeline import run as run_mod
from suwave_analysis.pipeline import run_pipeline
from suwave_analysis.pipeline.fingerprint import code_fingerprint

distributed = pytest.importorskip("distributed")

_fresh = code_fingerprint.__wrapped__  # the uncached computation


@pytest.fixture()
def tree(tmp_path: Path) -> Path:
    """A copy of the installed package's code (no byte-compiled files)."""
    src = Path(suwave_analysis.__file__).parent
    return Path(shutil.copytree(src, tmp_path / "pkg" / "suwave_analysis",
                                ignore=shutil.ignore_patterns("__pycache__")))


def test_fingerprint_is_the_version_and_a_sha256_and_is_computed_once() -> None:
    fp = code_fingerprint()
    assert re.fullmatch(re.escape(__version__) + r"\+[0-9a-f]{64}", fp)
    assert code_fingerprint() is fp  # cached for the process


def test_fingerprint_is_stable_and_does_not_depend_on_where_the_tree_lives(tree: Path, tmp_path: Path) -> None:
    other = shutil.copytree(tree, tmp_path / "elsewhere" / "suwave_analysis")
    assert _fresh(tree) == _fresh(tree) == _fresh(other)
    assert code_fingerprint(tree) == code_fingerprint(tree) == _fresh(tree)


def test_fingerprint_changes_when_code_changes(tree: Path) -> None:
    before = _fresh(tree)
    target = tree / "pipeline" / "cache.py"
    original = target.read_bytes()
    target.write_bytes(original + b"\n# an edit\n")
    edited = _fresh(tree)
    assert edited != before
    target.write_bytes(original)
    assert _fresh(tree) == before
    # a new TOML file counts, so does a renamed module
    (tree / "extra.toml").write_text("a = 1\n")
    assert _fresh(tree) not in (before, edited)
    (tree / "extra.toml").unlink()
    (tree / "pipeline" / "cache.py").rename(tree / "pipeline" / "cache2.py")
    assert _fresh(tree) != before


def test_fingerprint_ignores_files_that_are_not_code(tree: Path) -> None:
    before = _fresh(tree)
    (tree / "notes.txt").write_text("not code\n")
    (tree / "__pycache__").mkdir(exist_ok=True)
    (tree / "__pycache__" / "stale.py").write_text("x = 1\n")
    (tree / "pipeline" / "run.cpython-311.pyc").write_bytes(b"\x00\x01")
    assert _fresh(tree) == before


def test_cache_keys_follow_the_code_fingerprint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    make_campaign(tmp_path)
    pipe = write_pipeline(tmp_path)
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0") \
            as cluster, distributed.Client(cluster) as client, FakeSteps():
        first = run_pipeline(pipe, out=out, client=client)
        assert first.results["provenance"]["code_fingerprint"] == code_fingerprint()
        assert first.results["provenance"]["package_version"] == __version__
        assert run_pipeline(pipe, out=out, client=client).results["run"]["cache"] == {"hits": 5, "misses": 0}
        # same version, edited code: nothing comes from the cache
        monkeypatch.setattr(run_mod, "code_fingerprint", lambda: f"{__version__}+{'0' * 64}")
        edited = run_pipeline(pipe, out=out, client=client)
        assert edited.results["run"]["cache"] == {"hits": 0, "misses": 5}
        assert edited.results["provenance"]["code_fingerprint"] == f"{__version__}+{'0' * 64}"
