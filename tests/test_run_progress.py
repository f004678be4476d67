"""Progress inside one run (robtrack.run_progress): read from the C kernel's own time buffer,
never changing a number."""

from __future__ import annotations

import numpy as np
from tests.conftest import CONFIGS

import robtrack
from robtrack.run_progress import RunWatch, reached
from robtrack.scenario import load_scenario


def test_the_time_reached_is_the_last_recorded_instant():
    times = np.full(6, np.nan)
    assert reached(times) == 0.0
    times[:3] = [0.0, 0.1, 0.2]
    assert reached(times) == 0.2
    times[:] = np.arange(6) * 0.1
    assert reached(times) == 0.5
    assert reached(np.empty(0)) == 0.0


def test_a_watched_run_gives_the_numbers_of_an_unwatched_one():
    """The watch gets the kernel's NaN-filled time buffer; after the run every recorded entry
    is written, the time reached is the run's end, and the trace is bit-equal to the
    unwatched run's."""
    sc = load_scenario(CONFIGS / "case1.yaml", ["simulation.t_final=0.5"])
    seen = []

    class Recorder(RunWatch):
        def __call__(self, times):
            assert np.isnan(times).all()
            seen.append(times)
            super().__call__(times)

    with Recorder(sc.simulation.t_final) as watch:
        watched = robtrack.simulate(sc, watch=watch)
    plain = robtrack.simulate(sc)
    assert len(seen) == 1
    recorded = watched.trace.time.size
    assert np.isfinite(seen[0][:recorded]).all()
    assert reached(seen[0]) == watched.trace.time[-1] == plain.trace.time[-1]
    for name in ("time", "q", "dq", "e_hat", "tau", "estimate"):
        assert np.array_equal(getattr(watched.trace, name), getattr(plain.trace, name)), name
