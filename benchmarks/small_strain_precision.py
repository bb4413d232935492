"""What float32 arithmetic would buy the small-strain step (issue 14): a stand-alone model
of the fused small-strain sweep (parmca/grid/kernels.py ``sweep_small``: per node column
the corner forces of the zone column to its east into a two-column buffer, the node
velocities from the four zones around each node, then the stress of the zone column to its
west; square zones, one material, no boundaries, sources or Cerjan factors), timed in
three precisions:

``f64``       state and arithmetic in float64 (``grid.precision = "double"``)
``f32store``  state in float32, arithmetic in float64 (``grid.precision = "single"``: every
              load widened, one rounding per store)
``f32arith``  state and arithmetic in float32 (not built: 16 lanes per AVX-512 vector
              instead of 8)

Usage: ``python benchmarks/small_strain_precision.py [--n 1000] [--rounds 3]``; prints
the process CPU time per step (median of 7 x 10 steps after one warm-up) per variant and
round. Figures: BENCHMARKS.md, "float32 arithmetic in the small-strain step".
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit


def make(W):
    """The sweep with arithmetic in ``W`` (numpy float type); the state's dtype is the
    arrays'. Every literal is a ``W`` so that float32 stays float32."""
    c05, c13, c2, zero = W(0.5), W(1.0 / 3.0), W(2.0), W(0.0)

    @njit(boundscheck=False, error_model="numpy")
    def forces(P, Z, M, i, nz, ih2, hh, o):
        for k in range(nz):
            u0 = W(P[i, 2, k]); w0 = W(P[i, 3, k]); u1 = W(P[i + 1, 2, k]); w1 = W(P[i + 1, 3, k])  # noqa: E702
            u2 = W(P[i + 1, 2, k + 1]); w2 = W(P[i + 1, 3, k + 1])  # noqa: E702
            u3 = W(P[i, 2, k + 1]); w3 = W(P[i, 3, k + 1])  # noqa: E702
            du02 = u0 - u2; du13 = u1 - u3; dw02 = w0 - w2; dw13 = w1 - w3  # noqa: E702
            div = ih2 * (du13 - du02) - ih2 * (dw02 + dw13)
            comp = max(-div, zero)
            pq = W(Z[i, 3, k]) + comp * (M[2, k] * comp + M[3, k])
            qhx = M[4, k] * ((u0 - u1) + (u2 - u3)) + W(Z[i, 4, k])
            qhz = M[4, k] * ((w0 - w1) + (w2 - w3)) + W(Z[i, 5, k])
            nxz = W(Z[i, 2, k]); txx = W(Z[i, 0, k]) - pq; tzz = W(Z[i, 1, k]) - pq  # noqa: E702
            o[0, k] = qhx + hh * (txx + nxz); o[1, k] = qhz + hh * (nxz + tzz)  # noqa: E702
            o[2, k] = hh * (nxz - txx) - qhx; o[3, k] = hh * (tzz - nxz) - qhz  # noqa: E702
            o[4, k] = c2 * qhx; o[5, k] = c2 * qhz  # noqa: E702

    @njit(boundscheck=False, error_model="numpy")
    def nodes(P, west, east, invm, i, nz, dt):
        for k in range(1, nz):
            fx = ((west[4, k - 1] - west[0, k - 1]) - (east[2, k - 1] + east[4, k - 1])) + (west[2, k] + east[0, k])
            fz = ((west[5, k - 1] - west[1, k - 1]) - (east[3, k - 1] + east[5, k - 1])) + (west[3, k] + east[1, k])
            P[i, 2, k] = W(P[i, 2, k]) + dt * fx * invm[i, k]
            P[i, 3, k] = W(P[i, 3, k]) + dt * fz * invm[i, k]

    @njit(boundscheck=False, error_model="numpy")
    def zones(P, Z, M, j, nz, dt, ih2):
        for k in range(nz):
            u0 = W(P[j, 2, k]); w0 = W(P[j, 3, k]); u1 = W(P[j + 1, 2, k]); w1 = W(P[j + 1, 3, k])  # noqa: E702
            u2 = W(P[j + 1, 2, k + 1]); w2 = W(P[j + 1, 3, k + 1])  # noqa: E702
            u3 = W(P[j, 2, k + 1]); w3 = W(P[j, 3, k + 1])  # noqa: E702
            du02 = u0 - u2; du13 = u1 - u3; dw02 = w0 - w2; dw13 = w1 - w3  # noqa: E702
            lxx = ih2 * (du13 - du02); lxz = -ih2 * (du02 + du13)  # noqa: E702
            lzx = ih2 * (dw13 - dw02); lzz = -ih2 * (dw02 + dw13)  # noqa: E702
            div = lxx + lzz
            third = div * c13
            Z[j, 3, k] = W(Z[j, 3, k]) - dt * (M[0, k] * div)
            Z[j, 0, k] = W(Z[j, 0, k]) + dt * (M[1, k] * (lxx - third))
            Z[j, 1, k] = W(Z[j, 1, k]) + dt * (M[1, k] * (lzz - third))
            Z[j, 2, k] = W(Z[j, 2, k]) + dt * (M[1, k] * (c05 * (lxz + lzx)))
            khg = dt * M[5, k]
            Z[j, 4, k] = W(Z[j, 4, k]) - khg * ((u0 - u1) + (u2 - u3))
            Z[j, 5, k] = W(Z[j, 5, k]) - khg * ((w0 - w1) + (w2 - w3))

    @njit(boundscheck=False, error_model="numpy")
    def sweep(P, Z, invm, M, nz, nzc, dt, ih2, hh, buf):
        for i in range(nzc + 1):
            if i < nzc:
                forces(P, Z, M, i, nz, ih2, hh, buf[i & 1])
            if 1 <= i < nzc:
                nodes(P, buf[(i - 1) & 1], buf[i & 1], invm, i, nz, dt)
            if i >= 2:
                zones(P, Z, M, i - 1, nz, dt, ih2)

    return sweep


VARIANTS = {"f64": (np.float64, np.float64), "f32store": (np.float32, np.float64), "f32arith": (np.float32, np.float32)}


def time_variant(name, n):
    T, W = VARIANTS[name]
    sweep = make(W)
    rng = np.random.default_rng(0)
    P = (rng.standard_normal((n + 1, 4, n + 1)) * 1e-3).astype(T)
    Z = rng.standard_normal((n, 6, n)).astype(T)
    invm = np.full((n + 1, n + 1), 1e-3, dtype=W)
    M = np.full((6, n), 1e-3, dtype=W)
    buf = np.zeros((2, 6, n), dtype=W)
    args = (P, Z, invm, M, n, n, W(1e-4), W(0.25), W(1.0), buf)
    sweep(*args)
    ts = []
    for _ in range(7):
        t0 = time.process_time()
        for _ in range(10):
            sweep(*args)
        ts.append((time.process_time() - t0) / 10)
    return float(np.median(ts))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="zones per side (default 1000)")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of the three variants (default 3)")
    a = ap.parse_args()
    for r in range(a.rounds):
        t = {name: time_variant(name, a.n) for name in VARIANTS}
        print(f"round {r + 1}, {a.n} x {a.n} zones, ms per step (CPU): "
              + ", ".join(f"{k} {1e3 * v:.2f}" for k, v in t.items())
              + f"; f32arith over f32store {t['f32store'] / t['f32arith']:.2f}x, "
              f"over f64 {t['f64'] / t['f32arith']:.2f}x",
              flush=True)


if __name__ == "__main__":
    main()
