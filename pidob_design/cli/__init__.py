"""The ``pidob`` command line: a thin argparse front end, one module per command group.

Each module in :data:`COMMAND_MODULES` defines ``register(subparsers)``, which adds its
subcommands and sets ``handler`` to a function of the parsed arguments returning an exit code.
Bad input raises :class:`~pidob_design.errors.PidobError`; :func:`main` turns it into one line
on stderr and exit status 2 (``--debug`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import gc
import importlib
import os
import signal
import sys
from collections.abc import Sequence

import pidob_design
from pidob_design.cli.outputs import check_arguments
from pidob_design.errors import PidobError

__all__ = ["COMMAND_MODULES", "build_parser", "describe_failure", "main", "run"]

COMMANDS: dict[str, tuple[str, str]] = {
    "validate": ("design_commands", "check a design file"),
    "show": ("design_commands", "print the resolved design"),
    "derive": ("symbolic_commands", "symbolic error dynamics, eigenvalues, transfer functions"),
    "audit": ("symbolic_commands", "audit the paper's claims"),
    "analyze": ("analysis_commands", "analyse the observer per axis"),
    "sweep": ("analysis_commands", "sweep the observer gains along a ρ-scaling law"),
    "design": ("analysis_commands", "design k1, k2 from two specifications"),
    "bounds": ("bounds_commands", "guaranteed error bounds and the switching-law check"),
    "loop": ("loop_commands", "margins and robustness of the whole closed loop"),
    "simulate": ("simulation_commands", "simulate the nonlinear closed loop"),
    "montecarlo": ("simulation_commands", "Monte Carlo over mismatch, disturbance and noise"),
    "fly": ("fly_commands", "fly the controller in rotorpy, an independent 6-DoF simulator"),
    "report": ("report_commands", "write design-review reports (HTML, PDF, results.json)"),
    "compare": ("report_commands", "compare designs side by side, fairly (HTML and PDF)"),
    "explore": ("explorer_commands", "write the offline k1/k2 explorer page"),
    "campaign": ("campaign_commands", "run a Monte Carlo / gain-grid campaign"),
}
"""Every subcommand: the module that registers it and its one-line help. Only the module of
the command being run is imported, so that ``pidob validate`` does not load WeasyPrint."""

COMMAND_MODULES: tuple[str, ...] = tuple(dict.fromkeys(module for module, _ in COMMANDS.values()))


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"error: {self.prog}: {message}\n")


class _VersionAction(argparse.Action):
    """``--version``: the installed version is looked up only when it is asked for."""

    def __init__(self, option_strings: Sequence[str], dest: str, **keywords: object) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **keywords)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: object,
        option_string: str | None = None,
    ) -> None:
        sys.stdout.write(f"pidob {pidob_design.__version__}\n")
        parser.exit()


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the ``pidob`` parser.

    Parameters
    ----------
    command : str, optional
        Register only the module of this subcommand in full; the others get a stub that
        carries their help line. ``None`` registers every module.
    """
    parser = _Parser(
        prog="pidob",
        description="Design, verify and defend PI disturbance-observer attitude controllers.",
    )
    parser.add_argument("--version", action=_VersionAction, help="show the version and exit")
    parser.add_argument(
        "--debug", action="store_true", help="show tracebacks instead of one-line errors"
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    modules = COMMAND_MODULES if command not in COMMANDS else (COMMANDS[command][0],)
    for name in modules:
        importlib.import_module(f"pidob_design.cli.{name}").register(subparsers)
    for name, (_, summary) in COMMANDS.items():
        if name not in subparsers.choices:
            subparsers.add_parser(name, help=summary)
    return parser


def _command_in(arguments: list[str]) -> str | None:
    """The subcommand named in ``arguments``: the first word that is not an option."""
    return next((word for word in arguments if not word.startswith("-")), None)


def describe_failure(error: BaseException) -> str:
    """One line for a failure of the system rather than of the input's values.

    An ``OSError`` names its path; a ``RecursionError``, ``OverflowError`` or ``MemoryError``
    says which limit was met. Used once, here at the command-line boundary.
    """
    if isinstance(error, OSError):
        reason = error.strerror or str(error) or error.__class__.__name__
        if error.filename is None:
            return reason
        paths = str(error.filename)
        if error.filename2 is not None:
            paths += f" → {error.filename2}"
        return f"{paths}: {reason}"
    if isinstance(error, RecursionError):
        return "the input is nested too deeply to process (Python's recursion limit)"
    if isinstance(error, OverflowError):
        return f"a number is too large to compute with ({error})"
    if isinstance(error, MemoryError):
        return "out of memory: the computation asked for is too large for this machine"
    return str(error)  # pragma: no cover - only the types above are passed


@contextlib.contextmanager
def _loading_without_collection(process: bool):
    """Load a command's modules with the cyclic garbage collector paused, then freeze them.

    The modules a command loads (numba's type registries, sympy) are hundreds of thousands of
    objects that live as long as the process; the collector would trace them again and again,
    about a seventh of a Monte Carlo command's time. For a process's own command (``process``)
    they are moved to the permanent generation (:func:`gc.freeze`); in-process callers keep
    their collector as it was.
    """
    enabled = gc.isenabled()
    if process:
        gc.disable()
    try:
        yield
    finally:
        if process:
            gc.freeze()
            if enabled:
                gc.enable()


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pidob`` with ``argv`` (default ``sys.argv[1:]``) and return the exit status."""
    if signal.getsignal(signal.SIGINT) is pidob_design.exit_while_starting:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    arguments = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in arguments
    try:
        command = _command_in(arguments)
        with _loading_without_collection(process=argv is None):
            parser = build_parser(command if command in COMMANDS else "validate")
        options = parser.parse_args(arguments)
        debug = options.debug or getattr(options, "sub_debug", False)
        check_arguments(parser, options)
        return int(options.handler(options) or 0)
    except PidobError as error:
        if debug:
            raise
        for message in str(error).splitlines() or [""]:  # several problems: one line each
            print(f"error: {message}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        if debug:
            raise
        print("error: interrupted", file=sys.stderr)
        return 130
    except (OSError, RecursionError, OverflowError, MemoryError) as error:
        if debug:
            raise
        print(f"error: {describe_failure(error)}", file=sys.stderr)
        return 2


def run() -> None:
    """The ``pidob`` console command: :func:`main`, then a prompt end of the process.

    A report leaves a large heap behind (sympy, matplotlib, WeasyPrint, numba), and tearing it
    down object by object at interpreter exit takes about a second. Here the exit handlers
    still run (multiprocessing's, dask's, those of temporary folders), the standard streams
    are flushed, and the process then ends without that teardown. Nothing is left unwritten:
    every output is written and closed, atomically, before :func:`main` returns.
    """
    code = main()
    atexit._run_exitfuncs()  # what interpreter exit runs first; the teardown after it is skipped
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed pipe or a closed stream
            stream.flush()
    os._exit(code)
