"""The kernel's memory is declared once (robtrack.segments) and everything else follows it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from robtrack import segments
from robtrack.layout import constants_view, pack, scratch_offsets, scratch_view
from robtrack.segments import state_size


def test_every_generated_module_is_current():
    # regenerate with `python scripts/generate.py` after editing a table or the model registry
    from robtrack.codegen import generated_modules

    for path, source in generated_modules().items():
        assert path.read_text(encoding="utf-8") == source(), f"{path.name} is stale"
    assert {p.name for p in generated_modules()} == {
        "_scratch.py", "_state.py", "_model_dispatch.py", "_observer_dispatch.py",
        "_controller_dispatch.py",
    }  # fmt: skip


@pytest.mark.parametrize(("n", "m"), [(1, 1), (2, 3), (2, 2), (6, 60)])
def test_compiled_offsets_follow_the_table(n, m):
    offsets = scratch_offsets(n, m)
    slices = segments.scratch_slices(n, m)
    assert list(slices) == [name for name in offsets._fields if name != "END"]
    for name, part in slices.items():
        assert getattr(offsets, name) == part.start, name
    assert offsets.END == max(part.stop for part in slices.values())
    # every segment has one meaning, and no two overlap
    starts = sorted((p.start, p.stop) for p in slices.values())
    assert all(a[1] <= b[0] for a, b in itertools.pairwise(starts))


@pytest.mark.parametrize("n", [1, 2, 7])
def test_the_compiled_state_offsets_follow_the_tables(n):
    from robtrack._state import state_offsets
    from robtrack.controllers import CONTROLLERS
    from robtrack.observers import OBSERVERS

    m = 3
    for observer, obs in OBSERVERS.items():
        for controller, ctrl in CONTROLLERS.items():
            part = segments.state_slices(n, m, observer, controller)
            compiled = state_offsets(n, m, obs.kind, ctrl.kind)
            size = state_size(n, m, observer, controller)
            assert compiled.DIM == size == max(p.stop for p in part.values())
            assert part["q"] == slice(0, n) and part["dq"] == slice(n, 2 * n)
            assert compiled.OBSERVER == part[obs.states[0].name].start == 2 * n
            assert compiled.CONTROLLER == 2 * n + segments.controller_state_size(obs, n, m)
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
    part = segments.state_slices(2, 3, "hgo", "theorem1")
    assert [(k, p.start) for k, p in part.items()] == [
        ("q", 0), ("dq", 2), ("e_hat", 4), ("de_hat", 6), ("estimate", 8),
    ]  # fmt: skip
    assert state_size(2, 3, "hgo", "pd") == 8


def test_a_scratch_view_names_every_segment_of_a_packed_run():
    from tests.test_contracts import two_joint_scenario

    from robtrack.lmi import PAPER_P
    from robtrack.observers import HIGH_GAIN, ObserverArrays
    from robtrack.signals import ROW_SIZE, DisturbanceArrays, TrajectoryArrays
    from robtrack.simulation import build_controller, build_plant

    sc = two_joint_scenario("pd")
    plant, controller = build_plant(sc), build_controller(sc, PAPER_P)
    traj = TrajectoryArrays(np.zeros(2), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)))
    dist = DisturbanceArrays(np.zeros((1, ROW_SIZE)), np.zeros((1, 2)))
    observer = ObserverArrays(HIGH_GAIN, np.array([2.0, 1.0, 0.005, np.inf]))
    lay, par, w = pack(plant, traj, dist, observer, controller, state_size=8)
    view = scratch_view(w, 2, plant.n_theta, lay)
    assert set(view) == {s.name for s in segments.SCRATCH} | {"X", "DX", "ACTUATOR"}
    assert view["X"].shape == view["DX"].shape == (8,)
    assert view["ACTUATOR"].shape == (4,)  # no delay: one command and the last output
    constants = constants_view(lay, par)
    np.testing.assert_array_equal(constants["THETA_TABLE"], plant.theta.ravel())
    np.testing.assert_array_equal(constants["P22"], controller.P22.ravel())
    # what pack() leaves: no time or load cached yet
    assert np.isnan(view["SIGNAL_TIME"][0]) and view["LOAD_ROW"][0] == -1.0
    assert view["MASS"].shape == (4,) and view["W"].shape == (2 * (plant.n_theta + 6),)


def test_two_registry_entries_of_one_id_are_refused_when_generating():
    from robtrack.codegen import CONTROLLER_FUNCTIONS, Branch, _registry_dispatch_source

    branches = [Branch(5, "adrc", "adrc", "adrc"), Branch(5, "pid", "pid", "pid")]
    with pytest.raises(ValueError, match="entries adrc, pid share the id 5"):
        _registry_dispatch_source("CONTROLLERS", "controller", branches, CONTROLLER_FUNCTIONS,
                                  "x")  # fmt: skip
