"""The generated C kernel (issue 30): the same traces as the numba kernel, to the bit, in every
sensing mode; the fallback to numba when a variant has no C or no compiler is found; its source
made of numbers and robtrack's own files only; its library loaded only once its digest checks.

The laws, observers and models are held to their numpy references in both statements by
tests/test_contracts.py (``BACKENDS``)."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from tests.test_sensing import case1

from robtrack.compiled import c_build, c_kernel
from robtrack.controllers import CONTROLLERS
from robtrack.errors import InputError
from robtrack.models import MODELS
from robtrack.observers import HIGH_GAIN
from robtrack.sensing import IDEAL, SAMPLED, SENSED
from robtrack.simulation import build_system, kernel_variant, simulate

#: one scenario per sensing mode, each with every feature of its mode on
MODES = {
    IDEAL: {},
    SENSED: {"sensing": {"counts_per_revolution": 4096, "noise_std": 1e-4, "bias": 2e-4},
             "actuator": {"torque_limit": 60.0}},
    SAMPLED: {"sensing": {"counts_per_revolution": 4096, "noise_std": 1e-4},
              "control": {"period": 1e-3, "delay": 1},
              "actuator": {"torque_limit": 60.0, "rate_limit": 5e4}},
}  # fmt: skip
TRACE_FIELDS = ("time", "q", "dq", "q_d", "e_hat", "de_hat", "tau", "omega", "sigma", "estimate")


@pytest.mark.parametrize("mode", sorted(MODES))
def test_the_generated_kernel_gives_the_numba_kernels_trace_to_the_bit(mode, monkeypatch):
    scenario = case1(t_final=1.0, record_dt=1e-3, **MODES[mode])
    assert kernel_variant(build_system(scenario))[5] == mode
    generated = simulate(scenario).trace
    monkeypatch.setenv(c_kernel.ENVIRONMENT, "numba")
    numba = simulate(scenario).trace
    assert generated.provenance["kernel"].startswith("generated C")
    assert numba.provenance["kernel"] == f"numba ({c_kernel.ENVIRONMENT}=numba)"
    for field in TRACE_FIELDS:
        np.testing.assert_array_equal(getattr(generated, field), getattr(numba, field), field)
    assert generated.diverged == numba.diverged


def test_a_diverging_run_stops_at_the_same_step_for_the_same_reason(monkeypatch):
    scenario = case1(t_final=1.0, record_dt=1e-3, simulation={"torque_bound": 30.0})
    generated = simulate(scenario)
    monkeypatch.setenv(c_kernel.ENVIRONMENT, "numba")
    numba = simulate(scenario)
    assert generated.diverged and numba.diverged
    assert (generated.steps, generated.trace.divergence_reason) == (
        numba.steps, numba.trace.divergence_reason)  # fmt: skip
    np.testing.assert_array_equal(generated.trace.tau, numba.trace.tau)


@pytest.mark.parametrize("config", ["case1.yaml", "burg1997.yaml"])  # sines; ramped sines
def test_the_runs_own_library_gives_the_desired_velocity_to_the_bit(config, monkeypatch):
    """The summary's q̇_d comes from the run's generated C (no numba in a sweep's worker): the
    same bits as the numba statement, so the summaries of both kernels agree."""
    from tests.conftest import CONFIGS

    from robtrack import load_scenario
    from robtrack.experiment import run_summary
    from robtrack.signals import evaluate_trajectory

    scenario = load_scenario(CONFIGS / config, ["simulation.t_final=1"])
    generated = simulate(scenario)
    assert generated.desired_velocity is not None
    _, expected, _ = evaluate_trajectory(generated.system.trajectory, generated.trace.time)
    np.testing.assert_array_equal(generated.desired_velocity, expected)
    if config != "case1.yaml":  # one numba kernel suffices (the suite compiles case 1's)
        return
    monkeypatch.setenv(c_kernel.ENVIRONMENT, "numba")
    numba = simulate(scenario)
    assert numba.desired_velocity is None
    ignored = ("wall_time_s", "provenance")
    summaries = [{k: v for k, v in run_summary(r, scenario).items() if k not in ignored}
                 for r in (generated, numba)]  # fmt: skip
    assert repr(summaries[0]) == repr(summaries[1])


def test_without_a_compiler_robtrack_warns_once_and_runs_the_numba_kernel(monkeypatch):
    scenario = case1(t_final=0.2, record_dt=1e-3)
    expected = simulate(scenario).trace
    monkeypatch.setattr(c_kernel, "_LOADED", {})
    monkeypatch.setattr(c_kernel, "_WARNED", set())
    monkeypatch.setattr(c_kernel, "_UNAVAILABLE", {})
    monkeypatch.setenv("CC", "/nonexistent/cc")
    c_build._compiler.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="running the numba kernel"):
            fallback = simulate(scenario).trace
        attempts: list[str] = []
        monkeypatch.setattr(c_build, "compile_source", lambda *a: attempts.append(a[0]))
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # once per reason
            simulate(scenario)
        assert attempts == []  # and no second compile: a sweep's runs do not retry it
    finally:
        c_build._compiler.cache_clear()
    assert fallback.provenance["kernel"].startswith("numba (generated C unavailable")
    np.testing.assert_array_equal(fallback.q, expected.q)


def test_a_variant_without_a_c_statement_runs_in_numba():
    chain_id = MODELS["serial_chain"].model_id
    variant = (2, 22, chain_id, HIGH_GAIN, CONTROLLERS["theorem1"].kind, IDEAL)
    assert c_kernel.variant_source(variant) is None
    assert c_kernel.load(variant) is None
    # the serial chain read at run time (its generic id) holds a loop the translator refuses,
    # named with its line
    assert "not translated to C: robtrack.models.serial_chain." in c_kernel.describe(variant)


def test_the_c_loop_states_the_numba_kernels_tableau_and_divergence_codes():
    from robtrack.compiled.kernel import DIVERGENCE_REASONS, TABLEAU

    assert TABLEAU == c_kernel.STATED_TABLEAU
    assert DIVERGENCE_REASONS == c_kernel.STATED_REASONS


def test_an_unknown_backend_is_refused_by_name(monkeypatch):
    monkeypatch.setenv(c_kernel.ENVIRONMENT, "fortran")
    with pytest.raises(InputError, match=c_kernel.ENVIRONMENT):
        c_kernel.enabled()


@pytest.mark.parametrize("law", sorted(CONTROLLERS))
def test_every_registered_law_translates_and_its_source_is_numbers_and_translations(law):
    spec = CONTROLLERS[law]
    variant = (2, 3, MODELS["planar2"].model_id, HIGH_GAIN, spec.kind, IDEAL)
    source = c_kernel.variant_source(variant)
    assert source is not None, c_kernel._UNTRANSLATED.get(variant)
    header = source.split("\n\n", 1)[0].splitlines()[1:]
    assert header and all(re.fullmatch(r"#define [A-Z0-9_]+ ([0-9]+|[a-z0-9_]+)", line)
                          for line in header)  # fmt: skip
    law_function = next(line.split()[2] for line in header
                        if line.startswith("#define CONTROL_LAW"))  # fmt: skip
    assert law_function.endswith(f"_{spec.law}")
    # the law's C is its numba statement translated: named by the Python function it came from
    module = spec.module if "." in spec.module else f"robtrack.controllers.{spec.module}"
    assert f"/* {module}.{spec.law} */\nRT_INLINE void {law_function}(" in source


def test_a_damaged_kernel_library_is_rebuilt_never_loaded(monkeypatch):
    variant = (2, 3, MODELS["planar2"].model_id, HIGH_GAIN, CONTROLLERS["pd"].kind, IDEAL)
    path = c_kernel.load(variant).path
    monkeypatch.setattr(c_kernel, "_LOADED", {})
    # a new file under the name (as an attacker would leave it): the loaded mapping keeps its own
    foreign = path.with_name("foreign.tmp")
    foreign.write_bytes(b"\x7fELF not robtrack's")
    foreign.replace(path)
    with pytest.warns(RuntimeWarning, match="digest does not check"):
        rebuilt = c_kernel.load(variant)
    assert rebuilt is not None and rebuilt.path == path
    assert path.read_bytes()[:4] == b"\x7fELF" and len(path.read_bytes()) > 1000
