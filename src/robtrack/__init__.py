"""robtrack: robust adaptive output-feedback tracking of robot manipulators with friction and
switching loads, without velocity measurement — reproduce, check and extend the paper.

The public API is imported lazily so that ``robtrack --help`` stays fast:

>>> import robtrack
>>> scenario = robtrack.load_scenario("configs/case1.yaml", ["simulation.t_final=2"])
>>> result = robtrack.simulate(scenario)             # doctest: +SKIP
>>> robtrack.summarize(result)["max_abs_error_final"]  # doctest: +SKIP
>>> result.trace.to_pandas().head()                  # doctest: +SKIP
>>> arm = robtrack.load_scenario("configs/puma560.yaml")   # any serial arm: docs/robots.md
>>> arm.robot.chain.n
6

``dir(robtrack)`` lists the API: :func:`load_scenario`, :func:`scenario_from_dict`,
:func:`simulate`, :func:`build_system`, :func:`summarize`, :func:`summarize_runs` (many runs
in one compiled call, summaries computed there), :func:`run_scenario`,
:func:`read_trace`, :func:`load_trace`, :func:`write_trace`, :class:`Scenario`,
:class:`SimulationResult`, :class:`Trace`, :class:`InputError`.
"""

from __future__ import annotations

import importlib
from typing import Any

from robtrack.compiled import _generated

__version__ = "0.1.0"

# the compiled dispatch and offset modules are rendered from the registries at first import
# (robtrack.compiled._generated): a build output in the cache folder, never a committed file
_generated.install()

_EXPORTS = {
    "load_scenario": "robtrack.scenario",
    "scenario_from_dict": "robtrack.scenario",
    "Scenario": "robtrack.scenario",
    "simulate": "robtrack.simulation",
    "build_system": "robtrack.simulation",
    "SimulationResult": "robtrack.simulation",
    "Trace": "robtrack.trace",
    "summarize": "robtrack.metrics",
    "summarize_runs": "robtrack.evaluation",
    "run_scenario": "robtrack.experiment",
    "read_trace": "robtrack.io",
    "load_trace": "robtrack.io",
    "write_trace": "robtrack.io",
    "InputError": "robtrack.errors",
}

__all__ = ["__version__", *_EXPORTS]


def __dir__() -> list[str]:
    # the lazily imported API is part of the module, so dir() and tab completion show it
    return sorted({name for name in globals() if name.startswith("__")} | set(__all__))


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'robtrack' has no attribute {name!r}")
