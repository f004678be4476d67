"""The case 1 closed loop written the way a competent user would, with numpy only.

Shares nothing with robtrack's kernel but the equations (docs/control-law.md): plant (planar2
with friction, switched loads), high-gain observer and the Theorem 1 law. Used by the benchmarks
as (a) the right-hand side for scipy's solve_ivp and (b) a plain fixed-step RK4 loop.
"""

from __future__ import annotations

import numpy as np

P_PAPER = np.array(
    [
        [1.1264, 0.0, 0.1509, 0.0],
        [0.0, 1.1264, 0.0, 0.1509],
        [0.1509, 0.0, 0.1041, 0.0],
        [0.0, 0.1509, 0.0, 0.1041],
    ]
)
LOADS = [
    dict(m1=1.0, r1=1.0, l1=2.0, m2=1.0, r2=1.0, alpha=[1.0, 0.2, 0.1, 0.8, 0.1, 0.06]),
    dict(m1=1.0, r1=1.0, l1=2.0, m2=2.0, r2=1.5, alpha=[2.0, 0.3, 0.15, 1.9, 0.27, 0.1]),
]


class CaseOne:
    """Case 1 of the paper with a given switching signal (switch instants and loads)."""

    def __init__(self, switch_times, switch_loads, eps=0.005):
        self.switch_times = np.asarray(switch_times, dtype=float)
        self.loads = np.concatenate([[1], np.asarray(switch_loads, dtype=int)])
        self.eps = eps
        self.kp = np.diag([12.0, 12.0])
        self.kv = np.diag([12.0, 12.0])
        self.P21, self.P22 = P_PAPER[2:, :2], P_PAPER[2:, 2:]
        self.params = []
        for L in LOADS:
            J1 = 4 / 3 * L["m1"] * L["r1"] ** 2 + L["m2"] * L["l1"] ** 2
            J2 = 4 / 3 * L["m2"] * L["r2"] ** 2
            a = L["m2"] * L["r2"] * L["l1"]
            self.params.append((J1, J2, a, np.array(L["alpha"])))

    def load_at(self, t: float) -> int:
        return int(self.loads[np.searchsorted(self.switch_times, t, side="right")])

    @staticmethod
    def desired(t):
        qd = np.array([0.5 * np.sin(t), np.sin(3 * t)])
        dqd = np.array([0.5 * np.cos(t), 3 * np.cos(3 * t)])
        ddqd = np.array([-0.5 * np.sin(t), -9 * np.sin(3 * t)])
        return qd, dqd, ddqd

    @staticmethod
    def regressor(q, dq, ddq):
        c, s = np.cos(q[1] - q[0]), np.sin(q[1] - q[0])
        Y = np.array(
            [
                [ddq[0], 0.0, c * ddq[1] - s * dq[1] ** 2],
                [0.0, ddq[1], c * ddq[0] + s * dq[0] ** 2],
            ]
        )
        f = np.zeros((2, 6))
        for j in range(2):
            sg = np.sign(dq[j])
            f[j, 3 * j : 3 * j + 3] = sg * np.array([1.0, -np.sqrt(abs(dq[j])), abs(dq[j])])
        return np.hstack([Y, f])

    def rhs(self, t, x, load=None):
        q, dq, e1, e2, phi = x[0:2], x[2:4], x[4:6], x[6:8], x[8]
        sigma = self.load_at(t) if load is None else load
        J1, J2, a, alpha = self.params[sigma - 1]
        qd, dqd, ddqd = self.desired(t)
        e = q - qd
        s_hat = e2
        z = self.P21 @ e + self.P22 @ s_hat
        v = ddqd - self.kp @ e - self.kv @ s_hat
        Psi = self.regressor(q, dqd + s_hat, v)
        g = Psi.T @ z
        ng = np.linalg.norm(g)
        b = 0.5 * np.exp(-0.1 * t)
        tau_r = -(z / (2 * 0.7**2) + phi**2 * Psi @ g / (phi * ng + b))
        tau = v + tau_r
        omega = 2 * np.exp(-0.5 * t) * np.sin(5 * t) * np.ones(2)
        c, s = np.cos(q[1] - q[0]), np.sin(q[1] - q[0])
        M = np.array([[J1, a * c], [a * c, J2]])
        C = a * s * np.array([[0.0, -dq[1]], [dq[0], 0.0]])
        F = np.array(
            [
                np.sign(dq[j])
                * (
                    alpha[3 * j]
                    - alpha[3 * j + 1] * np.sqrt(abs(dq[j]))
                    + alpha[3 * j + 2] * abs(dq[j])
                )
                for j in range(2)
            ]
        )
        ddq = np.linalg.solve(M, tau + omega - C @ dq - F)
        innovation = e - e1
        de1 = e2 + 2.0 / self.eps * innovation
        de2 = 1.0 / self.eps**2 * innovation
        return np.concatenate([dq, ddq, de1, de2, [0.7 * ng]])

    def x0(self):
        return np.array([0.5, 0.2, 0.0, 0.0, 0.5, 0.2, 0.0, 0.0, 0.7])


def rk4(system, t_final: float, dt: float, record_dt: float = 1e-3):
    """Fixed-step RK4 with the load frozen over each step, as robtrack's kernel does, for any
    loop with ``x0()``, ``rhs(t, x, load)``, ``load_at(t)``, ``desired(t)`` and ``n`` joints
    (2 if it does not say)."""
    n = getattr(system, "n", 2)
    n_steps = round(t_final / dt)
    stride = round(record_dt / dt)
    x = system.x0()
    times, errors = [0.0], [x[0:n] - system.desired(0.0)[0]]
    for k in range(n_steps):
        t = k * dt
        load = system.load_at(t)
        k1 = system.rhs(t, x, load)
        k2 = system.rhs(t + dt / 2, x + dt / 2 * k1, load)
        k3 = system.rhs(t + dt / 2, x + dt / 2 * k2, load)
        k4 = system.rhs(t + dt, x + dt * k3, load)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if (k + 1) % stride == 0:
            times.append((k + 1) * dt)
            errors.append(x[0:n] - system.desired((k + 1) * dt)[0])
    return np.array(times), np.array(errors), n_steps
