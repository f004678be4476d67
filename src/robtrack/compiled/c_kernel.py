"""The kernel as generated C: one translation unit per variant, compiled in 1–3 s.

numba compiles :func:`robtrack.compiled.kernel.integrate` once per variant (n, m, model, observer,
law, sensing mode) in 10–30 s. This module writes the same closed loop as C instead: the variant's
sizes, kinds and every scratch, state and layout offset as ``#define`` lines (numbers from
:mod:`robtrack.compiled.abi`'s tables, nothing else), then

- ``csrc/common.c``: what every variant shares (friction, LDLᵀ solve, signals, sensing noise);
- the model's, the observer's and the law's numba functions translated to C by
  :mod:`robtrack.compiled.c_translate` (the very functions the generated dispatch hands the numba
  kernel for this variant: one statement, two backends), each role a ``#define`` to its C function;
- ``csrc/model.c`` (the model interface over the model's functions) and ``csrc/kernel.c`` (the
  right-hand side, the sampled law and the RK4 loop with its events and recording policy);
- ``csrc/summary.c``: a run's summary in compiled code and many runs in one call
  (:mod:`robtrack.evaluation`), its row laid out by :mod:`robtrack.compiled.summary_layout`.

Every C function states its numba twin operation for operation, so the traces agree with the
numba kernel's to the last bit wherever the C library's sin, cos, exp and log are the ones numba
calls (tests/test_c_kernel.py checks every registered entry). gcc compiles the unit with
:data:`robtrack.compiled.c_build.CFLAGS` into ``$ROBTRACK_CACHE_DIR/kernels``, cached by the
source's
hash; the library is loaded only after its digest checks (:mod:`robtrack.compiled.c_build`).

A variant runs in C when its statements translate and a compiler is found; otherwise, or with
``ROBTRACK_KERNEL=numba``, the numba kernel runs (a serial chain's generic model, read at run
time). Which one ran, and why, is in every run's provenance (:func:`provenance`).
"""

from __future__ import annotations

import ctypes
import os
import subprocess
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from robtrack.errors import InputError

#: the environment variable choosing the kernel's backend: ``c`` (the default: generated C where
#: the variant has it) or ``numba``
ENVIRONMENT = "ROBTRACK_KERNEL"
#: the cache folder of the compiled variants
FOLDER = "kernels"

#: what csrc/kernel.c states of robtrack.compiled.kernel: classical RK4's tableau and the divergence
#: codes (tests/test_c_kernel.py holds the two to each other)
STATED_TABLEAU = ((0.0, 0.5, 0.5, 1.0), (0.0, 0.5, 0.5, 1.0), (1 / 6, 1 / 3, 1 / 3, 1 / 6))
STATED_REASONS = {1: "non_finite", 2: "mass_not_pd", 3: "position", 4: "error", 5: "torque",
                  6: "estimate"}  # fmt: skip


def enabled() -> bool:
    """Whether generated C is asked for (``ROBTRACK_KERNEL`` is not ``numba``)."""
    choice = os.environ.get(ENVIRONMENT, "c").strip().lower() or "c"
    if choice not in ("c", "numba"):
        raise InputError(f"environment: {ENVIRONMENT}={choice!r}: needs 'c' or 'numba'")
    return choice == "c"


def _csrc(name: str) -> str:
    return resources.files("robtrack.compiled").joinpath("csrc", name).read_text(encoding="utf-8")


def _defines(prefix: str, values: dict[str, Any]) -> list[str]:
    lines = []
    for name, value in values.items():
        if not isinstance(value, int | np.integer) or isinstance(value, bool):
            raise TypeError(f"{prefix}{name}: only integers become #define lines")
        lines.append(f"#define {prefix}{name} {int(value)}")
    return lines


def _parts(variant: tuple[int, ...]) -> tuple[Any, Any, Any] | None:
    """The (model, observer, controller) registry entries of a variant, or None when one of them
    is not registered."""
    from robtrack.controllers import CONTROLLERS
    from robtrack.models import MODELS
    from robtrack.observers import OBSERVERS

    _, _, model_id, obs_kind, ctrl_kind, _ = variant
    model = next((s for s in MODELS.values() if model_id in (s.model_id, s.generated_id)), None)
    observer = next((s for s in OBSERVERS.values() if s.kind == obs_kind), None)
    law = next((s for s in CONTROLLERS.values() if s.kind == ctrl_kind), None)
    if model is None or observer is None or law is None:
        return None
    return model, observer, law


def _chain_numbers(n: int) -> dict[str, int]:
    """The serial chain's aux layout (robtrack.models.chain_aux) for its C statement."""
    from robtrack.models import chain_aux

    numbers = {name: getattr(chain_aux, name) for name in dir(chain_aux)
               if name.isupper() and isinstance(getattr(chain_aux, name), int)}  # fmt: skip
    numbers = {name.lstrip("_"): value for name, value in numbers.items()}
    return {**numbers, "CODE_START": chain_aux.code_start(n)}


#: the kernel's roles each statement fills, and the generated dispatch table numba takes it from
MODEL_ROLES = {"MODEL_INERTIA": "INERTIA", "MODEL_CORIOLIS": "CORIOLIS",
               "MODEL_GRAVITY": "GRAVITY", "MODEL_REGRESSOR": "REGRESSOR",
               "MODEL_CORIOLIS_SUBTRACT": "CORIOLIS_SUBTRACT",
               "MODEL_REGRESSOR_PROJECTION": "REGRESSOR_PROJECTION"}  # fmt: skip
OBSERVER_ROLES = {"OBSERVER_VELOCITY": "VELOCITY_ESTIMATE", "OBSERVER_RHS": "OBSERVER_RHS",
                  "OBSERVER_SAMPLE": "OBSERVER_SAMPLE"}  # fmt: skip
LAW_ROLES = {"CONTROL_LAW": "CONTROL_LAW"}


def statements(variant: tuple[int, ...]) -> tuple[list[str], dict[str, str]]:
    """The variant's model, observer and law translated to C (:mod:`robtrack.compiled.c_translate`)
    from
    the very numba functions its numba kernel calls (the generated dispatch's tables): the three
    texts and each role's C function. Raises
    :class:`robtrack.compiled.c_translate.UntranslatableError`."""
    from robtrack.compiled import _controller_dispatch, _model_dispatch, _observer_dispatch
    from robtrack.compiled.c_translate import UntranslatableError, translate

    found = _parts(variant)
    if found is None:
        raise UntranslatableError(f"variant {variant}: a part of it is not registered")
    _, _, model_id, obs_kind, ctrl_kind, _ = (int(v) for v in variant)
    groups = []
    for roles, table, key in ((MODEL_ROLES, _model_dispatch, model_id),
                              (OBSERVER_ROLES, _observer_dispatch, obs_kind),
                              (LAW_ROLES, _controller_dispatch, ctrl_kind)):  # fmt: skip
        groups.append({role: getattr(table, name)[key] for role, name in roles.items()})
    return translate(*groups)


def variant_source(variant: tuple[int, ...]) -> str | None:
    """The C translation unit of one kernel variant (n, m, model id, observer kind, law kind,
    sensing mode), or None when a part of it does not translate (:func:`why_numba` says why)."""
    from robtrack.compiled._scratch import scratch_offsets_of
    from robtrack.compiled._state import state_offsets_of
    from robtrack.compiled.abi import layout_indices
    from robtrack.compiled.c_translate import PRELUDE, UntranslatableError
    from robtrack.compiled.summary_layout import defines as summary_defines
    from robtrack.sensing import BIAS, IDEAL, INPUTS_ONLY, NOISE_STD, RESOLUTION, SAMPLED, SENSED
    from robtrack.signal_kinds import ROW_SIZE, SQUARE_TERM

    variant = tuple(int(v) for v in variant)
    try:
        (model_c, observer_c, law_c), roles = statements(variant)
    except UntranslatableError as exc:
        _UNTRANSLATED[variant] = str(exc)
        return None
    model = _parts(variant)[0]  # type: ignore[index]
    n, m, _, obs_kind, ctrl_kind, mode = variant
    lines = [
        "/* robtrack kernel variant: generated by robtrack.compiled.c_kernel and c_translate */",
        *_defines("", {"N": n, "M_THETA": m, "P_REG": m + 3 * n, "MODE": mode}),
        *_defines(
            "MODE_",
            {"IDEAL": IDEAL, "SENSED": SENSED, "SAMPLED": SAMPLED, "INPUTS_ONLY": INPUTS_ONLY},
        ),
        *_defines("O_", scratch_offsets_of(n, m)._asdict()),
        *_defines("S_", state_offsets_of(n, m, obs_kind, ctrl_kind)._asdict()),
        *_defines("L_", layout_indices()),
        *_defines("SENSING_", {"RESOLUTION": RESOLUTION, "NOISE_STD": NOISE_STD, "BIAS": BIAS}),
        *_defines("", {"DIST_ROW_SIZE": ROW_SIZE, "SQUARE_TERM": SQUARE_TERM}),
        *(_defines("CHAIN_", _chain_numbers(n)) if model.described else []),
        *(f"#define {role} {name}" for role, name in roles.items()),
        *_defines("", summary_defines(n)),
    ]
    units = [
        "\n".join(lines),
        _csrc("common.c"),
        PRELUDE,
        model_c,
        _csrc("model.c"),
        observer_c,
        law_c,
        _csrc("kernel.c"),
        _csrc("summary.c"),
    ]
    return "\n\n".join(units) + "\n"


_I64 = ctypes.POINTER(ctypes.c_int64)
_F64 = ctypes.POINTER(ctypes.c_double)
_ARGTYPES = (
    _F64, _F64, ctypes.c_double, ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, _I64, _I64,
    ctypes.c_int64, _I64, _F64, _F64, _F64, _F64, _F64, _F64, _F64, _F64, _F64, _I64, _I64,
)  # fmt: skip


@dataclass(frozen=True)
class CompiledKernel:
    """One variant's generated kernel, loaded into this process."""

    path: Path
    library: ctypes.CDLL
    function: Callable[..., int]


#: the variants loaded in this process (a library stays loaded for the process's life)
_LOADED: dict[tuple[int, ...], CompiledKernel] = {}
#: why a variant runs in numba, by variant (for :func:`describe`)
_REASONS: dict[tuple[int, ...], str] = {}
#: the variants found without generated C in this process, and why
_UNAVAILABLE: dict[tuple[int, ...], str] = {}
#: the variants whose statements did not translate, and the construct that stopped them
_UNTRANSLATED: dict[tuple[int, ...], str] = {}
_WARNED: set[str] = set()


def load(variant: tuple[int, ...]) -> CompiledKernel | None:
    """The variant's compiled C in this process (generated and compiled on first use), or None
    when it has no C statement, generated C is off, or it cannot be built here (then robtrack
    warns once per reason and the numba kernel runs)."""
    from robtrack.compiled.c_build import _load_verified, compile_source

    variant = tuple(int(v) for v in variant)
    if not enabled():
        _REASONS[variant] = f"{ENVIRONMENT}=numba"
        return None
    if variant in _LOADED:
        return _LOADED[variant]
    if variant in _UNAVAILABLE:  # asked once per process: a sweep's runs do not compile again
        _REASONS[variant] = _UNAVAILABLE[variant]
        return None
    source = variant_source(variant)
    if source is None:
        why = _UNTRANSLATED.get(variant, "a part of it is not registered")
        _REASONS[variant] = _UNAVAILABLE[variant] = f"not translated to C: {why}"
        return None
    try:
        path, fd = compile_source(source, FOLDER)
        library = _load_verified(path, fd)
    except (RuntimeError, OSError, subprocess.SubprocessError) as exc:
        reason = str(exc)
        _REASONS[variant] = _UNAVAILABLE[variant] = f"generated C unavailable: {reason}"
        if reason not in _WARNED:
            _WARNED.add(reason)
            warnings.warn(f"kernel: generated C unavailable ({reason}); running the numba "
                          "kernel", RuntimeWarning, stacklevel=2)  # fmt: skip
        return None
    function = library.rt_integrate
    function.argtypes = _ARGTYPES
    function.restype = ctypes.c_int64
    _LOADED[variant] = CompiledKernel(path, library, function)
    return _LOADED[variant]


def _pointer(array: np.ndarray, kind: Any) -> Any:
    return array.ctypes.data_as(kind)


class Runner:
    """A callable with :func:`robtrack.compiled.kernel.integrate`'s signature and results, over
    the C; after a call, :attr:`desired_velocity` holds q̇_d [rad/s] at the recorded times
    (bit-equal to :func:`robtrack.signals.evaluate_trajectory`'s: the kernel records the
    signals it evaluated at each recorded time), which numba's kernel does not record."""

    def __init__(self, compiled: CompiledKernel,
                 watch: Callable[[np.ndarray], None] | None = None) -> None:  # fmt: skip
        self.compiled = compiled
        self.watch = watch
        self.desired_velocity: np.ndarray | None = None

    def __call__(self, x0, dt, n_steps, stride, initial_load, switch_steps, switch_loads, lay,
                 par, w, bounds, n, m, model, obs_kind, ctrl_kind, io_mode):  # fmt: skip
        dim = x0.size
        # the scratch is the caller's, stepped in place (as numba's kernel does): no copy
        if w.dtype != np.float64 or not w.flags.c_contiguous or not w.flags.writeable:
            raise ValueError("kernel argument w: needs a writeable C-contiguous float64 array")
        lay64 = np.ascontiguousarray(lay, dtype=np.int64)
        par64 = np.ascontiguousarray(par, dtype=np.float64)
        steps = np.ascontiguousarray(switch_steps, dtype=np.int64)
        loads_in = np.ascontiguousarray(switch_loads, dtype=np.int64)
        limits = np.ascontiguousarray(bounds, dtype=np.float64)
        x = np.array(x0, dtype=np.float64)  # a copy: the kernel steps it
        increment = np.empty(dim)
        n_rec = int(n_steps) // int(stride) + 2
        times = np.empty(n_rec) if self.watch is None else np.full(n_rec, np.nan)
        if self.watch is not None:
            self.watch(times)
        states = np.empty((n_rec, dim))
        desired = np.empty((n_rec, n))
        velocities = np.empty((n_rec, n))
        torques = np.empty((n_rec, n))
        disturbances = np.empty((n_rec, n))
        loads = np.empty(n_rec, dtype=np.int64)
        result = np.zeros(2, dtype=np.int64)
        f64, i64 = _F64, _I64
        i_rec = self.compiled.function(
            _pointer(x, f64), _pointer(increment, f64), float(dt), int(n_steps), int(stride),
            int(initial_load), _pointer(steps, i64), _pointer(loads_in, i64), int(steps.size),
            _pointer(lay64, i64), _pointer(par64, f64), _pointer(w, f64), _pointer(limits, f64),
            _pointer(times, f64), _pointer(states, f64), _pointer(desired, f64),
            _pointer(velocities, f64), _pointer(torques, f64), _pointer(disturbances, f64),
            _pointer(loads, i64), _pointer(result, i64),
        )  # fmt: skip
        self.desired_velocity = velocities[:i_rec]
        return (times[:i_rec], states[:i_rec], desired[:i_rec], torques[:i_rec],
                disturbances[:i_rec], loads[:i_rec], int(result[0]), int(result[1]))  # fmt: skip


def runner(compiled: CompiledKernel,
           watch: Callable[[np.ndarray], None] | None = None) -> Runner:  # fmt: skip
    """The C kernel as a :class:`Runner`. ``watch`` (:class:`robtrack.run_progress.RunWatch`) is
    handed the time buffer, NaN-filled, before the kernel starts writing it in order."""
    return Runner(compiled, watch)


def _library(variant: tuple[int, ...]) -> ctypes.CDLL:
    compiled = load(variant)
    if compiled is None:
        raise RuntimeError(f"kernel variant {variant}: no generated C here ({describe(variant)})")
    return compiled.library


def call_law(variant: tuple[int, ...], lay: np.ndarray, par: np.ndarray, w: np.ndarray,
             t: float, load_index: int, x: int, dx: int) -> None:  # fmt: skip
    """The variant's law once on the packed scratch ``w`` (the C twin of
    :func:`robtrack.controllers.evaluate.control_law`; for the contract tests)."""
    function = _library(variant).rt_probe_law
    function.argtypes = (_I64, _F64, _F64, ctypes.c_double, ctypes.c_int64, ctypes.c_int64,
                         ctypes.c_int64)  # fmt: skip
    function.restype = None
    lay = np.ascontiguousarray(lay, dtype=np.int64)
    par = np.ascontiguousarray(par, dtype=np.float64)
    function(_pointer(lay, _I64), _pointer(par, _F64), _pointer(w, _F64), float(t),
             int(load_index), int(x), int(dx))  # fmt: skip


def call_observer(variant: tuple[int, ...], par: np.ndarray, prm: int, w: np.ndarray, x: int,
                  dx: int) -> None:  # fmt: skip
    """The variant's observer once: ŝ and its states' derivative into ``w``."""
    function = _library(variant).rt_probe_observer
    function.argtypes = (_F64, ctypes.c_int64, _F64, ctypes.c_int64, ctypes.c_int64)
    function.restype = None
    par = np.ascontiguousarray(par, dtype=np.float64)
    function(_pointer(par, _F64), int(prm), _pointer(w, _F64), int(x), int(dx))


def evaluate_model(model_id: int, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                   theta: np.ndarray, y: np.ndarray | None = None,
                   model_data: np.ndarray | None = None) -> dict[str, np.ndarray]:  # fmt: skip
    """A model's C statement at one point (new arrays; the C twin of
    :mod:`robtrack.compiled.dynamics`'
    conveniences): M(q), C(q, q̇), G(q), W(q, q̇, q̈) = [Y, f], C q̇ (``velocity_torque``) and
    the adaptive laws' products g = Wᵀ y, u = W g (y = 0 when not given). ``model_data``: a
    serial chain's (:meth:`robtrack.chain.Chain.model_data`, with its code's addresses) for the
    chain's generated id."""
    from robtrack.compiled._scratch import scratch_offsets_of
    from robtrack.controllers import CONTROLLERS
    from robtrack.observers import HIGH_GAIN
    from robtrack.sensing import IDEAL

    n, m = len(q), len(theta)
    p = m + 3 * n
    variant = (n, m, model_id, HIGH_GAIN, CONTROLLERS["pd"].kind, IDEAL)
    function = _library(variant).rt_probe_model
    function.argtypes = (_F64, *[ctypes.c_int64] * 14)
    function.restype = None
    o = scratch_offsets_of(n, m)
    w = np.full(o.END, np.nan)
    y = np.zeros(n) if y is None else y
    inputs = ((o.Q, q), (o.DQ, dq), (o.DDQ, ddq), (o.THETA, theta), (o.Y, y), (o.RHS, np.zeros(n)))
    for offset, value in inputs:
        w[offset : offset + len(value)] = value
    if model_data is not None:
        w[o.MODEL_AUX : o.MODEL_AUX + len(model_data)] = model_data
    function(_pointer(w, _F64), o.Q, o.DQ, o.DDQ, o.THETA, o.MASS, o.CORIOLIS, o.GRAVITY, o.W,
             o.RHS, o.Y, o.PSI_T_Z, o.U, o.W_SPARE, o.MODEL_AUX)  # fmt: skip
    square = (n, n)
    return {
        "M": w[o.MASS : o.MASS + n * n].reshape(square).copy(),
        "C": w[o.CORIOLIS : o.CORIOLIS + n * n].reshape(square).copy(),
        "G": w[o.GRAVITY : o.GRAVITY + n].copy(),
        "W": w[o.W : o.W + n * p].reshape(n, p).copy(),
        "velocity_torque": -w[o.RHS : o.RHS + n],
        "g": w[o.PSI_T_Z : o.PSI_T_Z + p].copy(),
        "u": w[o.U : o.U + n].copy(),
    }


def provenance(variant: tuple[int, ...]) -> dict[str, str]:
    """What integrated this variant in this process, for a run's provenance: ``kernel``
    (:func:`describe`), ``kernel_backend`` (``c`` or ``numba``) and ``kernel_artefact``, the
    compiled artefact that ran: the library ``kernels/<hash>.so`` (its hash covers the
    translated source, the compiler and the flags) or numba's cache folder
    ``numba-<kernel_code_hash>``."""
    from robtrack.provenance import kernel_code_hash

    variant = tuple(int(v) for v in variant)
    if variant in _LOADED and enabled():
        library = f"{FOLDER}/{_LOADED[variant].path.name}"
        artefact = {"kernel_backend": "c", "kernel_artefact": library}
    else:
        artefact = {"kernel_backend": "numba", "kernel_artefact": f"numba-{kernel_code_hash()}"}
    return {"kernel": describe(variant), **artefact}


def describe(variant: tuple[int, ...]) -> str:
    """Which code integrates this variant in this process, for a run's provenance."""
    variant = tuple(int(v) for v in variant)
    if variant in _LOADED and enabled():
        return f"generated C ({_LOADED[variant].path.name})"
    return f"numba ({_REASONS.get(variant, 'not loaded')})"
