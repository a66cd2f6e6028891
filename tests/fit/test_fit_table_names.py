"""Console tables of ``suwave fit thrust|impact`` show every trial name whole, however long."""

from __future__ import annotations

from pathlib import Path

import pytest

from suwave_analysis.cli import main
from suwave_analysis.kinds.trials import NAME_MAX_WIDTH, name_table

LONG_STEM = "static_thrust_stand_motor_TMotor_F80_prop_5x4_battery_6S"  # + ".csv": 60 characters


def _rename(directory: Path, old_stem: str, new_stem: str) -> Path:
    """Rename a synthetic trial and its sidecar; returns the new data file."""
    for p in directory.glob(old_stem + ".*"):
        p.rename(p.with_name(new_stem + p.suffix))
    return directory / f"{new_stem}.csv"


@pytest.fixture(scope="module")
def long_named(tmp_path_factory):
    from suwave_analysis.synth import make_campaign

    root = tmp_path_factory.mktemp("fitnames")
    make_campaign(root / "th", "thrust", 1, seed=1, thrust_format="plain")
    make_campaign(root / "im", "impact", 2, seed=2)
    thrust = _rename(root / "th" / "thrust", "stand_01", LONG_STEM)
    drop = _rename(root / "im" / "impact", "drop_01", "drop_" + "x" * 50 + "_01")
    very_long = _rename(root / "im" / "impact", "drop_02", "drop_" + "y" * 90 + "_02")
    return thrust, drop, very_long


def test_thrust_table_shows_a_60_character_file_name_whole(long_named, capsys) -> None:
    thrust, _, _ = long_named
    assert len(thrust.name) == 60
    assert main(["fit", "thrust", str(thrust), "--no-pooled"]) == 0
    lines = capsys.readouterr().out.splitlines()
    row = [ln for ln in lines if ln.startswith(thrust.name)]
    assert len(row) == 1 and row[0][60:65] == "    0"  # the name, then the step (index) on the same line
    assert lines[0].startswith(f"{'file':<60} step")  # the column is as wide as the name


def test_impact_table_shows_long_drop_names_whole(long_named, capsys) -> None:
    _, drop, very_long = long_named
    assert main(["fit", "impact", str(drop.parent)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines if ln.startswith("drop_x")] == [drop.stem]
    # a name longer than the widest column stands on its own line, its numbers on the next
    i = lines.index(very_long.stem)
    assert len(very_long.stem) > NAME_MAX_WIDTH
    assert lines[i + 1].startswith(" " * len(drop.stem)) and len(lines[i + 1].split()) == 7  # v0, its source, five results
    assert not any("…" in ln for ln in lines)


def test_name_table_aligns_to_the_longest_name() -> None:
    lines = name_table("file", "value", [("a", "1"), ("b" * 40, "2")])
    assert lines == [f"{'file':<40} value", f"{'a':<40} 1", f"{'b' * 40} 2"]
    lines = name_table("file", "value", [("a", "1"), ("c" * 70, "2")], max_width=64)
    assert lines == [f"{'file':<28} value", f"{'a':<28} 1", "c" * 70, f"{'':<28} 2"]
