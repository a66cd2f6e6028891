#!/usr/bin/env python
"""Regenerate ``sample_logs/``: the small embedded campaign that the README's pipeline run analyses.

    python tools/make_sample_logs.py            # rewrite sample_logs/ in place
    python tools/make_sample_logs.py --out DIR  # write elsewhere
    python tools/make_sample_logs.py --check    # regenerate in a temporary directory and compare with
                                                # sample_logs/ (exit 1 on any difference beyond the tolerance)

The campaign (seed :data:`SEED`, realistic noise) holds 3 takeoff trials under motion capture (Vicon Nexus
CSV, 200 Hz), 8 drops (512 Hz accelerometer CSV, 2-10 m/s), 3 stand logs (two plain 1 kHz logs and one
RCbenchmark export) and 2 righting trials (Vicon, 200 Hz, docs/model.md §8), each with a sidecar, plus
``campaign.toml``. The data come from docs/model.md's models with
ONE hidden effect on the vehicle, :data:`HIDDEN` (wing aerodynamics, docs/model.md §5 ``wing_aero``): the base
takeoff model flies in a vacuum, so a comparison shows it failing after the latch, and the diagnosis should
name ``wing_aero`` and show the error falling to the noise floor once it is added. The righting trials are
the same vehicle, so they carry the same wing aerodynamics (the righting model accepts takeoff effects):
their diagnosis should find ``wing_aero`` independently. Drops and stand logs are clean: there the diagnosis
must report no missing effect. ``README.md`` (written by this script) documents the truth; ``sha256.json``
lists the committed files and their checksums (a test checks that the files on disk are the ones listed).

``--check`` compares a fresh regeneration with the committed files *to a tolerance*, never byte for byte:
the last digit of a full-precision float differs between builds of numpy and scipy (libm, SIMD paths), so
a byte comparison fails on machines that compute correctly. Every number must agree within
:data:`RTOL` relative (plus :data:`ATOL` absolute, for values that should be 0), and everything that is
not a number (headers, names, units, separators, the count of rows and columns) must be identical. The
manifest's event times and angles and the righting tracks, which an adaptive integration through events
produced, have :data:`EVENT_TOLERANCE`.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import re
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from suwave_analysis.synth import make_campaign, make_righting_campaign  # noqa: E402
from suwave_analysis.synth.campaign import relative_manifest  # noqa: E402

SEED = 2017  #: the campaign seed (the paper's year)
COUNTS = {"takeoff": 3, "impact": 8, "thrust": 3}
N_RIGHTING = 2  #: righting trials (docs/model.md §8): the same vehicle, so the same hidden wing aerodynamics
#: the one hidden effect: catalogue name and its true parameters (docs/model.md §5 typical values)
HIDDEN = {"takeoff": ("wing_aero", {"A_W": 0.12, "L_AC": 0.17, "C_m0": 0.0})}
RTOL = 1e-9  #: relative tolerance of a regenerated number against the committed one (a build differs by ~1e-16)
ATOL = 1e-12  #: absolute tolerance, for numbers that are zero up to rounding
#: file or folder -> (rtol, atol) of numbers that an adaptive integration through events produced: the manifest's
#: truth (latch time and angle, t_righted) and the righting trials' marker tracks [mm] come from the compiled
#: Dormand-Prince run at rtol 1e-8 (docs/model.md), and another numba/LLVM build accepts other steps near the
#: events: measured between numba 0.59 and 0.68, events move by up to 2.7e-7 s and 1.2e-6 deg, righting markers
#: by up to 3e-4 mm beyond their printed precision. 1e-5 s or deg and 0.01 mm are far below what the data
#: resolve (5 ms frames, 0.5 mm noise) and far above what a build changes; any change of the generator moves
#: them by more. The takeoff, drop and stand files reproduce to RTOL.
EVENT_TOLERANCE = {"manifest.json": (1e-6, 1e-5), "righting/": (1e-6, 0.01)}
SUMS = "sha256.json"  #: {relative path: sha256} of every generated file (a .json, so the loader skips it)
GENERATED = ("campaign.toml", "manifest.json", "README.md", SUMS, "takeoff", "impact", "thrust", "righting")


def build(out: Path) -> list[Path]:
    """Write the campaign into ``out`` (generated entries are replaced, nothing else is touched)."""
    out.mkdir(parents=True, exist_ok=True)
    for name in GENERATED:
        p = out / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()
    # righting first: its writer also writes a campaign.toml, which make_campaign then replaces
    rig = make_righting_campaign(out, N_RIGHTING, hidden_effect=HIDDEN["takeoff"], seed=SEED, noise="realistic",
                                 name="sample_logs", write_manifest=False)
    man = make_campaign(out, COUNTS, hidden_effect=HIDDEN, seed=SEED, noise="realistic", name="sample_logs")
    man = dataclasses.replace(man, trials=[*man.trials, *rig.trials],
                              hidden_effect={**man.hidden_effect, **rig.hidden_effect})
    (out / "manifest.json").write_text(json.dumps(relative_manifest(man.to_dict(), out), indent=1,
                                                  sort_keys=True) + "\n", encoding="utf-8")
    (out / "README.md").write_text(_readme(man), encoding="utf-8")
    files = sorted(p for p in out.rglob("*") if p.is_file() and p.name != SUMS)
    sums = {p.relative_to(out).as_posix(): _sha(p) for p in files}
    (out / SUMS).write_text(json.dumps(sums, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return files


_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf", re.IGNORECASE)


def tolerance(name: str) -> tuple[float, float]:
    """``(rtol, atol)`` of a generated file (relative path): :data:`EVENT_TOLERANCE`, else :data:`RTOL`, :data:`ATOL`."""
    return next((tol for key, tol in EVENT_TOLERANCE.items() if name == key or name.startswith(key)), (RTOL, ATOL))


def differences(expected: Path, got: Path, rtol: float = RTOL, atol: float = ATOL, limit: int = 3) -> list[str]:
    """How ``got`` differs from ``expected`` (two files), up to ``limit`` lines; empty when they agree.

    The files agree when their non-numeric text is identical and every number is within ``rtol`` relative
    (plus ``atol`` absolute) of the committed one, or one unit of its last printed digit away (a value
    rounded to the file's precision flips its last digit when a build moves it across a rounding boundary).
    Numbers are compared token by token, line by line.
    """
    a, b = expected.read_bytes(), got.read_bytes()
    if a == b:
        return []
    la, lb = a.splitlines(), b.splitlines()
    if len(la) != len(lb):
        return [f"{len(lb)} lines, expected {len(la)}"]
    out: list[str] = []
    for i, (x, y) in enumerate(zip(la, lb), 1):
        if x == y:
            continue
        if _NUMBER.split(x) != _NUMBER.split(y):
            out.append(f"line {i}: text differs: {y[:80]!r}, expected {x[:80]!r}")
        else:
            for u, v in zip(_NUMBER.findall(x), _NUMBER.findall(y)):
                fu, fv = float(u), float(v)
                same = (math.isnan(fu) and math.isnan(fv)) or fu == fv or \
                    abs(fu - fv) <= max(atol + rtol * abs(fu), 1.000001 * _last_digit(u))
                if not same:
                    out.append(f"line {i}: {v.decode()} where {u.decode()} is committed "
                               f"(beyond {rtol:g} relative, {atol:g} absolute)")
                    break
        if len(out) >= limit:
            break
    return out


def _last_digit(token: bytes) -> float:
    """One unit of a rounded number's last digit (``b"-35.0426"`` -> 1e-4); 0 for integers (counts must
    match) and for full-precision floats (15 or more significant digits: :data:`RTOL` covers them)."""
    mant, _, exp = token.lower().partition(b"e")
    digits = mant.lstrip(b"+-")
    if b"." not in digits or len(digits.replace(b".", b"").lstrip(b"0")) >= 15:
        return 0.0
    decimals = len(digits.partition(b".")[2])
    return 10.0 ** (int(exp or 0) - decimals)


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _readme(man) -> str:
    eff = man.hidden_effect["takeoff"]
    lines = [
        "# sample_logs: a small synthetic SUWAVE campaign with one hidden effect",
        "",
        "Generated by `python tools/make_sample_logs.py` (do not edit by hand; `--check` verifies that the",
        f"script reproduces these files: the same text, every number within {RTOL:g} relative; `sha256.json`",
        "lists the committed files). Seed "
        f"{man.seed}, realistic sensor noise (`suwave_analysis.synth.Noise()`).",
        "",
        "Everything here was simulated with docs/model.md's models, seen through simulated instruments and",
        "written in the real file formats, so the truth is known exactly.",
        "",
        "## The hidden effect (the truth the analysis should find)",
        "",
        f"The **takeoff** trials were simulated with the base takeoff model **plus `{eff['name']}`** "
        "(docs/model.md §5: flat-plate aerodynamic normal force on the wing at r_A = -L_AC x̂W),",
        "with these true parameters:",
        "",
        "| parameter | value |",
        "|---|---|",
    ]
    lines += [f"| `{k}` | {v:g} |" for k, v in eff["params"].items()]
    lines += [
        "",
        "The base model has no aerodynamics (the paper: the simulation 'diverges after one second'), so a",
        "comparison with the base model fails mostly after the latch, and a diagnosis should name",
        f"`{eff['name']}` and show the error falling to the motion-capture noise floor (0.5 mm) once it is",
        "added. The **righting** trials (docs/model.md §8) are the same vehicle, so they were simulated with",
        f"the base righting model **plus the same `{eff['name']}`** (same parameters; the righting model accepts",
        "takeoff effects): their diagnosis should find it independently, with its own before/after story.",
        "The **drops** and **stand logs** were simulated with the base impact and thrust models only: there",
        "the right verdict is *no missing effect*. Each sidecar repeats the truth in a `[hidden_effect]`",
        "table (takeoffs and righting trials only), which the analysis never reads.",
        "",
        "## Files",
        "",
        "| file | what | truth |",
        "|---|---|---|",
    ]
    for t in man.trials:
        rel = t.path.relative_to(man.out_dir).as_posix()
        if t.kind == "takeoff":
            tr = t.truth
            what = f"Vicon Nexus Trajectories CSV, {tr['rate_hz']:g} Hz, subject SUWAVE, markers W1-W3, B1-B3"
            truth = (f"qC = {tr['motor_angle_deg']:.3f} deg, command at t = {tr['t_command_s']:.6f} s, "
                     f"latch {tr['latch_angle_deg']:.2f} deg {tr['latch_time_s']:.4f} s after it ({tr['outcome']})"
                     if tr.get("latch_angle_deg") is not None else
                     f"qC = {tr['motor_angle_deg']:.3f} deg, command at t = {tr['t_command_s']:.6f} s")
        elif t.kind == "impact":
            tr = t.truth
            what = "drop accelerometer CSV, 512 Hz, ±16 g, 16 bit, decel axis +x"
            truth = (f"entry {tr['v_impact_mps']:.3f} m/s at t = {tr['t_entry_s']:.4f} s, "
                     f"peak {tr['peak_decel_mps2']:.1f} m/s², depth {tr['max_depth_m']:.3f} m")
        elif t.kind == "righting":
            tr = t.truth
            what = f"Vicon Nexus Trajectories CSV, {tr['rate_hz']:g} Hz, capsized ({tr['start']}) start"
            truth = (f"qC = {tr['motor_angle_deg']:.3f} deg, command at t = {tr['t_command_s']:.6f} s, "
                     f"{tr['outcome']}" + (f", upright at t = {tr['t_righted_s']:.4f} s"
                                           if tr.get("t_righted_s") is not None else ""))
        else:
            tr = t.truth
            what = ("plain `t_s,command,thrust_N`, 1 kHz" if tr["format"] == "plain"
                    else "RCbenchmark/Tyto 1580 export (gf), ~50 Hz")
            truth = (f"T_ss = {t.params['T_ss']:g} N, tau = {t.params['tau']:g} s, t0 = {t.params['t0']:g} s, "
                     f"command at {tr['t_command_s']:.4f} s, tare {tr['tare_N']:+.4f} N")
        lines.append(f"| `{rel}` | {what} | {truth} |")
    lines += [
        "",
        "`manifest.json` holds the complete truth (every parameter, seed, event time, sensor bias and tare);",
        "the campaign loader ignores it. Sensor model: markers 0.5 mm white noise, underwater markers are",
        "gaps, random 1-6 frame dropouts (0.4 per marker per second); accelerometer 0.02 g white noise,",
        "bias within ±0.03 g per axis, cross-axis coupling up to 8 %, 16-bit quantisation over ±16 g; stand",
        "0.02 N noise, tare within ±0.4 N, propeller vibration 0.05 N at 160 Hz (full thrust).",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "sample_logs", help="output directory")
    ap.add_argument("--check", action="store_true",
                    help="regenerate in a temporary directory and compare with OUT (numbers to a tolerance)")
    args = ap.parse_args(argv)
    if not args.check:
        files = build(args.out)
        size = sum(p.stat().st_size for p in files)
        print(f"wrote {len(files)} files, {size / 1e6:.2f} MB, to {args.out}")
        return 0
    return check(args.out)


def check(out: Path) -> int:
    """Regenerate in a temporary directory and compare with ``out`` (see :func:`differences`); 0 when equal."""
    listed = json.loads((out / SUMS).read_text(encoding="utf-8"))
    problems = [f"  {n}: on disk {_sha(out / n)[:12]}, listed {d[:12]} in {SUMS}" if (out / n).is_file()
                else f"  {n}: listed in {SUMS}, missing on disk" for n, d in sorted(listed.items())
                if not (out / n).is_file() or _sha(out / n) != d]
    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp) / "sample_logs"
        build(fresh)
        made = json.loads((fresh / SUMS).read_text(encoding="utf-8"))
        for n in sorted(set(listed) | set(made)):
            if n not in made or n not in listed:
                problems.append(f"  {n}: {'not regenerated' if n not in made else 'regenerated but not committed'}")
            elif (out / n).is_file():
                problems += [f"  {n}: {d}" for d in differences(out / n, fresh / n, *tolerance(n))]
    if not problems:
        print(f"sample_logs reproduced ({len(listed)} files; numbers within {RTOL:g} relative, {ATOL:g} absolute; "
              "integrated events: " + ", ".join(f"{k} within {a:g}" for k, (_, a) in EVENT_TOLERANCE.items()) + ")")
        return 0
    print("sample_logs differ from a fresh regeneration:")
    print("\n".join(problems))
    return 1


if __name__ == "__main__":
    sys.exit(main())
