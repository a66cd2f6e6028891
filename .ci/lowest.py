"""Print a pip constraints file pinning every dependency of pyproject.toml to its lowest allowed version.

``name>=X`` becomes ``name==X`` (extras dropped: the constraint applies to the distribution). A requirement
without a lower bound is left free. CI installs the package with these constraints to test the oldest
versions that pyproject.toml promises to support (``.ci/run``).

    python .ci/lowest.py [--extra test] > constraints.txt
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_REQ = re.compile(r"^\s*([A-Za-z0-9_.-]+)(\[[^\]]*\])?\s*(.*)$")


def lowest(requirements: list[str]) -> list[str]:
    """``["numpy>=1.26", "dask[distributed]>=2024.1", "wheel"]`` -> ``["numpy==1.26", "dask==2024.1"]``."""
    out = []
    for req in requirements:
        m = _REQ.match(req.split(";")[0])
        if not m:
            continue
        low = re.search(r">=\s*([0-9][^,\s]*)", m.group(3))
        if low:
            out.append(f"{m.group(1)}=={low.group(1)}")
    return out


def main(argv: list[str]) -> int:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    reqs = list(project["dependencies"])
    if "--extra" in argv:
        for extra in argv[argv.index("--extra") + 1].split(","):
            reqs += project["optional-dependencies"][extra]
    print("\n".join(lowest(reqs)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
