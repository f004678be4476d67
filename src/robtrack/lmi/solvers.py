"""Inequalities (13) and (24) solved for P with cvxpy + Clarabel, in the regime c selects.

cvxpy is imported only when solving. Every solution is re-measured with numpy
(:mod:`robtrack.lmi.checks`): the margin reported is never the solver's own.
"""

from __future__ import annotations

import threading
from time import perf_counter
from typing import Any, Literal

import numpy as np

from robtrack.errors import InputError
from robtrack.lmi.checks import PResult, evaluate_13, evaluate_24, riccati_coefficient

Objective = Literal["min_trace", "max_margin", "min_condition"]
#: the upper bound on X = P⁻¹ that keeps 'max_margin' bounded when c < 0
_SCALE_BOUND = 1e3
#: the default cap λ_max(P) ≤ DEFAULT_MAX_EIGENVALUE of 'max_margin'. (13) with the paper's small c
#: is nearly homogeneous in P, so the margin grows with P's scale and the cap *is* the scale of
#: the solved P, which acts as a gain: z = BᵀP[e; ŝ]. 3 gives case 1 a smaller 20 s error than
#: the paper's P (median over 10 seeds 0.112 / 0.080 against 0.128 / 0.089 rad) but an earlier
#: long-run divergence (median 157 s against 193 s); see docs/results.md.
DEFAULT_MAX_EIGENVALUE = 3.0


def _clean(P: np.ndarray) -> np.ndarray:
    """Symmetrise and drop solver round-off far below P's scale (entries of 1e-23 next to 1)."""
    P = 0.5 * (P + P.T)
    P[np.abs(P) < 1e-13 * np.abs(P).max()] = 0.0
    return P


def _cvxpy() -> Any:
    import cvxpy as cp

    return cp


#: one solve at a time in a process: ``warnings.catch_warnings`` swaps process-wide state, so
#: two solves in threads (the report tunes two studies at once, each solving its trials' P)
#: would restore each other's and let the warning they keep out reach the command's own
_SOLVING = threading.Lock()


def _solve(problem: Any) -> str:
    import warnings

    cp = _cvxpy()
    # cvxpy's bare "Solution may be inaccurate" is not the user's concern: the status carries it
    # (``optimal_inaccurate``, in the PResult), every P is re-checked with numpy (its margin)
    # before it is used, re-solved stricter when it misses it and refused when it still does, so
    # a warning on a normal run or in validate would only alarm (issue 43)
    with _SOLVING, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as exc:
            return f"solver_error: {exc}"
    status = str(problem.status)
    for warning in caught:
        if "may be inaccurate" not in str(warning.message):
            warnings.warn_explicit(warning.message, warning.category, warning.filename,
                                   warning.lineno)  # fmt: skip
    return status


def _with_retries(solve, margin: float):
    """Re-solve with a 10× larger strictness margin while the solver's answer, re-measured with
    numpy, misses the margin (Clarabel can stop at 'optimal_inaccurate' just short of it)."""
    result = solve(margin)
    for factor in (10.0, 100.0, 1000.0):
        if result.feasible or not np.all(np.isfinite(result.P)):
            break
        result = solve(max(margin, 1e-9) * factor)
    return result


def solve_13(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    c: float,
    objective: Objective = "max_margin",
    margin: float = 1e-6,
    max_eigenvalue: float = DEFAULT_MAX_EIGENVALUE,
) -> PResult:
    """Solve (13) for P ≻ 0 with a strictness margin, in the regime that c selects.

    c > 0: Schur complement [[AᵀP + PA + Q + mI, PB], [BᵀP, −I/c]] ≤ 0, an LMI in P.
    c < 0: in X = P⁻¹, [[XAᵀ + AX + cBBᵀ, X], [X, −(Q + mI)⁻¹]] ≤ 0 (for ``max_margin`` the
    margin is maximised in X's coordinates). The margin reported is always re-measured on P.
    c = 0: the Lyapunov LMI AᵀP + PA + Q ≤ −mI.

    When round-off leaves the solver's answer just short of the margin, it is solved again
    with a larger one; when the ``min_condition`` solve itself fails, the minimum-trace P is
    returned and its status says so.
    """
    result = _with_retries(
        lambda m: _solve_13_once(A, B, Q, c, objective, m, max_eigenvalue), margin
    )
    if objective == "max_margin" and not result.feasible:
        return _raise_cap(
            result,
            solve_13(A, B, Q, c, "min_trace", margin),
            lambda cap: solve_13(A, B, Q, c, objective, margin, cap),
        )
    if objective == "min_condition" and not np.all(np.isfinite(result.P)):
        return _fallback(result, solve_13(A, B, Q, c, "min_trace", margin))
    return result


def solve_24(
    A: np.ndarray,
    H: np.ndarray,
    objective: Objective = "max_margin",
    margin: float = 1e-6,
    max_eigenvalue: float = DEFAULT_MAX_EIGENVALUE,
) -> PResult:
    """Solve (24), AᵀP + PA + H ≤ −mI with P ≻ 0, retrying as :func:`solve_13` does."""
    result = _with_retries(lambda m: _solve_24_once(A, H, objective, m, max_eigenvalue), margin)
    if objective == "max_margin" and not result.feasible:
        return _raise_cap(
            result,
            solve_24(A, H, "min_trace", margin),
            lambda cap: solve_24(A, H, objective, margin, cap),
        )
    if objective == "min_condition" and not np.all(np.isfinite(result.P)):
        return _fallback(result, solve_24(A, H, "min_trace", margin))
    return result


def _raise_cap(failed: PResult, minimum_trace: PResult, solve) -> PResult:
    """max_margin found nothing under the cap λ_max(P) ≤ max_eigenvalue but the inequality is
    feasible (weak gains need a large P): solve again with the cap at twice the minimum-trace
    P's largest eigenvalue, which admits that P, and say so in the status."""
    if not minimum_trace.feasible:
        return failed
    cap = 2.0 * float(np.linalg.eigvalsh(minimum_trace.P).max())
    result = solve(cap)
    if not result.feasible:
        return minimum_trace
    result.status += f" (max_eigenvalue raised to {cap:.4g}: no P under the cap)"
    return result


def _fallback(failed: PResult, minimum_trace: PResult) -> PResult:
    """The minimum-trace P when the condition-number solve fails (Clarabel can, on these
    badly scaled problems); its status says so."""
    minimum_trace.status = f"min_condition failed ({failed.status}); minimum-trace P returned"
    return minimum_trace


def _minimum_trace_floor(result: PResult, c: float) -> float | None:
    """λ_min of a minimum-trace solution in the solver's variable (P, or X = P⁻¹ for c < 0)."""
    if not result.feasible:
        return None
    variable = np.linalg.inv(result.P) if c < 0 else result.P
    # half of it leaves the solver room (on the boundary itself Clarabel can fail)
    return 0.5 * float(np.linalg.eigvalsh(variable).min())


def _solve_13_once(
    A, B, Q, c: float, objective: Objective, margin: float, max_eigenvalue: float
) -> PResult:
    """One solve of (13) with the given margin (see :func:`solve_13`)."""
    cp = _cvxpy()
    N = A.shape[0]
    k = B.shape[1]
    eye = np.eye(N)
    start = perf_counter()
    kappa = cp.Variable() if objective == "min_condition" else None
    t = cp.Variable() if objective == "max_margin" else None
    extra = t if t is not None else margin
    if c < 0:
        X = cp.Variable((N, N), symmetric=True)
        if t is None:
            # The margin goes into the weight, Q + mI: exactly "(13) ≤ −mI" in P's coordinates
            # (a margin added in X's coordinates shrinks by λ_min(P)² and drowns in round-off).
            Q_inv = np.linalg.inv(Q + margin * eye)
            top = X @ A.T + A @ X + c * (B @ B.T)
        else:
            Q_inv = np.linalg.inv(Q)
            top = X @ A.T + A @ X + c * (B @ B.T) + t * eye
        lmi = cp.bmat([[top, X], [X, -Q_inv]])
        constraints = [0.5 * (lmi + lmi.T) << 0]
        variable = X
    else:
        P = cp.Variable((N, N), symmetric=True)
        top = A.T @ P + P @ A + Q + extra * eye
        if c > 0:
            lmi = cp.bmat([[top, P @ B], [B.T @ P, -np.eye(k) / c]])
            constraints = [0.5 * (lmi + lmi.T) << 0]
        else:
            constraints = [top << 0]
        variable = P
    constraints.append(variable >> margin * eye)
    if objective == "min_condition":
        # (13) is not homogeneous in P (Q fixes a scale), so "I ≤ P ≤ κI" could exclude every
        # solution. The floor comes from the minimum-trace solution instead (half its smallest
        # eigenvalue), so that solution stays admissible and κ* ≤ 2 cond(P_min_trace).
        floor = _minimum_trace_floor(solve_13(A, B, Q, c, "min_trace", margin), c)
        if floor is None:
            return solve_13(A, B, Q, c, "min_trace", margin)
        constraints += [variable >> floor * eye, variable << kappa * floor * eye]
        goal = cp.Minimize(kappa)
    elif objective == "max_margin":
        if c < 0:  # λ_max(P) ≤ cap is X ≥ I/cap
            constraints += [variable >> eye / max_eigenvalue, variable << _SCALE_BOUND * eye]
        else:
            constraints.append(variable << max_eigenvalue * eye)
        constraints.append(t >= 0)
        goal = cp.Maximize(t)
    elif c < 0:
        goal = cp.Minimize(cp.tr_inv(variable))
    else:
        goal = cp.Minimize(cp.trace(variable))
    problem = cp.Problem(goal, constraints)
    status = _solve(problem)
    elapsed = perf_counter() - start
    if variable.value is None:
        nan = np.full((N, N), np.nan)
        return PResult(nan, False, float("-inf"), c, "13", "CLARABEL", status, objective, elapsed)
    value = 0.5 * (variable.value + variable.value.T)
    P_value = np.linalg.inv(value) if c < 0 else value
    P_value = _clean(P_value)
    return evaluate_13(
        P_value,
        A,
        B,
        Q,
        c,
        solver="CLARABEL",
        status=status,
        objective=objective,
        solve_time_s=elapsed,
    )


def _solve_24_once(A, H, objective: Objective, margin: float, max_eigenvalue: float) -> PResult:
    """One solve of (24) with the given margin (see :func:`solve_24`)."""
    cp = _cvxpy()
    N = A.shape[0]
    eye = np.eye(N)
    start = perf_counter()
    P = cp.Variable((N, N), symmetric=True)
    t = cp.Variable() if objective == "max_margin" else None
    extra = t if t is not None else margin
    constraints = [A.T @ P + P @ A + H + extra * eye << 0, P >> margin * eye]
    if objective == "min_condition":
        # (24) is homogeneous but for H: same floor as in solve_13.
        floor = _minimum_trace_floor(solve_24(A, H, "min_trace", margin), 0.0)
        if floor is None:
            return solve_24(A, H, "min_trace", margin)
        kappa = cp.Variable()
        constraints += [P >> floor * eye, P << kappa * floor * eye]
        goal = cp.Minimize(kappa)
    elif objective == "max_margin":
        constraints += [P << max_eigenvalue * eye, t >= 0]
        goal = cp.Maximize(t)
    else:
        goal = cp.Minimize(cp.trace(P))
    problem = cp.Problem(goal, constraints)
    status = _solve(problem)
    elapsed = perf_counter() - start
    if P.value is None:
        return PResult(
            np.full((N, N), np.nan),
            False,
            float("-inf"),
            0.0,
            "24",
            "CLARABEL",
            status,
            objective,
            elapsed,
        )
    value = _clean(P.value)
    return evaluate_24(
        value, A, H, solver="CLARABEL", status=status, objective=objective, solve_time_s=elapsed
    )


def best_margin_13(A: np.ndarray, B: np.ndarray, Q: np.ndarray, c: float) -> float:
    """The largest t with AᵀP + PA + Q + cPBBᵀP ≤ −tI for some I·1e-6 ≤ P ≤ 1e3·I (c > 0).

    Negative when (13) is infeasible: how far from feasible the gains are.
    """
    cp = _cvxpy()
    N, k = A.shape[0], B.shape[1]
    P = cp.Variable((N, N), symmetric=True)
    t = cp.Variable()
    lmi = cp.bmat([[A.T @ P + P @ A + Q + t * np.eye(N), P @ B], [B.T @ P, -np.eye(k) / c]])
    constraints = [0.5 * (lmi + lmi.T) << 0, P >> 1e-6 * np.eye(N), P << _SCALE_BOUND * np.eye(N)]
    problem = cp.Problem(cp.Maximize(t), constraints)
    _solve(problem)
    return float(t.value) if t.value is not None else float("-inf")


def minimum_rho(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, r: float, slack: float = 1e-3
) -> tuple[float, PResult]:
    """The smallest damping level ρ* for which (13) is feasible for this r and Q.

    Smaller ρ means larger c = 1/ρ² − 1/r; with s = 1/c the Schur form is an LMI in (P, s), so
    min s gives c* = 1/s*. ρ* is reported with a relative ``slack`` on s (so that (13) is
    verifiably feasible at ρ*), together with the P that proves it.
    """
    cp = _cvxpy()
    N = A.shape[0]
    k = B.shape[1]
    P = cp.Variable((N, N), symmetric=True)
    s = cp.Variable(nonneg=True)
    lmi = cp.bmat([[A.T @ P + P @ A + Q, P @ B], [B.T @ P, -s * np.eye(k)]])
    problem = cp.Problem(cp.Minimize(s), [0.5 * (lmi + lmi.T) << 0, P >> 1e-9 * np.eye(N)])
    status = _solve(problem)
    if s.value is None:
        raise InputError(f"minimum rho: the solver found no solution ({status})")
    c_star = 1.0 / (max(float(s.value), 1e-12) * (1.0 + slack))
    rho_star = float((c_star + 1.0 / r) ** -0.5)
    proof = solve_13(A, B, Q, riccati_coefficient(rho_star, r), objective="max_margin", margin=0.0)
    return rho_star, proof
