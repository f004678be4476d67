"""Compass search about a study's best trial: the last phase of a tuning, the one that converges.

A sampler (TPE, CMA-ES) explores well and closes in slowly. On these laws the error keeps falling
as the gains rise until a torque or variation budget binds, so the optimum lies on the edge of
the feasible set, where a sampler's draws land on either side of it for a long time: 4× the
trials still improved the training error by 1.3–3.3× (docs/results.md, session 18).

Compass search (Kolda, Lewis & Torczon, "Optimization by direct search", SIAM Review 45(3),
2003, section 3) polls the incumbent ± a step along each of d directions, on the parameters'
scales (log or linear) in units of their ranges. A round whose best feasible poll improves on
the incumbent moves there and keeps its step; a round that does not halves it. The search has
converged when the step falls below :data:`MIN_STEP`. An infeasible poll (a budget broken, a
run lost, a horizon not reached) is simply not an improvement, so the search never leaves the
feasible set. Along the coordinate axes alone it can stall on the edge of that set, where the
way down runs across the axes (Kolda et al., section 3.6); so, as OrthoMADS does (Abramson,
Audet, Dennis & Le Digabel, SIAM J. Optim. 20(2), 2009), each round after the first polls
along an orthonormal basis of its own, here drawn from numpy's ``SeedSequence([round])``. A
round's polls are independent trials, run in parallel.

Everything here is a pure function of the study's completed trials, so a resumed study polls
exactly what the uninterrupted one did. Imports nothing heavy (numpy only when a round draws
its directions).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

#: the first round's step, as a fraction of each parameter's range on its scale (a 3-decade log
#: range: 0.19 decades, a factor 1.5)
START_STEP = 1.0 / 16.0
#: converged once the step is below this fraction of each range (a 3-decade range: 0.012
#: decades, 2.7 %): four halvings after :data:`START_STEP`
MIN_STEP = 1.0 / 256.0
#: the user attributes of a polish trial: its round's step and the round's index
STEP_ATTRIBUTE = "polish_step"
ROUND_ATTRIBUTE = "polish_round"
#: two points closer than this on every parameter's unit scale are the same point (a point
#: polled again after the incumbent moved, up to the round-off of its scale's map)
SAME_POINT = 1e-9


def to_unit(value: float, low: float, high: float, log: bool) -> float:
    """``value`` on its range's unit scale: 0 at ``low``, 1 at ``high`` (log10 if ``log``)."""
    if log:
        return (math.log10(value) - math.log10(low)) / (math.log10(high) - math.log10(low))
    return (value - low) / (high - low)


def from_unit(u: float, low: float, high: float, log: bool) -> float:
    """The inverse of :func:`to_unit`."""
    if log:
        return 10.0 ** (math.log10(low) + u * (math.log10(high) - math.log10(low)))
    return low + u * (high - low)


@dataclass(frozen=True)
class PollRound:
    """One round of compass search: the points to try about the incumbent ``center`` (a trial
    number) at ``step``, the ``index``-th round of the study."""

    index: int
    step: float
    center: int
    points: list[dict[str, float]]


@dataclass(frozen=True)
class PolishState:
    """Where a study's compass search stands: rounds run, polish trials told, the step the
    next round would use, and whether that step is below :data:`MIN_STEP` (converged)."""

    rounds: int
    trials: int
    next_step: float
    converged: bool


def _polish_trials(complete: Sequence[Any]) -> list[Any]:
    return [t for t in complete if STEP_ATTRIBUTE in t.user_attrs]


def state(complete: Sequence[Any], best: Any) -> PolishState:
    """The compass search's state after ``complete`` (the study's completed trials, by number),
    whose best feasible trial is ``best``: the last round's step, kept if that round holds the
    best trial (it moved the incumbent), else halved."""
    polished = _polish_trials(complete)
    if not polished:
        return PolishState(0, 0, START_STEP, False)
    last = max(int(t.user_attrs[ROUND_ATTRIBUTE]) for t in polished)
    in_last = [t for t in polished if int(t.user_attrs[ROUND_ATTRIBUTE]) == last]
    step = float(in_last[0].user_attrs[STEP_ATTRIBUTE])
    moved = best is not None and any(t.number == best.number for t in in_last)
    following = step if moved else step / 2.0
    return PolishState(last + 1, len(polished), following, following < MIN_STEP)


def next_round(complete: Sequence[Any], best: Any, tunables: Mapping[str, Any],
               scale: Mapping[str, tuple[float, float]],
               allowed: Mapping[str, tuple[float, float]]) -> PollRound | None:  # fmt: skip
    """The next round's polls about ``best`` (None: no feasible trial to start from, or the
    search converged). ``tunables``: parameter name → its :class:`robtrack.tunable.Tunable`
    (its scale); ``scale``: the ranges that define a step (the study's own); ``allowed``: the
    ranges the polls must lie in (the study's, or as its widening has pushed them). A poll
    that lands where a completed trial was, or is clipped back onto the incumbent, is not run;
    a round with nothing to run halves its step at once."""
    if best is None:
        return None
    now = state(complete, best)
    step, index = now.next_step, now.rounds
    names = sorted(best.params)
    tried = [_unit_point(t.params, tunables, scale, names) for t in complete]
    center = _unit_point(best.params, tunables, scale, names)
    bounds = [sorted(to_unit(v, *scale[name], tunables[name].log) for v in allowed[name])
              for name in names]  # fmt: skip
    basis = directions(len(names), index)
    while step >= MIN_STEP:
        points = []
        for direction in basis:
            for sign in (1.0, -1.0):
                polled = [
                    min(max(c + sign * step * e, low), high)
                    for c, e, (low, high) in zip(center, direction, bounds, strict=True)
                ]
                if any(_same(polled, other) for other in tried):
                    continue  # the incumbent itself (clipped back) or a point already run
                points.append({name: _clipped(from_unit(u, *scale[name], tunables[name].log),
                                              allowed[name])
                               for name, u in zip(names, polled, strict=True)})  # fmt: skip
                tried.append(polled)
        if points:
            return PollRound(index, step, best.number, points)
        step /= 2.0
    return None


def directions(d: int, index: int) -> list[list[float]]:
    """Round ``index``'s d poll directions (unit vectors, orthonormal): the coordinate axes for
    the first round, then the columns of a random orthogonal matrix seeded by the round (the
    QR factor of a standard normal matrix, its columns' signs fixed by R's diagonal)."""
    if index == 0:
        return [[1.0 if i == k else 0.0 for i in range(d)] for k in range(d)]
    import numpy as np

    rng = np.random.default_rng(np.random.SeedSequence([index]))
    q, r = np.linalg.qr(rng.standard_normal((d, d)))
    q = q * np.sign(np.diag(r))
    return [[float(v) for v in q[:, k]] for k in range(d)]


def _clipped(value: float, bounds: tuple[float, float]) -> float:
    # the unit map's round-off must not put a poll a hair outside its range
    return min(max(value, bounds[0]), bounds[1])


def _unit_point(params: Mapping[str, float], tunables: Mapping[str, Any],
                scale: Mapping[str, tuple[float, float]],
                names: Sequence[str]) -> list[float]:  # fmt: skip
    return [to_unit(float(params[name]), *scale[name], tunables[name].log) if name in params
            else math.nan for name in names]  # fmt: skip


def _same(a: Sequence[float], b: Sequence[float]) -> bool:
    return all(abs(x - y) <= SAME_POINT for x, y in zip(a, b, strict=True))


def summary(complete: Sequence[Any], best: Any, budget: int, converged: bool) -> dict[str, Any]:
    """study.json's ``polish`` entry: the rule, the rounds and trials spent, the next step, and
    whether the search ``converged`` (else it stopped at its ``budget`` of trials, or had no
    feasible trial to start from)."""
    now = state(complete, best)
    return {
        "rule": (
            f"compass search about the best feasible trial, steps from {START_STEP:g} of each "
            "range on its scale, halved after a round without improvement; converged below "
            f"{MIN_STEP:g}"
        ),
        "budget": budget,
        "rounds": now.rounds,
        "trials": now.trials,
        "next_step": now.next_step,
        "converged": converged,
        "started": best is not None,
    }
