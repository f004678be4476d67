"""Time per evaluation of a serial chain's dynamics: the generic compiled model against the
chain's generated C (robtrack.compiled.chain_code), each called from a compiled loop as the kernel
calls them, q changing on every call (so each includes its kinematics or trigonometry)."""

from __future__ import annotations

import time

import numba as nb
import numpy as np

from robtrack.compiled import chain_code
from robtrack.models import serial_chain as sc

#: which function each loop times
FUNCTIONS = ("inertia", "gravity", "bias_subtract", "projection", "coriolis", "regressor")


@nb.njit(cache=False)
def _loop(w, which, calls, n, m, q, dq, ddq, y, theta, out, g, u, aux):
    for _ in range(calls):
        w[q] += 1e-9  # a new q: the model cannot reuse the previous call's kinematics
        if which == 0:
            sc.inertia(w, q, theta, out, n, aux)
        elif which == 1:
            sc.gravity(w, q, theta, out, n, aux)
        elif which == 2:
            sc.coriolis_subtract(w, q, dq, theta, out, out, n, aux)
        elif which == 3:
            sc.regressor_projection(w, q, dq, ddq, y, g, u, out, n, m, aux)
        elif which == 4:
            sc.coriolis(w, q, dq, theta, out, n, aux)
        else:
            sc.regressor(w, q, dq, ddq, out, n, m + 3 * n, aux)


def per_evaluation_us(chain, calls: int = 200_000) -> dict:
    """µs per call of :data:`FUNCTIONS`, generic and generated, for ``chain``."""
    n, m = chain.n, chain.n_theta
    p = m + 3 * n
    rng = np.random.default_rng(0)
    out: dict = {}
    for code in ("generic", "generated_c"):
        data = chain.model_data(chain_code.load(chain).addresses if code == "generated_c" else None)
        q, dq, ddq, y, theta = 0, n, 2 * n, 3 * n, 4 * n
        result = theta + m  # room for the regressor's n × p
        g, u = result + n * p, result + n * p + p
        aux = u + n
        w = np.zeros(aux + data.size)
        w[: 4 * n] = rng.uniform(-1.0, 1.0, 4 * n)
        w[theta : theta + m] = chain.theta()
        w[aux:] = data
        timings = {}
        for which, name in enumerate(FUNCTIONS):
            _loop(w, which, 10, n, m, q, dq, ddq, y, theta, result, g, u, aux)
            start = time.perf_counter()
            _loop(w, which, calls, n, m, q, dq, ddq, y, theta, result, g, u, aux)
            timings[name] = (time.perf_counter() - start) / calls * 1e6
        out[code] = timings
    return out


if __name__ == "__main__":
    from robtrack.chain import load_chain, resolve_description

    for robot in ("puma560", "panda"):
        print(robot, per_evaluation_us(load_chain(resolve_description(robot))))
