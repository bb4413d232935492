"""numba options of the grid kernels, shared by their modules.

No kernel uses fastmath (which would let LLVM reassociate and contract the sums, so
results would depend on the compiler's choices); vectorising the element-wise column
loops does not change a bit.  Vectorisation needs LLVM to check at run time that the
~30 rows a column loop touches do not overlap; its default limit is 8 such checks,
which the zone loop exceeds, so importing this module raises LLVM's limits
(``-runtime-memory-check-threshold`` and friends, process-wide; they only let more
loops vectorise, results are unchanged).  The kernels compile at their first call,
after every module that sets an option has been imported.
"""
from __future__ import annotations

import llvmlite.binding as _llvm

for _opt in ("-runtime-memory-check-threshold=1024", "-memory-check-merge-threshold=1024",
             "-vectorize-memory-check-threshold=1024"):
    try:
        _llvm.set_option("parmca", _opt)
    except Exception:  # pragma: no cover - an LLVM without the option: scalar code, same results
        pass

#: options of every grid kernel
OPTS = dict(cache=True, fastmath=False, nogil=True, error_model="numpy", boundscheck=False)
