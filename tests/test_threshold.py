"""robtrack threshold: the frozen-estimate stability threshold φ*, bracketed by runs on both
sides (issue 42's measurements: at ε = 0.005 stable for φ ≤ 15, diverged for φ ≥ 20)."""

from __future__ import annotations

import json

import pytest
from tests.conftest import CONFIGS
from tests.test_cli import robtrack

SHORT = ["simulation.t_final=8"]


def test_the_threshold_of_case_1_is_bracketed_by_runs_on_both_sides():
    from robtrack.threshold import frozen_threshold

    result = frozen_threshold(CONFIGS / "case1.yaml", SHORT, horizon=8.0)
    assert result.found and result.law == "theorem1"
    assert 15.0 <= result.low < result.high <= 20.0  # the frozen runs, independently
    assert result.high / result.low <= 1.05
    # the bracket is what the runs show: every stable φ at or below it, every diverged above
    assert all(run.phi <= result.low for run in result.runs if run.stable)
    assert all(run.phi >= result.high for run in result.runs if not run.stable)
    assert any(run.phi == result.low and run.stable for run in result.runs)
    assert any(run.phi == result.high and not run.stable for run in result.runs)


def test_a_smaller_eps_raises_the_threshold_and_the_command_line_prints_it():
    proc = robtrack("threshold", CONFIGS / "case1.yaml", "--horizon", "8", "--json",
                    "--set", "observer.eps=0.002")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    found = json.loads(proc.stdout)
    assert found["found"] and 35.0 < found["low"] < found["high"] < 50.0
    assert found["horizon"] == 8.0 and len(found["runs"]) >= 3


@pytest.mark.parametrize(("args", "needle"), [
    (("--set", "controller.type=adrc"), "the paper's laws"),
    (("--low", "5", "--high", "1"), "0 < low < high"),
    (("--tolerance", "2"), "--tolerance"),
])  # fmt: skip
def test_bad_threshold_requests_exit_2(args, needle):
    proc = robtrack("threshold", CONFIGS / "case1.yaml", *args)
    assert proc.returncode == 2 and needle in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_a_bracket_the_threshold_is_outside_says_so():
    from robtrack.threshold import describe, frozen_threshold

    above = frozen_threshold(CONFIGS / "case1.yaml", SHORT, low=1.0, high=5.0, horizon=2.0)
    assert above.low == 5.0 and above.high is None and not above.found
    assert "above 5" in describe(above)[0]
    below = frozen_threshold(CONFIGS / "case1.yaml", SHORT, low=100.0, high=200.0, horizon=2.0)
    assert below.low is None and below.high == 100.0 and len(below.runs) == 1
