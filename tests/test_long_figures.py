"""Run figures stay readable at any horizon (issue 28): a final divergence spike does not set the
torque axis, dense switching becomes switch counts instead of a solid block of shading, a long
run's error is drawn as its envelope on a log axis, and drawing is vectorised."""

from __future__ import annotations

import numpy as np
from tests.conftest import CONFIGS

from robtrack import plots


def _figure_of(monkeypatch, draw):
    captured = {}

    def keep(fig, path, fmt="png"):
        captured["fig"] = fig
        return path

    monkeypatch.setattr(plots, "_save", keep)
    draw()
    return captured["fig"]


def test_a_diverged_run_with_dense_switching_is_drawn_readably(monkeypatch, tmp_path):
    from robtrack.scenario import load_scenario
    from robtrack.simulation import simulate

    # case 1 diverges near 185 s, with a final spike of ~10⁴ N·m
    sc = load_scenario(CONFIGS / "case1.yaml", ["simulation.t_final=300", "switching.seed=37",
                                                "simulation.record_dt=0.01"])  # fmt: skip
    trace = simulate(sc).trace
    assert trace.diverged and trace.switch_times.size > 2 * plots.MAX_SHADED  # ~370 switches
    fig = _figure_of(monkeypatch, lambda: plots.plot_tracking(trace, tmp_path / "t.png", "x"))
    error_ax, tau_axes, sigma_ax = fig.axes[0], fig.axes[1:-1], fig.axes[-1]
    before = trace.time < trace.time[-1] - 1.0
    for j, ax in enumerate(tau_axes):  # the spike does not set the axis; it is written there
        usual = np.abs(trace.tau[before, j]).max()
        assert np.abs(trace.tau[:, j]).max() > 3 * usual
        assert ax.get_ylim()[1] <= 1.3 * usual + 1e-9
        assert any("at divergence" in t.get_text() for t in ax.texts)
    assert not any(ax.patches for ax in [error_ax, *tau_axes])  # no axvspan shading
    assert "switches" in sigma_ax.get_ylabel()
    assert error_ax.get_yscale() == "linear"  # 185 s: the paper's linear layout


def test_a_long_run_draws_its_error_envelope_on_a_log_axis(monkeypatch, tmp_path):
    from robtrack.trace import Trace

    time = np.linspace(0.0, 1200.0, 600_001)
    e = np.column_stack([0.01 * np.sin(3 * time) * np.exp(time / 800), 0.005 * np.cos(time)])
    trace = Trace.__new__(Trace)
    values = {"time": time, "e": e, "tau": 10 * e, "sigma": np.ones(time.size, dtype=int),
              "switch_times": np.array([100.0]), "switch_loads": np.array([2]),
              "diverged": False, "non_realizable": [], "notes": []}  # fmt: skip
    for key, value in values.items():
        object.__setattr__(trace, key, value)
    monkeypatch.setattr(Trace, "joints", property(lambda self: 2), raising=False)
    fig = _figure_of(monkeypatch, lambda: plots.plot_tracking(trace, tmp_path / "t.png", "x"))
    assert fig.axes[0].get_yscale() == "log"
    assert all(line.get_xdata().size <= 1000 for line in fig.axes[0].lines)


def test_decimation_keeps_every_bins_extremes():
    time = np.arange(1_000_003, dtype=float)
    values = np.sin(time / 977.0) + (time == 123_457) * 5.0
    t, v = plots._decimated(time, values)
    assert t.size <= plots.MAX_POINTS and np.all(np.diff(t) > 0)
    assert v.max() == values.max() and v.min() == values.min()


def test_the_sensing_heat_map_and_the_remedies_figure_draw_every_case(tmp_path):
    """Measured, partly diverged and all-diverged cells; remedies settled, settled late, lost and
    one with no finished run: both figures are drawn, and a study with nothing finished says so
    instead of an empty axis."""
    from robtrack.plots import plot_remedies, plot_sensing_heatmap

    def cell(eps, counts, period, error, ok=1, diverged=0):
        return {"eps": eps, "counts": counts, "period": period, "ok": [{}] * ok,
                "diverged": [{}] * diverged, "error": error}  # fmt: skip

    cells = [
        cell(0.001, None, None, [0.01, 0.02]),
        cell(0.005, None, None, [0.1, 0.3], 2, 1),
        cell(0.001, 4096, 0.001, None, 0, 3),
        cell(0.005, 4096, 0.001, [0.5, 0.2]),
    ]
    heat = plot_sensing_heatmap(cells, tmp_path / "heat.png")
    assert heat.stat().st_size > 1000
    points = [{"name": "delta0", "outcome": "every", "error": 0.01, "share": 0.02},
              {"name": "sigma", "outcome": "last", "error": 0.05, "share": 0.3},
              {"name": "none", "outcome": "not", "error": 0.2, "share": 0.6},
              {"name": "lost", "outcome": "not", "error": None, "share": None}]  # fmt: skip
    both = plot_remedies({"ideal": points, "sensed": points[3:]}, tmp_path / "remedies.png")
    assert both.stat().st_size > 1000
