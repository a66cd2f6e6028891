"""``cli/_common.py``: the --plot suffix check (plot_option / check_plot_path) and its use by simulate/sweep."""

from __future__ import annotations

import click
import pytest
from click.testing import CliRunner

from suwave_analysis.cli import main
from suwave_analysis.cli._common import check_plot_path, plot_formats, plot_option


def test_plot_formats_are_matplotlibs():
    fmts = plot_formats()
    assert {"png", "pdf", "svg"} <= set(fmts) and "txt" not in fmts


@pytest.mark.parametrize("value", [None, "a.png", "dir/b.PDF", "c.svg"])
def test_callback_accepts_supported_suffixes(value):
    assert check_plot_path(None, None, value) == value


@pytest.mark.parametrize("value, found", [("x.txt", "format 'txt'"), ("x", "no file extension"),
                                          ("x.png.csv", "format 'csv'")])
def test_callback_rejects_the_rest(value, found):
    with pytest.raises(click.BadParameter, match=found) as info:
        check_plot_path(None, None, value)
    assert "\n" not in info.value.format_message() and ".png" in info.value.format_message()


def test_plot_option_on_a_command(tmp_path):
    @click.command()
    @plot_option()
    def cmd(plot):
        click.echo(f"plot={plot}")

    runner = CliRunner()
    assert runner.invoke(cmd, ["--plot", "f.svg"]).output == "plot=f.svg\n"
    assert runner.invoke(cmd, []).output == "plot=None\n"
    res = runner.invoke(cmd, ["--plot", "f.txt"])
    assert res.exit_code == 2 and "Invalid value for '--plot'" in res.output and "format 'txt'" in res.output


@pytest.mark.parametrize("argv", [["simulate", "impact"], ["simulate", "takeoff"], ["simulate", "thrust"],
                                  ["sweep", "takeoff"], ["sweep", "impact"]])
def test_simulate_and_sweep_reject_a_bad_plot_suffix_before_running(argv, tmp_path, capsys):
    target = tmp_path / "x.txt"
    assert main([*argv, "--plot", str(target)]) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "format 'txt'" in errors[0] and "Traceback" not in err
    assert not target.exists()
