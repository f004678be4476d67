"""docs/extending.md's worked example, applied to a scratch copy of the package and run.

The page's code blocks that start with ``# file: PATH`` are written to PATH, those that start
with ``# append to: PATH`` are appended to it; then the generated modules are regenerated and a
pendulum (the new model) tracks under PID (the new controller, with a state and a setting of
its own) with a cosine disturbance (the new kind).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys

import pytest
from tests.conftest import ROOT

RUN = """
import numpy as np
import robtrack
from robtrack.compiled import dynamics
from robtrack.models import MODELS
from robtrack.scenario import scenario_from_dict

spec = MODELS["pendulum"]
theta = spec.theta_from_load({"m": 2.0, "l": 0.5, "g": 9.81})
q, dq, ddq = np.array([0.4]), np.array([-1.2]), np.array([0.7])
M = dynamics.mass_matrix(spec.model_id, q, theta)
G = dynamics.gravity_vector(spec.model_id, q, theta)
W = dynamics.regressor_matrix(spec.model_id, q, dq, ddq, 2)
alpha = np.zeros(3)
assert np.allclose(M, [[0.5]]) and np.allclose(G, [2.0 * 9.81 * 0.5 * np.sin(0.4)])
assert np.allclose(W @ np.concatenate([theta, alpha]), M @ ddq + G)
scenario = scenario_from_dict({
    "name": "pendulum",
    "robot": {"model": "pendulum", "loads": [
        {"m": 1.0, "l": 0.5, "g": 9.81, "alpha": [0.1, 0.0, 0.05]},
        {"m": 2.0, "l": 0.5, "g": 9.81, "alpha": [0.2, 0.0, 0.1]}]},
    "initial": {"q": [0.3]},
    "trajectory": {"joints": [{"terms": [{"amplitude": 0.5, "frequency": 1.0}]}]},
    "disturbance": [{"kind": "cosine", "amplitude": 0.5, "frequency": 3.0}],
    "controller": {"type": "pid", "kp": [12.0], "kv": [12.0], "ki": 5.0},
    "simulation": {"t_final": 4.0},
})
result = robtrack.simulate(scenario)
omega = result.trace.omega[:, 0]
assert np.allclose(omega, 0.5 * np.cos(3.0 * result.trace.time))
error = robtrack.summarize(result, 1.0)["max_abs_error_final"][0]
assert not result.diverged and error < 0.1, (result.diverged, error)  # from 0.3 rad
# the PID's own state is in the closed-loop state after the observer's: ∫e dt
from robtrack.compiled.state_layout import state_slices
part = state_slices(1, 2, "hgo", "pid")
assert part["e_integral"] == slice(4, 5) and result.system.x0.size == 5
# the pendulum's and the PID's numba statements, translated to C, run and give numba's trace
# to the bit
assert result.trace.provenance["kernel"].startswith("generated C"), result.trace.provenance
import os
os.environ["ROBTRACK_KERNEL"] = "numba"
numba = robtrack.simulate(scenario)
assert numba.trace.provenance["kernel"].startswith("numba")
assert np.array_equal(numba.trace.q, result.trace.q) and np.array_equal(numba.trace.tau,
                                                                         result.trace.tau)
print("ok", error)
"""


DISPATCH = """
import robtrack.compiled._controller_dispatch as laws
import robtrack.compiled._model_dispatch as models
assert "pendulum.inertia(" in open(models.__file__).read()
assert "pid.pid," in open(laws.__file__).read()
print("ok")
"""


def blocks(text: str) -> list[tuple[str, str, str]]:
    """(action, path, code) of the page's applicable python and C blocks."""
    found = []
    for language, code in re.findall(r"```(python|c)\n(.*?)```", text, flags=re.S):
        first, _, rest = code.partition("\n")
        pattern = r"# (file|append to): (\S+)" if language == "python" else r"/\* (file): (\S+) \*/"
        match = re.match(pattern, first)
        if match:
            found.append((match.group(1), match.group(2), rest))
    return found


@pytest.mark.slow
def test_the_worked_example_of_docs_extending_runs(tmp_path):
    copy = tmp_path / "checkout"
    skip = shutil.ignore_patterns("__pycache__", "*.egg-info", ".pytest_cache")
    for folder in ("src", "tests", "configs"):
        shutil.copytree(ROOT / folder, copy / folder, ignore=skip)
    shutil.copy(ROOT / "pyproject.toml", copy / "pyproject.toml")
    steps = blocks((ROOT / "docs" / "extending.md").read_text(encoding="utf-8"))
    assert [a for a, _, _ in steps] == [
        "file", "append to", "append to", "file", "append to", "file"]  # fmt: skip
    for action, path, code in steps:
        target = copy / path
        if action == "file":
            assert not target.exists()
            target.write_text(code, encoding="utf-8")
        else:
            target.write_text(target.read_text(encoding="utf-8") + "\n" + code, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(copy / "src"),
           "ROBTRACK_CACHE_DIR": str(tmp_path / "cache")}  # fmt: skip
    # nothing to regenerate: the dispatch is rendered from the registries at first import
    dispatch = subprocess.run([sys.executable, "-c", DISPATCH], capture_output=True, text=True,
                              env=env, timeout=120)  # fmt: skip
    assert dispatch.returncode == 0 and dispatch.stdout.strip() == "ok", dispatch.stderr
    run = subprocess.run([sys.executable, "-c", RUN], capture_output=True, text=True, env=env,
                         timeout=600, cwd=tmp_path)  # fmt: skip
    assert run.returncode == 0 and run.stdout.startswith("ok"), run.stderr[-3000:]
    # the page's law passes every registry-wide test of a law: its numpy statement against both
    # backends, its tunables, its translation to C, the registry's reference check
    registry_wide = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/test_contracts.py",
         "tests/test_tuning.py", "tests/test_c_kernel.py", "-k", "pid or registered_controller"],
        capture_output=True, text=True, env=env, timeout=900, cwd=copy,
    )  # fmt: skip
    assert registry_wide.returncode == 0, registry_wide.stdout[-3000:]
    passed = re.search(r"(\d+) passed", registry_wide.stdout)
    assert passed and int(passed.group(1)) >= 6, registry_wide.stdout[-500:]
