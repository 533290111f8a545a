"""The README's examples run as written: each block marked ``<!-- example: NAME -->``.

Python examples are saved as scripts and run in a fresh interpreter in an empty folder (so
a process pool's workers re-import them, as they do for a user's script); the cluster
example is shell and is checked for what it must do, listen on loopback only.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import rlci

README = Path(__file__).resolve().parents[1] / "README.md"
MARKER = re.compile(
    r"^<!-- example: (?P<name>[\w-]+) -->\n```(?P<lang>\w*)\n(?P<code>.*?)^```$", re.M | re.S
)


def _examples() -> dict[str, tuple[str, str]]:
    """name -> (language, code) of every marked block."""
    found = {m["name"]: (m["lang"], m["code"]) for m in MARKER.finditer(README.read_text())}
    expected = {"own-agent", "own-experiment", "run-experiment", "cluster", "plots", "results-data"}
    assert expected <= set(found), sorted(found)
    return found


def _run_script(code: str, folder: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    script = folder / "example.py"
    script.write_text(code)
    source = str(Path(rlci.__file__).resolve().parents[1])  # the rlci under test
    env = {**os.environ, "PYTHONPATH": source + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run(
        [sys.executable, script.name],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def test_the_own_agent_recipe_runs_and_prints_an_interval_per_query(tmp_path):
    language, code = _examples()["own-agent"]
    assert language == "python"
    done = _run_script(code, tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 3
    for line in lines:
        numbers = [float(x) for x in re.findall(r"-?\d+\.\d+", line.split(":", 1)[1])]
        low_values, high_values, low_thetas, high_thetas = numbers
        assert low_values < high_values and low_thetas < high_thetas


def _rlci(folder: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``python -m rlci ARGS`` in ``folder`` with the rlci under test."""
    source = str(Path(rlci.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": source + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run(
        [sys.executable, "-m", "rlci", *args],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def test_the_own_experiment_example_runs_and_rlci_report_reports_it(tmp_path):
    language, code = _examples()["own-experiment"]
    assert language == "python"
    done = _run_script(code, tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "6 jobs run, ok: True; report: bandit-results/report.md\n"
    assert "## Bandit: how much to explore" in (tmp_path / "bandit-results/report.md").read_text()
    (tmp_path / "bandit-results/report.md").unlink()

    unknown = _rlci(tmp_path, "report", "--out", "bandit-results")
    assert unknown.returncode == 2
    assert "holds experiment(s) 'bandit' that rlci does not register" in unknown.stderr
    assert "--experiment FILE.py:NAME" in unknown.stderr

    named = _rlci(tmp_path, "report", "--out", "bandit-results", "--experiment", "example.py:STUDY")
    assert named.returncode == 0, named.stderr
    assert "(1 sections, 0 figures)" in named.stdout
    report = (tmp_path / "bandit-results/report.md").read_text()
    assert "## Bandit: how much to explore" in report
    assert "| 0.1 | " in report


@pytest.mark.slow
def test_the_run_experiment_example_runs_as_a_script_with_a_process_pool(tmp_path):
    language, code = _examples()["run-experiment"]
    assert language == "python"
    assert 'if __name__ == "__main__":' in code
    done = _run_script(code, tmp_path, timeout=900)
    assert done.returncode == 0, done.stderr
    assert "report: results/report.md" in done.stdout
    assert (tmp_path / "results" / "results.sqlite").is_file()
    assert (tmp_path / "results" / "report.md").is_file()


def test_the_run_experiment_example_reports_failures_with_a_non_zero_exit(tmp_path):
    # The same script with a job that fails (the reference experiment's test hook): the
    # outcome is checked, the failure printed and the exit status is 1.
    _, code = _examples()["run-experiment"]
    failing = code.replace('get_experiment("exploration")', 'get_experiment("reference")').replace(
        '{"epsilon": 0.05, "episodes": 3}', '{"fail_run": 0, "episodes": 3}'
    )
    assert failing != code
    done = _run_script(failing, tmp_path, timeout=600)
    assert done.returncode == 1, done.stderr
    assert ": failed: RuntimeError: reference job asked to fail on run 0" in done.stdout


def test_the_plots_example_writes_both_figures(tmp_path):
    language, code = _examples()["plots"]
    assert language == "python"
    done = _run_script(code, tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "AggregateInterval(metric='iqm'" in done.stdout
    for name in ("aggregates.png", "improvement.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_cluster_example_listens_on_loopback_only():
    language, code = _examples()["cluster"]
    assert language == ""
    commands = code.replace("\\\n", " ").splitlines()
    daemons = [c for c in commands if re.search(r"\bdask (scheduler|worker)\b", c)]
    assert len(daemons) == 2
    for command in daemons:
        assert "--host 127.0.0.1" in command, command
        assert "--dashboard-address 127.0.0.1:0" in command, command
    for command in commands:
        for address in re.findall(r"tcp://([\w.]+):", command):
            assert address == "127.0.0.1", command


@pytest.mark.slow
def test_the_results_data_example_reads_both_configurations_and_compares_in_each(tmp_path):
    pytest.importorskip("pandas")
    language, code = _examples()["results-data"]
    assert language == "python"
    done = _run_script(code, tmp_path, timeout=900)
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("P(A beats B) = ") == 2  # one comparison per configuration
    assert "episodes=3" in done.stdout and "episodes=5" in done.stdout
    assert "exploration: return, sum over each run's episodes" in done.stdout
