"""The ``suwave`` command: a thin layer over the library.

Each sub-command lives in its own module (``cli/<name>.py``) exposing a Click command named
``command``; :data:`COMMANDS` lists them and they are imported only when called, so ``suwave --help``
stays fast. Library errors (:class:`~suwave_analysis.errors.SuwaveError`) and usage errors (Click's,
without its usage block) become one line on stderr and exit code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys

import click

from ..errors import SuwaveError
from ..progress import Heartbeat

#: sub-command name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "ingest": ("ingest", "Read recordings and campaigns; print channels, defects and sidecars."),
    "plot": ("plot", "Quick look at any log: summary and standard panels in one offline HTML page."),
    "simulate": ("simulate", "Simulate a model (takeoff, righting, impact, thrust)."),
    "sweep": ("sweep", "Sweep a parameter of a model and find the acceptable range."),
    "fit": ("fit", "Fit thrust responses or impact coefficients to trials."),
    "compare": ("compare", "Compare a model with measurements, per channel, phase and window."),
    "diagnose": ("diagnose", "Find which physical effect a model is missing."),
    "run": ("run", "Run a declarative pipeline (pipelines/*.toml) and write its report."),
    "history": ("history", "Show a fitted parameter's trend across runs."),
    "validate": ("validate", "Check data and models for CI: exit codes, JUnit XML, annotations."),
}


class _LazyGroup(click.Group):
    def list_commands(self, ctx: click.Context) -> list[str]:
        return [name for name, (mod, _) in COMMANDS.items() if _available(mod)]

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in COMMANDS or not _available(COMMANDS[name][0]):
            return None
        module = importlib.import_module(f"{__name__}.{COMMANDS[name][0]}")
        return module.command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = [(n, COMMANDS[n][1]) for n in self.list_commands(ctx)]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


def _print_version(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    if value and not ctx.resilient_parsing:
        from .. import __version__

        click.echo(f"suwave, version {__version__}")
        ctx.exit()


def _available(module: str) -> bool:
    return importlib.util.find_spec(f"{__name__}.{module}") is not None


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True, callback=_print_version,
              help="Show the version and exit.")
@click.option("--debug", is_flag=True, help="Show the full traceback on errors.")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """suwave: turn aquatic-UAV test data into validated physical models."""
    ctx.obj = {"debug": debug}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``suwave`` console script; returns the exit code."""
    args = sys.argv[1:] if argv is None else argv
    debug = "--debug" in args
    name = " ".join(["suwave", *[a for a in args if not a.startswith("-")][:1]])
    try:
        with Heartbeat(name):  # from 2 s on, which step is running, on stderr
            code = cli.main(args=args, prog_name="suwave", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.UsageError as exc:  # one line, as every other error (no usage block)
        where = exc.ctx.command_path if exc.ctx is not None else "suwave"
        click.echo(f"error: {exc.format_message()} (see '{where} --help')", err=True)
        return 2
    except click.ClickException as exc:
        click.echo(f"error: {exc.format_message()}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        return 130
    except SuwaveError as exc:
        if debug:
            raise
        click.echo(f"error: {exc}", err=True)
        return 2
    except SystemExit as exc:  # a command that chose its own exit code (validate: 0/1/2)
        return int(exc.code or 0)
    return code if isinstance(code, int) else 0  # ctx.exit(n) comes back as the return value


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
