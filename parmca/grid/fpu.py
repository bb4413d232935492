"""Flush-to-zero / denormals-are-zero for the calling thread (x86-64 MXCSR bits 0x8040).

A wavefront running into a field of zeros creates subnormal floats, which x86 cores
handle tens of times slower than normal numbers (see the design note on performance).
numba's ``fastmath`` does not set FTZ/DAZ, so this module reads and writes the MXCSR
register directly through the LLVM intrinsics ``llvm.x86.sse.stmxcsr`` and
``llvm.x86.sse.ldmxcsr`` compiled by numba: no C compiler is needed at run time.

MXCSR is per thread: call :func:`enable_flush_to_zero` in the thread that runs the
kernels (the main thread; parmca's numba kernels are single-threaded).  With FTZ|DAZ
on, results below ~2.2e-308 become 0: physically irrelevant, but it changes the last
bits of nothing else, so runs with and without it agree to within 1e-300 absolute.
"""
from __future__ import annotations

import platform

FTZ = 0x8000
DAZ = 0x0040
_MASK = FTZ | DAZ

_IS_X86_64 = platform.machine().lower() in ("x86_64", "amd64")

if _IS_X86_64:
    from llvmlite import ir
    from numba import njit, types
    from numba.core import cgutils
    from numba.extending import intrinsic

    @intrinsic
    def _stmxcsr(typingctx):
        def codegen(context, builder, signature, args):
            i32 = ir.IntType(32)
            slot = cgutils.alloca_once(builder, i32)
            fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(8).as_pointer()])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse.stmxcsr")
            builder.call(fn, [builder.bitcast(slot, ir.IntType(8).as_pointer())])
            return builder.load(slot)
        return types.uint32(), codegen

    @intrinsic
    def _ldmxcsr(typingctx, value):
        def codegen(context, builder, signature, args):
            i32 = ir.IntType(32)
            slot = cgutils.alloca_once(builder, i32)
            builder.store(args[0], slot)
            fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(8).as_pointer()])
            fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.sse.ldmxcsr")
            builder.call(fn, [builder.bitcast(slot, ir.IntType(8).as_pointer())])
            return context.get_dummy_value()
        return types.void(types.uint32), codegen

    @njit(cache=True)
    def get_mxcsr():
        """Current MXCSR value of the calling thread."""
        return _stmxcsr()

    @njit(cache=True)
    def _set_mxcsr(value):
        _ldmxcsr(value)


def flush_to_zero_enabled() -> bool:
    """True when both FTZ and DAZ are set for the calling thread."""
    if not _IS_X86_64:
        return False
    return (int(get_mxcsr()) & _MASK) == _MASK


def enable_flush_to_zero(on: bool = True) -> bool:
    """Set (``on=True``) or clear FTZ|DAZ for the calling thread.

    Returns
    -------
    bool
        Whether the register now has the requested setting (``False`` on machines
        that are not x86-64, where nothing is changed).
    """
    if not _IS_X86_64:
        return False
    import numpy as np
    cur = int(get_mxcsr())
    new = (cur | _MASK) if on else (cur & ~_MASK)
    _set_mxcsr(np.uint32(new))
    return flush_to_zero_enabled() == bool(on)
