from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

# CI draws the same examples every time (a landing must not depend on luck); local runs keep
# exploring new ones.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"

TABLE1 = [
    {
        "m1": 1.0,
        "r1": 1.0,
        "l1": 2.0,
        "m2": 1.0,
        "r2": 1.0,
        "alpha": [1.0, 0.2, 0.1, 0.8, 0.1, 0.06],
    },
    {
        "m1": 1.0,
        "r1": 1.0,
        "l1": 2.0,
        "m2": 2.0,
        "r2": 1.5,
        "alpha": [2.0, 0.3, 0.15, 1.9, 0.27, 0.1],
    },
]


def planar2_numpy(q, dq, ddq, load):
    """Independent numpy statement of the spec's planar2 model: M, C, F and W."""
    m1, r1, l1, m2, r2 = (load[k] for k in ("m1", "r1", "l1", "m2", "r2"))
    J1 = 4 / 3 * m1 * r1**2 + m2 * l1**2
    J2 = 4 / 3 * m2 * r2**2
    a = m2 * r2 * l1
    c, s = np.cos(q[1] - q[0]), np.sin(q[1] - q[0])
    M = np.array([[J1, a * c], [a * c, J2]])
    C = a * s * np.array([[0.0, -dq[1]], [dq[0], 0.0]])
    alpha = np.asarray(load["alpha"])
    f = np.zeros((2, 6))
    for j in range(2):
        sg = np.sign(dq[j])
        f[j, 3 * j : 3 * j + 3] = sg * np.array([1.0, -np.sqrt(abs(dq[j])), abs(dq[j])])
    F = f @ alpha
    Y = np.array(
        [
            [ddq[0], 0.0, c * ddq[1] - s * dq[1] ** 2],
            [0.0, ddq[1], c * ddq[0] + s * dq[0] ** 2],
        ]
    )
    W = np.hstack([Y, f])
    phi = np.concatenate([[J1, J2, a], alpha])
    return M, C, F, W, phi


@pytest.fixture
def case1_tree():
    from robtrack.scenario import read_yaml

    return read_yaml(CONFIGS / "case1.yaml")


def linear_scenario(**over):
    """A point-mass scenario whose closed loop is linear (pd law, no friction, no disturbance)."""
    from robtrack.scenario import scenario_from_dict

    tree = {
        "name": "linear",
        "robot": {"model": "point_masses", "loads": [{"masses": [2.0, 0.5], "alpha": [0.0] * 6}]},
        "initial": {"q": [0.3, -0.2], "dq": [0.1, 0.4]},
        "trajectory": {"joints": [{"constant": 0.0}, {"constant": 0.0}]},
        "switching": {"type": "none"},
        "observer": {"type": "none"},
        "controller": {"type": "pd", "kp": [4.0, 9.0], "kv": [3.0, 2.0]},
        "simulation": {"t_final": 2.0, "dt": 0.01, "record_dt": 0.01},
        "output": {"plots": False},
    }
    overrides = [f"{k.replace('__', '.')}={v}" for k, v in over.items()]
    return scenario_from_dict(tree, "<linear>", overrides)


CHEN_LOADS = [
    {"m1": 1.0, "m2": 10.0, "l1": 1.0, "l2": 1.0, "g": 9.8, "alpha": [0.0] * 6},
    {"m1": 1.0, "m2": 5.0, "l1": 1.0, "l2": 1.0, "g": 9.8, "alpha": [0.0] * 6},
]


def chen1994_numpy(q, dq, load):
    """Independent numpy statement of the 1994 point-mass arm: M, C, G (docs/baseline-hinf.md)."""
    m1, m2, l1, l2, g = (load[k] for k in ("m1", "m2", "l1", "l2", "g"))
    a = m2 * l1 * l2
    c, s = np.cos(q[0] - q[1]), np.sin(q[0] - q[1])
    M = np.array([[(m1 + m2) * l1**2, a * c], [a * c, m2 * l2**2]])
    C = a * s * np.array([[0.0, dq[1]], [-dq[0], 0.0]])
    G = np.array([-(m1 + m2) * l1 * g * np.sin(q[0]), -m2 * l2 * g * np.sin(q[1])])
    return M, C, G


#: Burg, Dawson & Vedagarbha (1997)'s arm, its own load and a heavier one
RELATIVE_LOADS = [
    {"p1": 3.473, "p2": 0.193, "p3": 0.242, "alpha": [0.0, 0.0, 5.3, 0.0, 0.0, 1.1]},
    {"p1": 4.1, "p2": 0.35, "p3": 0.5, "alpha": [0.2, 0.01, 5.3, 0.1, 0.0, 1.1]},
]


def relative2_numpy(q, dq, load):
    """The relative-angle arm's M from its published form and C from M alone, by the Christoffel
    symbols c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i), the partials by the complex step."""
    p1, p2, p3 = (load[k] for k in ("p1", "p2", "p3"))

    def inertia(q):
        c2 = np.cos(q[1])
        return np.array([[p1 + 2 * p3 * c2, p2 + p3 * c2], [p2 + p3 * c2, p2 + 0 * c2]])

    h = 1e-30
    partials = [inertia(np.asarray(q, dtype=complex) + 1j * h * np.eye(2)[k]).imag / h
                for k in range(2)]  # fmt: skip
    C = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            C[i, j] = sum(0.5 * (partials[k][i, j] + partials[j][i, k] - partials[i][j, k])
                          * dq[k] for k in range(2))  # fmt: skip
    return inertia(np.asarray(q, dtype=float)), C, np.zeros(2)


#: the arm of the 2020 saturated output-feedback PD's simulation, its own load and a lighter one
RELATIVE_GRAVITY_LOADS = [
    {"p1": 8.77, "p2": 0.51, "p3": 0.76, "p4": 0.62, "p5": 74.48, "p6": 6.174, "alpha": [0.0] * 6},
    {
        "p1": 6.0,
        "p2": 0.3,
        "p3": 0.5,
        "p4": 0.45,
        "p5": 50.0,
        "p6": 4.0,
        "alpha": [0.3, 0.02, 1.0, 0.1, 0.0, 0.5],
    },
]


def relative2_gravity_numpy(q, dq, load):
    """M and G of the 6-group arm as its source states them, C from M by the Christoffel
    symbols (relative2_numpy's construction)."""
    p1, p2, p3, p4, p5, p6 = (load[k] for k in ("p1", "p2", "p3", "p4", "p5", "p6"))
    M, C, _ = relative2_numpy(q, dq, {"p1": p1, "p2": p3, "p3": p2})
    M[1, 1] = p4  # M22 is its own group here; C does not depend on it
    G = np.array([p5 * np.sin(q[0]) + p6 * np.sin(q[0] + q[1]), p6 * np.sin(q[0] + q[1])])
    return M, C, G


def free_motion_energies(model_id, theta, q, dq, energy, h, steps, model_data=None):
    """The energy (``energy(q, q̇)``) along a free motion M q̈ + C q̇ + G = 0 of a model from
    (q, q̇), integrated by RK4 in Python over the model's own M, C q̇ and G (a kernel variant of
    its own would cost seconds of compiling), and the final q̇."""
    from robtrack.compiled import dynamics

    def acceleration(q, dq):
        rhs = -dynamics.velocity_torque(model_id, q, dq, theta, model_data)
        rhs -= dynamics.gravity_vector(model_id, q, theta, model_data)
        return dynamics.solve_spd_system(dynamics.mass_matrix(model_id, q, theta, model_data), rhs)

    q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    energies = [energy(q, dq)]
    for _ in range(steps):
        k1q, k1v = dq, acceleration(q, dq)
        k2q, k2v = dq + h / 2 * k1v, acceleration(q + h / 2 * k1q, dq + h / 2 * k1v)
        k3q, k3v = dq + h / 2 * k2v, acceleration(q + h / 2 * k2q, dq + h / 2 * k2v)
        k4q, k4v = dq + h * k3v, acceleration(q + h * k3q, dq + h * k3v)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        dq = dq + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        energies.append(energy(q, dq))
    return np.array(energies), dq


def in_a_process_of_its_own(test):
    """Run ``test`` in a pytest process of its own, in a session of its own: what the test
    starts (a Dask cluster's nanny and workers) can neither take the suite's worker down with
    it nor be reached by a signal sent to the suite's process group. A newcomer's first suite
    on a loaded machine once lost its xdist worker ("node down") in the Dask loopback test;
    isolated, a failure is the test's own, reported with its output."""
    import functools
    import subprocess
    import sys

    @functools.wraps(test)
    def wrapper(*args, **kwargs):
        if os.environ.get("ROBTRACK_ISOLATED_TEST") == test.__name__:
            return test(*args, **kwargs)
        module = sys.modules[test.__module__].__file__
        proc = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
             f"{module}::{test.__name__}"],
            env={**os.environ, "ROBTRACK_ISOLATED_TEST": test.__name__}, cwd=ROOT,
            start_new_session=True, capture_output=True, text=True, timeout=900,
        )  # fmt: skip
        assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]

    return wrapper
