"""Inequalities (13) and (24): checks, solutions re-verified with numpy, CARE, minimum ρ, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_are
from tests.conftest import CONFIGS
from tests.test_cli import robtrack, run_config

from robtrack import lmi


def _check_json(config: str, *extra: str) -> dict:
    proc = robtrack("solve-p", CONFIGS / config, "--check", "--json", *extra)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize(
    ("config", "expected"), [("case1.yaml", -0.848), ("case1_kv12-2.yaml", -0.064)]
)
def test_paper_P_margin_is_reproduced(config, expected):
    result = _check_json(config)
    assert round(result["lambda_max_unweighted"], 3) == expected
    assert result["feasible"] and result["inequality"] == "13"
    assert result["c"] == pytest.approx(1 / 0.7**2 - 1 / 0.5)
    # margin = −λ_max(AᵀP + PA + Q + cPBBᵀP) with the default Q = 0.05 I
    assert result["margin"] == pytest.approx(-expected - 0.05, abs=1e-3)
    for key in ("P", "feasible", "margin", "c", "inequality", "solver", "status"):
        assert key in result


@st.composite
def stable_gains(draw):
    n = draw(st.integers(1, 4))
    kp = np.diag(draw(st.lists(st.floats(0.5, 30), min_size=n, max_size=n)))
    kv = np.diag(draw(st.lists(st.floats(0.5, 30), min_size=n, max_size=n)))
    if draw(st.booleans()):  # a full (still positive definite) kp
        R = np.eye(n) + 0.2 * np.tril(np.ones((n, n)), -1)
        kp = R @ kp @ R.T
    return kp, kv


@settings(max_examples=40, deadline=None)
@given(
    gains=stable_gains(),
    c=st.sampled_from([0.0408, 0.5, 0.0, -0.5, -3.0]),
    q=st.floats(0.01, 1.0),
    objective=st.sampled_from(["min_trace", "max_margin", "min_condition"]),
)
def test_every_solution_satisfies_13_by_numpy_eigenvalues(gains, c, q, objective):
    kp, kv = gains
    A, B = lmi.closed_loop_matrices(kp, kv)
    Q = q * np.eye(A.shape[0])
    res = lmi.solve_13(A, B, Q, c, objective=objective)
    if not res.feasible:
        # c > 0 can be infeasible for weak gains: then no P may pass the check either
        assert c > 0
        return
    P = res.P
    np.testing.assert_allclose(P, P.T, atol=1e-12)
    assert np.linalg.eigvalsh(P).min() > 0
    lam = np.linalg.eigvalsh(A.T @ P + P @ A + Q + c * P @ B @ B.T @ P).max()
    assert lam < 0
    assert res.margin == pytest.approx(-lam, rel=1e-9, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(gains=stable_gains(), h=st.floats(0.01, 2.0))
def test_every_solution_satisfies_24(gains, h):
    kp, kv = gains
    A, _ = lmi.closed_loop_matrices(kp, kv)
    H = h * np.eye(A.shape[0])
    res = lmi.solve_24(A, H)
    assert res.feasible
    assert np.linalg.eigvalsh(A.T @ res.P + res.P @ A + H).max() < 0
    assert np.linalg.eigvalsh(res.P).min() > 0


@pytest.mark.parametrize("c", [-0.5, -2.0])
def test_negative_c_agrees_with_the_riccati_equation(c):
    # AᵀP + PA + Q − |c| PBBᵀP = 0 is the CARE with R = I/|c|; its stabilizing solution is the
    # smallest P > 0 satisfying (13), which is what minimum trace converges to.
    A, B = lmi.closed_loop_matrices(np.diag([12.0, 5.0]), np.diag([12.0, 3.0]))
    Q = 0.3 * np.eye(4)
    care = solve_continuous_are(A, B, Q, np.eye(2) / abs(c))
    assert np.linalg.eigvalsh(lmi.riccati_lhs(care, A, B, Q, c)).max() == pytest.approx(0, abs=1e-9)
    res = lmi.solve_13(A, B, Q, c, objective="min_trace", margin=1e-9)
    assert res.feasible
    assert np.trace(res.P) == pytest.approx(np.trace(care), rel=1e-3)
    np.testing.assert_allclose(res.P, care, atol=1e-3 * np.abs(care).max())


def test_minimum_rho_is_tight():
    A, B = lmi.closed_loop_matrices(12 * np.eye(2), 12 * np.eye(2))
    Q, r = 0.05 * np.eye(4), 0.5
    rho_star, proof = lmi.minimum_rho(A, B, Q, r)
    assert 0 < rho_star < 0.7
    assert proof.feasible

    def best(rho):
        c = lmi.riccati_coefficient(rho, r)
        return lmi.solve_13(A, B, Q, c, objective="max_margin", margin=0.0)

    assert best(rho_star).feasible and best(rho_star).margin > 0
    assert not best(0.99 * rho_star).feasible


def test_solve_p_reports_and_solves():
    proc = robtrack("solve-p", CONFIGS / "case1.yaml")
    assert proc.returncode == 0, proc.stderr
    assert "satisfied" in proc.stdout and "ρ*" in proc.stdout
    solved = json.loads(robtrack("solve-p", CONFIGS / "case2.yaml", "--json").stdout)
    assert solved["inequality"] == "24" and solved["feasible"] and solved["margin"] > 0
    assert solved["solver"] == "CLARABEL"


def test_run_with_solved_P_records_it(tmp_path):
    proc = run_config(tmp_path, "controller.P=solve", "simulation.t_final=0.5")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    P = np.array(summary["P"])
    assert P.shape == (4, 4) and not np.allclose(P, lmi.PAPER_P)
    assert any(note.startswith("P solved") for note in summary["notes"])
    import h5py

    with h5py.File(tmp_path / "trace.h5") as f:
        np.testing.assert_allclose(np.asarray(f["P"]), P)


def test_violating_P_is_refused_unless_allowed(tmp_path):
    args = (
        "run",
        CONFIGS / "case1_kv12-2.yaml",
        "--out",
        tmp_path,
        "--no-plots",
        "--set",
        "controller.lmi.Q=0.5",
        "--set",
        "simulation.t_final=0.2",
    )
    refused = robtrack(*args)
    assert refused.returncode == 2 and "violates inequality (13)" in refused.stderr
    allowed = robtrack(*args, "--set", "controller.lmi.allow_violation=true")
    assert allowed.returncode == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert any("WARNING: P violates" in note for note in summary["notes"])


@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ("controller.kv=[-1, 2]", "not Hurwitz"),
        ("controller.rho=5", "ρ² = 25 > r"),
        ("controller.P=[[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]", "not symmetric"),
        (
            "controller.P=[[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
            "not positive definite",
        ),
    ],
)
def test_solve_p_bad_input_exits_2(override, needle):
    proc = robtrack("solve-p", CONFIGS / "case1.yaml", "--check", "--set", override)
    assert proc.returncode == 2, proc.stdout
    assert needle in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_infeasible_13_exits_2():
    # weak gains and a tiny ρ: c is large and no P exists
    proc = robtrack(
        "solve-p",
        CONFIGS / "case1.yaml",
        "--set",
        "controller.rho=0.01",
        "--set",
        "controller.kp=[1, 1]",
        "--set",
        "controller.kv=[1, 1]",
    )
    assert proc.returncode == 2
    assert "inequality (13) is infeasible" in proc.stderr
    assert "best margin attainable is -" in proc.stderr


def test_the_default_solved_P_is_at_least_as_good_as_the_papers_on_case1():

    from robtrack.metrics import summarize
    from robtrack.scenario import load_scenario
    from robtrack.simulation import simulate

    paper = simulate(load_scenario(CONFIGS / "case1.yaml"))
    solved = simulate(load_scenario(CONFIGS / "case1.yaml", ["controller.P=solve"]))
    assert np.linalg.eigvalsh(solved.system.P).max() == pytest.approx(3.0, rel=1e-3)
    assert solved.system.p_check.margin > lmi.LOW_MARGIN
    assert not any(n.startswith("WARNING") for n in solved.trace.notes)
    ours = summarize(solved)["max_abs_error_final"]
    theirs = summarize(paper)["max_abs_error_final"]
    assert all(a <= b for a, b in zip(ours, theirs, strict=True)), (ours, theirs)
    # the minimum-trace P barely satisfies (13): every output says so
    weak_overrides = ["controller.P=solve", "controller.lmi.objective=min_trace"]
    weak = load_scenario(CONFIGS / "case1.yaml", weak_overrides)
    from robtrack.lmi import run_notes
    from robtrack.simulation import build_system

    notes = run_notes(weak, build_system(weak).p_check)
    assert any("WARNING: P's margin" in n for n in notes)


def test_a_solve_that_ends_optimal_inaccurate_warns_nobody_and_keeps_its_status():
    """Issue 43: Clarabel ends some solves 'optimal_inaccurate' (the PUMA 560's, 145 variables)
    and cvxpy warns "may be inaccurate"; the P is re-checked with numpy, re-solved or refused,
    so a warning on every run and in validate only alarmed. The status stays in the result; a
    warning of another kind still reaches the user."""
    import warnings

    from robtrack.lmi import solvers

    class Problem:
        status = "optimal_inaccurate"

        def __init__(self, message):
            self.message = message

        def solve(self, solver):
            warnings.warn(self.message, UserWarning, stacklevel=1)

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert solvers._solve(Problem("Solution may be inaccurate.")) == "optimal_inaccurate"
    with pytest.warns(UserWarning, match="something else"):
        solvers._solve(Problem("something else"))


def test_a_repeated_solve_gives_the_same_p_without_solving_again(monkeypatch):
    """A study's trial solves its gains' P once per worker, not once per training run: the same
    inputs give the first solve's result (a copy), other inputs solve anew, and the memo stays
    bounded."""
    import numpy as np

    from robtrack.lmi import for_scenario
    from robtrack.scenario import load_scenario

    monkeypatch.setattr(for_scenario, "_SOLVED", {})
    calls = []
    solve = for_scenario._solve_for_scenario

    def counted(*args):
        calls.append(1)
        return solve(*args)

    monkeypatch.setattr(for_scenario, "_solve_for_scenario", counted)
    scenario = load_scenario(CONFIGS / "case1.yaml", ["controller.P=solve"])
    first = for_scenario.solve_for_scenario(scenario)
    first.P[0, 0] = np.nan  # a caller's edit does not reach the memo
    again = for_scenario.solve_for_scenario(load_scenario(CONFIGS / "case1.yaml",
                                                          ["controller.P=solve"]))  # fmt: skip
    assert len(calls) == 1 and np.isfinite(again.P).all()
    fresh = solve(scenario, for_scenario.scenario_matrices(scenario), scenario.controller.lmi)
    assert np.array_equal(again.P, fresh.P)  # what a solve gives, to the bit
    for kp in range(40, 40 + for_scenario.SOLVED_MEMO_SIZE + 2):
        given = ["controller.P=solve", f"controller.kp={kp}"]
        for_scenario.solve_for_scenario(load_scenario(CONFIGS / "case1.yaml", given))
    assert len(for_scenario._SOLVED) == for_scenario.SOLVED_MEMO_SIZE
    assert len(calls) == 1 + for_scenario.SOLVED_MEMO_SIZE + 2


def test_solves_in_threads_keep_cvxpys_accuracy_warning_to_themselves():
    """The report tunes two studies at a time in threads, each solving its trials' P; the
    solver's 'Solution may be inaccurate' (its status says so) must not leak past the solve
    into the command's own warnings, however the threads interleave."""
    import threading
    import warnings

    from robtrack.lmi.for_scenario import scenario_matrices
    from robtrack.lmi.solvers import solve_13
    from robtrack.scenario import load_scenario

    m = scenario_matrices(load_scenario(CONFIGS / "case1.yaml"))
    statuses = []

    def solve_many() -> None:
        for _ in range(15):
            statuses.append(solve_13(m["A"], m["B"], m["Q"], m["c"], "max_margin").status)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        threads = [threading.Thread(target=solve_many) for _ in range(4)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    assert any("inaccurate" in status for status in statuses)  # the case this is about
    assert not [w for w in caught if "may be inaccurate" in str(w.message)]
