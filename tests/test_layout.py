"""The kernel's memory is declared once (robtrack.segments) and everything else follows it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from robtrack import segments
from robtrack.closed_loop import state_size
from robtrack.layout import pack, scratch_offsets, scratch_view


def test_every_generated_module_is_current():
    # regenerate with `python scripts/generate.py` after editing a table or the model registry
    from robtrack.codegen import generated_modules

    for path, source in generated_modules().items():
        assert path.read_text(encoding="utf-8") == source(), f"{path.name} is stale"
    assert {p.name for p in generated_modules()} == {"_scratch.py", "_model_dispatch.py"}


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


def test_the_state_table_matches_the_kernel_layout():
    for n in (1, 2, 7):
        part = segments.state_slices(n)
        assert state_size(n) == 4 * n + 1 == max(p.stop for p in part.values())
        # the compiled right-hand side reads x at these offsets
        assert [part[k].start for k in ("q", "dq", "e_hat", "de_hat", "estimate")] == [
            0, n, 2 * n, 3 * n, 4 * n,
        ]  # fmt: skip
        x = scratch_offsets(n, 3)
        assert x.DX - x.X == state_size(n)


def test_a_scratch_view_names_every_segment_of_a_packed_run():
    from tests.test_contracts import two_joint_scenario

    from robtrack.lmi import PAPER_P
    from robtrack.observer import HIGH_GAIN, ObserverArrays
    from robtrack.signals import ROW_SIZE, DisturbanceArrays, TrajectoryArrays
    from robtrack.simulation import build_controller, build_plant

    sc = two_joint_scenario("pd")
    plant, controller = build_plant(sc), build_controller(sc, PAPER_P)
    traj = TrajectoryArrays(np.zeros(2), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)))
    dist = DisturbanceArrays(np.zeros((1, ROW_SIZE)), np.zeros((1, 2)))
    observer = ObserverArrays(HIGH_GAIN, np.array([2.0, 1.0, 0.005, np.inf]))
    _, w = pack(plant, traj, dist, observer, controller)
    view = scratch_view(w, 2, plant.n_theta)
    assert set(view) == {s.name for s in segments.SCRATCH}
    # what pack() leaves: no time or load cached yet
    assert np.isnan(view["SIGNAL_TIME"][0]) and view["LOAD_ROW"][0] == -1.0
    assert view["MASS"].shape == (4,) and view["W"].shape == (2 * (plant.n_theta + 6),)
