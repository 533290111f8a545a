"""The ``rlci`` command line: the only module of rlci that reads argv.

Every command is a small function from parsed arguments to an exit status. Bad input of
any kind ends in one line on stderr and exit status 2, never a traceback: argument
errors, validators' errors (converted to :class:`UsageError` where the validation
happens: argument parsing, the experiment lookup, ``--set``, the executor flags, the
interval command's per-column checks), and errors of the file system or of the results
database (``OSError``, ``sqlite3.Error``: a folder that cannot be created, a file that
is not a database, a locked database). Anything else is a bug in rlci: it prints one
line ``rlci: internal error: <type>: <message>`` and exits with status 1, so it is not
mistaken for bad input (run ``python -m rlci ...`` under a debugger to see the trace).
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NoReturn

from rlci import __version__
from rlci._cli_interval import add_interval
from rlci._cli_parsing import (
    UsageError,
    add_out,
    bad_input,
    parse_overrides,
    positive_int,
    seed_arg,
    set_arg,
)
from rlci._cli_results import add_compare, add_config, add_export

if TYPE_CHECKING:
    from rlci.experiments.executors import Executor
    from rlci.experiments.experiment import Experiment

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_BROKEN_PIPE = 128 + 13
"""A reader of stdout that went away (``rlci ... | head``): the shell's status of a
command ended by SIGPIPE, reached quietly."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and raise instead of exiting."""

    def error(self, message: str) -> NoReturn:
        """Raise UsageError with argparse's message (and the sub-command) instead of exiting."""
        command = self.prog.removeprefix("rlci").strip()
        raise UsageError(f"{command}: {message}" if command else message)


# --------------------------------------------------------------------------- experiments


def _add_execution(parser: _Parser) -> None:
    """--workers | --scheduler, --seed and --quiet."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="local worker processes (default: the number of cores; 1 runs in this process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help="Dask scheduler address, e.g. tcp://127.0.0.1:PORT (cluster extra)",
    )
    parser.add_argument(
        "--seed",
        type=seed_arg,
        default=None,
        metavar="S",
        help="root seed (default: the experiment's own)",
    )
    parser.add_argument(
        "--quiet", action="store_true", help="no progress output (bar or lines) on stderr"
    )


def _recorded_args(args: argparse.Namespace) -> list[str]:
    """The parsed arguments as ``key=value`` strings, recorded with the run's session."""
    return [f"{key}={value!r}" for key, value in sorted(vars(args).items()) if key != "handler"]


def _executor(args: argparse.Namespace, experiments: Sequence[Experiment]) -> Executor:
    """The executor ``--workers``/``--scheduler`` ask for (UsageError if it cannot start).

    ``--workers`` is capped at the number of jobs (a worker without a job only costs its
    start-up) and a count above the cores is allowed with a warning (the workers then
    share the cores and every job takes longer).
    """
    from rlci.experiments.executors import default_workers, make_executor

    workers = args.workers
    if workers is not None and args.scheduler is None:
        n_jobs = sum(len(e.jobs()) for e in experiments)
        cores = default_workers()
        if workers > cores:
            print(
                f"rlci: warning: --workers {workers} is more than the {cores} cores; "
                "the workers share them",
                file=sys.stderr,
            )
        if workers > n_jobs:
            print(
                f"rlci: warning: --workers {workers} capped at {n_jobs}, the number of jobs",
                file=sys.stderr,
            )
            workers = max(1, n_jobs)
    with bad_input():
        return make_executor(workers=workers, scheduler=args.scheduler)


def _cmd_run(args: argparse.Namespace) -> int:
    """``rlci run``: see :func:`rlci.experiments.commands.run_command`."""
    from rlci.experiments import commands

    with bad_input():
        base = commands.variant(args.experiment, quick=args.quick)
    overrides = parse_overrides(base, args.set)
    with bad_input("--set: " if overrides else ""):
        experiment = commands.variant(
            args.experiment, quick=args.quick, runs=args.runs, seed=args.seed, overrides=overrides
        )
    executor = _executor(args, [experiment])
    try:
        ok = commands.run_command(
            experiment,
            executor=executor,
            out=args.out,
            quiet=args.quiet,
            argv=_recorded_args(args),
            as_json=args.json,
        )
    finally:
        executor.shutdown()
    return EXIT_OK if ok else EXIT_FAILURE


def _add_run(commands: argparse._SubParsersAction[_Parser]) -> None:
    """Add the ``run`` sub-command."""
    from rlci.experiments.registry import EXPERIMENTS

    parser = commands.add_parser(
        "run",
        help="run (or resume) one experiment into DIR/results.sqlite",
        description="Run the jobs of one experiment that are not yet in DIR/results.sqlite "
        "(a rerun resumes). Experiments: " + ", ".join(EXPERIMENTS) + ".",
    )
    parser.add_argument("experiment", metavar="EXPERIMENT", help="experiment name")
    parser.add_argument("--quick", action="store_true", help="the quick variant (fewer runs)")
    parser.add_argument(
        "--runs",
        type=positive_int,
        default=None,
        metavar="N",
        help="independent runs per setting (default: the experiment's, 30)",
    )
    parser.add_argument(
        "--set",
        action="append",
        type=set_arg,
        metavar="KEY=VALUE",
        help="override a parameter (repeatable), e.g. --set episodes=100",
    )
    add_out(parser)
    _add_execution(parser)
    _add_json(parser, "print the summary as one JSON object")
    parser.set_defaults(handler=_cmd_run)


def _add_json(parser: _Parser, what: str) -> None:
    """The --json option."""
    parser.add_argument("--json", action="store_true", help=f"{what} (strict JSON)")


def _cmd_report(args: argparse.Namespace) -> int:
    """``rlci report``: see :func:`rlci.experiments.commands.report_command`."""
    from rlci.experiments import commands
    from rlci.experiments._config_diff import UnknownConfig

    with bad_input("--experiment: "):
        own = [commands.load_experiment(spec) for spec in args.experiment or ()]
    try:
        ok = commands.report_command(
            out=args.out, experiments=own, configs=args.config, as_json=args.json
        )
    except (FileNotFoundError, UnknownConfig, commands.UnknownExperiments) as err:
        raise UsageError(str(err)) from None
    return EXIT_OK if ok else EXIT_FAILURE


def _add_report(commands: argparse._SubParsersAction[_Parser]) -> None:
    """Add the ``report`` sub-command."""
    parser = commands.add_parser(
        "report",
        help="write DIR/report.md, figures and summary.json from DIR/results.sqlite",
        description="Write the report (markdown, PNG figures, summary.json) from the results "
        "database only; nothing is rerun. Each configuration of an experiment in the "
        "folder gets a section of its own that names it.",
    )
    add_out(parser)
    parser.add_argument(
        "--experiment",
        action="append",
        metavar="FILE.py:NAME",
        help="an Experiment of your own recorded in DIR (repeatable), e.g. my_study.py:STUDY",
    )
    add_config(parser)
    _add_json(parser, "print what was written as one JSON object")
    parser.set_defaults(handler=_cmd_report)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    """``rlci reproduce``: see :func:`rlci.experiments.commands.reproduce_command`."""
    from rlci.experiments import commands

    with bad_input():
        experiments = commands.reproduce_variants(quick=args.quick, seed=args.seed)
    executor = _executor(args, experiments)
    try:
        ok = commands.reproduce_command(
            experiments,
            executor=executor,
            out=args.out,
            quiet=args.quiet,
            argv=_recorded_args(args),
        )
    finally:
        executor.shutdown()
    return EXIT_OK if ok else EXIT_FAILURE


def _add_reproduce(commands: argparse._SubParsersAction[_Parser]) -> None:
    """Add the ``reproduce`` sub-command."""
    parser = commands.add_parser(
        "reproduce",
        help="run every experiment of the paper, then write the report",
        description="Run (or resume) every experiment of the paper and the coverage study "
        "into DIR/results.sqlite, then write DIR/report.md.",
    )
    parser.add_argument("--quick", action="store_true", help="the quick variants (minutes)")
    add_out(parser)
    _add_execution(parser)
    parser.set_defaults(handler=_cmd_reproduce)


# --------------------------------------------------------------------------- main

COMMANDS: list[Callable[[argparse._SubParsersAction[_Parser]], None]] = [
    add_interval,
    _add_run,
    _add_report,
    _add_reproduce,
    add_export,
    add_compare,
]
"""Functions that each add one sub-command to the parser."""


def build_parser() -> _Parser:
    """The argument parser of ``rlci`` with every sub-command."""
    parser = _Parser(
        prog="rlci",
        description="Confidence intervals on reinforcement-learning value estimates.",
    )
    parser.add_argument("--version", action="version", version=f"rlci {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True
    for add in COMMANDS:
        add(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rlci`` with ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    from rlci.experiments.errors import ClusterError

    parser = build_parser()
    given = sys.argv[1:] if argv is None else list(argv)
    if not given:
        sys.stderr.write(parser.format_usage())
        print("rlci: error: no command given; 'rlci --help' lists them", file=sys.stderr)
        return EXIT_USAGE
    try:
        args = parser.parse_args(given)
        status: int = args.handler(args)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except UsageError as err:
        print(f"rlci: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except (OSError, sqlite3.Error) as err:
        print(f"rlci: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except ClusterError as err:  # the cluster failed during the run: stored jobs stay
        print(f"rlci: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("rlci: interrupted", file=sys.stderr)
        return 130
    except Exception as err:  # a bug in rlci, not bad input: one line, exit 1
        print(f"rlci: internal error: {type(err).__name__}: {_one_line(err)}", file=sys.stderr)
        return EXIT_FAILURE
    return status


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush into the closed pipe
    does not print an error (the recipe of Python's signal documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout is not a file (a test's capture)
        pass


def _one_line(err: BaseException) -> str:
    """The first line of an exception's message (its type name if it has none)."""
    from rlci.experiments.store import DamagedStore, NotAStore

    text = str(err).strip()
    ours = isinstance(err, (DamagedStore, NotAStore, sqlite3.OperationalError))
    if isinstance(err, sqlite3.DatabaseError) and not ours:
        text = f"{text} (is it an rlci results database?)"
    return text.splitlines()[0] if text else type(err).__name__


def console_main() -> NoReturn:
    """Entry point of the ``rlci`` console script."""
    sys.exit(main())
