"""Code generated from robtrack's tables, so that numba sees plain, cacheable source files.

numba caches a compiled function by its source file, and folds branches and offsets only when
they are written out; a registry in Python cannot be looped over inside compiled code. So the
compiled pieces that follow a table are generated from it, at first import, into the cache
folder (:mod:`robtrack.compiled._generated`): a build output, never committed, so never stale.

- ``robtrack.compiled._scratch`` from :data:`robtrack.compiled.abi.SCRATCH` (the scratch offsets);
- ``robtrack.compiled._state`` from the state tables (the closed-loop state's offsets per observer
and
  controller kind);
- ``robtrack.compiled._model_dispatch`` from :data:`robtrack.models.MODELS`;
- ``robtrack.compiled._observer_dispatch`` from :data:`robtrack.observers.OBSERVERS`;
- ``robtrack.compiled._controller_dispatch`` from :data:`robtrack.controllers.CONTROLLERS`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

if TYPE_CHECKING:
    from robtrack.compiled.abi import Segment

_PACKAGE = Path(__file__).resolve().parent
#: what a generated dispatch raises for an id it was not generated for ({}: model, observer, …)
UNKNOWN_ID = "unknown {} id in the compiled dispatch"


class Branch(NamedTuple):
    """One registry entry as a dispatch sees it."""

    kind: int
    label: str  # the registry key
    module: str  # the module's name as imported in the generated file
    function: str  # the function of that module this branch calls (for ``*``)


class Function(NamedTuple):
    """One generated dispatch function."""

    name: str
    arguments: str  # after the kind
    computes: str
    member: str  # the implementing function's name in each module ("*": the branch's own)
    #: the statements for a module without ``member`` ({module}: its name), or None: required
    fallback: str | None = None
    #: inlined into its caller by numba (so n and m stay compile-time constants in its loops)
    inline: bool = False
    #: the literal overload compiled as a function of its own, without numba's reference
    #: counting, and called; otherwise it is inlined into the caller, which types its body a
    #: second time there (a control law: 19 → 12 s of case 1's first compile, 3 % slower)
    called: bool = False


#: the model interface's compiled functions
MODEL_FUNCTIONS = (
    Function("inertia", "w, q, theta, out, n, aux", "M(q) [kg·m²] into w[out : out + n²]",
             "inertia"),
    Function("coriolis", "w, q, dq, theta, out, n, aux",
             "C(q, q̇) [kg·m²/s] into w[out : out + n²]", "coriolis"),
    Function("gravity", "w, q, theta, out, n, aux", "G(q) [N·m] into w[out : out + n]", "gravity"),
    Function("regressor", "w, q, dq, ddq, out, n, row_stride, aux",
             "Y(q, q̇, q̈)'s m columns into rows of row_stride at w[out]", "regressor"),
    # optional: a model whose C(q, q̇) costs more than C(q, q̇) q̇ (Newton–Euler) defines it
    Function("coriolis_subtract", "w, q, dq, theta, cor, rhs, n, aux",
             "w[rhs : rhs + n] −= C(q, q̇) q̇ (C may be left at w[cor])", "coriolis_subtract",
             "{module}.coriolis(w, q, dq, theta, cor, n, aux)\n"
             "subtract_product(w, cor, dq, rhs, n)"),
    # optional: a model that can apply its regressor without forming it (Newton–Euler) defines
    # it; the fallback forms W at w[W] and multiplies
    Function("regressor_projection", "w, q, dq, ddq, y, g, u, W, n, m, aux",
             "g = W(q, q̇, q̈)ᵀ y (m + 3n) and u = W g (n), W = [Y, f]", "regressor_projection",
             "{module}.regressor(w, q, dq, ddq, W, n, m + 3 * n, aux)\n"
             "friction_regressor(w, dq, W, n, m)\n"
             "project_through(w, W, y, g, u, n, m)", inline=True),
)  # fmt: skip
OBSERVER_FUNCTIONS = (
    Function("velocity_estimate", "par, prm, w, x, n, m",
             "ŝ [rad/s] into the scratch's S_HAT from the observer's states at w[x]", "velocity"),
    Function("observer_rhs", "par, prm, w, x, dx, n, m",
             "the observer states' time derivative into w[dx]", "rhs"),
    Function("observer_sample", "par, prm, w, x, n, m",
             "the states at w[x] advanced one control sample (sampled control, held e)",
             "sample"),
)  # fmt: skip
CONTROLLER_FUNCTIONS = (
    Function("control_law", "lay, par, w, t, n, m, model, load_index, x, dx",
             "τ [N·m] into the scratch's TAU and the law's state derivative into w[dx]", "*",
             called=True),
)  # fmt: skip


def check_unique_ids(registry: str, labelled: Sequence[tuple[str, int]]) -> None:
    """Refuse two entries of one registry with the same compiled id."""
    for kind in sorted({kind for _, kind in labelled}):
        sharing = [label for label, other in labelled if other == kind]
        if len(sharing) > 1:
            raise ValueError(f"{registry}: entries {', '.join(sharing)} share the id {kind}")


def literal_dispatch_lines(
    function: Function, kind_name: str, what: str, implementations: dict[int, str],
    labels: dict[int, str], runtime_branches: bool,
) -> list[str]:  # fmt: skip
    """One dispatch function over a registry, as a numba ``overload`` on the literal id.

    ``implementations`` maps each id to the function that implements it (``labels``: its
    registry key). Where the id is a compile-time constant (the kernel) a variant compiles
    that id's implementation only. Where it is not: from Python the table is looked up;
    compiled code gets an ``if``/``elif`` over every id (``runtime_branches``) or, without
    it, a typing error. An unregistered id raises instead of running another entry's code.
    """
    name, arguments = function.name, function.arguments
    how = 'jit_options={"_nrt": False}' if function.called else 'inline="always"'
    table = name.upper()
    unknown = f'UNKNOWN_ID.format("{what}")'
    lines = ["", "", f"#: {name}'s implementation for each id", f"{table} = {{",
             *[f"    {kind}: {impl},  # {labels[kind]}" for kind, impl in implementations.items()],
             "}"]  # fmt: skip
    if runtime_branches:
        lines += ["", "", "@jit", f"def _{name}_any({kind_name}, {arguments}):",
                  '    """A branch per registered id (an id known at run time)."""']  # fmt: skip
        for i, (kind, impl) in enumerate(implementations.items()):
            keyword = "if" if i == 0 else "elif"
            lines += [f"    {keyword} {kind_name} == {kind}:  # {labels[kind]}",
                      f"        {impl}({arguments})"]  # fmt: skip
        # compiled: the message as a constant (numba formats no strings)
        lines += ["    else:", f'        raise ValueError("{UNKNOWN_ID.format(what)}")']
    lines += ["", "", f"def {name}({kind_name}, {arguments}):",
              '    """For the registered entry with this id:',
              f'    {function.computes}."""',
              f"    if {kind_name} not in {table}:",
              f"        raise ValueError({unknown})",
              f"    {table}[{kind_name}]({arguments})",
              "", "", f"@overload({name}, prefer_literal=True, {how})",
              f"def _{name}_overload({kind_name}, {arguments}):",
              f"    if isinstance({kind_name}, types.IntegerLiteral):",
              f"        if {kind_name}.literal_value not in {table}:",
              f"            raise ValueError({unknown})",
              f"        chosen = {table}[{kind_name}.literal_value]",
              "",
              f"        def implementation({kind_name}, {arguments}):",
              f"            chosen({arguments})",
              "",
              "        return implementation"]  # fmt: skip
    if runtime_branches:
        lines += ["", f"    def generic({kind_name}, {arguments}):",
                  f"        _{name}_any({kind_name}, {arguments})",
                  "", "    return generic"]  # fmt: skip
    else:
        lines += [f'    raise TypeError("{name}: the {what} kind must be a compile-time constant")']
    return lines


def module_header(doc: Sequence[str], imports: Sequence[str]) -> list[str]:
    """The first lines of a generated module: its docstring lines and its imports."""
    return ['"""' + doc[0], *doc[1:], '"""', "", "from __future__ import annotations", "",
            *imports, "", ""]  # fmt: skip


def _short(module: str) -> str:
    return module.rsplit(".", 1)[-1]


def model_dispatch_source() -> str:
    """The text of :mod:`robtrack.compiled._model_dispatch`.

    Like the law dispatch, each model function is a numba ``overload`` on the model id: where
    the id is a compile-time constant (the kernel) a variant compiles its own model's code
    only (an ``if``/``elif`` over every model compiled the serial chain's Newton–Euler code into
    every variant: case 1's first compile took 46 s instead of 19); where it is not (the Python
    conveniences of :mod:`robtrack.compiled.dynamics`) the ``if``/``elif`` version runs.
    """
    from robtrack.models import MODELS

    specs = sorted(MODELS.values(), key=lambda s: s.model_id)
    generated = [s for s in specs if s.generated_id is not None]
    entries = [(s.name, s.model_id) for s in specs]
    entries += [(f"{s.name} (generated code)", s.generated_id) for s in generated]
    check_unique_ids("robtrack.models.MODELS", entries)
    # a shipped model is a module of robtrack.models; a plug-in's is imported by its full name
    # under an alias of its own
    shipped = {s.module_name for s in specs if s.module_name.startswith("robtrack.models.")}
    plugins = sorted({s.module_name for s in specs} - shipped)
    alias = {name: _short(name) for name in shipped} | {name: f"_plugin{i}" for i, name in
                                                         enumerate(plugins)}  # fmt: skip
    short = {s.model_id: alias[s.module_name] for s in specs}
    names = {s.model_id: s.name for s in specs}
    names.update({s.generated_id: f"{s.name}, generated code" for s in generated})
    modules = sorted(alias[name] for name in shipped)
    header = module_header(
        ["The compiled dispatch over robtrack.models.MODELS.", "",
         "GENERATED from the registry at first import (robtrack.compiled._generated): a",
         "build output in the cache folder, never edited. Each function takes the model id",
         "first; in compiled code with the id a compile-time constant it compiles to that model's",
         "function only, elsewhere to a branch per registered id. An id that is not",
         "registered stops with an error instead of running another entry's code."],
        ["from numba import types", "from numba.extending import overload", "",
         "from robtrack.compiled._jit import inline_jit, jit",
         "from robtrack.compiled.codegen import UNKNOWN_ID",
         f"from robtrack.models import {', '.join(modules)}",
         "from robtrack.models._shared import (\n    friction_regressor,\n"
         "    project_through,\n    subtract_product,\n)",
         *[f"import {name} as {alias[name]}" for name in plugins]],
    )  # fmt: skip
    ids = [f'    {kind}: "{name}",' for kind, name in sorted(names.items())]
    lines = [*header[:-1], "#: the registered ids and names this dispatch was generated for",
             "COMPILED_IDS = {", *ids, "}"]  # fmt: skip
    for function in MODEL_FUNCTIONS:
        arguments = function.arguments
        implementations = {}
        for spec in specs:
            module = short[spec.model_id]
            if function.fallback is None or hasattr(spec.module, function.member):
                implementations[spec.model_id] = f"{module}.{function.member}"
                continue
            name = f"_{module}_{function.name}"
            body = function.fallback.format(module=module).splitlines()
            decorator = "inline_jit" if function.inline else "jit"
            lines += ["", "", f"@{decorator}", f"def {name}({arguments}):",
                      f'    """The fallback {function.name} for {module}."""',
                      *[f"    {statement}" for statement in body]]  # fmt: skip
            implementations[spec.model_id] = name
        for spec in generated:
            own = f"{function.member}_generated"
            implementations[spec.generated_id] = (
                f"{short[spec.model_id]}.{own}" if hasattr(spec.module, own)
                else implementations[spec.model_id]
            )  # fmt: skip
        lines += literal_dispatch_lines(
            function, "model_id", "model", implementations, names, runtime_branches=True
        )
    return "\n".join(lines) + "\n"


def _registry_dispatch_source(
    registry: str, what: str, entries: Sequence[Branch], functions: Sequence[Function],
    package: str,
) -> str:  # fmt: skip
    """A dispatch module over a registry whose entries are modules of ``package``."""
    kind_name = "kind"
    check_unique_ids(registry, [(b.label, b.kind) for b in entries])
    # a shipped entry's module is a short name in ``package``; a plug-in's a full name,
    # imported under an alias of its own
    modules = sorted({b.module for b in entries if "." not in b.module})
    plugins = sorted({b.module for b in entries if "." in b.module})
    alias = {name: name for name in modules} | {name: f"_plugin{i}" for i, name in
                                                 enumerate(plugins)}  # fmt: skip
    imports = [f"from {package} import {', '.join(modules)}"] if modules else []
    imports += [f"import {name} as {alias[name]}" for name in plugins]
    header = module_header(
        [f"The compiled dispatch over {registry}.", "",
         "GENERATED from the registry at first import (robtrack.compiled._generated): a",
         "build output in the cache folder, never edited. Each function takes the",
         f"{what}'s {kind_name} first and compiles to that entry's function only (the",
         f"{kind_name} is a compile-time constant in the kernel); an unregistered {kind_name}",
         "stops with an error."],
        ["from numba import types", "from numba.extending import overload", "",
         "from robtrack.compiled.codegen import UNKNOWN_ID", *imports],
    )  # fmt: skip
    labels = {b.kind: b.label for b in entries}
    lines = [*header[:-1], "#: the registered ids and names this dispatch was generated for",
             "COMPILED_IDS = {", *[f'    {kind}: "{label}",' for kind, label in labels.items()],
             "}"]  # fmt: skip
    for function in functions:
        implementations = {
            b.kind: f"{alias[b.module]}.{b.function if function.member == '*' else function.member}"
            for b in entries
        }
        lines += literal_dispatch_lines(function, kind_name, what, implementations, labels,
                                        runtime_branches=False)  # fmt: skip
    return "\n".join(lines) + "\n"


def observer_dispatch_source() -> str:
    """The text of :mod:`robtrack.compiled._observer_dispatch`."""
    from robtrack.observers import OBSERVERS

    entries = [Branch(s.kind, name, s.module, "")
               for name, s in sorted(OBSERVERS.items(), key=lambda i: i[1].kind)]  # fmt: skip
    return _registry_dispatch_source("robtrack.observers.OBSERVERS", "observer", entries,
                                     OBSERVER_FUNCTIONS, "robtrack.observers")  # fmt: skip


def controller_dispatch_source() -> str:
    """The text of :mod:`robtrack.compiled._controller_dispatch`.

    The law is chosen when the kernel is compiled, not at run time: an ``if``/``elif`` dispatch
    typed every registered law into every variant (twice the compile time). The chosen law is
    compiled as a function of its own, without reference counting, and called (see
    :attr:`Function.called`).
    """
    from robtrack.controllers import CONTROLLERS

    entries = [Branch(spec.kind, name, spec.module, spec.law)
               for name, spec in sorted(CONTROLLERS.items(), key=lambda i: i[1].kind)]  # fmt: skip
    return _registry_dispatch_source("robtrack.controllers.CONTROLLERS", "controller", entries,
                                     CONTROLLER_FUNCTIONS, "robtrack.controllers")  # fmt: skip


def scratch_source() -> str:
    """The text of :mod:`robtrack.compiled._scratch`, generated from
    :data:`robtrack.compiled.abi.SCRATCH`."""
    from robtrack.compiled.abi import SCRATCH

    names = [s.name for s in SCRATCH]
    header = module_header(
        [
            "Scratch offsets of the compiled kernel: GENERATED from robtrack.compiled.abi.SCRATCH",
            "at first import (robtrack.compiled._generated): a build output, never edited.",
        ],
        [
            "from typing import NamedTuple",
            "",
            "from robtrack.compiled._jit import jit",
            "from robtrack.compiled.dynamics import MODEL_AUX_PER_JOINT, MODEL_AUX_SIZE",
        ],
    )
    lines = [
        *header,
        "class ScratchOffsets(NamedTuple):",
        '    """Offsets of the segments of robtrack.compiled.abi.SCRATCH in the packed array."""',
        "",
        *[f"    {name}: int" for name in names],
        "    END: int",
        "",
        "",
        "def scratch_offsets_of(n, m):",
        '    """The scratch offsets for n joints and m rigid-body parameters, in plain Python',
        "    (packing and the C kernel's generation call it, with no numba to load).",
        '    """',
        "    p = m + 3 * n",
        "    o0 = 0",
    ]
    for i, segment in enumerate(SCRATCH):
        lines.append(f"    o{i + 1} = o{i} + {segment.size}  # {segment.name}")
    lines.append("    return ScratchOffsets(")
    lines += [f"        o{i}," for i in range(len(names) + 1)]
    lines += [
        "    )",
        "",
        "",
        "#: the same, compiled: with n and m compile-time constants (as in the kernel) every",
        "#: offset folds to a constant, so the hot loop reads no offsets from memory",
        "scratch_offsets = jit(scratch_offsets_of)",
    ]
    return "\n".join(lines) + "\n"


def _sum(segments: tuple[Segment, ...]) -> str:
    # parentheses only where needed, so that the generated module is already ruff-formatted
    parts = [s.size if s.size.isidentifier() or s.size.isdigit() else f"({s.size})"
             for s in segments]  # fmt: skip
    return " + ".join(parts) or "0"


#: the docstrings of robtrack.compiled._state's two functions
PLAIN_STATE_DOC = [
    '    """The state offsets for n joints, m rigid-body parameters and the two kinds, in plain',
    "    Python (the C kernel's generation and the run's checks call it, with no numba to load).",
    '    """',
]
COMPILED_STATE_DOC = [
    '    """The state offsets for n joints, m rigid-body parameters and the two kinds (all',
    '    compile-time constants in the kernel, so every offset folds to a number)."""',
]


def state_source() -> str:
    """The text of :mod:`robtrack.compiled._state`, generated from the state tables and the
    registries."""
    header = module_header(
        [
            "Closed-loop state offsets: GENERATED from robtrack.compiled.abi.PLANT_STATE and the",
            "states of robtrack.observers.OBSERVERS and robtrack.controllers.CONTROLLERS at",
            "first import (robtrack.compiled._generated): a build output, never edited.",
        ],
        [
            "from typing import NamedTuple",
            "",
            "from robtrack.compiled._jit import jit",
            "from robtrack.compiled._scratch import scratch_offsets, scratch_offsets_of",
        ],
    )
    lines = [
        *header,
        "class StateOffsets(NamedTuple):",
        '    """Where each part of the closed-loop state x lives."""',
        "",
        "    DIM: int  # the state's length",
        "    OBSERVER: int  # the observer's states start here in x",
        "    CONTROLLER: int  # the controller's states start here in x",
        "    ESTIMATE: int  # the state judged by the estimate bound starts here in x",
        "    ESTIMATE_SIZE: int  # its length (0: the controller has none)",
        "    X: int  # the stage state's offset in the scratch w",
        "    DX: int  # its time derivative's offset in w",
        "",
        "",
        *_state_offsets_function("state_offsets_of", "scratch_offsets_of", PLAIN_STATE_DOC),
        "",
        "",
        "@jit",
        *_state_offsets_function("state_offsets", "scratch_offsets", COMPILED_STATE_DOC),
    ]
    return "\n".join(lines) + "\n"


def _state_offsets_function(name: str, scratch: str, docstring: list[str]) -> list[str]:
    """The lines of the function ``name`` of :mod:`robtrack.compiled._state`, which takes the
    scratch's end from the function ``scratch``."""
    from robtrack.compiled.abi import PLANT_STATE
    from robtrack.controllers import CONTROLLERS
    from robtrack.observers import OBSERVERS

    lines = [f"def {name}(n, m, obs_kind, ctrl_kind):", *docstring]
    sizes = [
        seg.size for spec in [*OBSERVERS.values(), *CONTROLLERS.values()] for seg in spec.states
    ]
    if any(re.search(r"\bp\b", size) for size in sizes):
        lines.append("    p = m + 3 * n")
    for i, (name, spec) in enumerate(sorted(OBSERVERS.items(), key=lambda i: i[1].kind)):
        keyword = "if" if i == 0 else "elif"
        lines += [f"    {keyword} obs_kind == {spec.kind}:  # {name}",
                  f"        observer_size = {_sum(spec.states)}"]  # fmt: skip
    lines += ["    else:", f'        raise ValueError("{UNKNOWN_ID.format("observer")}")']
    for i, (name, spec) in enumerate(sorted(CONTROLLERS.items(), key=lambda i: i[1].kind)):
        keyword = "if" if i == 0 else "elif"
        names = [s.name for s in spec.states]
        if spec.estimate is None:
            estimate, estimate_size = "0", "0"
        else:
            at = names.index(spec.estimate)
            estimate = _sum(spec.states[:at])
            estimate_size = spec.states[at].size
        lines += [f"    {keyword} ctrl_kind == {spec.kind}:  # {name}",
                  f"        controller_size = {_sum(spec.states)}",
                  f"        estimate = {estimate}",
                  f"        estimate_size = {estimate_size}"]  # fmt: skip
    lines += ["    else:", f'        raise ValueError("{UNKNOWN_ID.format("controller")}")']
    lines += [
        f"    observer = {_sum(PLANT_STATE)}",
        "    controller = observer + observer_size",
        "    dim = controller + controller_size",
        f"    end = {scratch}(n, m).END",
        "    return StateOffsets(",
        "        dim, observer, controller, controller + estimate, estimate_size, end, end + dim",
        "    )",
    ]
    return lines
