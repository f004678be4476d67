"""Build and run the hand-written C case 1 loop (reference_loop.c) for the kernel-vs-C benchmark.

Compiled here with the machine's gcc and the flags robtrack compiles its own generated C with
(:data:`robtrack.compiled.c_build.CFLAGS`: ``-O3 -std=c99 -ffp-contract=off -fno-math-errno``, IEEE
arithmetic), so that the comparison is of the code, not of the flags; loaded through ctypes.
:func:`build` returns None with the reason when gcc is missing or fails.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from robtrack.compiled.c_build import CFLAGS

SOURCE = Path(__file__).resolve().parent / "reference_loop.c"
FLAGS = list(CFLAGS)
RECORD_COLUMNS = 14  # t, q (2), dq (2), e (2), e1 (2), e2 (2), tau (2), phi


def build(folder: Path) -> tuple[ctypes.CDLL | None, str]:
    """(the loaded library, the gcc command) or (None, why not)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return None, "gcc not found: the C reference is skipped"
    target = Path(folder) / "reference_loop.so"
    command = [gcc, *FLAGS, str(SOURCE), "-o", str(target), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        return None, f"gcc failed: {result.stderr.strip()[:300]}"
    lib = ctypes.CDLL(str(target))
    pointer = ctypes.POINTER(ctypes.c_double)
    lib.run_case1.restype = ctypes.c_long
    lib.run_case1.argtypes = [pointer, ctypes.c_double, ctypes.c_long, ctypes.c_long,
                              ctypes.c_double, pointer, pointer, ctypes.POINTER(ctypes.c_int),
                              ctypes.c_long, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                              ctypes.c_double, pointer]  # fmt: skip
    return lib, " ".join(["gcc", *FLAGS, SOURCE.name, "-lm"])


def load_parameters(scenario) -> np.ndarray:
    """Per load: J1, J2, a (the planar2 inertias) and the six friction coefficients."""
    rows = []
    for load in scenario.robot.loads:
        j1 = 4 / 3 * load.m1 * load.r1**2 + load.m2 * load.l1**2
        j2 = 4 / 3 * load.m2 * load.r2**2
        rows.append([j1, j2, load.m2 * load.r2 * load.l1, *load.alpha])
    return np.ascontiguousarray(rows, dtype=float).ravel()


def run(lib: ctypes.CDLL, scenario, system) -> dict:
    """The C loop over the scenario's horizon with robtrack's switching signal: wall time,
    steps and the record (time and e columns)."""
    sim = scenario.simulation
    dt = sim.dt
    n_steps = round(sim.t_final / dt)
    stride = round(sim.record_dt / dt)
    switching = system.switching
    times = np.ascontiguousarray(switching.switching_times(dt), dtype=float)
    sequence = np.concatenate([[scenario.switching.initial_load], switching.switch_loads])
    loads = np.ascontiguousarray(sequence, dtype=np.int32)
    # robtrack's initial state: q, dq, the observer's e_hat1, e_hat2 and the estimate phi
    x = np.array(system.x0, dtype=float)
    if x.shape != (9,):
        raise ValueError(f"the C reference is case 1's loop (9 states), not {x.shape[0]}")
    params = load_parameters(scenario)
    record = np.zeros((n_steps // stride + 1, RECORD_COLUMNS))

    def pointer(a: np.ndarray):
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    start = time.perf_counter()
    done = lib.run_case1(pointer(x), dt, n_steps, stride, scenario.observer.eps, pointer(params),
                         pointer(times), loads.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                         len(times), sim.position_bound, sim.error_bound, sim.torque_bound,
                         sim.estimate_bound, pointer(record))  # fmt: skip
    wall = time.perf_counter() - start
    return {"wall_s": wall, "steps": int(done), "time": record[:, 0], "e": record[:, 5:7]}
