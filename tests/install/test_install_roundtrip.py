"""Install, run, uninstall, reinstall editable, run: nothing is ever written into the installed package.

The issue this guards: a run wrote numba's cache files into ``site-packages/suwave_analysis/**/__pycache__``;
``pip uninstall`` left them (they are not in pip's record of the install) and the leftover folder then hid a
later editable install, so every ``suwave`` call failed with ``cannot import name '__version__'``.

The test builds a throw-away virtual environment that sees the current environment's dependencies through a
``.pth`` line (no network, no dependency downloads) and installs this checkout into it with
``--no-deps --no-build-isolation`` (needs setuptools and wheel, which the ``test`` extra lists). It installs a
copy of the package sources, so the build leaves nothing (``build/``, ``*.egg-info``) in the checkout.
"""

from __future__ import annotations

import os
import shutil
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.slow


def _run(args: list[str], env: dict[str, str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    res = subprocess.run(args, env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{' '.join(map(str, args))} exited {res.returncode}:\n{res.stdout}\n{res.stderr}"
    return res


def _package_files(site_dir: Path) -> set[str]:
    pkg = site_dir / "suwave_analysis"
    return {p.relative_to(site_dir).as_posix() for p in pkg.rglob("*") if p.is_file()} if pkg.exists() else set()


def _recorded(site_dir: Path) -> set[str]:
    (dist,) = site_dir.glob("suwave_analysis-*.dist-info")
    rows = (dist / "RECORD").read_text(encoding="utf-8").splitlines()
    return {r.split(",")[0] for r in rows if r.startswith("suwave_analysis/")}


@pytest.mark.skipif(sys.prefix == sys.base_prefix, reason="needs to run inside a virtual environment")
def test_install_run_uninstall_editable_run(tmp_path: Path) -> None:
    pytest.importorskip("wheel", reason="the offline build needs the 'wheel' package (pip install -e '.[test]')")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    site_dir = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                   capture_output=True, text=True, check=True).stdout.strip())
    parents = [p for p in {sysconfig.get_paths()["purelib"], *site.getsitepackages()} if Path(p).is_dir()]
    (site_dir / "_parent_env.pth").write_text("\n".join(parents) + "\n", encoding="utf-8")
    cache = tmp_path / "cache"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "VIRTUAL_ENV")}
    env.update(SUWAVE_CACHE_DIR=str(cache), PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    src = tmp_path / "src"
    shutil.copytree(ROOT / "suwave_analysis", src / "suwave_analysis", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    work = tmp_path / "work"  # run from elsewhere, so the checkout is not importable from the current directory
    work.mkdir()
    pip = [str(py), "-m", "pip", "--no-cache-dir"]
    suwave = [str(venv / "bin" / "suwave")]

    # 1. a regular (non-editable) install, then a run that compiles the kernels
    _run([*pip, "install", "--no-deps", "--no-build-isolation", "--quiet", str(src)], env, work)
    installed = _package_files(site_dir)
    assert installed and installed <= _recorded(site_dir)
    out = _run([*suwave, "simulate", "impact", "--velocity", "5"], env, work).stdout
    assert "peak" in out
    assert _package_files(site_dir) == installed, "a run wrote into the installed package"
    assert any(cache.rglob("*.nbi")), "the compiled kernels were not cached in SUWAVE_CACHE_DIR"

    # 2. uninstall leaves nothing behind
    _run([*pip, "uninstall", "--yes", "--quiet", "suwave-analysis"], env, work)
    assert not (site_dir / "suwave_analysis").exists(), sorted(_package_files(site_dir))[:5]

    # 3. an editable install of the same checkout works, runs, and reports its version
    _run([*pip, "install", "--no-deps", "--no-build-isolation", "--quiet", "-e", str(src)], env, work)
    assert "peak" in _run([*suwave, "simulate", "impact", "--velocity", "5"], env, work).stdout
    version = _run([*suwave, "--version"], env, work).stdout
    assert version.startswith("suwave, version ") and "unknown" not in version
    _run([*pip, "uninstall", "--yes", "--quiet", "suwave-analysis"], env, work)
