"""What the ``run``, ``report`` and ``reproduce`` commands do (``rlci.cli`` parses).

The CLI first builds what a command needs (:func:`variant`, :func:`reproduce_variants`,
:func:`~rlci.experiments.executors.make_executor`); their ValueError, TypeError and
:class:`~rlci.experiments.executors.SchedulerUnreachable` are bad input. Then it calls
the command, which first compiles (or loads from numba's cache) the agents' kernels once
in this process (:func:`rlci.agents.warm_up`: the workers then find them cached), then
prints a short summary to ``stdout`` and failures to ``stderr`` and
returns True when every job is done and every analysis ran. Only the building step is
treated as bad input, so a bug raising ValueError while running or reporting is not
mistaken for it.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from rlci import _json as strict_json
from rlci.agents import warm_up
from rlci.experiments._config_diff import short_id
from rlci.experiments.executors import Executor
from rlci.experiments.experiment import Experiment
from rlci.experiments.registry import get_experiment, reproduced_experiments
from rlci.experiments.report import Report
from rlci.experiments.runner import RunOutcome, run_experiments
from rlci.experiments.setting import Scalar
from rlci.experiments.store import db_path

DEFAULT_OUT = "rlci-results"
"""Default output folder of every command."""


def variant(
    name: str,
    *,
    quick: bool = False,
    runs: int | None = None,
    seed: int | None = None,
    overrides: Mapping[str, Scalar] | None = None,
) -> Experiment:
    """The registered experiment ``name`` (its quick variant if ``quick``) with ``runs``,
    ``seed`` and parameter ``overrides`` applied (ValueError/TypeError if bad)."""
    experiment = get_experiment(name).variant(quick=quick)
    if runs is None and seed is None and not overrides:
        return experiment
    return experiment.with_overrides(overrides, runs=runs, seed=seed)


def reproduce_variants(*, quick: bool = False, seed: int | None = None) -> list[Experiment]:
    """The experiments ``rlci reproduce`` runs, as :func:`variant` builds them."""
    return [variant(e.name, quick=quick, seed=seed) for e in reproduced_experiments()]


def outcome_json(outcome: RunOutcome, out_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """What ``rlci run --json`` prints: the counts, the failures and where they went."""
    return {
        "experiment": outcome.experiment,
        "config": short_id(outcome.config_id),
        "config_id": outcome.config_id,
        "jobs": outcome.n_jobs,
        "skipped": outcome.n_skipped,
        "run": outcome.n_done,
        "failures": [
            {"job": f.job_id, "status": f.status, "message": f.message} for f in outcome.failures
        ],
        "seconds": round(outcome.seconds, 3),
        "database": str(db_path(out_dir)),
    }


def _print_outcome(outcome: RunOutcome, out_dir: str | os.PathLike[str]) -> None:
    """One summary line on stdout, one line per failed job on stderr."""
    print(
        f"{outcome.experiment}: {outcome.n_jobs} jobs ({outcome.n_skipped} already done, "
        f"{outcome.n_done} run, {len(outcome.failures)} failed) in {outcome.seconds:.1f} s "
        f"-> {db_path(out_dir)}"
    )
    for failure in outcome.failures:
        print(f"rlci: job {failure.job_id} {failure.status}: {failure.message}", file=sys.stderr)


def run_command(
    experiment: Experiment,
    *,
    executor: Executor,
    out: str | os.PathLike[str] = DEFAULT_OUT,
    quiet: bool = False,
    argv: Sequence[str] = (),
    as_json: bool = False,
) -> bool:
    """``rlci run``: run (or resume) one experiment into ``out/results.sqlite``.

    With ``as_json`` the summary is one JSON object on stdout (:func:`outcome_json`);
    failed jobs are named on stderr either way.
    """
    warm_up(None if quiet else sys.stderr)
    (outcome,) = run_experiments(
        [experiment], out, executor=executor, quiet=quiet, argv=argv, check=False
    )
    if as_json:
        print(strict_json.dumps(outcome_json(outcome, out), indent=2))
        for failure in outcome.failures:
            print(
                f"rlci: job {failure.job_id} {failure.status}: {failure.message}", file=sys.stderr
            )
    else:
        _print_outcome(outcome, out)
    return outcome.ok


class UnknownExperiments(LookupError):
    """The store holds experiments that rlci does not register and the caller did not give."""


def _import(where: str) -> ModuleType:
    """The module at the file ``where`` (executed as a module of its own) or named ``where``."""
    if not (where.endswith(".py") or os.sep in where):
        return importlib.import_module(where)
    path = Path(where)
    if not path.is_file():
        raise FileNotFoundError(f"no file {where!r}")
    spec = importlib.util.spec_from_file_location(f"_rlci_own_{path.stem}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def load_experiment(spec: str) -> Experiment:
    """The :class:`Experiment` named by ``FILE.py:NAME`` or ``package.module:NAME``.

    A file is executed as a module of its own (a script's ``if __name__ ==
    "__main__":`` part does not run). ValueError for a malformed ``spec``, a file or
    module that cannot be loaded or a missing name; TypeError if ``NAME`` is not an
    Experiment.
    """
    where, sep, name = spec.rpartition(":")
    if not sep or not where or not name.isidentifier():
        raise ValueError(f"experiment must be FILE.py:NAME or MODULE:NAME; got {spec!r}")
    try:
        module = _import(where)
    except Exception as err:  # the user's code: whatever it raises is bad input here
        raise ValueError(f"cannot load {where!r}: {type(err).__name__}: {err}") from None
    if not hasattr(module, name):
        raise ValueError(f"{where!r} defines no {name!r}")
    experiment = getattr(module, name)
    if not isinstance(experiment, Experiment):
        raise TypeError(f"{spec!r} must name an Experiment; got {type(experiment).__name__}")
    return experiment


def _report_json(report: Report) -> dict[str, Any]:
    """What ``rlci report --json`` prints: the files written and each section's
    experiment, configuration and verdict."""
    return {
        "report": str(report.path),
        "summary": str(report.summary_path),
        "sections": [
            {"experiment": s.experiment, "config": c, "verdict": s.verdict}
            for s, c in zip(report.sections, report.configs, strict=True)
        ],
        "figures": list(report.figures),
        "errors": list(report.errors),
        "unknown": list(report.unknown),
    }


def _write_report(
    out: str | os.PathLike[str],
    experiments: Sequence[Experiment],
    *,
    configs: Sequence[str] | None = None,
    as_json: bool = False,
) -> Report:
    """Write the report; its summary on stdout (a line, or JSON with ``as_json``), one
    line per failed analysis on stderr."""
    from rlci.experiments.report import write_report

    report = write_report(out, experiments=experiments, configs=configs)
    if as_json:
        print(strict_json.dumps(_report_json(report), indent=2))
    else:
        print(
            f"report: {report.path} ({len(report.sections)} sections, "
            f"{len(report.figures)} figures); summary: {report.summary_path}"
        )
    for error in report.errors:
        print(f"rlci: {error}", file=sys.stderr)
    return report


def report_command(
    *,
    out: str | os.PathLike[str] = DEFAULT_OUT,
    experiments: Sequence[Experiment] = (),
    configs: Sequence[str] | None = None,
    as_json: bool = False,
) -> bool:
    """``rlci report``: write ``out/report.md``, figures and ``summary.json`` from the store.

    ``experiments`` are one's own experiments recorded there (``--experiment``);
    ``configs`` limits the report to those configurations (ids or prefixes); with
    ``as_json`` stdout gets one JSON object (the files written and each section's
    experiment, configuration and verdict) instead of the summary line. Raises
    :class:`UnknownExperiments` (after writing the report of the others) if the store
    holds an experiment that is neither registered nor given: its analysis is in the
    user's code, and a report without it would look complete.
    """
    report = _write_report(out, experiments, configs=configs, as_json=as_json)
    if report.unknown:
        names = ", ".join(repr(name) for name in report.unknown)
        reported = len({section.experiment for section in report.sections})
        others = f"; the report of the other {reported} was written" if reported else ""
        raise UnknownExperiments(
            f"{db_path(out)} holds experiment(s) {names} that rlci does not register (an "
            f"Experiment of your own): give its definition with --experiment FILE.py:NAME{others}"
        )
    return not report.errors


def reproduce_command(
    experiments: Sequence[Experiment],
    *,
    executor: Executor,
    out: str | os.PathLike[str] = DEFAULT_OUT,
    quiet: bool = False,
    argv: Sequence[str] = (),
) -> bool:
    """``rlci reproduce``: run every experiment of the paper (and coverage), then report."""
    clock = time.perf_counter()
    warm_up(None if quiet else sys.stderr)
    outcomes = run_experiments(
        experiments, out, executor=executor, quiet=quiet, argv=argv, check=False
    )
    for outcome in outcomes:
        _print_outcome(outcome, out)
    reported = not _write_report(out, ()).errors
    print(
        f"reproduce: {len(experiments)} experiments in {time.perf_counter() - clock:.1f} s"
        f" -> {Path(out) / 'report.md'}"
    )
    failed = [f.job_id for o in outcomes for f in o.failures]
    if failed:
        print(f"rlci: {len(failed)} job(s) failed: {', '.join(failed)}", file=sys.stderr)
    return reported and not failed
