"""Run under mpirun: a 3-point smoothing iterated with halo exchange on a strip
decomposition must equal the serial result bit for bit; records exchange too."""
import sys

import numpy as np
from mpi4py import MPI

from parmca.halo import StripExchange, exchange_records
from parmca.layout import Layout, RegionExtent

N, NZ, STEPS, G = 37, 5, 20, 1


def serial(a):
    for _ in range(STEPS):
        b = a.copy()
        b[1:-1] = 0.25 * a[:-2] + 0.5 * a[1:-1] + 0.25 * a[2:]
        a = b
    return a


comm = MPI.COMM_WORLD
lay = Layout(comm, [RegionExtent("grid", N, NZ, 0.0, 1.0)])
strip = lay.strip("grid")
rng = np.random.default_rng(1)
full = rng.standard_normal((N, NZ))
ref = serial(full.copy())
a0, a1 = strip.start, strip.stop
local = np.zeros((a1 - a0 + 2 * G, NZ))
local[G:-G] = full[a0:a1]
ex = StripExchange(strip.comm, strip.left, strip.right)
for _ in range(STEPS):
    ex.start([local], G)
    ex.finish()
    new = local.copy()
    new[G:-G] = 0.25 * local[:-2] + 0.5 * local[1:-1] + 0.25 * local[2:]
    # physical edges keep their values, as in the serial reference
    if strip.left == MPI.PROC_NULL:
        new[G] = local[G]
    if strip.right == MPI.PROC_NULL:
        new[-G - 1] = local[-G - 1]
    local = new
parts = comm.gather(local[G:-G], root=0)

# accumulate mode: each rank adds 1 into its right ghost, which lands on the neighbour's
# first owned column
acc = np.zeros((a1 - a0 + 2, 1))
acc[-1] = 1.0
ex.exchange([acc], 1, accumulate=True)
acc_ok = (acc[1, 0] == (1.0 if strip.left != MPI.PROC_NULL else 0.0))

# records: send my rank id (k copies) to each neighbour
me = strip.index
to_l = np.full((me + 1, 2), me, np.int64)
to_r = np.full((me + 2, 2), me, np.int64)
from_l, from_r = exchange_records(strip.comm, strip.left, strip.right, to_l, to_r)
rec_ok = True
if strip.left != MPI.PROC_NULL:
    rec_ok &= from_l.shape == (me - 1 + 2, 2) and np.all(from_l == me - 1)
else:
    rec_ok &= from_l.shape == (0, 2)
if strip.right != MPI.PROC_NULL:
    rec_ok &= from_r.shape == (me + 1 + 1, 2) and np.all(from_r == me + 1)
oks = comm.gather(bool(acc_ok and rec_ok), root=0)
if comm.Get_rank() == 0:
    got = np.concatenate(parts)
    assert np.array_equal(got, ref), f"halo result differs: max {np.abs(got - ref).max()}"
    assert all(oks), f"accumulate/records failed on ranks {[k for k, o in enumerate(oks) if not o]}"
    print("halo ok on", comm.Get_size(), "ranks")
