"""Inequalities (13) and (24) checked with numpy: the matrices, the left sides, the margins.

    (13)  AᵀP + PA + Q + c P B Bᵀ P ≤ 0,  c = 1/ρ² − 1/r
    (24)  AᵀP + PA ≤ −H

with A = [[0, I], [−kp, −kv]] and B = [0; I]. Nothing here needs a solver.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np

from robtrack.errors import InputError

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


def require_hurwitz(A: np.ndarray, where: str) -> None:
    eig = np.linalg.eigvals(A)
    if np.max(eig.real) >= 0:
        shown = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in eig)
        raise InputError(f"{where}: A = [[0, I], [-kp, -kv]] is not Hurwitz (eigenvalues {shown})")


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
