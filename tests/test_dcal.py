"""The DCAL law without velocity measurements (Burg, Dawson & Vedagarbha 1997) on its source's
own example, ``configs/burg1997.yaml``, against an independent statement of that example.

The statement below restates the example's public implementation (ADiGator's ``TwoLinkSys.m``
and ``getDCALcontrol.m``: the arm in its own 5 parameters, Γ = diag(5, 5, 30, 80, 10), Ẏ_d by the
complex step, exact to round-off) and integrates it with scipy's LSODA at tight tolerances.
robtrack runs the same example through its own model (``relative2``, 9 regressor columns with Γ
= 0 on Coulomb and Stribeck friction), its own Ẏ_d (a central difference) and RK4 at 0.1 ms.
The paper's figures could not be compared: its text was not available to this project.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import robtrack
from robtrack.errors import InputError

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "burg1997.yaml"
P1, P2, P3, FD1, FD2 = 3.473, 0.193, 0.242, 5.3, 1.1
GAMMA = np.diag([5.0, 5.0, 30.0, 80.0, 10.0])
K = 250.0
#: robtrack's e against the independent statement's over the example's first 3 s (its onset,
#: the largest errors): the difference is RK4's and the central difference's, ~1e-10 rad
TOLERANCE_RAD = 1e-8


def desired(t):
    """q_d, q̇_d, q̈_d of 0.7 sin(2t)(1 − exp(−0.3 t³)) on both links, analytic in t (so complex
    t serves the complex step)."""
    s, c, decay = np.sin(2 * t), np.cos(2 * t), np.exp(-0.3 * t**3)
    ramp, d_ramp, dd_ramp = 1 - decay, 0.9 * t**2 * decay, (1.8 * t - 0.81 * t**4) * decay
    q = 0.7 * s * ramp
    dq = 0.7 * (2 * c * ramp + s * d_ramp)
    ddq = 0.7 * (-4 * s * ramp + 4 * c * d_ramp + s * dd_ramp)
    return np.array([q, q]), np.array([dq, dq]), np.array([ddq, ddq])


def desired_regressor(t):
    """The source's Y_d (2 × 5) on [p1, p2, p3, fd1, fd2]."""
    q, dq, ddq = desired(t)
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    zero = 0 * t
    return np.array([
        [ddq[0], ddq[1], 2 * c2 * ddq[0] + c2 * ddq[1] - s2 * dq[0] * dq[1]
         - s2 * (dq[0] + dq[1]) * dq[1], dq[0], zero],
        [zero, ddq[0] + ddq[1], c2 * ddq[0] + s2 * dq[0] ** 2, zero, dq[1]],
    ])  # fmt: skip


def source_example(times):
    """e = q − q_d [rad] of the source example at ``times``."""

    def rhs(t, x):
        q, dq, p, z = x[:2], x[2:4], x[4:6], x[6:]
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        M = np.array([[P1 + 2 * P3 * c2, P2 + P3 * c2], [P2 + P3 * c2, P2]])
        V = np.array([[-P3 * s2 * dq[1], -P3 * s2 * (dq[0] + dq[1])], [P3 * s2 * dq[0], 0.0]])
        error = desired(t)[0] - q
        filtered = -K * error + p
        Y = desired_regressor(t)
        Y_rate = desired_regressor(t + 1e-30j).imag / 1e-30
        u = Y @ (GAMMA @ (z + Y.T @ error)) - K * filtered + error
        ddq = np.linalg.solve(M, u - V @ dq - np.array([FD1, FD2]) * dq)
        return np.concatenate([dq, ddq, -(K + 1) * p + (K**2 + 1) * error,
                               Y.T @ (error + filtered) - Y_rate.T @ error])  # fmt: skip

    z0 = np.linalg.solve(GAMMA, 0.5 * np.array([P1, P2, P3, FD1, FD2]))
    solution = solve_ivp(rhs, (0.0, times[-1]), np.concatenate([np.zeros(6), z0]),
                         method="LSODA", t_eval=times, rtol=1e-10, atol=1e-12)  # fmt: skip
    assert solution.success
    return solution.y[:2].T - np.array([desired(t)[0] for t in times])


def test_dcal_reproduces_its_source_example():
    sc = robtrack.load_scenario(CONFIG, ["simulation.t_final=3.0"])
    trace = robtrack.simulate(sc).trace
    reference = source_example(trace.time)
    assert np.abs(reference).max() > 1e-3  # the onset's error is there to be matched
    np.testing.assert_allclose(trace.e, reference, rtol=0, atol=TOLERANCE_RAD)
    # the estimates the source does not have (Coulomb, Stribeck) stay at the nominal's 0
    states = dict(zip(trace.controller_state_names, trace.controller_state.T, strict=True))
    for column in (4, 5, 7, 8):
        assert np.all(states[f"dcal_integral_{column} [1]"] == 0.0)


def test_a_per_parameter_gain_needs_one_value_per_regressor_column():
    with pytest.raises(InputError, match=r"controller.dcal_gamma: needs m \+ 3n = 3 \+ 6 values"):
        robtrack.load_scenario(CONFIG, ["controller.dcal_gamma=[5, 5, 30, 80, 10]"])
    scalar = robtrack.load_scenario(CONFIG, ["controller.dcal_gamma=5"])
    assert scalar.controller.dcal_gamma == 5.0


def test_a_single_gain_adapts_the_smooth_columns_only():
    """One Γ adapts θ and the viscous columns; the Coulomb and Stribeck estimates, whose Ẏ_d is
    an impulse where q̇_d reverses, stay at their start (docs/control-law.md)."""
    sc = robtrack.load_scenario(CONFIG, ["simulation.t_final=2.0", "controller.dcal_gamma=5"])
    trace = robtrack.simulate(sc).trace
    states = dict(zip(trace.controller_state_names, trace.controller_state.T, strict=True))
    moved = [np.ptp(states[f"dcal_integral_{c} [1]"]) > 0.0 for c in range(1, 10)]
    # θ = [p1, p2, p3], then per joint [Coulomb, Stribeck, viscous]
    assert moved == [True, True, True, False, False, True, False, False, True]
