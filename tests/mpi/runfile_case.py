"""Run under mpirun: collective writes where some ranks have nothing to write must not hang,
and the file must hold exactly what the owning ranks wrote."""
import sys

import numpy as np
from mpi4py import MPI

from parmca.output.runfile import RunFile

comm = MPI.COMM_WORLD
rank, size = comm.Get_rank(), comm.Get_size()
path = sys.argv[1]
NA = 10
rf = RunFile(path, comm, case_toml="[case]\nname = 't'\n", case_name="t", layout_text="test",
             receiver_names=["a", "bb"], receiver_positions=np.arange(4.0).reshape(2, 2),
             source_positions=np.ones((1, 2)), n_samples=5, n_snapshots=2, grid_nodes=(6, 3), grid_zones=(5, 2),
             mca_count=NA, dt=0.1)
rf.write_receivers(0, np.arange(5.0), np.ones((2, 5, 2)) * 3.0, np.ones((1, 5, 2)))
# grid held by rank 0 only: the other ranks write nothing
rf.write_grid_field("vx", 1, 0, np.full((6, 3), 2.0) if rank == 0 else None)
# automata: owned round-robin, the last rank owns none
gid = np.array([g for g in range(NA) if g % max(1, size - 1) == rank and rank < size - 1 or size == 1], np.int64)
rf.write_mca_field("x", 1, gid, gid * 10.0)
rf.write_snapshot_meta(1, 0.5, 5)
rf.mark_valid(5, 0.5)
rf.close(True)
