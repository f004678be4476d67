"""Calling a C function by its address from compiled code, with pointers into the scratch.

The generated code of a serial chain (:mod:`robtrack.compiled.chain_code`) is loaded at run time,
so its address cannot be a constant of the cached compiled kernel: the scratch carries it (a double
holds any user-space address exactly, below 2⁵³) and these intrinsics turn it back into a
function pointer and pass the addresses of ``w[offset]`` for each offset. ``void`` functions of
doubles only. Nothing here checks the address: the serial chain writes it, from the library it
loaded in this process, when a run is packed.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


def _codegen(context, builder, signature, args):
    address, array, *offsets = args
    data = context.make_array(signature.args[1])(context, builder, array).data
    double_pointer = ir.DoubleType().as_pointer()
    function_type = ir.FunctionType(ir.VoidType(), [double_pointer] * len(offsets))
    integer_address = builder.fptoui(address, cgutils.intp_t)
    function = builder.inttoptr(integer_address, function_type.as_pointer())
    pointers = []
    for value, kind in zip(offsets, signature.args[2:], strict=True):
        index = context.cast(builder, value, kind, types.intp)
        pointers.append(builder.gep(data, [index]))
    builder.call(function, pointers)
    return context.get_dummy_value()


def _typed(address, array, offsets):
    """(signature, codegen) for a float64 address, a float64 array and integer offsets."""
    if not isinstance(address, types.Float) or not isinstance(array, types.Array):
        return None
    if array.dtype != types.float64 or not all(isinstance(o, types.Integer) for o in offsets):
        return None
    return types.void(address, array, *offsets), _codegen


@intrinsic
def call3(typingctx, address, w, a, b, c):
    """f(&w[a], &w[b], &w[c]) for the C function f at ``address`` (a float64)."""
    return _typed(address, w, (a, b, c))


@intrinsic
def call4(typingctx, address, w, a, b, c, d):
    """f(&w[a], &w[b], &w[c], &w[d])."""
    return _typed(address, w, (a, b, c, d))


@intrinsic
def call6(typingctx, address, w, a, b, c, d, e, f):
    """f(&w[a], …, &w[f])."""
    return _typed(address, w, (a, b, c, d, e, f))
