"""``suwave validate``: exit 0 when every check passes, 1 when one fails, 2 for a usage or tool error."""

from __future__ import annotations

import sys

import click

from ._common import segment_option, write_json


@click.command("validate")
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--rules", "rules_path", type=click.Path(), default=None,
              help="TOML rules file (defaults: suwave_analysis/validate/default_rules.toml).")
@click.option("--junit", "junit_path", type=click.Path(), default=None, help="Write JUnit XML here.")
@click.option("--format", "fmt", type=click.Choice(["text", "json", "github"]), default="text", show_default=True,
              help="text for people, json for scripts, github for workflow annotations + job summary.")
@click.option("--baseline", type=click.Path(), default=None,
              help="results.json (suwave run) or `suwave fit --json` output: enables the model gates.")
@click.option("--verbose", "-v", is_flag=True, help="Text format: list passing and skipped checks too.")
@segment_option("Each chosen segment is checked as a trial of its kind instead of the log as a whole.")
@click.pass_context
def command(ctx: click.Context, paths: tuple[str, ...], rules_path: str | None, junit_path: str | None,
            fmt: str, baseline: str | None, verbose: bool, segment: str | None) -> None:
    """Check data files and campaign directories before anyone analyses them.

    Exit codes: 0 all checks passed, 1 a check failed, 2 usage or tool error (bad rules file, missing path).
    """
    from rich.progress import Progress

    from ..validate import github_annotations, load_rules, markdown_summary, validate, write_junit
    from ..validate.output import write_step_summary

    rules = load_rules(rules_path)  # a SchemaError here exits 2 through cli.main
    with Progress(transient=True, console=_stderr_console(), disable=not sys.stderr.isatty()) as bar:
        task = bar.add_task("validating", total=None)

        def progress(done: int, total: int, name: str) -> None:
            bar.update(task, completed=done, total=total, description=f"validating {name}")

        report = validate(paths, rules=rules, baseline=baseline, progress=progress, segment=segment)
    if junit_path:
        write_junit(report, junit_path)
    if fmt == "json":
        write_json(report.to_dict(), "-")
    elif fmt == "github":
        for line in github_annotations(report):
            click.echo(line)
        if not write_step_summary(report):
            click.echo(markdown_summary(report))
    else:
        click.echo(report.text(verbose=verbose))
    ctx.exit(report.exit_code)


def _stderr_console():
    from rich.console import Console

    return Console(stderr=True)
