"""Packed IEEE divisions for the scalar formulas of the automata (:mod:`.formulas`, the
fused kernels).

The walks of the MCA step are bound by their divisions and square roots, which
numba leaves scalar: the loops gather their operands through the pair indices (the
loop vectoriser does not take them) and numba runs LLVM without its SLP vectoriser
(``NUMBA_SLP_VECTORIZE`` is 0 by default), which would otherwise pair the independent
divisions of one pair or automaton (``dx/r`` and ``dz/r``, ``dt fx/m`` and
``dt fz/m``). The divider of a core takes a packed division of two (SSE/AVX ``divpd``
xmm) or four (ymm) doubles in about the time of one scalar ``divsd`` (Zen 3: 4.5 and 5
cycles against 4.5; Intel since Skylake alike), so these functions issue the
independent quotients of a formula as ONE packed ``fdiv`` of LLVM vectors.

Each lane of a vector ``fdiv`` is the correctly rounded IEEE quotient of its operands,
exactly what the scalar division gives: the results are the same to the bit on every
machine (no ``fastmath``, no reciprocal). They are ``@intrinsic`` functions of scalars,
inlined into the calling kernel like the formulas.
"""
from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_F64 = ir.DoubleType()
_I32 = ir.IntType(32)


def _packed_quotients(context, builder, return_type, nums, dens, width):
    """``nums[k] / dens[k]`` as one ``fdiv`` of ``width``-lane vectors (the lanes beyond
    the operands divide 1 by 1), returned as a tuple."""
    vt = ir.VectorType(_F64, width)
    one = ir.Constant(_F64, 1.0)
    num = ir.Constant(vt, ir.Undefined)
    den = ir.Constant(vt, ir.Undefined)
    for k in range(width):
        num = builder.insert_element(num, nums[k] if k < len(nums) else one, _I32(k))
        den = builder.insert_element(den, dens[k] if k < len(dens) else one, _I32(k))
    q = builder.fdiv(num, den)
    out = [builder.extract_element(q, _I32(k)) for k in range(len(nums))]
    return context.make_tuple(builder, return_type, out)


@intrinsic
def div2(typingctx, a, b, c, d):
    """``(a / c, b / d)`` (float64) as one packed division of two lanes."""
    sig = types.UniTuple(types.float64, 2)(types.float64, types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        a, b, c, d = args
        return _packed_quotients(context, builder, signature.return_type, (a, b), (c, d), 2)

    return sig, codegen


@intrinsic
def div3(typingctx, a, b, c, d, e, f):
    """``(a / d, b / e, c / f)`` (float64) as one packed division of four lanes (the
    fourth divides 1 by 1)."""
    sig = types.UniTuple(types.float64, 3)(*(types.float64,) * 6)

    def codegen(context, builder, signature, args):
        a, b, c, d, e, f = args
        return _packed_quotients(context, builder, signature.return_type, (a, b, c), (d, e, f), 4)

    return sig, codegen
