"""The serial chains' generated C (robtrack.compiled.chain_code) against the generic compiled model.

pinocchio checks both code paths in tests/test_serial_chain.py and tests/test_contracts.py;
here: the tracer's folding, agreement of the two paths on chains with every joint kind and axis
(prismatic joints, unaligned axes, payloads), the switch and the fallback without a compiler,
the cache, and a whole closed loop run both ways.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tests.test_serial_chain import CHAIN_ID, CHAINS, FLANGE_LOAD

from robtrack.chain import load_chain, resolve_description
from robtrack.compiled import chain_code, dynamics
from robtrack.errors import InputError
from robtrack.models import MODELS


def _unaligned(chain):
    """The chain with every joint's axis tilted off the coordinate axes."""
    rng = np.random.default_rng(7)
    joints = []
    for joint in chain.joints:
        axis = joint.axis + 0.3 * rng.normal(size=3)
        joints.append(dataclasses.replace(joint, axis=axis / np.linalg.norm(axis)))
    return dataclasses.replace(chain, joints=tuple(joints), name="unaligned")


CODE_CHAINS = {
    **CHAINS,
    "planar2": load_chain(resolve_description("planar2")),
    "unaligned": _unaligned(CHAINS["random_standard"]),
}


def test_the_tracer_folds_constants_and_shares_subexpressions():
    tracer = chain_code._Tracer()
    x, y = tracer.input("q", 0), tracer.input("q", 1)
    assert 0.0 * x == 0.0 and x * 1.0 is x and x + 0.0 is x and 0.0 - x is -x
    assert (x * y) is (y * x)  # one statement for both orders
    assert (x + -y).name == (x - y).name  # a + (−b) is a − b
    assert (2.0 * 3.0 + x).name == "t4"
    assert tracer.lines == ["const double t0 = -q[0];", "const double t1 = q[0] * q[1];",
                            "const double t2 = -q[1];", "const double t3 = q[0] - q[1];",
                            "const double t4 = 6.0 + q[0];"]  # fmt: skip


def _paths(chain):
    return chain.model_data(), chain.model_data(chain_code.load(chain).addresses)


vector = st.floats(-2.5, 2.5, allow_nan=False)


@pytest.mark.parametrize("name", sorted(CODE_CHAINS))
@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_generated_code_equals_the_generic_model(name, data):
    chain = CODE_CHAINS[name]
    n = chain.n
    q, dq, ddq, y = (np.array(data.draw(st.lists(vector, min_size=n, max_size=n)))
                     for _ in range(4))  # fmt: skip
    theta = chain.theta(FLANGE_LOAD if data.draw(st.booleans()) else None)
    generic, generated = _paths(chain)

    def close(a, b):
        scale = max(1.0, np.abs(a).max())
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * scale)

    for function, args in [(dynamics.mass_matrix, (q, theta)),
                           (dynamics.gravity_vector, (q, theta)),
                           (dynamics.velocity_torque, (q, dq, theta)),
                           (dynamics.coriolis_matrix, (q, dq, theta)),
                           (dynamics.regressor_matrix, (q, dq, ddq, chain.n_theta))]:  # fmt: skip
        close(function(CHAIN_ID, *args, model_data=generic),
              function(CHAIN_ID, *args, model_data=generated))  # fmt: skip
    for a, b in zip(dynamics.regressor_products(CHAIN_ID, q, dq, ddq, y, chain.n_theta, generic),
                    dynamics.regressor_products(CHAIN_ID, q, dq, ddq, y, chain.n_theta,
                                                generated), strict=True):  # fmt: skip
        close(a, b)
    M = dynamics.mass_matrix(CHAIN_ID, q, theta, generated)
    assert np.array_equal(M, M.T)


def test_a_rotation_by_90_degrees_is_exact_in_the_generated_code(monkeypatch):
    # the PUMA's DH twists are ±90°: cos(π/2) = 6e-17 in floating point, taken as 0, which
    # folds away a third of M's statements
    source = chain_code.generate_source(CHAINS["puma560"])
    assert "6.123233995736766e-17" not in source
    monkeypatch.setattr(chain_code, "SNAP", -1.0)
    unsnapped = chain_code.generate_source(CHAINS["puma560"])
    assert "6.123233995736766e-17" in unsnapped

    def inertia_lines(text):
        start = text.index("void rt_inertia")
        return text[start : text.index("void rt_", start + 1)].count("\n")

    assert inertia_lines(source) < 0.8 * inertia_lines(unsnapped)


def test_the_environment_turns_generated_code_off(monkeypatch):
    chain = CHAINS["puma560"]
    monkeypatch.setenv(chain_code.ENVIRONMENT, "numba")
    assert chain_code.addresses(chain) is None
    assert "numba" in chain_code.describe(chain)
    monkeypatch.setenv(chain_code.ENVIRONMENT, "fortran")
    with pytest.raises(InputError, match="ROBTRACK_CHAIN_CODE='fortran'"):
        chain_code.addresses(chain)


def test_without_a_compiler_the_generic_model_runs_with_a_warning(monkeypatch, tmp_path):
    chain = CODE_CHAINS["unaligned"]
    monkeypatch.setenv("CC", str(tmp_path / "no-such-gcc"))
    monkeypatch.setenv("ROBTRACK_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(chain_code, "_LOADED", {})
    monkeypatch.setattr(chain_code, "_WARNED", set())
    chain_code._compiler.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="generated C unavailable"):
            assert chain_code.addresses(chain) is None
        assert "no C compiler" in chain_code.describe(chain)
    finally:
        chain_code._compiler.cache_clear()


def test_the_compiled_library_is_cached_by_its_source(monkeypatch, tmp_path):
    monkeypatch.setenv("ROBTRACK_CACHE_DIR", str(tmp_path))
    source = chain_code.generate_source(CODE_CHAINS["planar2"])

    def compiled(text):
        path, fd = chain_code.compile_source(text)
        os.close(fd)
        return path

    first = compiled(source)
    assert first.parent == tmp_path / "chains" and first.is_file()
    stamp = first.stat().st_mtime_ns
    assert compiled(source) == first and first.stat().st_mtime_ns == stamp
    assert compiled(source + "\n") != first
    # nothing but the libraries and their sidecars is left behind (the build folders are
    # temporary)
    suffixes = sorted(p.suffix for p in (tmp_path / "chains").iterdir())
    assert suffixes == [".json", ".json", ".so", ".so"]
    assert not os.access(tmp_path / "chains" / "chain.c", os.F_OK)


def test_the_kernel_compiles_the_generated_code_unless_it_is_off(monkeypatch):
    """The PUMA's variant holds the calls into its generated code (model id 103); with the code
    off it is the generic model's (id 3), and the run's provenance says which ran. (The generic
    variant's closed loop is compared with the generated one's in make bench: compiling it
    here would cost about 25 s.)"""
    from tests.conftest import ROOT

    from robtrack.scenario import load_scenario
    from robtrack.simulation import build_system, kernel_variant, simulate

    sc = load_scenario(ROOT / "configs" / "puma560.yaml", ["simulation.t_final=0.01"])
    system = build_system(sc)
    assert kernel_variant(system)[2] == MODELS["serial_chain"].generated_id
    assert simulate(sc, system).trace.provenance["model_code"].startswith("generated C")
    monkeypatch.setenv(chain_code.ENVIRONMENT, "numba")
    assert kernel_variant(system)[2] == MODELS["serial_chain"].model_id
    assert "ROBTRACK_CHAIN_CODE=numba" in chain_code.describe(system.plant.chain)
