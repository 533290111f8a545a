"""``rlci run``, ``rlci report`` and ``rlci reproduce``, in-process through rlci.cli.main."""

from __future__ import annotations

import io
import json
import sqlite3

import pytest

from rlci.cli import main
from rlci.experiments import commands
from rlci.experiments.reference import REFERENCE
from rlci.experiments.runner import run_experiment

QUICK = ["reference", "--quick", "--workers", "1", "--quiet"]


def _error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_run_then_rerun_skips_what_is_done(tmp_path, capsys):
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0
    assert "4 jobs (0 already done, 4 run, 0 failed)" in capsys.readouterr().out
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0
    assert "4 jobs (4 already done, 0 run, 0 failed)" in capsys.readouterr().out


def test_run_with_a_process_pool_and_options(tmp_path, capsys):
    args = [
        "run",
        "reference",
        "--quick",
        "--workers",
        "2",
        "--runs",
        "4",
        "--seed",
        "3",
        "--set",
        "episodes=10",
        "--set",
        "barrier=2",
        "--quiet",
        "--out",
        str(tmp_path),
    ]
    assert main(args) == 0
    assert "2 jobs (0 already done, 2 run, 0 failed)" in capsys.readouterr().out


def test_failed_jobs_end_non_zero_and_are_named(tmp_path, capsys):
    status = main(["run", *QUICK, "--set", "fail_run=1", "--out", str(tmp_path)])
    assert status == 1
    err = capsys.readouterr().err
    assert "job reference/walk/barrier=3/runs=0-2 failed: RuntimeError" in err
    assert "job reference/walk/barrier=5/runs=0-2 failed" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "nope"], "unknown experiment 'nope'"),
        (["run", *QUICK, "--set", "nope=1"], "unknown key 'nope'"),
        (["run", *QUICK, "--set", "barrier=x"], "--set barrier: expected an integer"),
        (["run", *QUICK, "--set", "barrier"], "must be key=value; got 'barrier'"),
        (["run", *QUICK, "--set", "barrier=-2"], "barrier must be an integer >= 1; got -2"),
        (["run", *QUICK, "--runs", "0"], "must be a positive integer; got '0'"),
        (
            ["run", "reference", "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
            "not allowed with argument",
        ),
        (["reproduce", "--seed", "-1"], "must be a non-negative integer; got '-1'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    assert main([*args, "--out", str(tmp_path)]) == 2
    assert message in _error_line(capsys)


def test_an_unreachable_scheduler_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr("rlci.experiments.executors.DEFAULT_CONNECT_TIMEOUT", 0.5)
    status = main(["run", "reference", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path)])
    assert status == 2
    assert "cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'" in _error_line(capsys)


def test_report_reads_the_store_and_writes_markdown_figures_and_summary(tmp_path, capsys):
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0
    assert main(["report", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "Reference: random-walk exit times" in report
    assert "Verdict: indicative (6 runs; fewer than 10 runs per setting decide nothing)" in report
    assert "| indicative (6 runs) |" in report and "**Verdict" not in report
    assert "took " in report
    assert (tmp_path / "reference_exit_times.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    estimate = summary["reference.barrier_3.mean_steps"]
    assert set(estimate) == {"value", "low", "high", "n", "bootstrap", "iqm"}
    assert estimate["n"] == REFERENCE.variant(quick=True).runs
    assert estimate["low"] <= estimate["value"] <= estimate["high"]
    assert summary["reference.verdict"] in {"reproduced", "partly", "not reproduced"}
    assert summary["reference.indicative"] is True


def test_a_verdict_from_ten_runs_is_stated_in_bold(tmp_path, capsys):
    args = ["run", *QUICK, "--runs", "10", "--set", "runs_per_job=10", "--out", str(tmp_path)]
    assert main(args) == 0
    assert main(["report", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "**Verdict: " in report and "indicative" not in report
    assert json.loads((tmp_path / "summary.json").read_text())["reference.indicative"] is False


def test_a_quick_verdict_names_what_the_full_study_measured(monkeypatch):
    from rlci.experiments._full_run import FULL_RUN, verdict_cell, verdict_lines
    from rlci.experiments.types import Section

    section = Section("tracking", "reproduced", "a rule", "x", "")
    data = _data_with_runs("tracking", 6)
    assert verdict_cell(section, data) == "indicative (6 runs); full study: not reproduced"
    lines = verdict_lines(section, data)
    assert lines[0].startswith("Verdict: indicative (6 runs;") and "'reproduced'" in lines[0]
    assert FULL_RUN["tracking"].measured in lines[2] and "30 runs per setting" in lines[2]
    assert verdict_cell(section, _data_with_runs("tracking", 10)) == "**reproduced**"


def _data_with_runs(name, runs):
    from rlci.experiments.types import ExperimentData, SettingData

    setting = REFERENCE.settings[0]
    return ExperimentData(name, {}, (SettingData(setting, {}, (), runs),), 0.0)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("study", "must be FILE.py:NAME or MODULE:NAME"),
        ("missing.py:STUDY", "cannot load 'missing.py': FileNotFoundError"),
        ("rlci.experiments.reference:NOTHING", "defines no 'NOTHING'"),
        ("rlci.experiments.reference.sweep:NAME", "must name an Experiment; got str"),
    ],
)
def test_a_bad_own_experiment_is_one_line_and_exit_2(tmp_path, capsys, spec, message):
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["report", "--out", str(tmp_path), "--experiment", spec]) == 2
    assert message in _error_line(capsys)


def test_report_takes_an_own_experiment_by_module_name(tmp_path, capsys, monkeypatch):
    import dataclasses
    import sys
    import types

    own = dataclasses.replace(REFERENCE, name="walks", settings=tuple(
        dataclasses.replace(s, experiment="walks") for s in REFERENCE.settings
    ))  # fmt: skip
    module = types.ModuleType("my_walks")
    module.WALKS = own  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "my_walks", module)
    run_experiment(own.variant(quick=True), tmp_path, quiet=True)
    assert main(["report", "--out", str(tmp_path)]) == 2
    assert "'walks' that rlci does not register" in _error_line(capsys)
    assert main(["report", "--out", str(tmp_path), "--experiment", "my_walks:WALKS"]) == 0
    assert "(1 sections, 1 figures)" in capsys.readouterr().out
    text = (tmp_path / "report.md").read_text()
    assert "## Reference: random-walk exit times" in text
    # one's own experiment alone is not a reproduction of the paper
    assert text.startswith("# rlci report\n\nExperiments `walks`, analysed with rlci")
    assert "White & White" not in text.split("\n## ")[0]


def test_an_own_experiment_gets_a_section_per_configuration(tmp_path, capsys, monkeypatch):
    import dataclasses
    import sys
    import types

    def analyse_walks(data, out_dir):
        return dataclasses.replace(REFERENCE.analyse(data, out_dir), experiment="walks")

    own = dataclasses.replace(REFERENCE, name="walks", analyse=analyse_walks, settings=tuple(
        dataclasses.replace(s, experiment="walks") for s in REFERENCE.settings
    ))  # fmt: skip
    module = types.ModuleType("my_walks")
    module.WALKS = own  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "my_walks", module)
    first = own.variant(quick=True)
    second = first.with_overrides({}, runs=3)
    for experiment in (first, second):
        run_experiment(experiment, tmp_path, quiet=True)
    one, two = first.config_id()[:8], second.config_id()[:8]
    args = ["report", "--out", str(tmp_path), "--experiment", "my_walks:WALKS", "--json"]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    assert [(s["experiment"], s["config"]) for s in report["sections"]] == [
        ("walks", one),
        ("walks", two),
    ]
    assert report["unknown"] == []
    text = (tmp_path / "report.md").read_text()
    assert f"## Reference: random-walk exit times (config {two})" in text
    assert "indicative (3 runs)" in text
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["walks.config"] == two and summary["walks.indicative"] is True
    assert summary["configs"][one]["walks.config"] == one
    assert main([*args, "--config", one]) == 0
    assert [s["config"] for s in json.loads(capsys.readouterr().out)["sections"]] == [one]


def test_report_without_a_database_is_exit_2(tmp_path, capsys):
    assert main(["report", "--out", str(tmp_path / "empty")]) == 2
    assert "no results database" in _error_line(capsys)


def test_reproduce_runs_every_experiment_then_reports(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(commands, "reproduced_experiments", lambda: (REFERENCE,))
    assert main(["reproduce", "--quick", "--workers", "1", "--quiet", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "reference: 4 jobs" in out and "reproduce: 1 experiments" in out
    assert (tmp_path / "report.md").exists() and (tmp_path / "summary.json").exists()


def test_a_failing_analysis_is_reported_and_does_not_hide_the_others(tmp_path, capsys, monkeypatch):
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0

    def broken(data, out_dir):
        raise RuntimeError("no figure today")

    import dataclasses

    from rlci.experiments import registry

    experiments = dict(registry.EXPERIMENTS)
    experiments["reference"] = dataclasses.replace(REFERENCE, analyse=broken)
    monkeypatch.setattr("rlci.experiments._report_sections.EXPERIMENTS", experiments)
    assert main(["report", "--out", str(tmp_path)]) == 1
    assert "reference: analysis failed: RuntimeError: no figure today" in capsys.readouterr().err
    assert "RuntimeError: no figure today" in (tmp_path / "report.md").read_text()


def test_an_experiment_whose_jobs_all_failed_gets_an_inconclusive_section(tmp_path, capsys):
    args = ["run", *QUICK, "--set", "fail_run=0", "--set", "runs_per_job=6", "--out", str(tmp_path)]
    assert main(args) == 1
    assert main(["report", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "| reference |" in report and "**inconclusive**" in report
    assert "No finished job. Failed or diverged: reference/walk/barrier=3/runs=0-5@" in report
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reference.verdict"] == "inconclusive"


def test_progress_is_lines_off_a_terminal_and_a_bar_on_one(tmp_path, capsys, monkeypatch):
    args = ["run", "reference", "--quick", "--workers", "1", "--out", str(tmp_path)]
    assert main(args) == 0
    lines = capsys.readouterr().err.splitlines()  # stderr is not a terminal under pytest
    assert lines[0] == "rlci: reference: 4 jobs to run"
    assert lines[-1].startswith("rlci: reference finished: 4 jobs (0 failed) after ")
    assert not any("%|" in line for line in lines)

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main([*args, "--set", "barrier=4"]) == 0
    assert "reference (2/2 jobs, 0 failed): 100%" in terminal.getvalue()
    terminal.truncate(0)
    assert main([*args, "--set", "barrier=6", "--quiet"]) == 0
    assert terminal.getvalue() == ""


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["run", "lambda", "--set", "lambda_rule=bootsrap"],
            "'lambda_rule' defines the settings' groups",
        ),
        (
            ["run", "exploration", "--set", "policy=greedy"],
            "cannot be overridden; got policy='greedy'",
        ),
        (
            ["run", "coverage", "--quick", "--runs", "1"],
            "runs must be >= 2 for experiment 'coverage'; got 1",
        ),
        (
            ["run", "reference", "--quick", "--workers", "1", "--out", "/proc/rlci-x"],
            "/proc/rlci-x",
        ),
    ],
)
def test_refused_overrides_and_unusable_folders_are_one_line_and_exit_2(
    tmp_path, capsys, args, message
):
    if "--out" not in args:
        args = [*args, "--out", str(tmp_path)]
    assert main(args) == 2
    assert message in _error_line(capsys)


def test_a_file_that_is_not_a_database_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "results.sqlite").write_text("not a database\n" * 100)
    assert main(["report", "--out", str(tmp_path)]) == 2
    line = _error_line(capsys)
    assert line.startswith("rlci: error: ") and "not a database" in line


@pytest.mark.parametrize(
    "error",
    [PermissionError(13, "Permission denied"), sqlite3.OperationalError("database is locked")],
)
def test_permission_and_locking_errors_are_one_line_and_exit_2(
    tmp_path, capsys, monkeypatch, error
):
    def fail(**kwargs):
        raise error

    monkeypatch.setattr(commands, "report_command", fail)
    assert main(["report", "--out", str(tmp_path)]) == 2
    assert str(error).splitlines()[0] in _error_line(capsys)


def test_a_bug_is_an_internal_error_with_exit_1_not_bad_input(tmp_path, capsys, monkeypatch):
    def buggy(**kwargs):
        raise ValueError("operands could not be broadcast together")

    monkeypatch.setattr(commands, "report_command", buggy)
    assert main(["report", "--out", str(tmp_path)]) == 1
    line = _error_line(capsys)
    assert line == ("rlci: internal error: ValueError: operands could not be broadcast together\n")


def test_the_overview_gives_compute_time_per_experiment_and_the_wall_time_once(tmp_path, capsys):
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0
    assert main(["report", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "| verdict | compute time |" in report
    assert "total wall time of the recorded sessions" in report
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["wall_seconds"] >= 0.0


@pytest.mark.parametrize("name", ["exploration", "lambda", "tracking", "classic"])
@pytest.mark.parametrize("value", ["ideal", "1000"])
def test_n_resamples_takes_an_integer_or_ideal_in_every_experiment(name, value):
    from rlci._cli_parsing import parse_overrides

    base = commands.variant(name, quick=True)
    experiment = commands.variant(
        name, quick=True, overrides=parse_overrides(base, [("n_resamples", value)])
    )
    values = {s.param("n_resamples") for s in experiment.settings if s.has("n_resamples")}
    wanted = "ideal" if value == "ideal" else int(value)
    assert wanted in values
    ideal_groups = {s.group for s in base.settings if s.group.endswith("_ideal")}
    for setting in experiment.settings:
        if setting.group in ideal_groups:  # a group of its own: stays the ideal bootstrap
            assert setting.param("n_resamples") == "ideal"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["reference", "--set", "episodes=9223372036854775807"], "at most 10,000,000"),
        (["reference", "--runs", "1000000000000"], "at most 1,000,000 are accepted"),
        (["exploration", "--set", "interval_alpha=1e-300"], "too small to resample"),
        (["exploration", "--set", "n_resamples=10"], "n_resamples must be at least 27"),
        (["exploration", "--set", "n_resamples=lots"], "expected an integer or 'ideal'"),
        (["reference", "--set", "episodes=\u0663"], "expected an integer; got"),
        (["reference", "--set", "episodes=1_000"], "expected an integer; got"),
    ],
)
def test_set_values_are_checked_before_any_job_runs(tmp_path, capsys, args, message):
    assert main(["run", *args, "--quick", "--quiet", "--out", str(tmp_path)]) == 2
    assert message in _error_line(capsys)
    assert not (tmp_path / "results.sqlite").exists()


@pytest.mark.parametrize("cell", ["1_000", "\u0661\u0662", "\uff11"])
def test_csv_numbers_are_ascii_digits_only(tmp_path, capsys, cell):
    path = tmp_path / "x.csv"
    path.write_text("x\n1.5\n" + cell + "\n2.5\n")
    assert main(["interval", str(path)]) == 2
    assert "non-numeric cell" in _error_line(capsys)


def test_one_run_per_setting_is_inconclusive_not_a_verdict(tmp_path, capsys):
    assert main(["run", *QUICK, "--runs", "1", "--out", str(tmp_path)]) == 0
    assert main(["report", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reference.verdict"] == "inconclusive"
    assert "fewer than 2 finite runs" in (tmp_path / "report.md").read_text()


def test_a_rerun_of_a_diverged_run_fails_as_the_first_and_the_advice_says_so(tmp_path, capsys):
    args = ["run", *QUICK, "--set", "diverge_run=0", "--out", str(tmp_path)]
    assert main(args) == 1
    first = capsys.readouterr().err
    assert main(args) == 1  # nothing reruns, and it still is not a finished experiment
    again = capsys.readouterr()
    assert "already done" in again.out and "diverged" in again.err
    assert first.count("diverged") == again.err.count("diverged")
    main(["report", "--out", str(tmp_path)])
    text = (tmp_path / "report.md").read_text()
    assert "Rerun the same `rlci run` command to resume" not in text
    assert "a rerun skips these jobs" in text
