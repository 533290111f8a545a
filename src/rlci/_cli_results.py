"""The ``rlci export`` and ``rlci compare`` commands: stored results as data.

Part of the command-line layer (:mod:`rlci.cli` adds them to its parser and maps
:class:`~rlci._cli_parsing.UsageError` to one line and exit status 2): ``export`` writes
the records of a results database as one tidy table, ``compare`` compares two settings
of one experiment across runs.
"""

from __future__ import annotations

import argparse
from typing import Any

from rlci import _json as strict_json
from rlci._cli_parsing import UsageError, add_out, bad_input, positive_int, seed_arg


def _cmd_export(args: argparse.Namespace) -> int:
    """``rlci export``: :func:`rlci.experiments.results.export_results`, then its path."""
    from rlci._files import UnsafeOutput
    from rlci.experiments._config_diff import UnknownConfig
    from rlci.experiments.results import MissingDependency, export_results

    try:
        path = export_results(args.out, args.file, format=args.format, configs=args.config)
    except (MissingDependency, FileNotFoundError, UnsafeOutput, UnknownConfig) as err:
        raise UsageError(str(err)) from None
    except IsADirectoryError as err:
        raise UsageError(f"--file {args.file!r} is a folder: {err.strerror}") from None
    print(path)
    return 0


def add_export(commands: argparse._SubParsersAction[Any]) -> None:
    """Add the ``export`` sub-command."""
    from rlci.experiments.results import EXPORT_FORMATS

    parser = commands.add_parser(
        "export",
        help="write DIR/results.sqlite's records as one tidy table (csv, parquet or json)",
        description="Write every stored value as one row (configuration, experiment, setting "
        "id and parameters, run, episode, metric, value) to DIR/results.csv, .parquet or "
        ".json; needs pandas (pip install 'rlci[pandas]'), and pyarrow for parquet.",
    )
    add_out(parser)
    add_config(parser)
    parser.add_argument(
        "--format", choices=EXPORT_FORMATS, default="csv", help="file format (default: csv)"
    )
    parser.add_argument(
        "--file",
        default=None,
        metavar="PATH",
        help="file to write (default: DIR/results.FORMAT)",
    )
    parser.set_defaults(handler=_cmd_export)


def add_config(parser: argparse.ArgumentParser) -> None:
    """The --config option of the commands that read a store."""
    parser.add_argument(
        "--config",
        action="append",
        default=None,
        metavar="ID",
        help="only this configuration (its id or a prefix, as the report names it; "
        "repeatable; default: every configuration, each reported separately)",
    )


def _cmd_compare(args: argparse.Namespace) -> int:
    """``rlci compare``: :func:`rlci.experiments.compare.compare_all` as tables."""
    from rlci.experiments.compare import compare_all, format_comparison

    if args.config is not None and len(args.config) > 1:
        raise UsageError("compare: give --config once (and --config-b for B)")
    _check_plot_file(args.plot)
    try:
        with bad_input():
            comparisons = compare_all(
                args.out,
                args.a,
                args.b,
                out_b=args.out_b,
                experiment=args.experiment,
                config=args.config[0] if args.config else None,
                config_b=args.config_b,
                metric=args.metric,
                reduce=args.reduce,
                lower_is_better=args.lower_is_better,
                n_resamples=args.resamples,
                seed=args.seed,
            )
    except FileNotFoundError as err:
        raise UsageError(str(err)) from None
    if args.plot is not None and len(comparisons) > 1:
        shown_configs = ", ".join(c.config_a for c in comparisons)
        raise UsageError(
            f"compare --plot draws one comparison; A and B were compared in "
            f"{len(comparisons)} configurations ({shown_configs}): choose one with --config ID"
        )
    if args.json:
        shown = [c.to_json() for c in comparisons]
        print(strict_json.dumps(shown[0] if len(shown) == 1 else shown, indent=2))
    else:
        print("\n\n".join(format_comparison(c) for c in comparisons))
    if args.plot is not None:
        _write_comparison_plot(comparisons[0], args.plot, args.out)
    return 0


def _check_plot_file(path: str | None) -> None:
    """UsageError unless ``--plot`` names a file of a format the figure is written in."""
    from rlci.experiments.compare_figure import figure_format

    if path is not None:
        with bad_input():
            figure_format(path)


def _write_comparison_plot(comparison: Any, path: str, out_dir: str) -> None:
    """``--plot FILE``: :func:`rlci.experiments.compare_figure.save_comparison_figure`."""
    from rlci._files import UnsafeOutput
    from rlci.experiments.compare_figure import save_comparison_figure

    try:
        save_comparison_figure(comparison, path, out_dir)
    except UnsafeOutput as err:
        raise UsageError(str(err)) from None
    except OSError as err:
        raise UsageError(f"--plot {path!r}: {err.strerror or err}") from None


def add_compare(commands: argparse._SubParsersAction[Any]) -> None:
    """Add the ``compare`` sub-command."""
    from rlci.experiments.compare import REDUCTIONS

    parser = commands.add_parser(
        "compare",
        help="two settings (or policies at their best settings) of one experiment, across runs",
        description="Compare two settings of one experiment across runs, in each "
        "configuration that holds both, or across two folders (--out-b) or two "
        "configurations (--config, --config-b): the mean and the "
        "interquartile mean with 95% stratified-bootstrap intervals (beside the Student-t "
        "interval of the mean) and the probability that a run of A beats a run of B. A and B "
        "are setting ids, labels (group/key=value) or groups (a group stands for its best "
        "setting by mean score).",
    )
    parser.add_argument("a", metavar="A", help="setting id, label or group")
    parser.add_argument("b", metavar="B", help="setting id, label or group")
    add_out(parser)
    parser.add_argument(
        "--out-b",
        default=None,
        metavar="DIR",
        help="B's output folder, to compare two stores (default: --out)",
    )
    parser.add_argument(
        "--experiment",
        default=None,
        metavar="E",
        help="the experiment (default: the one in which both A and B name settings)",
    )
    add_config(parser)
    parser.add_argument(
        "--config-b",
        default=None,
        metavar="ID",
        help="B's configuration, to compare across configurations (A's is --config)",
    )
    parser.add_argument(
        "--metric",
        default=None,
        metavar="M",
        help="a records column (default: return), or COLUMN=VALUE for the fraction of a "
        "run's episodes whose text column holds VALUE, e.g. outcome=flashing",
    )
    parser.add_argument(
        "--reduce",
        choices=REDUCTIONS,
        default="mean",
        help="a run's score: mean, sum or last of the metric over its episodes (default: mean)",
    )
    parser.add_argument(
        "--lower-is-better",
        action="store_true",
        help="A beats B with a lower score (e.g. --metric steps)",
    )
    parser.add_argument(
        "--resamples",
        type=positive_int,
        default=2000,
        metavar="B",
        help="bootstrap resamples (default: 2000)",
    )
    parser.add_argument(
        "--seed", type=seed_arg, default=0, metavar="S", help="bootstrap seed (default: 0)"
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print a JSON object (strict JSON: a non-finite number is null)",
    )
    parser.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="also write the comparison's figure (mean and IQM of A and B, P(A beats B)) "
        "to FILE (.png, .pdf or .svg); one comparison only: where A and B are compared in "
        "several configurations, choose one with --config",
    )
    parser.set_defaults(handler=_cmd_compare)
