"""The numba statements of the laws, observers and models rendered as C, operation for operation.

A law, an observer or a model is written once, as the numba-subset Python of its module
(``robtrack.controllers.paper.theorem1`` …). :func:`translate` reads that function's syntax tree
and writes the same computation in C99 for :mod:`robtrack.compiled.c_kernel`'s translation unit:
the same operations on the same operands in the same order (every binary operation parenthesised as
Python grouped it; ``-ffp-contract=off`` keeps gcc from fusing them), so the C kernel's traces
equal numba's to the last bit wherever the C library's sin, cos, exp and log are the ones numba
calls (tests/test_c_kernel.py checks every registered entry).

What the translator accepts is small on purpose: assignments to locals and to ``w[…]``, augmented
assignments, ``for … in range(…)``, ``while``, ``if``/``elif``/``else``, ``return`` (of a value or
a tuple), ``break``/``continue``/``pass``; arithmetic, comparisons, ``and``/``or``/``not``,
conditional expressions, ``abs``/``min``/``max``/``int``/``float``, :mod:`math`'s functions that
numba lowers to the C library, calls of other numba functions (translated in turn, one C function
per argument-type signature, as numba specialises), the engine's functions
(:func:`engine_functions`, stated in ``csrc/``) and the scratch offsets ``L.scratch_offsets(n,
m)``. The joint count ``n``, the parameter count ``m`` and the model are the variant's constants
in C (``N``, ``M_THETA``, the ``MODEL_*`` functions), so those parameters are dropped. Globals
are read from the function's module when it is translated: an index tuple reordered in Python
reorders the C with it, and the text (hence the library's cache key) changes.

Anything else is refused by name (:class:`UntranslatableError`), and that variant runs in numba.
Nothing read from a scenario or a robot file reaches the text: it holds the module's source
constructs, its numbers and names the translator makes (``v_`` locals, ``f_`` functions).
"""

from __future__ import annotations

import ast
import inspect
import math
import re
import textwrap
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

#: C types of the values the statements handle
F64, I64, BOOL = "double", "i64", "int"
#: the three arrays a statement reads and writes, by their parameter names
LAY, PAR, W = "const i64 *restrict", "const double *restrict", "double *restrict"
_POINTERS = {"lay": LAY, "par": PAR, "w": W}
_ELEMENT = {LAY: I64, PAR: F64, W: F64}
#: parameters that are the variant's constants in C, and what each must be passed
_DIMENSIONS = {"n": "N", "m": "M_THETA", "n_theta": "M_THETA", "model": "MODEL",
               "model_id": "MODEL"}  # fmt: skip
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}\Z")
#: math's functions numba lowers to the C library's (or to an instruction that equals it)
_MATH = {"sqrt": "sqrt", "exp": "exp", "log": "log", "sin": "sin", "cos": "cos", "tan": "tan",
         "tanh": "tanh", "sinh": "sinh", "cosh": "cosh", "atan": "atan", "atan2": "atan2",
         "asin": "asin", "acos": "acos", "fabs": "fabs", "copysign": "copysign",
         "hypot": "hypot"}  # fmt: skip
_MATH_TESTS = {"isnan": "isnan", "isinf": "isinf", "isfinite": "isfinite"}
_COMPARE = {ast.Eq: "==", ast.NotEq: "!=", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">",
            ast.GtE: ">="}  # fmt: skip
_ARITHMETIC = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*"}

#: helpers the translated text may call: Python's semantics where C's differ (max and min as
#: numba reduces them, floor division and modulo of integers)
PRELUDE = """\
/* Python's semantics where C's differ, as numba lowers them */
RT_INLINE double rtx_fmax(double a, double b) { return b > a ? b : a; }
RT_INLINE double rtx_fmin(double a, double b) { return b < a ? b : a; }
RT_INLINE i64 rtx_imax(i64 a, i64 b) { return b > a ? b : a; }
RT_INLINE i64 rtx_imin(i64 a, i64 b) { return b < a ? b : a; }
RT_INLINE i64 rtx_iabs(i64 a) { return a < 0 ? -a : a; }
RT_INLINE i64 rtx_imod(i64 a, i64 b) {
    i64 r = a % b;
    return (r != 0 && ((r < 0) != (b < 0))) ? r + b : r;
}
RT_INLINE i64 rtx_ifloordiv(i64 a, i64 b) {
    i64 q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}
"""


class UntranslatableError(ValueError):
    """A construct the translator does not render: the variant runs in numba."""


@dataclass(frozen=True)
class EngineFunction:
    """A compiled function of robtrack's engine that has a C statement in ``csrc/``: its C name
    and the Python parameters the C drops (the variant's constants)."""

    c_name: str
    dropped: tuple[str, ...] = ()
    #: the C type it returns (None: void)
    returns: str | None = None


def engine_functions() -> dict[int, tuple[Any, EngineFunction]]:
    """The engine's numba functions a statement may call, by ``id``: the model interface of
    :mod:`robtrack.compiled.dynamics`, the reference of :mod:`robtrack.signals` and the small shared
    pieces of :mod:`robtrack.models._shared`, each stated in ``csrc/`` as the C name given."""
    from robtrack import signals
    from robtrack.compiled import dynamics
    from robtrack.models import _shared

    table: dict[int, tuple[Any, EngineFunction]] = {}

    def add(function: Any, c_name: str, returns: str | None = None) -> None:
        names = tuple(inspect.signature(getattr(function, "py_func", function)).parameters)
        dropped = tuple(p for p in names if p in _DIMENSIONS)
        table[id(function)] = (function, EngineFunction(c_name, dropped, returns))

    for name in ("inertia", "coriolis", "gravity"):
        add(getattr(dynamics, name), f"MODEL_{name.upper()}")
    for name in ("full_regressor", "friction_regressor", "regressor_projection"):
        add(getattr(dynamics, name), f"rt_{name}")
    add(signals.desired_into, "rt_desired_into")
    for name in ("cos_sin_cached", "symmetric_2x2", "relative_coriolis", "subtract_product",
                 "friction_regressor", "project_through"):  # fmt: skip
        add(getattr(_shared, name), f"rt_{name}")
    add(_shared.sign, "rt_sign", F64)
    return table


@dataclass
class _Namespace:
    """A local bound to the scratch offsets: ``o.Z`` is the #define ``O_Z``."""

    prefix: str
    fields: frozenset[str]


@dataclass
class _Function:
    """One translated C function (a Python function at one argument-type signature)."""

    c_name: str
    text: str
    returns: str | tuple[str, ...] | None


@dataclass
class Translation:
    """The C of a set of numba statements and what they call, in definition order."""

    functions: list[_Function] = field(default_factory=list)
    by_key: dict[tuple[int, tuple[str, ...]], _Function] = field(default_factory=dict)
    names: set[str] = field(default_factory=set)


def _where(function: Any, node: ast.AST | None = None) -> str:
    py = getattr(function, "py_func", function)
    name = f"{py.__module__}.{py.__qualname__}"
    if node is not None and hasattr(node, "lineno"):
        first = py.__code__.co_firstlineno
        return f"{name} (line {first + node.lineno - 1})"
    return name


def _is_dispatcher(value: Any) -> bool:
    return callable(value) and hasattr(value, "py_func") and hasattr(value, "targetoptions")


def _unify(a: str | None, b: str) -> str:
    if a is None or a == b:
        return b
    if F64 in (a, b):
        return F64
    return I64


def _number(value: Any, where: str) -> tuple[str, str]:
    if isinstance(value, bool):
        return ("1" if value else "0"), BOOL
    if isinstance(value, int):
        if abs(value) >= 2**62:
            raise UntranslatableError(f"{where}: integer constant out of range")
        return (f"{value}" if value >= 0 else f"({value})"), I64
    if isinstance(value, float):
        if math.isnan(value):
            return "NAN", F64
        if math.isinf(value):
            return ("INFINITY" if value > 0 else "(-INFINITY)"), F64
        text = repr(value)
        return (text if value >= 0 else f"({text})"), F64
    raise UntranslatableError(f"{where}: a constant of type {type(value).__name__}")


class _FunctionTranslator:
    """Translates one Python function at one argument-type signature."""

    def __init__(self, owner: _Translator, function: Any, types: tuple[str, ...], c_name: str):
        self.owner = owner
        self.function = function
        self.py = function.py_func
        self.c_name = c_name
        source = textwrap.dedent(inspect.getsource(self.py))
        tree = ast.parse(source)
        node = tree.body[0]
        if not isinstance(node, ast.FunctionDef):
            raise UntranslatableError(f"{_where(function)}: not a plain function")
        self.node = node
        args = node.args
        if args.vararg or args.kwarg or args.kwonlyargs or args.defaults or args.posonlyargs:
            raise UntranslatableError(f"{_where(function)}: only positional parameters translate")
        self.params = [a.arg for a in args.args]
        self.kept = [p for p in self.params if p not in _DIMENSIONS]
        if len(types) != len(self.kept):
            raise UntranslatableError(f"{_where(function)}: called with {len(types)} arguments")
        self.param_types = dict(zip(self.kept, types, strict=True))
        self.globals = self.py.__globals__
        self.locals: dict[str, str] = {}
        self.namespaces: dict[str, _Namespace] = {}
        self.returns: str | tuple[str, ...] | None = None
        self.temporaries = 0

    # names ------------------------------------------------------------------------------
    def local_name(self, name: str, node: ast.AST) -> str:
        if not _NAME.match(name):
            raise UntranslatableError(f"{_where(self.function, node)}: the name is not ASCII")
        return f"v_{name}"

    def type_of_name(self, name: str) -> str | None:
        if name in self.param_types:
            return self.param_types[name]
        return self.locals.get(name)

    def resolve_global(self, name: str, node: ast.AST) -> Any:
        if name in self.globals:
            return self.globals[name]
        import builtins

        if hasattr(builtins, name):
            return getattr(builtins, name)
        raise UntranslatableError(f"{_where(self.function, node)}: unknown name")

    def attribute_value(self, node: ast.Attribute) -> Any:
        """The value of a dotted global (``L.CTRL_PARAMS``, ``math.sqrt``)."""
        parts = []
        current: ast.AST = node
        while isinstance(current, ast.Attribute):
            parts.append(current.attr)
            current = current.value
        if not isinstance(current, ast.Name) or self.type_of_name(current.id) is not None:
            raise UntranslatableError(f"{_where(self.function, node)}: attribute of a value")
        value = self.resolve_global(current.id, node)
        for part in reversed(parts):
            if not hasattr(value, part):
                raise UntranslatableError(f"{_where(self.function, node)}: unknown attribute")
            value = getattr(value, part)
        return value

    # expressions --------------------------------------------------------------------------
    def expr(self, node: ast.expr) -> tuple[str, str]:
        """(C text, C type) of an expression."""
        method = getattr(self, f"expr_{type(node).__name__}", None)
        if method is None:
            raise UntranslatableError(
                f"{_where(self.function, node)}: {type(node).__name__} does not translate"
            )
        return method(node)

    def expr_Constant(self, node: ast.Constant) -> tuple[str, str]:
        return _number(node.value, _where(self.function, node))

    def expr_Name(self, node: ast.Name) -> tuple[str, str]:
        name = node.id
        if name in _DIMENSIONS and name in self.params:
            return _DIMENSIONS[name], I64
        kind = self.type_of_name(name)
        if kind is not None:
            return self.local_name(name, node), kind
        if name in self.namespaces:
            raise UntranslatableError(f"{_where(self.function, node)}: offsets used as a value")
        return _number(self.resolve_global(name, node), _where(self.function, node))

    def expr_Attribute(self, node: ast.Attribute) -> tuple[str, str]:
        if isinstance(node.value, ast.Name) and node.value.id in self.namespaces:
            space = self.namespaces[node.value.id]
            if node.attr not in space.fields:
                raise UntranslatableError(f"{_where(self.function, node)}: no such offset")
            return f"{space.prefix}{node.attr}", I64
        return _number(self.attribute_value(node), _where(self.function, node))

    def expr_Subscript(self, node: ast.Subscript) -> tuple[str, str]:
        array, element = self.array(node)
        index, kind = self.expr(node.slice)
        if kind == F64:
            raise UntranslatableError(f"{_where(self.function, node)}: a float index")
        return f"{array}[{index}]", element

    def array(self, node: ast.Subscript) -> tuple[str, str]:
        if not isinstance(node.value, ast.Name):
            raise UntranslatableError(f"{_where(self.function, node)}: subscript of an expression")
        kind = self.type_of_name(node.value.id)
        if kind not in _ELEMENT:
            raise UntranslatableError(f"{_where(self.function, node)}: subscript of a non-array")
        return self.local_name(node.value.id, node), _ELEMENT[kind]

    def expr_UnaryOp(self, node: ast.UnaryOp) -> tuple[str, str]:
        operand, kind = self.expr(node.operand)
        if isinstance(node.op, ast.USub):
            return f"(-{operand})", (I64 if kind == BOOL else kind)
        if isinstance(node.op, ast.UAdd):
            return operand, kind
        if isinstance(node.op, ast.Not):
            return f"(!{operand})", BOOL
        raise UntranslatableError(f"{_where(self.function, node)}: {type(node.op).__name__}")

    def expr_BinOp(self, node: ast.BinOp) -> tuple[str, str]:
        left, lt = self.expr(node.left)
        right, rt = self.expr(node.right)
        op = type(node.op)
        both_int = lt != F64 and rt != F64
        if op in _ARITHMETIC:
            return f"({left} {_ARITHMETIC[op]} {right})", (I64 if both_int else F64)
        if op is ast.Div:
            if both_int:
                return f"((double){left} / (double){right})", F64
            return f"({left} / {right})", F64
        if op is ast.Mod and both_int:
            return f"rtx_imod({left}, {right})", I64
        if op is ast.FloorDiv and both_int:
            return f"rtx_ifloordiv({left}, {right})", I64
        raise UntranslatableError(
            f"{_where(self.function, node)}: the operator {op.__name__} on these types"
        )

    def expr_BoolOp(self, node: ast.BoolOp) -> tuple[str, str]:
        parts = []
        for value in node.values:
            text, kind = self.expr(value)
            if kind != BOOL:
                raise UntranslatableError(
                    f"{_where(self.function, node)}: and/or of a non-boolean (its value "
                    "would be an operand)"
                )
            parts.append(text)
        joiner = " && " if isinstance(node.op, ast.And) else " || "
        return f"({joiner.join(parts)})", BOOL

    def expr_Compare(self, node: ast.Compare) -> tuple[str, str]:
        operands = [node.left, *node.comparators]
        if len(operands) > 2 and not all(
            isinstance(o, ast.Name | ast.Constant | ast.Attribute) for o in operands[1:-1]
        ):
            raise UntranslatableError(f"{_where(self.function, node)}: a chained comparison")
        parts = []
        for op, a, b in zip(node.ops, operands[:-1], operands[1:], strict=True):
            if type(op) not in _COMPARE:
                raise UntranslatableError(f"{_where(self.function, node)}: {type(op).__name__}")
            parts.append(f"({self.expr(a)[0]} {_COMPARE[type(op)]} {self.expr(b)[0]})")
        if len(parts) == 1:
            return parts[0], BOOL
        return f"({' && '.join(parts)})", BOOL

    def expr_IfExp(self, node: ast.IfExp) -> tuple[str, str]:
        test, _ = self.expr(node.test)
        body, bt = self.expr(node.body)
        other, ot = self.expr(node.orelse)
        return f"({test} ? {body} : {other})", _unify(bt, ot)

    def expr_Call(self, node: ast.Call) -> tuple[str, str]:
        text, kind = self.call(node)
        if kind is None or isinstance(kind, tuple):
            raise UntranslatableError(f"{_where(self.function, node)}: a call without one value")
        return text, kind

    def callee(self, node: ast.Call) -> Any:
        if node.keywords:
            raise UntranslatableError(f"{_where(self.function, node)}: keyword arguments")
        target = node.func
        if isinstance(target, ast.Name):
            if self.type_of_name(target.id) is not None:
                raise UntranslatableError(f"{_where(self.function, node)}: a call of a value")
            return self.resolve_global(target.id, node)
        if isinstance(target, ast.Attribute):
            return self.attribute_value(target)
        raise UntranslatableError(f"{_where(self.function, node)}: a call of an expression")

    def call(self, node: ast.Call) -> tuple[str, str | tuple[str, ...] | None]:
        """(C text, its type: a C type, a tuple of them, or None for void)."""
        import builtins

        from robtrack.compiled import _ccall

        value = self.callee(node)
        where = _where(self.function, node)
        args = [self.expr(a) for a in node.args]
        if value is builtins.abs and len(args) == 1:
            text, kind = args[0]
            return (f"fabs({text})", F64) if kind == F64 else (f"rtx_iabs({text})", I64)
        if value in (builtins.max, builtins.min) and len(args) >= 2:
            floating = any(k == F64 for _, k in args)
            name = ("rtx_f" if floating else "rtx_i") + value.__name__
            text = args[0][0]
            for other, _ in args[1:]:
                text = f"{name}({text}, {other})"
            return text, (F64 if floating else I64)
        if value is builtins.int and len(args) == 1:
            text, kind = args[0]
            return (f"((i64){text})", I64) if kind == F64 else (text, I64)
        if value is builtins.float and len(args) == 1:
            text, kind = args[0]
            return (text, F64) if kind == F64 else (f"((double){text})", F64)
        if getattr(value, "__module__", None) == "math" and callable(value):
            name = value.__name__
            if name in _MATH:
                return f"{_MATH[name]}({', '.join(t for t, _ in args)})", F64
            if name in _MATH_TESTS:
                return f"{_MATH_TESTS[name]}({args[0][0]})", BOOL
            raise UntranslatableError(f"{where}: math.{name} does not translate")
        for arity, intrinsic in ((3, _ccall.call3), (4, _ccall.call4), (6, _ccall.call6)):
            if value is intrinsic:
                return self.address_call(node, args, arity), None
        if _is_dispatcher(value) or id(value) in self.owner.engine:
            return self.owner.call(self, value, node, args)
        raise UntranslatableError(f"{where}: a call of {type(value).__name__}")

    def address_call(self, node: ast.Call, args: list[tuple[str, str]], arity: int) -> str:
        """robtrack.compiled._ccall.callN(address, w, a, …): f(&w[a], …) for the C function at the
        address (a double, as the scratch holds it)."""
        array_node = node.args[1] if len(node.args) > 1 else None
        if (
            len(args) != arity + 2
            or args[0][1] != F64
            or not isinstance(array_node, ast.Name)
            or self.type_of_name(array_node.id) != W
        ):
            raise UntranslatableError(f"{_where(self.function, node)}: an address call's arguments")
        array = self.local_name(array_node.id, node)
        pointer_type = f"void (*)({', '.join(['double *'] * arity)})"
        offsets = ", ".join(f"{array} + {text}" for text, _ in args[2:])
        return f"(({pointer_type})(uintptr_t)(uint64_t){args[0][0]})({offsets})"

    # statements ---------------------------------------------------------------------------
    def translate(self) -> _Function:
        body = self.node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]  # the docstring
        # the locals' types: assignments typed until nothing changes (a variable assigned an
        # integer and a float is a double, as numba unifies it)
        for _ in range(8):
            before = dict(self.locals)
            self.temporaries = 0
            self.returns = None
            self.namespaces = {}
            try:
                list(self.block(body, 1))
            except _UnknownTypeError:
                pass
            if before == self.locals:
                break
        self.returns = None
        self.namespaces = {}
        self.temporaries = 0
        try:
            lines = list(self.block(body, 1))
        except _UnknownTypeError:
            where = _where(self.function)
            raise UntranslatableError(f"{where}: a name read before it is set") from None
        if self.returns is not None and not _always_returns(body):
            raise UntranslatableError(f"{_where(self.function)}: a path that returns no value")
        return _Function(self.c_name, self.render(lines), self.returns)

    def return_type(self) -> str:
        if self.returns is None:
            return "void"
        if isinstance(self.returns, tuple):
            return f"{self.c_name}_t"
        return self.returns

    def render(self, lines: list[str]) -> str:
        params = []
        for name in self.kept:
            kind = self.param_types[name]
            params.append(f"{kind} {self.local_name(name, self.node)}")
        header = []
        if isinstance(self.returns, tuple):
            members = " ".join(f"{k} v{i};" for i, k in enumerate(self.returns))
            header.append(f"typedef struct {{ {members} }} {self.c_name}_t;")
        declarations = [
            f"    {kind} {self.local_name(name, self.node)};"
            for name, kind in self.locals.items()
            if name not in self.param_types
        ]
        signature = f"RT_INLINE {self.return_type()} {self.c_name}({', '.join(params) or 'void'})"
        comment = f"/* {_where(self.function)} */"
        return "\n".join([*header, comment, signature + " {", *declarations, *lines, "}", ""])

    def block(self, statements: list[ast.stmt], depth: int) -> Iterator[str]:
        for statement in statements:
            method = getattr(self, f"stmt_{type(statement).__name__}", None)
            if method is None:
                raise UntranslatableError(
                    f"{_where(self.function, statement)}: {type(statement).__name__} does not "
                    "translate"
                )
            yield from method(statement, "    " * depth, depth)

    def assign_local(self, name: str, kind: str, node: ast.AST) -> str:
        if name in _DIMENSIONS and name in self.params:
            raise UntranslatableError(f"{_where(self.function, node)}: {name} rebound")
        if name in self.param_types:
            if self.param_types[name] in _ELEMENT:
                raise UntranslatableError(f"{_where(self.function, node)}: an array rebound")
            return self.local_name(name, node)
        self.locals[name] = _unify(self.locals.get(name), kind)
        return self.local_name(name, node)

    def typed_expr(self, node: ast.expr) -> tuple[str, str]:
        try:
            return self.expr(node)
        except UntranslatableError:
            if self._unknown_names(node):
                raise _UnknownTypeError from None
            raise

    def _unknown_names(self, node: ast.AST) -> bool:
        import builtins

        return any(
            isinstance(n, ast.Name)
            and self.type_of_name(n.id) is None
            and n.id not in self.globals
            and n.id not in self.namespaces
            and n.id not in self.params
            and not hasattr(builtins, n.id)
            for n in ast.walk(node)
        )

    def stmt_Expr(self, node: ast.Expr, pad: str, depth: int) -> Iterator[str]:
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return  # a comment string
        if not isinstance(node.value, ast.Call):
            raise UntranslatableError(f"{_where(self.function, node)}: an expression statement")
        text, _ = self.call(node.value)
        yield f"{pad}{text};"

    def stmt_Pass(self, node: ast.Pass, pad: str, depth: int) -> Iterator[str]:
        yield from ()

    def stmt_Break(self, node: ast.Break, pad: str, depth: int) -> Iterator[str]:
        yield f"{pad}break;"

    def stmt_Continue(self, node: ast.Continue, pad: str, depth: int) -> Iterator[str]:
        yield f"{pad}continue;"

    def stmt_Assign(self, node: ast.Assign, pad: str, depth: int) -> Iterator[str]:
        if len(node.targets) != 1:
            raise UntranslatableError(f"{_where(self.function, node)}: a chained assignment")
        target, value = node.targets[0], node.value
        if isinstance(target, ast.Name) and self.is_offsets_call(value):
            self.namespaces[target.id] = self.offsets_namespace()
            return
        if isinstance(target, ast.Tuple):
            yield from self.assign_tuple(target, value, pad)
            return
        yield from self.assign_one(target, value, pad)

    def is_offsets_call(self, value: ast.expr) -> bool:
        from robtrack.compiled import layout

        if not isinstance(value, ast.Call):
            return False
        try:
            callee = self.callee(value)
        except UntranslatableError:
            return False
        if callee is not layout.scratch_offsets:
            return False
        names = [a.id if isinstance(a, ast.Name) else None for a in value.args]
        if names != ["n", "m"] or "n" not in self.params or "m" not in self.params:
            raise UntranslatableError(f"{_where(self.function, value)}: offsets of other sizes")
        return True

    def offsets_namespace(self) -> _Namespace:
        from robtrack.compiled._scratch import ScratchOffsets

        return _Namespace("O_", frozenset(ScratchOffsets._fields))

    def assign_one(self, target: ast.expr, value: ast.expr, pad: str) -> Iterator[str]:
        text, kind = self.typed_expr(value)
        if isinstance(target, ast.Name):
            yield f"{pad}{self.assign_local(target.id, kind, target)} = {text};"
        elif isinstance(target, ast.Subscript):
            array, _ = self.array(target)
            if self.type_of_name(target.value.id) != W:  # type: ignore[union-attr]
                raise UntranslatableError(f"{_where(self.function, target)}: a read-only array")
            index, index_kind = self.expr(target.slice)
            if index_kind == F64:
                raise UntranslatableError(f"{_where(self.function, target)}: a float index")
            yield f"{pad}{array}[{index}] = {text};"
        else:
            raise UntranslatableError(f"{_where(self.function, target)}: this assignment target")

    def assign_tuple(self, target: ast.Tuple, value: ast.expr, pad: str) -> Iterator[str]:
        names = target.elts
        if not all(isinstance(n, ast.Name) for n in names):
            raise UntranslatableError(f"{_where(self.function, target)}: unpacking into non-names")
        if isinstance(value, ast.Tuple):
            if len(value.elts) != len(names):
                raise UntranslatableError(f"{_where(self.function, target)}: unpacking lengths")
            # Python evaluates the whole right side first
            values = [self.typed_expr(v) for v in value.elts]
            read = {n.id for v in value.elts for n in ast.walk(v) if isinstance(n, ast.Name)}
            written = {n.id for n in names}  # type: ignore[attr-defined]
            if read & written:
                raise UntranslatableError(f"{_where(self.function, target)}: a swap")
            for name, (text, kind) in zip(names, values, strict=True):
                local = self.assign_local(name.id, kind, name)  # type: ignore[attr-defined]
                yield f"{pad}{local} = {text};"
            return
        if not isinstance(value, ast.Call):
            raise UntranslatableError(f"{_where(self.function, target)}: unpacking a non-tuple")
        try:
            text, kinds = self.call(value)
        except UntranslatableError:
            if self._unknown_names(value):
                raise _UnknownTypeError from None
            raise
        if not isinstance(kinds, tuple) or len(kinds) != len(names):
            raise UntranslatableError(f"{_where(self.function, target)}: unpacking a call")
        self.temporaries += 1
        temporary = f"t{self.temporaries}"
        yield f"{pad}{{"
        yield f"{pad}    const {text.split('(', 1)[0]}_t {temporary} = {text};"
        for i, (name, kind) in enumerate(zip(names, kinds, strict=True)):
            if name.id == "_":  # type: ignore[attr-defined]
                continue
            local = self.assign_local(name.id, kind, name)  # type: ignore[attr-defined]
            yield f"{pad}    {local} = {temporary}.v{i};"
        yield f"{pad}}}"

    def stmt_AugAssign(self, node: ast.AugAssign, pad: str, depth: int) -> Iterator[str]:
        op = type(node.op)
        if op not in _ARITHMETIC and op is not ast.Div:
            raise UntranslatableError(f"{_where(self.function, node)}: {op.__name__}=")
        binary = ast.BinOp(left=_load(node.target), op=node.op, right=node.value)
        ast.copy_location(binary, node)
        yield from self.assign_one(node.target, binary, pad)

    def stmt_Return(self, node: ast.Return, pad: str, depth: int) -> Iterator[str]:
        if node.value is None:
            if self.returns is not None:
                raise UntranslatableError(f"{_where(self.function, node)}: mixed returns")
            yield f"{pad}return;"
            return
        if isinstance(node.value, ast.Tuple):
            values = [self.typed_expr(v) for v in node.value.elts]
            kinds = tuple(k for _, k in values)
            if isinstance(self.returns, tuple):
                kinds = tuple(_unify(a, b) for a, b in zip(self.returns, kinds, strict=True))
            self.returns = kinds
            fields = ", ".join(t for t, _ in values)
            yield f"{pad}return ({self.c_name}_t){{{fields}}};"
            return
        text, kind = self.typed_expr(node.value)
        if isinstance(self.returns, tuple):
            raise UntranslatableError(f"{_where(self.function, node)}: mixed returns")
        self.returns = _unify(self.returns, kind)
        yield f"{pad}return {text};"

    def stmt_If(self, node: ast.If, pad: str, depth: int) -> Iterator[str]:
        test, _ = self.typed_expr(node.test)
        yield f"{pad}if ({test}) {{"
        yield from self.block(node.body, depth + 1)
        if node.orelse:
            yield f"{pad}}} else {{"
            yield from self.block(node.orelse, depth + 1)
        yield f"{pad}}}"

    def stmt_While(self, node: ast.While, pad: str, depth: int) -> Iterator[str]:
        if node.orelse:
            raise UntranslatableError(f"{_where(self.function, node)}: while … else")
        test, _ = self.typed_expr(node.test)
        yield f"{pad}while ({test}) {{"
        yield from self.block(node.body, depth + 1)
        yield f"{pad}}}"

    def stmt_For(self, node: ast.For, pad: str, depth: int) -> Iterator[str]:
        import builtins

        where = _where(self.function, node)
        if node.orelse or not isinstance(node.target, ast.Name):
            raise UntranslatableError(f"{where}: only for NAME in range(…) translates")
        if not isinstance(node.iter, ast.Call) or self.callee(node.iter) is not builtins.range:
            raise UntranslatableError(f"{where}: only for NAME in range(…) translates")
        bounds = [self.typed_expr(a) for a in node.iter.args]
        if not 1 <= len(bounds) <= 3 or any(k == F64 for _, k in bounds):
            raise UntranslatableError(f"{where}: range of these arguments")
        start, stop = ("0", bounds[0][0]) if len(bounds) == 1 else (bounds[0][0], bounds[1][0])
        step = 1
        if len(bounds) == 3:
            try:
                step = ast.literal_eval(node.iter.args[2])
            except ValueError:
                step = 0
            if not isinstance(step, int) or isinstance(step, bool) or step == 0:
                raise UntranslatableError(f"{where}: a range step that is not a constant")
        variable = self.assign_local(node.target.id, I64, node.target)
        self.temporaries += 1
        k, end = f"k{self.temporaries}", f"e{self.temporaries}"
        # Python's range: the bounds evaluated once, the variable set from a counter of its own
        # (an assignment to it in the body does not change the iteration) and left at the last
        # value after the loop
        compare = "<" if step > 0 else ">"
        yield f"{pad}for (i64 {k} = {start}, {end} = {stop}; {k} {compare} {end}; {k} += {step}) {{"
        yield f"{pad}    {variable} = {k};"
        yield from self.block(node.body, depth + 1)
        yield f"{pad}}}"


class _UnknownTypeError(Exception):
    """A name whose type the inference has not reached yet."""


def _load(target: ast.expr) -> ast.expr:
    copy = ast.parse(ast.unparse(target), mode="eval").body
    ast.copy_location(copy, target)
    for node in ast.walk(copy):
        ast.copy_location(node, target)
    return copy


def _always_returns(statements: list[ast.stmt]) -> bool:
    if not statements:
        return False
    last = statements[-1]
    if isinstance(last, ast.Return):
        return True
    if isinstance(last, ast.If):
        return _always_returns(last.body) and _always_returns(last.orelse)
    return False


class _Translator:
    """Translates a set of entry functions and everything they call, once each."""

    def __init__(self) -> None:
        self.result = Translation()
        self.engine = engine_functions()
        self.active: set[tuple[int, tuple[str, ...]]] = set()
        self.prefixes: dict[str, str] = {}

    def c_name(self, function: Any, types: tuple[str, ...]) -> str:
        py = function.py_func
        if not _NAME.match(py.__name__):
            raise UntranslatableError(f"{_where(function)}: the name is not ASCII")
        module = py.__module__
        if module not in self.prefixes:
            self.prefixes[module] = f"f{len(self.prefixes)}"
        base = f"{self.prefixes[module]}_{py.__name__}"
        name, k = base, 1
        while name in self.result.names:
            k += 1
            name = f"{base}_{k}"
        return name

    def function(self, function: Any, types: tuple[str, ...]) -> _Function:
        key = (id(function), types)
        if key in self.result.by_key:
            return self.result.by_key[key]
        if key in self.active:
            raise UntranslatableError(f"{_where(function)}: recursion")
        self.active.add(key)
        name = self.c_name(function, types)
        self.result.names.add(name)
        translated = _FunctionTranslator(self, function, types, name).translate()
        self.active.discard(key)
        self.result.by_key[key] = translated
        self.result.functions.append(translated)
        return translated

    def call(self, caller: _FunctionTranslator, value: Any, node: ast.Call,
             args: list[tuple[str, str]]) -> tuple[str, str | tuple[str, ...] | None]:  # fmt: skip
        names = list(inspect.signature(getattr(value, "py_func", value)).parameters)
        where = _where(caller.function, node)
        if len(names) != len(args):
            raise UntranslatableError(f"{where}: a call with {len(args)} of {len(names)} arguments")
        kept = []
        for name, (text, kind) in zip(names, args, strict=True):
            if name in _DIMENSIONS:
                if text != _DIMENSIONS[name]:
                    raise UntranslatableError(f"{where}: {name} must be passed the variant's own")
                continue
            kept.append((text, kind))
        engine = self.engine.get(id(value))
        if engine is not None:
            stated = engine[1]
            return f"{stated.c_name}({', '.join(t for t, _ in kept)})", stated.returns
        types = tuple(kind for _, kind in kept)
        translated = self.function(value, types)
        return f"{translated.c_name}({', '.join(t for t, _ in kept)})", translated.returns


def translate(*groups: dict[str, Any]) -> tuple[list[str], dict[str, str]]:
    """The C text of each group of entries (a role, e.g. ``"CONTROL_LAW"``, mapped to a numba
    function, translated at its interface types, :func:`interface_types`) with every function
    they call that an earlier group did not, and the C name of each role's function. A group's
    text comes after the earlier groups' (a later group may call their functions). Raises
    :class:`UntranslatableError` naming the construct and its line."""
    translator = _Translator()
    roles: dict[str, str] = {}
    texts = []
    for group in groups:
        start = len(translator.result.functions)
        for role, function in group.items():
            if not (_is_dispatcher(function) and _NAME.match(role)):
                raise UntranslatableError(f"{role}: not a numba function")
            roles[role] = translator.function(function, interface_types(function)).c_name
        texts.append("\n".join(f.text for f in translator.result.functions[start:]))
    return texts, roles


def interface_types(function: Any) -> tuple[str, ...]:
    """The C types of an interface function's kept parameters: the three arrays by name, ``t``
    a double, every other one an integer offset, index or flag (as ``csrc/kernel.c`` passes
    them)."""
    names = inspect.signature(function.py_func).parameters
    return tuple(_POINTERS.get(p, F64 if p == "t" else I64) for p in names if p not in _DIMENSIONS)


def translatable(function: Callable[..., Any]) -> str | None:
    """None when the function translates at its interface types, otherwise why not."""
    try:
        translate({"ENTRY": function})
    except UntranslatableError as exc:
        return str(exc)
    return None
