"""The numba-to-C translator (robtrack.compiled.c_translate): Python's semantics kept where C's
differ,
refusals named, and one statement per law in fact: in a scratch copy of the package, a reordered
index tuple is a no-op in C as in numba, and an edit of the numba law changes the C run."""

from __future__ import annotations

import ctypes
import importlib.util
import itertools
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from tests.conftest import ROOT

from robtrack.compiled import c_build, c_translate
from robtrack.compiled.c_translate import F64, I64, UntranslatableError

STATEMENTS = """
import math

from robtrack.compiled._jit import jit

SCALE = 1.5
(FIRST, SECOND) = range(2)


@jit
def pair(a, i):
    return a * i, a - i


@jit
def clipped(value, limit):
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@jit
def mixed(a, b, i, j):
    acc = 0
    for k in range(i, -3, -2):
        acc += k % 3 + (k // 2) * a
    x = max(a, b) - min(b, a, SCALE)
    count = 0
    while acc > 10.0:
        acc = acc / 3
        count += 1
        if count > 50:
            break
    y = a / i if i != 0 else b
    z = (i // j) + (i % j) if j != 0 else SECOND
    flag = a > b and i < j or not (a == b)
    s, c2 = pair(a, i)
    _, c3 = pair(b, j)
    return (acc + x + y + z + s * c2 - c3 + (1.0 if flag else -1.0) + abs(i - j)
            + abs(a - 2 * b) + int(a * 3.7) + math.tanh(b) + clipped(a, 2.0) + clipped(i, 1.5))
"""


@pytest.fixture(scope="module")
def statements(tmp_path_factory):
    folder = tmp_path_factory.mktemp("statements")
    path = folder / "translated_statements.py"
    path.write_text(STATEMENTS)
    spec = importlib.util.spec_from_file_location("translated_statements", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_translation_keeps_pythons_semantics_bit_for_bit(statements):
    translator = c_translate._Translator()
    function = translator.function(statements.mixed, (F64, F64, I64, I64))
    text = "\n".join(f.text for f in translator.result.functions)
    source = "\n".join([
        "#include <math.h>", "#include <stdint.h>", "typedef int64_t i64;",
        "#define RT_INLINE static inline", c_translate.PRELUDE, text,
        "double probe(double a, double b, i64 i, i64 j) {",
        f"    return {function.c_name}(a, b, i, j);", "}",
    ])  # fmt: skip
    path, fd = c_build.compile_source(source, "kernels")
    library = c_build._load_verified(path, fd)
    probe = library.probe
    probe.argtypes = (ctypes.c_double, ctypes.c_double, ctypes.c_int64, ctypes.c_int64)
    probe.restype = ctypes.c_double
    floats = (0.0, -0.0, 1.25, -2.5, 7.0, 1e300, float("nan"), float("inf"))
    integers = (-7, -1, 0, 1, 4, 9)
    for a, b, i, j in itertools.product(floats, floats[:6], integers, integers):
        expected = statements.mixed(a, b, i, j)
        got = probe(a, b, i, j)
        same = np.float64(expected).tobytes() == np.float64(got).tobytes()
        assert same or (np.isnan(expected) and np.isnan(got)), (a, b, i, j, expected, got)


@pytest.mark.parametrize("body, construct", [
    ("return a ** 2", "Pow"),
    ("return [a][0]", "subscript of an expression"),
    ("x = [a]\n    return a", "List"),
    ("raise ValueError('x')", "Raise"),
    ("for k in [1, 2]:\n        a += k\n    return a", "range"),
    ("with open('x'):\n        pass\n    return a", "With"),
])  # fmt: skip
def test_a_construct_outside_the_subset_is_refused_by_name_and_line(tmp_path, body, construct):
    path = tmp_path / "refused_statement.py"
    path.write_text("from robtrack.compiled._jit import jit\n\n\n@jit\ndef law(a, i):\n    "
                    + textwrap.dedent(body) + "\n")  # fmt: skip
    spec = importlib.util.spec_from_file_location("refused_statement", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    expected = rf"refused_statement\.law \(line 6\): .*{construct}"
    with pytest.raises(UntranslatableError, match=expected):
        c_translate._Translator().function(module.law, (F64, I64))


def test_every_registered_statement_translates():
    """The shipped laws, observers and models (and a plug-in's, were one registered) translate,
    so C runs them; only the serial chain's generic model (read at run time) is refused."""
    from robtrack.compiled import _controller_dispatch, _model_dispatch, _observer_dispatch
    from robtrack.models import MODELS

    generic = {s.model_id for s in MODELS.values() if s.described}
    for table in (_controller_dispatch.CONTROL_LAW, _observer_dispatch.VELOCITY_ESTIMATE,
                  _observer_dispatch.OBSERVER_RHS, _observer_dispatch.OBSERVER_SAMPLE,
                  *(getattr(_model_dispatch, t) for t in c_translate_model_tables())):  # fmt: skip
        for key, function in table.items():
            why = c_translate.translatable(function)
            if table is not _controller_dispatch.CONTROL_LAW and key in generic:
                continue
            assert why is None, why


def c_translate_model_tables():
    from robtrack.compiled.c_kernel import MODEL_ROLES

    return MODEL_ROLES.values()


SCRATCH_RUN = """
import json, sys
import numpy as np
import robtrack
from robtrack.controllers.evaluate import evaluate_control_law
from robtrack.scenario import load_scenario
from robtrack.simulation import build_system

scenario = load_scenario(sys.argv[1], ["simulation.t_final=1.0", "output.plots=false"])
result = robtrack.simulate(scenario)
system = build_system(scenario)
rng = np.random.default_rng(4)
laws = []
for _ in range(3 if sys.argv[2] == "probe" else 0):
    args = [float(rng.uniform(0, 2))] + [rng.normal(size=2) for _ in range(6)] + [1.3]
    laws.append([evaluate_control_law(system.plant, system.controller, *args, backend=b)
                 for b in ("numba", "c")])
same = all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in laws)
print(json.dumps({"q": result.trace.q[-1].tolist(), "kernel": result.trace.provenance["kernel"],
                  "backends_equal": same}))
"""


@pytest.mark.slow
def test_a_reordered_declaration_is_a_no_op_and_an_edit_changes_both_backends(tmp_path):
    """issue 40's two silent failures, in a scratch copy of the package: the index tuple of the
    paper's law reordered (build_params and the law follow by name, so numba's numbers cannot
    move) gives the default C run's numbers to the bit; the numba law edited (δ and υ swapped
    where the law reads them) changes the C run, and the C law equals the numba law at random
    points."""

    def scratch(name: str, edit, probe: bool = False) -> dict:
        copy = tmp_path / name
        shutil.copytree(ROOT / "src", copy / "src",
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))  # fmt: skip
        law = copy / "src" / "robtrack" / "controllers" / "paper.py"
        law.write_text(edit(law.read_text(encoding="utf-8")), encoding="utf-8")
        env = {**os.environ, "PYTHONPATH": str(copy / "src"),
               "ROBTRACK_CACHE_DIR": str(tmp_path / "cache")}  # fmt: skip
        env.pop("ROBTRACK_KERNEL", None)
        command = [sys.executable, "-c", SCRATCH_RUN, str(ROOT / "configs/case1.yaml"),
                   "probe" if probe else "run"]  # fmt: skip
        ran = subprocess.run(command, capture_output=True, text=True, env=env, timeout=900)
        assert ran.returncode == 0, ran.stderr[-3000:]
        return json.loads(ran.stdout.strip().splitlines()[-1])

    declared = "(GAMMA, DELTA, UPSILON, LINEAR_GAIN, DELTA0,"
    import robtrack
    from robtrack.scenario import load_scenario

    scenario = load_scenario(ROOT / "configs" / "case1.yaml",
                             ["simulation.t_final=1.0", "output.plots=false"])  # fmt: skip
    run = robtrack.simulate(scenario)
    original = {"q": run.trace.q[-1].tolist(), "kernel": run.trace.provenance["kernel"],
                "backends_equal": True}  # fmt: skip
    reordered = scratch("reordered", lambda text: text.replace(
        declared, "(GAMMA, UPSILON, DELTA, LINEAR_GAIN, DELTA0,"))  # fmt: skip
    edited = scratch("edited", lambda text: re.sub(
        r"par\[prm \+ DELTA\] \* math\.exp\(-par\[prm \+ UPSILON\]",
        "par[prm + UPSILON] * math.exp(-par[prm + DELTA]", text), probe=True)  # fmt: skip
    for run in (original, reordered, edited):
        assert run["kernel"].startswith("generated C"), run["kernel"]
        assert run["backends_equal"]
    assert reordered["q"] == original["q"]
    assert edited["q"] != original["q"]


def test_every_engine_function_a_statement_may_call_is_stated_in_csrc_with_its_arguments():
    """The interface between the translated statements and the engine's hand-written C: each
    engine function is defined in csrc/ (or is a model role the kernel defines), taking the
    Python parameters less the variant's constants, and returning what the table says."""
    import inspect
    from importlib import resources

    text = "\n".join(
        resources.files("robtrack.compiled").joinpath("csrc", name).read_text(encoding="utf-8")
        for name in ("common.c", "model.c")
    )
    for function, stated in c_translate.engine_functions().values():
        python = list(inspect.signature(getattr(function, "py_func", function)).parameters)
        kept = [p for p in python if p not in stated.dropped]
        if stated.c_name.startswith("MODEL_"):  # a role: the model's translated function
            continue
        match = re.search(rf"RT_INLINE (\w+) {stated.c_name}\(([^)]*)\)", text)
        assert match, stated.c_name
        arguments = [a for a in match.group(2).replace("\n", " ").split(",") if a.strip()]
        assert len(arguments) == len(kept), (stated.c_name, arguments, kept)
        assert match.group(1) == (stated.returns or "void"), stated.c_name
