"""P for a scenario: its matrices, its given P checked, its P solved, and a readable report."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from robtrack.errors import InputError
from robtrack.lmi import checks
from robtrack.lmi.solvers import best_margin_13, solve_13, solve_24

if TYPE_CHECKING:
    from robtrack.scenario import Scenario


def _inequality(controller_type: str) -> str:
    """The inequality a controller's P must satisfy ((13) unless the registry says (24))."""
    from robtrack.controllers import CONTROLLERS

    return CONTROLLERS[controller_type].inequality or "13"


def scenario_matrices(scenario: Scenario) -> dict[str, Any]:
    """A, B, Q, H, c and the inequality that the scenario's controller needs."""
    ctrl = scenario.controller
    n = scenario.robot.joints
    kp, kv = checks.as_matrix(ctrl.kp, n), checks.as_matrix(ctrl.kv, n)
    A, B = checks.closed_loop_matrices(kp, kv)
    return {
        "A": A,
        "B": B,
        "Q": checks.as_matrix(ctrl.lmi.Q, 2 * n),
        "H": checks.as_matrix(ctrl.lmi.H, 2 * n),
        "c": checks.riccati_coefficient(ctrl.rho, ctrl.r),
        "inequality": _inequality(ctrl.type),
    }


def _require_attenuation_order(scenario: Scenario, m: dict[str, Any]) -> None:
    """Theorem 1's proof needs ρ² ≤ r (c ≥ 0); refuse ρ² > r unless violations are allowed."""
    ctrl = scenario.controller
    if m["inequality"] == "13" and m["c"] < 0 and not ctrl.lmi.allow_violation:
        raise InputError(
            f"controller.rho: ρ² = {ctrl.rho**2:.4g} > r = {ctrl.r:.4g} makes c = 1/ρ² − 1/r "
            f"= {m['c']:.4g} < 0, but Theorem 1's proof needs ρ² ≤ r "
            "(set controller.lmi.allow_violation: true to solve it anyway)"
        )


def check_P(scenario: Scenario, P: np.ndarray) -> checks.PResult:
    """Evaluate a given P against the scenario's inequality (no solver)."""
    return _check_P(scenario_matrices(scenario), P)


def _check_P(m: dict[str, Any], P: np.ndarray) -> checks.PResult:
    if m["inequality"] == "24":
        return checks.evaluate_24(P, m["A"], m["H"])
    return checks.evaluate_13(P, m["A"], m["B"], m["Q"], m["c"])


def validate_P_matrix(P: np.ndarray, where: str = "controller.P") -> None:
    """Symmetric and positive definite, or InputError saying which."""
    if P.ndim != 2 or P.shape[0] != P.shape[1]:
        raise InputError(f"{where}: P must be square, got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        raise InputError(f"{where}: P has non-finite entries")
    asym = float(np.abs(P - P.T).max())
    if asym > 1e-9 * max(1.0, float(np.abs(P).max())):
        raise InputError(f"{where}: P is not symmetric (max |P − Pᵀ| = {asym:.3g})")
    lam = float(np.linalg.eigvalsh(P).min())
    if lam <= 0:
        raise InputError(f"{where}: P is not positive definite (smallest eigenvalue {lam:.4g})")


#: solved P by their inputs, most recent last: a study's trial runs its gains on every training
#: seed and horizon, and each run would solve the same LMI again (about 40 ms, more than the
#: kernel of a 10 s case-1 run); the solver is deterministic, so a memo changes no number
_SOLVED: dict[tuple[Any, ...], checks.PResult] = {}
#: how many solutions the memo keeps (a few trials' worth per worker)
SOLVED_MEMO_SIZE = 32


def _memo_key(m: dict[str, Any], settings: Any) -> tuple[Any, ...]:
    """Everything a solve depends on, as exact bytes: the matrices (with their shapes), c, the
    inequality and the whole ``controller.lmi`` section (objective, margin, cap, weights)."""
    arrays = tuple((np.asarray(m[k], dtype=float).shape, np.asarray(m[k], dtype=float).tobytes())
                   for k in ("A", "B", "Q", "H"))  # fmt: skip
    return (m["inequality"], float(m["c"]), *arrays, settings.model_dump_json())


def solve_for_scenario(scenario: Scenario) -> checks.PResult:
    """Solve the scenario's inequality; InputError if A is not Hurwitz or no P exists. A solve
    of the same inputs as one of the last :data:`SOLVED_MEMO_SIZE` gives its result again (a
    copy of its P)."""
    import dataclasses

    m = scenario_matrices(scenario)
    settings = scenario.controller.lmi
    key = _memo_key(m, settings)
    if key in _SOLVED:
        found = _SOLVED[key]
        return dataclasses.replace(found, P=found.P.copy())
    result = _solve_for_scenario(scenario, m, settings)
    _SOLVED[key] = dataclasses.replace(result, P=result.P.copy())
    while len(_SOLVED) > SOLVED_MEMO_SIZE:
        del _SOLVED[next(iter(_SOLVED))]
    return result


def _solve_for_scenario(scenario: Scenario, m: dict[str, Any], settings: Any) -> checks.PResult:
    checks.require_hurwitz(m["A"], "controller.kp/kv")
    _require_attenuation_order(scenario, m)
    if m["inequality"] == "24":
        result = solve_24(
            m["A"], m["H"], settings.objective, settings.margin, settings.max_eigenvalue
        )
    else:
        result = solve_13(
            m["A"], m["B"], m["Q"], m["c"], settings.objective, settings.margin,
            settings.max_eigenvalue,
        )  # fmt: skip
    if not result.feasible:
        which = f"({result.inequality})"
        if np.all(np.isfinite(result.P)):
            detail = f"best margin found {result.margin:.4g}"
        elif result.inequality == "13" and m["c"] > 0:
            best = best_margin_13(m["A"], m["B"], m["Q"], m["c"])
            detail = f"no P exists; the best margin attainable is {best:.4g} (needs > 0)"
        else:
            detail = "no P found"
        raise InputError(
            f"controller.P: inequality {which} is infeasible: {detail} "
            f"(solver status {result.status})"
        )
    return result


def given_P(scenario: Scenario) -> np.ndarray:
    """The P the scenario states ('paper' or a matrix); InputError for 'solve' or a wrong size."""
    spec = scenario.controller.P
    n = scenario.robot.joints
    if isinstance(spec, str) and spec == "solve":
        raise InputError("controller.P: 'solve' states no P to check")
    if isinstance(spec, str):
        if n != 2:
            raise InputError(
                f"controller.P: 'paper' is the paper's 4×4 P, but the robot has {n} joints"
            )
        return checks.PAPER_P.copy()
    return np.asarray(spec, dtype=float)


#: checked P by their inputs, most recent last: a sweep's runs over seeds check the same P
#: against the same inequality (0.4 ms a run, in a batch evaluation a sixth of what a run costs
#: beside its kernel); the check is a pure function of the key, so the memo changes no number
_CHECKED: dict[tuple[Any, ...], checks.PResult] = {}


def checked_given_P(scenario: Scenario) -> checks.PResult:
    """Validate the scenario's stated P (SPD, Hurwitz A) and measure it against its inequality.
    A check of the same P and inputs as one of the last :data:`SOLVED_MEMO_SIZE` gives its
    result again (a copy of its P)."""
    import dataclasses

    P = given_P(scenario)
    m = scenario_matrices(scenario)
    key = (P.shape, P.tobytes(), _memo_key(m, scenario.controller.lmi))
    if key in _CHECKED:
        found = _CHECKED[key]
        return dataclasses.replace(found, P=found.P.copy())
    validate_P_matrix(P)
    checks.require_hurwitz(m["A"], "controller.kp/kv")
    _require_attenuation_order(scenario, m)
    result = _check_P(m, P)
    _CHECKED[key] = dataclasses.replace(result, P=result.P.copy())
    while len(_CHECKED) > SOLVED_MEMO_SIZE:
        del _CHECKED[next(iter(_CHECKED))]
    return result


def format_report(
    result: checks.PResult, scenario: Scenario, extra: dict[str, Any] | None = None
) -> str:
    """A readable report of a solved or checked P."""
    extra = extra or {}
    ctrl = scenario.controller
    weight = "Q" if result.inequality == "13" else "H"
    if result.inequality == "13":
        form = "AᵀP + PA + Q + c PBBᵀP ≤ 0"
        lhs = "AᵀP + PA + cPBBᵀP"
    else:
        form = "AᵀP + PA + H ≤ 0"
        lhs = "AᵀP + PA"
    lines = [
        f"inequality ({result.inequality}): {form}",
        f"  c = 1/ρ² − 1/r = {result.c:.6g} (ρ = {ctrl.rho:g}, r = {ctrl.r:g})"
        if result.inequality == "13"
        else "",
        f"  {weight} = {getattr(ctrl.lmi, weight)!r}; objective: {result.objective}",
        f"P ({'checked' if result.objective == 'check' else 'solved'}):",
        np.array2string(result.P, precision=6, suppress_small=True, max_line_width=120),
        f"eigenvalues of P: {np.array2string(result.eigenvalues, precision=6)}",
        f"λ_max({lhs}) = {result.lambda_max_unweighted:.6g}",
        f"margin −λ_max(left side with {weight}) = {result.margin:.6g}  "
        f"-> {'satisfied' if result.feasible else 'VIOLATED'}",
        f"solver: {result.solver}, status: {result.status}, time {result.solve_time_s:.3f} s",
    ]
    if extra.get("rho_min") is not None:
        lines.append(
            f"smallest attainable ρ for these gains, r and Q: ρ* = {extra['rho_min']:.6g} "
            f"(scenario ρ = {ctrl.rho:g})"
        )
    return "\n".join(line for line in lines if line)


def resolve_P(scenario: Scenario) -> checks.PResult:
    """The P the controller uses (the paper's, the scenario's matrix, or a solved one), checked.

    A stated P must be symmetric positive definite and satisfy the controller's inequality
    ((13) or (24)) unless ``controller.lmi.allow_violation`` is set.
    """
    if scenario.controller.P == "solve":
        return solve_for_scenario(scenario)
    result = checked_given_P(scenario)
    if not result.feasible and not scenario.controller.lmi.allow_violation:
        raise InputError(
            f"controller.P: violates inequality ({result.inequality}) with the scenario's weights: "
            f"margin {result.margin:.4g} <= 0 "
            "(set controller.lmi.allow_violation: true to run anyway)"
        )
    return result


def run_notes(scenario: Scenario, p_check: checks.PResult | None) -> list[str]:
    """What every output of this run must say besides its numbers (P provenance, violations)."""
    if p_check is None:
        return []
    source = "solved" if scenario.controller.P == "solve" else "given"
    notes = [f"P {source}: inequality ({p_check.inequality}) margin {p_check.margin:.4g}"]
    if p_check.feasible and p_check.margin < checks.LOW_MARGIN:
        notes.append(
            f"WARNING: P's margin {p_check.margin:.3g} on inequality ({p_check.inequality}) is "
            f"below {checks.LOW_MARGIN:g}: P satisfies it only barely and gives a weak controller "
            "(objective max_margin gives a larger P)"
        )
    if not p_check.feasible:
        notes.append(
            f"WARNING: P violates inequality ({p_check.inequality}) (margin {p_check.margin:.4g}); "
            "run anyway because controller.lmi.allow_violation is set"
        )
    return notes
