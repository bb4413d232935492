"""Small automata cases on several ``px x pz`` block shapes in one job.

Usage: ``mpirun -n N python -m mpi4py tests/mpi/mca_blocks_case.py OUTDIR PHASES``

``PHASES``: phases separated by ``;``, each a comma-separated list of runs ``CASE:PXxPZ``
run side by side on consecutive ranks of the job (the first ``px pz`` ranks the first
run, the next ones the second ...; ``CASE:PXxPZ<AxB`` runs half-way on ``A x B``, then
hands the state to ``PX x PZ`` as a checkpoint restart on another decomposition does,
through :meth:`parmca.model.Model.redistribute_state`'s rule: each rank takes the
records whose position at the last search lies in its box). One job runs them all so
that the start of the job (imports, the numba cache) is paid once, and ranks do not
wait idle while others run.

CASE:

``wave-hex``, ``wave-square``
    a 30 x 20 block of automata with a Ricker line load on its free top (elastic,
    lumped mass), ``wave-hex-corrected`` with the dispersion-corrected mass; 100 steps.
``tear-hex``
    a free 30 x 16 hexagonal plate with a weak notch at the middle of its bottom, its
    two halves flying apart (+-``PULL`` in x) while the whole plate drifts down and to
    the right by ``DRIFT``, so that pairs break along the notch's column and automata
    cross the block edges and the corner at the middle of the plate on 2 x 2 blocks.

Rank 0 of each run writes ``OUTDIR/CASE_SHAPE.npz`` (``<`` written ``-from-``): the final
owned fields of every automaton sorted by gid (:func:`parmca.mca.examples.gather_sorted`),
``traces`` (nt, nrec, 2) summed over ranks from the owned receiver samples, ``owners``
(nrec,) how many ranks owned each receiver, ``broken`` (the broken pairs: gids and
step), ``nbroken``, ``linked``, ``energy`` and the migrations seen: ``migrated`` (the
automata that changed rank) and ``corner`` (those that moved to a diagonal neighbour,
across a block corner, at one neighbour search).
"""
import sys

import numpy as np
from mpi4py import MPI

from parmca.layout import Layout, RegionExtent
from parmca.loads import Force
from parmca.mca.examples import RHO, VP, VS, gather_sorted
from parmca.mca.records import AUT_SLICES
from parmca.mca.solver import MCASolver
from parmca.mca.spec import MCASpec
from parmca.sources import RickerSource

NSTEPS = {"wave": 100, "tear": 700}
DRIFT = (-5.7, -8.66)
PULL = 1.0
#: the tear's search skin (fraction of d): twice the default, so that the searches are
#: further apart and an automaton passing by the block corner crosses both of its edges
#: between two of them
SKIN = 0.5
RECEIVERS = np.array([[x, z] for x in (0.5, 7.25, 15.0, 22.0, 29.5) for z in (0.0, -5.0, -10.0, -14.5)])


def spec_of(case):
    kind, packing, *rest = case.split("-")
    mass = "corrected" if rest == ["corrected"] else "lumped"
    if kind == "wave":
        return MCASpec(packing=packing, d=1.0, x0=0.0, x1=30.0, z0=-20.0, z1=0.0, rho=RHO, vp=VP, vs=VS,
                       mass=mass)
    xc, height = 15.0, 16.0
    sigma_t = 1e-3 * 2 * RHO * VS ** 2 * 1.25

    def weak(x, z):
        notch = (np.abs(x - xc) < 0.6) & (z < -height + 4.0)
        return np.where(notch, 1e-3 * sigma_t, sigma_t)

    return MCASpec(packing=packing, d=1.0, x0=0.0, x1=30.0, z0=-height, z1=0.0, rho=RHO, vp=VP, vs=VS,
                   sigma_t=weak, sigma_c=lambda x, z: 10.0 * weak(x, z), friction=0.5, mass=mass,
                   skin=SKIN)


def solver_on(comm, case, shape):
    spec = spec_of(case)
    lay = Layout(comm, [RegionExtent("mca", spec.ncols, spec.nrows, spec.x0, spec.x1)],
                 block_settings={"mca": shape} if shape[1] > 1 else {})
    forces = ()
    if case.startswith("wave"):
        f0 = VS / 12.0
        forces = (Force(x=10.25, z=0.0, width=3.0, direction=(0.3, -1.0), magnitude=1e6,
                        stf=RickerSource(f0=f0, t0=1.2 / f0)),)
    s = MCASolver(spec, lay.strip("mca"), forces=forces)
    return s, spec


def start(s, spec, case):
    if case.startswith("tear"):
        s.track_energy = False
        x = s.initial_position[:, 0]
        s.velocity[:, 0] = DRIFT[0] + PULL * np.sign(x - 0.5 * (spec.x0 + spec.x1))
        s.velocity[:, 1] = DRIFT[1]


def owners_of(s):
    """(gid, rank in the run's communicator) of the owned automata, on every rank."""
    parts = s.comm.allgather(s.gid.copy())
    return {int(g): r for r, p in enumerate(parts) for g in p}


def run(comm, out, case, shape, before=None):
    s, spec = solver_on(comm, case, before or shape)
    start(s, spec, case)
    dt = s.stable_dt(0.9)
    nt = NSTEPS[case.split("-")[0]]
    traces = np.zeros((nt, len(RECEIVERS), 2))
    owners = np.zeros(len(RECEIVERS))
    migrated, corner = set(), set()
    last, searches = owners_of(s), s.n_searches
    for n in range(nt):
        if before and n == nt // 2:
            parts = comm.allgather(s.get_state())
            s, spec = solver_on(comm, case, shape)
            s.track_energy = not case.startswith("tear")
            aut = np.concatenate([p["aut"] for p in parts])
            xref = aut[:, AUT_SLICES["xref"]]
            mine = s.owns(xref[:, 0], xref[:, 1])
            s.set_state({"aut": aut[mine], "pairs": np.concatenate([p["pairs"] for p in parts]),
                         "steps": parts[0]["steps"], "t": parts[0]["t"],
                         "broken_log": (np.concatenate([p["broken_log"] for p in parts]) if comm.rank == 0
                                        else np.zeros((0, 3), np.int64)),
                         "ke": parts[0]["ke"] if comm.rank == 0 else np.zeros(3)})
            last, searches = owners_of(s), s.n_searches
        s.step(dt, n * dt)
        if s.n_searches != searches and comm.size > 1:
            now = owners_of(s)
            px, pz = s.strip.dims if hasattr(s.strip, "dims") else (comm.size, 1)
            for g, r in now.items():
                if last[g] != r:
                    migrated.add(g)
                    if r // pz != last[g] // pz and r % pz != last[g] % pz:
                        corner.add(g)
            last, searches = now, s.n_searches
        if not case.startswith("wave"):
            continue
        v, owned = s.sample_velocity(RECEIVERS)
        traces[n] = np.where(owned[:, None], v, 0.0)
        if n == 0:
            owners = owned.astype(float)
    total = np.zeros_like(traces) if comm.rank == 0 else None
    comm.Reduce(traces, total, op=MPI.SUM, root=0)
    own_total = np.zeros_like(owners) if comm.rank == 0 else None
    comm.Reduce(owners, own_total, op=MPI.SUM, root=0)
    e = s.energies()
    g = gather_sorted(s)
    broken = s.broken_pairs()
    counts = s.pair_counts()
    if comm.rank == 0:
        np.savez(out, traces=total, owners=own_total, broken=broken, nbroken=counts["broken"],
                 linked=counts["linked"], energy=e["total"], migrated=len(migrated), corner=len(corner),
                 searches=s.n_searches, **g)


def main(outdir, phases):
    world = MPI.COMM_WORLD
    for phase in phases.split(";"):
        runs, first = [], 0
        for item in phase.split(","):
            case, shape = item.split(":")
            now, _, before = shape.partition("<")
            dims = tuple(int(v) for v in now.split("x"))
            prev = tuple(int(v) for v in before.split("x")) if before else None
            runs.append((first, first + dims[0] * dims[1], case, dims, prev, shape.replace("<", "-from-")))
            first += dims[0] * dims[1]
        if first > world.size:
            raise SystemExit(f"phase {phase!r} needs {first} ranks, the job has {world.size}")
        mine = next((r for r in runs if r[0] <= world.rank < r[1]), None)
        comm = world.Split(runs.index(mine) if mine else MPI.UNDEFINED, world.rank)
        if mine is not None:
            _, _, case, dims, prev, name = mine
            run(comm, f"{outdir}/{case}_{name}.npz", case, dims, prev)
            comm.Free()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
