"""`robtrack report --quick`: images, numbers and verdicts that follow the runs."""

from __future__ import annotations

import json
import re
import struct

import pytest
from tests.test_cli import robtrack

from robtrack.report import build_report, verdicts


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    proc = robtrack("report", "--quick", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", data[16:24])


def test_every_image_exists_and_is_a_sensible_png(quick_report):
    text = (quick_report / "REPORT.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(images) >= 10
    for rel in images:
        width, height = png_size(quick_report / rel)
        assert 400 <= width <= 3000 and 200 <= height <= 3000


def test_numbers_match_the_runs_summaries(quick_report):
    text = (quick_report / "REPORT.md").read_text()
    for case in ("case1", "case2"):
        summary = json.loads((quick_report / "runs" / case / "summary.json").read_text())
        errors = " / ".join(f"{v:.3g}" for v in summary["max_abs_error_final"])
        assert f"max |e| final {errors} rad" in text
    thm2 = json.loads((quick_report / "runs" / "compare_theorem2" / "summary.json").read_text())
    assert " / ".join(f"{v:.3g}" for v in thm2["torque_range"]) in text


def test_rerun_reuses_the_runs(quick_report):
    before = (quick_report / "runs" / "case1" / "summary.json").stat().st_mtime_ns
    build_report(quick_report, quick=True)
    assert (quick_report / "runs" / "case1" / "summary.json").stat().st_mtime_ns == before


def test_verdicts_follow_the_runs(quick_report, tmp_path):
    baseline = json.loads((quick_report / "measurements.json").read_text())
    observer_row = "no velocity measurement needed (observer vs true velocity)"
    assert dict((c, v) for c, v, _ in verdicts(baseline))[observer_row] == "shown"
    # a slower observer (a changed default) makes the observer run's error grow: the verdict moves
    build_report(tmp_path, quick=True, overrides=["observer.eps=0.05"])
    worse = json.loads((tmp_path / "measurements.json").read_text())
    assert max(worse["case1"]["max_abs_error_final"]) > max(
        baseline["case1"]["max_abs_error_final"]
    )
    assert dict((c, v) for c, v, _ in verdicts(worse))[observer_row] == "not shown"
