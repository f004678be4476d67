"""The PUMA 560 closed loop (Theorem 1 with the high-gain observer) with pinocchio from Python.

The way a user would write it without robtrack: pinocchio's crba, nonLinearEffects and
computeJointTorqueRegressor for the plant and the law's regressor, numpy for the rest, and the
plain fixed-step RK4 loop of benchmarks/reference_loop.py. It shares robtrack's scenario numbers
(gains, P, loads, switching signal) but none of its dynamics code, so it is also a check of
robtrack's whole closed loop on a serial chain (the benchmark reports the largest difference of
the tracking errors).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from robtrack.chain import pinocchio_inertia, to_pinocchio
from robtrack.models.serial_chain import PARAMETERS_PER_JOINT


class PinocchioLoop:
    """Plant + high-gain observer + Theorem 1 of a scenario on the serial-chain model."""

    def __init__(self, scenario, system):
        chain = scenario.robot.chain
        self.n = n = chain.n
        self.models = []
        for theta in system.plant.theta:
            model = to_pinocchio(chain)
            for j in range(n):
                params = theta[PARAMETERS_PER_JOINT * j : PARAMETERS_PER_JOINT * j + 10]
                model.inertias[j + 1] = pinocchio_inertia(params)
            model.armature = theta[PARAMETERS_PER_JOINT - 1 :: PARAMETERS_PER_JOINT].copy()
            self.models.append((model, model.createData()))
        self.alpha = system.plant.alpha
        c = system.controller
        self.kp, self.kv, self.M0, self.M0_inv = c.kp, c.kv, c.M0, c.M0_inv
        self.P21, self.P22 = c.P21, c.P22
        ctrl = scenario.controller
        self.gamma, self.delta, self.upsilon = ctrl.gamma, ctrl.delta, ctrl.upsilon
        self.delta0, self.linear_gain = ctrl.boundary_floor, 1.0 / (2.0 * ctrl.rho**2)
        obs = scenario.observer
        self.eps, self.kappa1, self.kappa2 = obs.eps, obs.kappa1, obs.kappa2
        tr = system.trajectory
        self.offset, self.amplitude = tr.offset, tr.amplitude
        self.frequency, self.phase = tr.frequency, tr.phase
        dt = scenario.simulation.dt
        self.switch_times = np.asarray(system.switching.switching_times(dt), dtype=float)
        switching = system.switching
        self.loads = np.concatenate([[switching.initial_load], switching.switch_loads])
        self.initial = system.x0.copy()

    def load_at(self, t: float) -> int:
        return int(self.loads[np.searchsorted(self.switch_times, t, side="right")])

    def desired(self, t: float):
        arg = self.frequency * t + self.phase
        qd = self.offset + (self.amplitude * np.sin(arg)).sum(axis=1)
        dqd = (self.amplitude * self.frequency * np.cos(arg)).sum(axis=1)
        ddqd = -(self.amplitude * self.frequency**2 * np.sin(arg)).sum(axis=1)
        return qd, dqd, ddqd

    def friction_columns(self, dq):
        f = np.zeros((self.n, 3 * self.n))
        for j in range(self.n):
            s = np.sign(dq[j])
            f[j, 3 * j : 3 * j + 3] = s * np.array([1.0, -math.sqrt(abs(dq[j])), abs(dq[j])])
        return f

    def regressor(self, model, data, q, dq, ddq):
        """W = [Y (10 per joint, then the armature's column), f] in robtrack's θ order."""
        n = self.n
        Y10 = pin.computeJointTorqueRegressor(model, data, q, dq, ddq).reshape(n, n, 10)
        Y = np.concatenate([Y10, np.zeros((n, n, 1))], axis=2)
        Y[np.arange(n), np.arange(n), 10] = ddq
        return np.hstack([Y.reshape(n, PARAMETERS_PER_JOINT * n), self.friction_columns(dq)])

    def rhs(self, t, x, load):
        n = self.n
        q, dq, e1, e2, phi = x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n : 4 * n], x[4 * n]
        model, data = self.models[load - 1]
        qd, dqd, ddqd = self.desired(t)
        e = q - qd
        s_hat = e2
        z = self.P21 @ e + self.P22 @ s_hat
        v = ddqd - self.kp @ e - self.kv @ s_hat
        W = self.regressor(model, data, q, dqd + s_hat, v)
        g = W.T @ (self.M0_inv.T @ z)
        norm = np.linalg.norm(g)
        b = max(self.delta * math.exp(-self.upsilon * t), self.delta0)
        gain = phi**2 / (phi * norm + b)
        tau = self.M0 @ v - self.M0 @ (self.linear_gain * z + gain * self.M0_inv @ (W @ g))
        omega = 2.0 * math.exp(-0.5 * t) * math.sin(5.0 * t) * np.ones(n)
        alpha = self.alpha[load - 1].reshape(n, 3)
        a = np.abs(dq)
        F = np.sign(dq) * (alpha[:, 0] - alpha[:, 1] * np.sqrt(a) + alpha[:, 2] * a)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, dq)
        ddq = np.linalg.solve(M, tau + omega - h - F)
        innovation = e - e1
        de1 = e2 + self.kappa1 / self.eps * innovation
        de2 = self.kappa2 / self.eps**2 * innovation
        return np.concatenate([dq, ddq, de1, de2, [self.gamma * norm]])

    def x0(self) -> np.ndarray:
        return self.initial.copy()
