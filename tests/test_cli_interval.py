"""``rlci interval``, run in-process through ``rlci.cli.main``."""

import importlib
import json
import re

import numpy as np
import pytest

from rlci.cli import main
from rlci.stats import INTERVAL_METHODS, bootstrap_interval, normal_interval


@pytest.fixture
def csv_file(tmp_path):
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal(60), rng.exponential(1.0, 45)
    lines = ["walk,noise"]
    for t in range(60):
        lines.append(f"{float(a[t])!r}," + (f"{float(b[t])!r}" if t < 45 else ""))
    path = tmp_path / "series.csv"
    path.write_text("\n".join(lines) + "\n")
    return path, {"walk": a, "noise": b}


def _run(argv, capsys):
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def test_json_output_matches_the_library(csv_file, capsys):
    path, series = csv_file
    status, out, err = _run(["interval", str(path), "--json", "--seed", "3"], capsys)
    assert status == 0 and err == ""
    rows = json.loads(out)
    assert [row["name"] for row in rows] == ["walk", "noise"]
    for row in rows:
        samples = series[row["name"]]
        expected = bootstrap_interval(samples, rng=3)
        assert row["n"] == samples.size
        assert row["mean"] == pytest.approx(samples.mean())
        assert row["low"] == pytest.approx(float(expected.low))
        assert row["high"] == pytest.approx(float(expected.high))


def test_options_reach_the_library(csv_file, capsys):
    path, series = csv_file
    argv = ["interval", str(path), "--json", "--seed", "1", "--alpha", "0.1",
            "--block-length", "3", "--resamples", "200", "--method", "studentized"]  # fmt: skip
    status, out, _ = _run(argv, capsys)
    assert status == 0
    row = json.loads(out)[0]
    expected = bootstrap_interval(
        series["walk"], alpha=0.1, block_length=3, n_resamples=200, method="studentized", rng=1
    )
    assert row["high"] == pytest.approx(float(expected.high))


def test_resamples_ideal_is_the_library_s_ideal_bootstrap(csv_file, capsys):
    path, series = csv_file
    argv = ["interval", str(path), "--json", "--resamples", "ideal", "--method", "percentile"]
    status, out, _ = _run(argv, capsys)
    assert status == 0
    for row in json.loads(out):
        expected = bootstrap_interval(series[row["name"]], n_resamples=None, method="percentile")
        assert row["low"] == pytest.approx(float(expected.low))
        assert row["high"] == pytest.approx(float(expected.high))


def test_normal_method_and_auto_block_length(csv_file, capsys):
    path, series = csv_file
    status, out, _ = _run(["interval", str(path), "--json", "--method", "normal"], capsys)
    assert status == 0
    assert json.loads(out)[1]["low"] == pytest.approx(float(normal_interval(series["noise"]).low))
    status, out, _ = _run(["interval", str(path), "--json", "--block-length", "auto"], capsys)
    assert status == 0 and len(json.loads(out)) == 2


def test_table_output_has_one_line_per_series(csv_file, capsys):
    path, series = csv_file
    status, out, _ = _run(["interval", str(path), "--seed", "0"], capsys)
    assert status == 0
    heading, header, *lines = out.strip().splitlines()
    assert heading.startswith("method basic (") and heading.endswith(
        "; confidence level 0.95 (alpha 0.05)"
    )
    assert header.split() == ["name", "n", "mean", "low", "high"]
    assert [line.split()[0] for line in lines] == ["walk", "noise"]
    assert [int(line.split()[1]) for line in lines] == [60, 45]
    low, high = (float(v) for v in lines[0].split()[3:])
    assert low < series["walk"].mean() < high


@pytest.mark.parametrize("method", list(INTERVAL_METHODS))
def test_a_confidence_level_is_the_alpha_it_names(csv_file, capsys, method):
    path, _ = csv_file
    extra = ["--seed", "2"] if INTERVAL_METHODS[method].bootstrap else []
    outputs = []
    for level in (["--alpha", "0.1"], ["--confidence-level", "0.9"]):
        status, out, err = _run(
            ["interval", str(path), "--json", "--method", method, *level, *extra], capsys
        )
        assert status == 0 and err == ""
        outputs.append(json.loads(out))
    assert outputs[0] == outputs[1]  # 1 - 0.9 is taken as 0.1 exactly: the same intervals
    for row in outputs[0]:
        assert (row["method"], row["alpha"], row["confidence_level"]) == (method, 0.1, 0.9)


def test_the_heading_names_a_method_and_level_given(csv_file, capsys):
    path, _ = csv_file
    argv = ["interval", str(path), "--method", "normal", "--confidence-level", "0.99"]
    status, out, _ = _run(argv, capsys)
    assert status == 0
    assert out.splitlines()[0] == (
        f"method normal ({INTERVAL_METHODS['normal'].summary}); confidence level 0.99 (alpha 0.01)"
    )


def test_every_registered_method_is_a_choice(capsys):
    from rlci.cli import build_parser

    interval = build_parser()._subparsers._group_actions[0].choices["interval"]
    method = next(a for a in interval._actions if a.dest == "method")
    assert list(method.choices) == list(INTERVAL_METHODS)


def test_bundled_example_runs(capsys):
    from importlib.resources import files

    example = files("rlci") / "data" / "example.csv"
    status, out, _ = _run(["interval", str(example), "--seed", "0"], capsys)
    assert status == 0 and len(out.strip().splitlines()) >= 2


@pytest.mark.parametrize(
    ("content", "extra", "match"),
    [
        (None, [], r"cannot read"),
        ("a,b\n1,2\n3,x\n", [], r"column 'b' has a non-numeric cell 'x'"),
        ("a\n1\n2\n", ["--alpha", "1.5"], r"--alpha must be in \(0, 0.5\] .*; got 1.5"),
        (
            "a\n1\n2\n",
            ["--alpha", "0.95"],
            r"--alpha is 1 - confidence level .*got 0.95: did you mean --confidence-level 0.95\?",
        ),
        (
            "a\n1\n2\n",
            ["--confidence-level", "0.05"],
            r"--confidence-level is 1 - alpha, .*got 0.05: did you mean --alpha 0.05\?",
        ),
        ("a\n1\n2\n", ["--confidence-level", "1"], r"--confidence-level must be in \[0.5, 1\)"),
        (
            "a\n1\n2\n",
            ["--alpha", "0.1", "--confidence-level", "0.9"],
            r"argument --confidence-level: not allowed with argument --alpha",
        ),
        ("a\n1\n2\n", ["--alpha", "abc"], r"argument --alpha: invalid float value"),
        ("a\n1\n2\n3\n", ["--block-length", "9"], r"block_length must be in \[1, n=3\]; got 9"),
        ("a\n1\n2\n3\n", ["--block-length", "x"], r"must be a positive integer or 'auto'"),
        ("a\n1\n2\n", ["--resamples", "5"], r"n_resamples must be at least 27"),
        ("a\n1\n2\n", ["--resamples", "many"], r"--resamples: must be an integer or 'ideal'"),
        (
            "a\n1\n2\n3\n",
            ["--resamples", "ideal", "--method", "studentized"],
            r"column 'a': method='studentized' has no ideal form",
        ),
        ("a\n1\n", [], r"column 'a': samples needs at least 2 samples"),
        ("a\n", [], r"needs a header row and at least one row of numbers"),
        ("a\n1\nnan\n", [], r"non-finite cell 'nan'"),
        ("a\n1\n2\n", ["--method", "bca"], r"argument --method: invalid choice: 'bca'"),
        (
            "a\n1\n2\n3\n",
            ["--resamples", "1000000000"],
            r"--resamples 1000000000 needs about \d+\.\d GiB for 3 values; at most half",
        ),
        (
            "a\n1\n2\n3\n",
            ["--method", "normal", "--resamples", "10"],
            r"--resamples applies to the bootstrap methods .*--method normal does not resample",
        ),
        (
            "a\n1\n2\n3\n",
            ["--method", "hac", "--resamples", "10", "--block-length", "2"],
            r"--resamples and --block-length apply to the bootstrap methods",
        ),
        (
            "a\n1\n2\n3\n",
            ["--method", "fixed_b", "--block-length", "auto"],
            r"--block-length applies to the bootstrap methods .*--method fixed_b",
        ),
    ],
)
def test_bad_input_is_one_line_and_status_2(tmp_path, capsys, content, extra, match):
    path = tmp_path / "bad.csv"
    if content is not None:
        path.write_text(content)
    status, out, err = _run(["interval", str(path), *extra], capsys)
    assert status == 2
    assert out == ""
    assert err.startswith("rlci: error: ") and err.endswith("\n") and err.count("\n") == 1
    assert re.search(match, err), err


def test_a_byte_order_mark_is_not_part_of_the_first_column_name(tmp_path, capsys):
    path = tmp_path / "excel.csv"
    path.write_bytes("\ufeffwalk,noise\n1,2\n2,4\n3,5\n".encode())
    status, out, _ = _run(["interval", str(path), "--json", "--method", "normal"], capsys)
    assert status == 0
    assert [row["name"] for row in json.loads(out)] == ["walk", "noise"]


@pytest.mark.parametrize("alpha", ["5e-324", "1e-320", "1e-300"])
def test_a_tiny_alpha_is_named_or_answered_never_an_internal_error(csv_file, capsys, alpha):
    path, _ = csv_file
    status, _, err = _run(["interval", str(path), "--alpha", alpha], capsys)
    assert status == 2 and err.count("\n") == 1 and "too small to resample" in err
    for method in ("normal", "hac"):
        status, out, err = _run(
            ["interval", str(path), "--alpha", alpha, "--method", method, "--json"], capsys
        )
        assert status == 0 and err == ""
        assert all(np.isfinite([r["low"], r["high"]]).all() for r in json.loads(out))
    status, _, err = _run(["interval", str(path), "--alpha", alpha, "--resamples", "ideal"], capsys)
    assert status == 2 and "for the ideal bootstrap" in err


def test_the_memory_check_uses_the_block_length_auto_will_use(tmp_path, capsys, monkeypatch):
    import os

    from rlci.stats import auto_block_lengths, paper_block_length

    x = np.random.default_rng(1).standard_normal(3000)
    assert auto_block_lengths(x) < paper_block_length(3000) // 3  # many more blocks
    path = tmp_path / "x.csv"
    path.write_text("x\n" + "\n".join(map(repr, x.tolist())) + "\n")
    pages = {"SC_PAGE_SIZE": 4096, "SC_PHYS_PAGES": 2 * 20 * 2**20 // 4096}  # 40 MiB
    monkeypatch.setattr(os, "sysconf", lambda name: pages[name])
    status, _, err = _run(["interval", str(path)], capsys)  # paper's length: ~5 MB, fits
    assert status == 0, err
    status, _, err = _run(["interval", str(path), "--block-length", "auto"], capsys)
    assert status == 2 and err.count("\n") == 1 and "GiB for 3000 values" in err


def test_running_out_of_memory_is_one_line(csv_file, capsys, monkeypatch):
    def exhausted(*args, **kwargs):
        raise MemoryError

    basic = INTERVAL_METHODS["basic"]
    monkeypatch.setattr(importlib.import_module(basic.module), basic.function, exhausted)
    status, _, err = _run(["interval", str(csv_file[0])], capsys)
    assert status == 2 and err.count("\n") == 1 and "out of memory" in err
