"""Code generated from robtrack's tables, so that numba sees plain, cacheable source files.

numba caches a compiled function by its source file, and folds branches and offsets only when
they are written out; a registry in Python cannot be looped over inside compiled code. So the
compiled pieces that follow a table are generated from it into ordinary modules, and
``tests/test_layout.py`` fails while a generated module differs from what its table gives:

- :mod:`robtrack._scratch` from :data:`robtrack.segments.SCRATCH` (the scratch offsets);
- :mod:`robtrack._model_dispatch` from :data:`robtrack.models.MODELS` (the model dispatch).

``python scripts/generate.py`` rewrites both.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
#: what the generated dispatch raises for an id it was not generated for
UNKNOWN_ID = "unknown model id in the compiled dispatch"

#: the model interface's compiled functions: name → (arguments after model_id, what it computes)
MODEL_FUNCTIONS = {
    "inertia": ("w, q, theta, out, n, aux", "M(q) [kg·m²] into w[out : out + n²]"),
    "coriolis": ("w, q, dq, theta, out, n, aux", "C(q, q̇) [kg·m²/s] into w[out : out + n²]"),
    "gravity": ("w, q, theta, out, n, aux", "G(q) [N·m] into w[out : out + n]"),
    "regressor": (
        "w, q, dq, ddq, out, n, row_stride, aux",
        "Y(q, q̇, q̈)'s m columns into rows of row_stride at w[out]",
    ),
}


def model_dispatch_source() -> str:
    """The text of :mod:`robtrack._model_dispatch`, generated from the model registry."""
    from robtrack.models import MODELS

    specs = sorted(MODELS.values(), key=lambda spec: spec.model_id)
    modules = sorted({spec.module.__name__.rsplit(".", 1)[-1] for spec in specs})
    lines = [
        '"""The compiled model dispatch: GENERATED from robtrack.models.MODELS by',
        "``python scripts/generate.py``. Do not edit; register the model and regenerate.",
        "",
        "Each function takes the model id first; an id that is not registered stops with an error",
        "instead of running another model's physics.",
        '"""',
        "",
        "from __future__ import annotations",
        "",
        "from robtrack._jit import jit",
        f"from robtrack.models import {', '.join(modules)}",
        "",
        "#: the registered ids and names this dispatch was generated for",
        "COMPILED_IDS = {" + ", ".join(f'{s.model_id}: "{s.name}"' for s in specs) + "}",
    ]
    for function, (arguments, computes) in MODEL_FUNCTIONS.items():
        lines += ["", "", "@jit", f"def {function}(model_id, {arguments}):",
                  f'    """{computes}, for the model with this id."""']  # fmt: skip
        for i, spec in enumerate(specs):
            keyword = "if" if i == 0 else "elif"
            module = spec.module.__name__.rsplit(".", 1)[-1]
            lines += [f"    {keyword} model_id == {spec.model_id}:  # {spec.name}",
                      f"        {module}.{function}({arguments})"]  # fmt: skip
        lines += ["    else:", f'        raise ValueError("{UNKNOWN_ID}")']
    return "\n".join(lines) + "\n"


def generated_modules() -> dict[Path, Callable[[], str]]:
    """Each generated module's path and the function that writes its text."""
    from robtrack.segments import scratch_source

    return {
        _PACKAGE / "_scratch.py": scratch_source,
        _PACKAGE / "_model_dispatch.py": model_dispatch_source,
    }
