"""Outputs of a validation run: JUnit XML, GitHub annotations and a Markdown job summary."""

from __future__ import annotations

import os
import socket
import xml.etree.ElementTree as ET
from datetime import datetime, timezone
from os import PathLike
from pathlib import Path

from .findings import Finding, ValidationReport

__all__ = ["write_junit", "github_annotations", "markdown_summary", "JUNIT_XSD"]

JUNIT_XSD = Path(__file__).with_name("junit.xsd")


def _fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def write_junit(report: ValidationReport, path: str | PathLike[str]) -> Path:
    """Write one ``<testcase>`` per file x check (classname = file, name = check@version).

    The measured value, limit and unit are ``<properties>``; failures carry the message; not-applicable
    checks are ``<skipped>``; warnings pass with the message in ``<system-out>``. Written atomically.
    """
    suites = ET.Element("testsuites", name="suwave validate")
    totals = {"tests": 0, "failures": 0, "skipped": 0}
    stamp = datetime.now(timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "")
    for file, findings in report.by_file().items():
        n_fail = sum(f.status == "fail" for f in findings)
        n_skip = sum(f.status == "skip" for f in findings)
        suite = ET.SubElement(suites, "testsuite", name=file, tests=str(len(findings)), failures=str(n_fail),
                              errors="0", skipped=str(n_skip), time="0", timestamp=stamp,
                              hostname=socket.gethostname())
        for f in findings:
            _case(suite, f)
        totals["tests"] += len(findings)
        totals["failures"] += n_fail
        totals["skipped"] += n_skip
    for key, val in totals.items():
        suites.set(key, str(val))
    suites.set("errors", "0")
    suites.set("time", f"{report.elapsed_s:.3f}")
    ET.indent(suites)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    ET.ElementTree(suites).write(tmp, encoding="utf-8", xml_declaration=True)
    tmp.replace(path)
    return path


def _case(suite: ET.Element, f: Finding) -> None:
    case = ET.SubElement(suite, "testcase", name=f.check_id, classname=f.file, time="0")
    if f.line:
        case.set("line", str(f.line))
    props = {"value": f.value, "limit": f.limit, "unit": f.unit or None, "channel": f.channel,
             "location": f.location, "status": f.status}
    present = {k: v for k, v in props.items() if v is not None}
    for key, val in (f.details or {}).items():  # nested figures flattened: submerged_fraction.SUWAVE:B2
        present.update({f"{key}.{k}": v for k, v in val.items()} if isinstance(val, dict) else {key: val})
    if present:
        pe = ET.SubElement(case, "properties")
        for k, v in present.items():
            ET.SubElement(pe, "property", name=k, value=_fmt(v))
    if f.status == "fail":
        ET.SubElement(case, "failure", message=f.message, type=f.check).text = f.message
    elif f.status == "skip":
        ET.SubElement(case, "skipped", message=f.message)
    elif f.status == "warn":
        ET.SubElement(case, "system-out").text = f"warning: {f.message}"


def _escape(text: str, prop: bool = False) -> str:
    """GitHub workflow-command escaping (data and, for properties, also ':' and ',')."""
    out = text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
    if prop:
        out = out.replace(":", "%3A").replace(",", "%2C")
    return out


def github_annotations(report: ValidationReport) -> list[str]:
    """``::error file=...,line=...,title=...::message`` lines for failures and ``::warning`` for warnings."""
    lines = []
    for f in report.findings:
        if f.status not in ("fail", "warn"):
            continue
        level = "error" if f.status == "fail" else "warning"
        props = [f"file={_escape(f.file, True)}"]
        if f.line:
            props.append(f"line={f.line}")
        props.append(f"title={_escape(f.check_id, True)}")
        where = f" [{f.location}]" if f.location else ""
        lines.append(f"::{level} {','.join(props)}::{_escape(f.message + where)}")
    return lines


def markdown_summary(report: ValidationReport) -> str:
    """A Markdown table (one row per file) for ``$GITHUB_STEP_SUMMARY``."""
    c = report.counts()
    head = "PASSED" if report.exit_code == 0 else "FAILED"
    rows = [f"## suwave validate: {head}", "",
            f"{len(report.files)} files · {c['pass']} passed · {c['fail']} failed · {c['warn']} warnings · "
            f"{c['skip']} not applicable", "",
            "| file | passed | failed | warnings | failing checks |", "|---|---:|---:|---:|---|"]
    for file, fs in report.by_file().items():
        failing = sorted({f.check_id for f in fs if f.status == "fail"})
        rows.append(f"| `{file}` | {sum(f.status == 'pass' for f in fs)} | {sum(f.status == 'fail' for f in fs)} "
                    f"| {sum(f.status == 'warn' for f in fs)} | {', '.join(failing) or '–'} |")
    return "\n".join(rows) + "\n"


def write_step_summary(report: ValidationReport) -> bool:
    """Append the Markdown summary to ``$GITHUB_STEP_SUMMARY``; False when the variable is not set."""
    target = os.environ.get("GITHUB_STEP_SUMMARY")
    if not target:
        return False
    with open(target, "a", encoding="utf-8") as fh:
        fh.write(markdown_summary(report))
    return True
