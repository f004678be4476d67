"""Inequalities (13) and (24) for P: checks with numpy, solutions with cvxpy + Clarabel.

    (13)  AᵀP + PA + Q + c P B Bᵀ P ≤ 0,  c = 1/ρ² − 1/r
    (24)  AᵀP + PA ≤ −H

with A = [[0, I], [−kp, −kv]] and B = [0; I]. cvxpy is imported only when solving.
"""

from __future__ import annotations

import numpy as np

#: the P printed in the paper's simulation study (n = 2)
PAPER_P = np.array(
    [
        [1.1264, 0.0, 0.1509, 0.0],
        [0.0, 1.1264, 0.0, 0.1509],
        [0.1509, 0.0, 0.1041, 0.0],
        [0.0, 0.1509, 0.0, 0.1041],
    ]
)


def as_matrix(value: float | list | np.ndarray, n: int) -> np.ndarray:
    """A scalar (× I), a diagonal (list of n) or an n × n matrix, as an (n, n) array."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return float(arr) * np.eye(n)
    if arr.ndim == 1:
        return np.diag(arr)
    return arr.copy()


def closed_loop_matrices(kp: np.ndarray, kv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A = [[0, I], [−kp, −kv]] and B = [0; I] of the error dynamics (9)."""
    n = kp.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-kp, -kv]])
    B = np.vstack([np.zeros((n, n)), np.eye(n)])
    return A, B


def riccati_coefficient(rho: float, r: float) -> float:
    """c = 1/ρ² − 1/r of inequality (13)."""
    return 1.0 / rho**2 - 1.0 / r


def riccati_lhs(P: np.ndarray, A: np.ndarray, B: np.ndarray, Q: np.ndarray, c: float) -> np.ndarray:
    """AᵀP + PA + Q + c P B Bᵀ P (symmetrised)."""
    S = A.T @ P + P @ A + Q + c * P @ B @ B.T @ P
    return 0.5 * (S + S.T)


def lyapunov_lhs(P: np.ndarray, A: np.ndarray, H: np.ndarray) -> np.ndarray:
    """AᵀP + PA + H (symmetrised)."""
    S = A.T @ P + P @ A + H
    return 0.5 * (S + S.T)


def margin_13(P: np.ndarray, A: np.ndarray, B: np.ndarray, Q: np.ndarray, c: float) -> float:
    """−λ_max of (13)'s left side: positive exactly when P satisfies (13) strictly."""
    return float(-np.linalg.eigvalsh(riccati_lhs(P, A, B, Q, c)).max())


def margin_24(P: np.ndarray, A: np.ndarray, H: np.ndarray) -> float:
    """−λ_max(AᵀP + PA + H): positive exactly when P satisfies (24) strictly."""
    return float(-np.linalg.eigvalsh(lyapunov_lhs(P, A, H)).max())


# --- solving ---------------------------------------------------------------------------------

from dataclasses import asdict, dataclass  # noqa: E402
from time import perf_counter  # noqa: E402
from typing import TYPE_CHECKING, Any, Literal  # noqa: E402

from robtrack.errors import InputError  # noqa: E402

if TYPE_CHECKING:
    from robtrack.scenario import Scenario

Objective = Literal["min_trace", "max_margin", "min_condition"]
#: the upper bound on X = P⁻¹ that keeps 'max_margin' bounded when c < 0
_SCALE_BOUND = 1e3
#: the default cap λ_max(P) ≤ DEFAULT_MAX_EIGENVALUE of 'max_margin'. (13) with the paper's small c
#: is nearly homogeneous in P, so the margin grows with P's scale and the cap *is* the scale of
#: the solved P, which acts as a gain: z = BᵀP[e; ŝ]. 3 gives case 1 a smaller 20 s error than
#: the paper's P (median over 10 seeds 0.112 / 0.080 against 0.128 / 0.089 rad) but an earlier
#: long-run divergence (median 157 s against 193 s); see docs/results.md.
DEFAULT_MAX_EIGENVALUE = 3.0
#: a solved or given P whose margin is below this is flagged in every output: it satisfies its
#: inequality only barely, and the controller it gives is weak (min_trace returns margin ≈ 1e-6)
LOW_MARGIN = 1e-3


@dataclass
class PResult:
    """A P and how well it satisfies its inequality."""

    P: np.ndarray
    feasible: bool
    margin: float  # −λ_max of the inequality's left side, weight included
    c: float
    inequality: Literal["13", "24"]
    solver: str
    status: str
    objective: str = "check"
    solve_time_s: float = 0.0
    lambda_max_unweighted: float = float("nan")  # λ_max without Q (13) or H (24)

    @property
    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvalsh(self.P)

    def to_json(self) -> dict[str, Any]:
        """The keys of docs/interfaces.md plus a few more."""
        out = asdict(self)
        out["P"] = self.P.tolist()
        out["eigenvalues"] = self.eigenvalues.tolist()
        return out


def _clean(P: np.ndarray) -> np.ndarray:
    """Symmetrise and drop solver round-off far below P's scale (entries of 1e-23 next to 1)."""
    P = 0.5 * (P + P.T)
    P[np.abs(P) < 1e-13 * np.abs(P).max()] = 0.0
    return P


def _require_hurwitz(A: np.ndarray, where: str) -> None:
    eig = np.linalg.eigvals(A)
    if np.max(eig.real) >= 0:
        shown = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in eig)
        raise InputError(f"{where}: A = [[0, I], [-kp, -kv]] is not Hurwitz (eigenvalues {shown})")


def _cvxpy() -> Any:
    import cvxpy as cp

    return cp


def _solve(problem: Any) -> str:
    cp = _cvxpy()
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        return f"solver_error: {exc}"
    return str(problem.status)


def evaluate_13(
    P: np.ndarray, A: np.ndarray, B: np.ndarray, Q: np.ndarray, c: float, **meta: Any
) -> PResult:
    """Check P against (13) with numpy eigenvalues (independently of any solver)."""
    margin = margin_13(P, A, B, Q, c)
    unweighted = float(np.linalg.eigvalsh(riccati_lhs(P, A, B, np.zeros_like(Q), c)).max())
    pd = bool(np.linalg.eigvalsh(0.5 * (P + P.T)).min() > 0)
    meta.setdefault("solver", "numpy")
    meta.setdefault("status", "checked")
    return PResult(P, pd and margin > 0, margin, c, "13", lambda_max_unweighted=unweighted, **meta)


def evaluate_24(P: np.ndarray, A: np.ndarray, H: np.ndarray, **meta: Any) -> PResult:
    """Check P against (24) with numpy eigenvalues."""
    margin = margin_24(P, A, H)
    unweighted = float(np.linalg.eigvalsh(lyapunov_lhs(P, A, np.zeros_like(H))).max())
    pd = bool(np.linalg.eigvalsh(0.5 * (P + P.T)).min() > 0)
    meta.setdefault("solver", "numpy")
    meta.setdefault("status", "checked")
    return PResult(
        P, pd and margin > 0, margin, 0.0, "24", lambda_max_unweighted=unweighted, **meta
    )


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


# --- scenario-level helpers ------------------------------------------------------------------


def scenario_matrices(scenario: Scenario) -> dict[str, Any]:
    """A, B, Q, H, c and the inequality that the scenario's controller needs."""
    ctrl = scenario.controller
    n = scenario.robot.joints
    kp, kv = as_matrix(ctrl.kp, n), as_matrix(ctrl.kv, n)
    A, B = closed_loop_matrices(kp, kv)
    return {
        "A": A,
        "B": B,
        "Q": as_matrix(ctrl.lmi.Q, 2 * n),
        "H": as_matrix(ctrl.lmi.H, 2 * n),
        "c": riccati_coefficient(ctrl.rho, ctrl.r),
        "inequality": "24" if ctrl.type == "theorem2" else "13",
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


def check_P(scenario: Scenario, P: np.ndarray) -> PResult:
    """Evaluate a given P against the scenario's inequality (no solver)."""
    m = scenario_matrices(scenario)
    if m["inequality"] == "24":
        return evaluate_24(P, m["A"], m["H"])
    return evaluate_13(P, m["A"], m["B"], m["Q"], m["c"])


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


def solve_for_scenario(scenario: Scenario) -> PResult:
    """Solve the scenario's inequality; InputError if A is not Hurwitz or no P exists."""
    m = scenario_matrices(scenario)
    settings = scenario.controller.lmi
    _require_hurwitz(m["A"], "controller.kp/kv")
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
        return PAPER_P.copy()
    return np.asarray(spec, dtype=float)


def checked_given_P(scenario: Scenario) -> PResult:
    """Validate the scenario's stated P (SPD, Hurwitz A) and measure it against its inequality."""
    P = given_P(scenario)
    validate_P_matrix(P)
    m = scenario_matrices(scenario)
    _require_hurwitz(m["A"], "controller.kp/kv")
    _require_attenuation_order(scenario, m)
    return check_P(scenario, P)


def format_report(result: PResult, scenario: Scenario, extra: dict[str, Any] | None = None) -> str:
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
