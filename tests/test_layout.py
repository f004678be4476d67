"""The kernel's memory is declared once (robtrack.compiled.abi) and everything else follows it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from robtrack.compiled import abi, layout, state_layout
from robtrack.compiled.layout import constants_view, scratch_offsets, scratch_view
from robtrack.compiled.packing import pack
from robtrack.compiled.state_layout import state_size


def test_generated_modules_are_a_build_output_never_committed():
    """Each generated module is imported from the cache folder, where its file holds exactly the
    text its registries render now; none is committed to the package."""
    import importlib
    from pathlib import Path

    import robtrack
    from robtrack.cache import cache_base
    from robtrack.compiled._generated import GENERATED, renderer

    package = Path(robtrack.__file__).parent
    for name in GENERATED:
        module = importlib.import_module(name)
        path = Path(module.__file__)
        assert path.parent == cache_base() / "generated", name
        assert path.read_text(encoding="utf-8") == renderer(name)(), name
        assert not (package / f"{name.rsplit('.', 1)[1]}.py").exists(), name
    assert not (package.parents[1] / "scripts" / "generate.py").exists()


def test_a_new_registry_entry_needs_no_regeneration(tmp_path):
    """Registering a controller before the dispatch is imported is all it takes: the dispatch
    and the state offsets are rendered with it (forgetting to regenerate is impossible)."""
    import os
    import subprocess
    import sys

    code = """
import dataclasses
from robtrack.controllers import CONTROLLERS
kind = max(spec.kind for spec in CONTROLLERS.values()) + 1
CONTROLLERS["theorem1_copy"] = dataclasses.replace(CONTROLLERS["theorem1"], kind=kind)
import robtrack.compiled._controller_dispatch as dispatch
import robtrack.compiled._state as state
assert dispatch.COMPILED_IDS[kind] == "theorem1_copy", dispatch.COMPILED_IDS
assert f"ctrl_kind == {kind}:  # theorem1_copy" in open(state.__file__).read()
print("ok")
"""
    env = {**os.environ, "ROBTRACK_CACHE_DIR": str(tmp_path / "cache")}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=300)  # fmt: skip
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]


@pytest.mark.parametrize(("n", "m"), [(1, 1), (2, 3), (2, 2), (6, 60)])
def test_compiled_offsets_follow_the_table(n, m):
    offsets = scratch_offsets(n, m)
    slices = layout.scratch_slices(n, m)
    assert list(slices) == [name for name in offsets._fields if name != "END"]
    for name, part in slices.items():
        assert getattr(offsets, name) == part.start, name
    assert offsets.END == max(part.stop for part in slices.values())
    # every segment has one meaning, and no two overlap
    starts = sorted((p.start, p.stop) for p in slices.values())
    assert all(a[1] <= b[0] for a, b in itertools.pairwise(starts))


@pytest.mark.parametrize("n", [1, 2, 7])
def test_the_compiled_state_offsets_follow_the_tables(n):
    from robtrack.compiled._state import state_offsets

    from robtrack.controllers import CONTROLLERS
    from robtrack.observers import OBSERVERS

    m = 3
    for observer, obs in OBSERVERS.items():
        for controller, ctrl in CONTROLLERS.items():
            part = state_layout.state_slices(n, m, observer, controller)
            compiled = state_offsets(n, m, obs.kind, ctrl.kind)
            size = state_size(n, m, observer, controller)
            assert compiled.DIM == size == max(p.stop for p in part.values())
            assert part["q"] == slice(0, n) and part["dq"] == slice(n, 2 * n)
            assert compiled.OBSERVER == part[obs.states[0].name].start == 2 * n
            assert compiled.CONTROLLER == 2 * n + state_layout.controller_state_size(obs, n, m)
            if ctrl.estimate is None:
                assert compiled.ESTIMATE_SIZE == 0
            else:
                estimate = part[ctrl.estimate]
                assert (compiled.ESTIMATE, compiled.ESTIMATE_SIZE) == (
                    estimate.start, estimate.stop - estimate.start,
                )  # fmt: skip
            end = scratch_offsets(n, m).END
            assert (compiled.X, compiled.DX) == (end, end + size)


def test_the_shipped_laws_keep_the_historical_state():
    # x = [q, q̇, ê1, ê2, estimate] for the adaptive laws, without the estimate for the others
    part = state_layout.state_slices(2, 3, "hgo", "theorem1")
    assert [(k, p.start) for k, p in part.items()] == [
        ("q", 0), ("dq", 2), ("e_hat", 4), ("de_hat", 6), ("estimate", 8),
    ]  # fmt: skip
    assert state_size(2, 3, "hgo", "pd") == 8


def test_a_scratch_view_names_every_segment_of_a_packed_run():
    from tests.test_contracts import two_joint_scenario

    from robtrack.controllers import build_controller
    from robtrack.lmi import PAPER_P
    from robtrack.models import build_plant
    from robtrack.observers import HIGH_GAIN, ObserverArrays
    from robtrack.signals import ROW_SIZE, DisturbanceArrays, TrajectoryArrays

    sc = two_joint_scenario("pd")
    plant, controller = build_plant(sc), build_controller(sc, PAPER_P)
    traj = TrajectoryArrays(np.zeros(2), *(np.zeros((2, 1)) for _ in range(5)))
    dist = DisturbanceArrays(np.zeros((1, ROW_SIZE)), np.zeros((1, 2)))
    observer = ObserverArrays(HIGH_GAIN, np.array([2.0, 1.0, 0.005, np.inf]))
    lay, par, w = pack(plant, traj, dist, observer, controller, state_size=8)
    view = scratch_view(w, 2, plant.n_theta, lay)
    assert set(view) == {s.name for s in abi.SCRATCH} | {"X", "DX", "ACTUATOR"}
    assert view["X"].shape == view["DX"].shape == (8,)
    assert view["ACTUATOR"].shape == (4,)  # no delay: one command and the last output
    constants = constants_view(lay, par)
    np.testing.assert_array_equal(constants["THETA_TABLE"], plant.theta.ravel())
    np.testing.assert_array_equal(constants["P22"], controller.P22.ravel())
    # what pack() leaves: no time or load cached yet
    assert np.isnan(view["SIGNAL_TIME"][0]) and view["LOAD_ROW"][0] == -1.0
    assert view["MASS"].shape == (4,) and view["W"].shape == (2 * (plant.n_theta + 6),)


def test_two_registry_entries_of_one_id_are_refused_when_generating():
    from robtrack.compiled.codegen import CONTROLLER_FUNCTIONS, Branch, _registry_dispatch_source

    branches = [Branch(5, "adrc", "adrc", "adrc"), Branch(5, "pid", "pid", "pid")]
    with pytest.raises(ValueError, match="entries adrc, pid share the id 5"):
        _registry_dispatch_source("CONTROLLERS", "controller", branches, CONTROLLER_FUNCTIONS,
                                  "x")  # fmt: skip


SWAPPED = """
import numpy as np
from robtrack.compiled import layout
from robtrack.controllers import build_controller
from robtrack.lmi import PAPER_P
from robtrack.models import build_plant
from robtrack.observers import build_observer
from robtrack.compiled.packing import pack
from robtrack.provenance import kernel_code_hash
from robtrack.scenario import load_scenario
from robtrack.signals import build_disturbance, build_trajectory

sc = load_scenario("configs/case1.yaml", ["controller.kv=[3.0, 4.0]"])
lay, par, w = pack(build_plant(sc), build_trajectory(sc), build_disturbance(sc),
                   build_observer(sc), build_controller(sc, PAPER_P), 8)
view = layout.constants_view(lay, par)
from robtrack.simulation import simulate

run = simulate(load_scenario("configs/case1.yaml", ["controller.kv=[3.0, 4.0]",
                                                    "simulation.t_final=0.5"]))
print(layout.KP, layout.KV, kernel_code_hash(), view["KP"].tolist(), view["KV"].tolist(),
      np.abs(run.trace.e).max().hex(), np.abs(run.trace.tau).max().hex())
"""


def test_swapping_two_par_segments_is_a_no_op_with_its_own_cache_key(tmp_path):
    """The KP/KV swap of issue 26, on a scratch copy, with this package's kernel cache warm: the
    indices, the packing and the kernel's cache key all follow robtrack.compiled.abi, so the
    swapped copy
    compiles its own kernel (a new key) and gives the same error and torque to the last bit."""
    import os
    import shutil
    import subprocess
    import sys

    from tests.conftest import ROOT

    from robtrack.provenance import _PACKAGE

    copy = tmp_path / "src" / "robtrack"
    shutil.copytree(_PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    abi_file = copy / "compiled" / "abi.py"
    text = abi_file.read_text()
    kp = next(line for line in text.splitlines() if line.strip().startswith('ParSegment("KP"'))
    kv = next(line for line in text.splitlines() if line.strip().startswith('ParSegment("KV"'))
    abi_file.write_text(text.replace(kp, "@@").replace(kv, kp).replace("@@", kv))

    def run(src: str) -> list[str]:
        env = {**os.environ, "PYTHONPATH": src}
        out = subprocess.run([sys.executable, "-c", SWAPPED], cwd=ROOT, env=env, check=True,
                             capture_output=True, text=True).stdout  # fmt: skip
        return out.split(" ", 3)

    original, swapped = run(str(ROOT / "src")), run(str(tmp_path / "src"))
    assert (original[0], original[1]) == (swapped[1], swapped[0])  # the indices swapped
    assert original[2] != swapped[2]  # a new kernel cache key
    assert original[3] == swapped[3]  # the same gains where the kernel reads them, and the
    assert "[3.0, 0.0, 0.0, 4.0]" in original[3]  # same max |e| and peak |τ| bit for bit


def test_the_kernel_key_is_remembered_by_its_inputs_and_a_damaged_memory_is_rewritten(
    tmp_path, monkeypatch
):
    """kernel_code_hash reads robtrack's key from the cache when the package's sources and the
    libraries are the ones it was computed for: the same value as parsing the closure, and a
    remembered text that is not a key is computed and written again."""
    from robtrack import provenance

    monkeypatch.setenv("ROBTRACK_CACHE_DIR", str(tmp_path))
    parsed = provenance.kernel_code_hash_of(provenance._PACKAGE)
    assert provenance._remembered_kernel_code_hash() == parsed
    (memory,) = (tmp_path / provenance.KEY_FOLDER).iterdir()
    assert memory.read_text() == parsed
    memory.write_text("../../not a key")
    assert provenance._remembered_kernel_code_hash() == parsed
    assert memory.read_text() == parsed
    memory.write_text("0123456789abcdef")  # a valid key is trusted: the folder is private
    assert provenance._remembered_kernel_code_hash() == "0123456789abcdef"
