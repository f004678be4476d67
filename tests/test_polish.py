"""Compass search (robtrack.polish): converges to a minimum, on the feasible side of a bound,
keeps its step after a round that improved and halves it otherwise, and never polls a point
twice; in a study, it resumes to the very trials of the study that ran through."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import pytest
from tests.conftest import CONFIGS

from robtrack import polish
from robtrack.errors import InputError
from robtrack.tunable import Tunable
from robtrack.tuning import TuneSettings, tune

QUICK = ["simulation.t_final=0.5", "simulation.record_dt=0.001"]


@dataclass
class FakeTrial:
    number: int
    params: dict[str, float]
    value: float
    feasible: bool
    user_attrs: dict[str, Any] = field(default_factory=dict)


def _best(trials):
    return min((t for t in trials if t.feasible), key=lambda t: t.value, default=None)


TUNABLES = {"a": Tunable(1.0, 1000.0, log=True), "b": Tunable(0.0, 2.0, log=False)}
RANGES = {"a": (1.0, 1000.0), "b": (0.0, 2.0)}


def _search(objective, feasible, start, rounds=200):
    """Drive compass search on a function of the parameters, as a study would."""
    trials = [FakeTrial(0, dict(start), objective(start), feasible(start))]
    for _ in range(rounds):
        poll = polish.next_round(trials, _best(trials), TUNABLES, RANGES, RANGES)
        if poll is None:
            return trials
        for point in poll.points:
            trials.append(FakeTrial(len(trials), point, objective(point), feasible(point),
                                    {polish.STEP_ATTRIBUTE: poll.step,
                                     polish.ROUND_ATTRIBUTE: poll.index}))  # fmt: skip
    raise AssertionError("compass search did not converge")


def _units(point):
    return [polish.to_unit(point[k], *RANGES[k], TUNABLES[k].log) for k in ("a", "b")]


def test_it_converges_to_the_minimum_of_a_smooth_function_within_its_last_step():
    target = {"a": 37.0, "b": 1.3}
    u_target = _units(target)

    def objective(p):
        return sum((u - v) ** 2 for u, v in zip(_units(p), u_target, strict=True))

    trials = _search(objective, lambda p: True, {"a": 2.0, "b": 0.2})
    found = _units(_best(trials).params)
    assert all(abs(u - v) <= polish.MIN_STEP for u, v in zip(found, u_target, strict=True))
    assert polish.state(trials, _best(trials)).converged


def test_it_stops_on_the_feasible_side_of_a_budget_it_presses_against():
    """The error falls as the gain rises; a budget makes gains above a ≈ 200 infeasible."""
    trials = _search(lambda p: 1.0 / p["a"] + (p["b"] - 1.0) ** 2, lambda p: p["a"] <= 200.0,
                     {"a": 3.0, "b": 1.0})  # fmt: skip
    best = _best(trials)
    assert best.params["a"] <= 200.0
    # within the last step of the budget, on its scale
    assert _units({"a": 200.0, "b": 1.0})[0] - _units(best.params)[0] <= polish.MIN_STEP
    assert all(t.feasible or t.params["a"] > 200.0 for t in trials)


def test_a_round_that_improved_keeps_its_step_and_one_that_did_not_halves_it():
    start = FakeTrial(0, {"a": 10.0, "b": 1.0}, 1.0, True)
    first = polish.next_round([start], start, TUNABLES, RANGES, RANGES)
    assert first.step == polish.START_STEP and first.index == 0 and len(first.points) == 4

    def told(values):
        return [FakeTrial(k + 1, p, v, True, {polish.STEP_ATTRIBUTE: first.step,
                                              polish.ROUND_ATTRIBUTE: 0})
                for k, (p, v) in enumerate(zip(first.points, values, strict=True))]  # fmt: skip

    better = [start, *told([2.0, 0.5, 3.0, 4.0])]
    assert polish.state(better, _best(better)).next_step == polish.START_STEP
    worse = [start, *told([2.0, 1.5, 3.0, 4.0])]
    assert polish.state(worse, _best(worse)).next_step == polish.START_STEP / 2
    # a tie is no improvement: the earlier trial stays the incumbent
    tie = [start, *told([1.0, 1.5, 3.0, 4.0])]
    assert polish.state(tie, _best(tie)).next_step == polish.START_STEP / 2


def test_it_polls_no_point_twice_and_clips_at_the_ends_of_a_range():
    start = FakeTrial(0, {"a": 1000.0, "b": 0.0}, 1.0, True)  # a corner of the space
    poll = polish.next_round([start], start, TUNABLES, RANGES, RANGES)
    assert len(poll.points) == 2  # the other two would be the incumbent itself
    assert all(RANGES[k][0] <= p[k] <= RANGES[k][1] for p in poll.points for k in p)
    # the incumbent moved to a poll: polling back from it would repeat the start
    moved = FakeTrial(1, poll.points[0], 0.5, True, {polish.STEP_ATTRIBUTE: poll.step,
                                                     polish.ROUND_ATTRIBUTE: 0})  # fmt: skip
    again = polish.next_round([start, moved], moved, TUNABLES, RANGES, RANGES)
    units = [_units(p) for p in again.points]
    assert all(max(abs(u - v) for u, v in zip(x, _units(start.params), strict=True)) > 1e-9
               for x in units)  # fmt: skip
    assert polish.next_round([], None, TUNABLES, RANGES, RANGES) is None  # nothing feasible


def test_the_unit_scale_round_trips():
    for value, (low, high), log in [(37.0, (1.0, 1000.0), True), (0.7, (0.0, 2.0), False)]:
        u = polish.to_unit(value, low, high, log)
        assert 0 < u < 1 and math.isclose(polish.from_unit(u, low, high, log), value)


def test_a_polished_study_converges_says_so_and_resumes_to_the_trials_that_ran_through(tmp_path):
    settings = TuneSettings(law="adrc", trials=6, seeds=1, sampler_seed=3, workers=1, polish=60)
    through = tune(CONFIGS / "case1.yaml", settings, tmp_path / "through", QUICK, progress=False)
    entry = through["polish"]
    assert entry["started"] and entry["trials"] == through["trials_complete"] - 6
    assert entry["converged"] and entry["next_step"] < polish.MIN_STEP
    # polish moved the best past the sampler's (on these short runs it does)
    curve = through["convergence_curve"]
    assert curve[-1] <= curve[5]
    out = tmp_path / "resumed"
    tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False, stop_after=12)
    resumed = tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    assert resumed["convergence_curve"] == curve
    assert json.loads((out / "study.json").read_text())["polish"] == entry


def test_polish_settings_are_checked():
    for bad in (TuneSettings(law="adrc", polish=-1),
                TuneSettings(law="adrc", polish=5, objective="front"),
                TuneSettings(law="slotine_li", polish=5, hand_family=True)):  # fmt: skip
        with pytest.raises(InputError, match="--polish"):
            bad.check()


def test_each_rounds_directions_are_orthonormal_and_the_same_on_every_call():
    import numpy as np

    assert polish.directions(3, 0) == np.eye(3).tolist()
    for index in (1, 2, 7):
        basis = np.array(polish.directions(5, index))
        assert np.allclose(basis @ basis.T, np.eye(5), atol=1e-12)
        assert basis.tolist() == polish.directions(5, index)
    assert polish.directions(5, 1) != polish.directions(5, 2)


def test_a_tuning_plans_polish_reaches_every_study_per_parameter_and_4x_in_its_yardstick(
    tmp_path, monkeypatch
):
    import robtrack.comparison as comparison
    from robtrack.comparison import Condition, TuningPlan, tune_every_law, yardstick_plans

    plan = TuningPlan(5, 1, (Condition("ideal", (1.0,)),), (300.0,), polish_per_parameter=3)
    asked = {}

    def record(arguments, pool):
        asked[arguments[1].law] = arguments[1]
        return {}

    monkeypatch.setattr(comparison, "_tune_or_retune", record)
    tune_every_law(CONFIGS, tmp_path, plan, [], workers=1, progress=False)
    for law, settings in asked.items():
        assert settings.polish == 3 * comparison._parameters(CONFIGS / "case1.yaml", law)
    tune_every_law(CONFIGS, tmp_path, plan, [], workers=1, progress=False, hand_family=True)
    assert all(settings.polish == 0 for settings in asked.values())  # a family is not polished
    assert yardstick_plans(plan)["4x"].polish_per_parameter == 12


def test_the_reports_tuning_table_says_how_far_a_studys_compass_search_went():
    from robtrack.report.sections import _tuning_table

    polished = {"rounds": 1, "trials": 4, "next_step": 0.03125, "converged": False}
    study = {"best": {"values": [0.01], "overrides": {"controller.kp": [1.0, 2.0]}},
             "trials_feasible": 9, "trials_complete": 12, "convergence": {"converged": False},
             "limited_by_range": {}, "polish": polished}  # fmt: skip
    lines: list[str] = []
    _tuning_table("ideal", {"pd@150": study}, lines)
    assert "| pd@150 | 9 of 12 | 0.01 | no (compass search: 1 round, 4 trials, next step " \
           "0.0312) |" in "\n".join(lines)  # fmt: skip
    study["polish"] = None  # a study without compass search: the rule's verdict alone
    lines = []
    _tuning_table("ideal", {"pd@150": study}, lines)
    assert "| pd@150 | 9 of 12 | 0.01 | no | no |" in "\n".join(lines)
