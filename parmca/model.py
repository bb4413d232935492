"""From a validated case to the objects of a run: layout, region solvers, matching lines.

This module translates the case schema (:mod:`parmca.case.schema`) into the settings
of the two solvers (:mod:`parmca.grid`, :mod:`parmca.mca`); the physics lives there.
"""
from __future__ import annotations

import math

import numpy as np
from mpi4py import MPI

from .case.zones import box_sides, in_zones
from .check import block_settings
from .coupling import build_couplings
from .geometry import coupled_sides, material_field, mca_bounds, region_boundaries, region_extents
from .grid import GridSolver, GridSpec
from .layout import Layout
from .loads import Cavity, Force, PlaneWave
from .mca import MCASolver, MCASpec
from .mca.records import AUT_SLICES
from .sources import StepSource, time_function
from .strips import grid_zone_strip, line_grid_strip, mca_strip
from .timestep import substeps, time_step



def make_layout(case, comm) -> Layout:
    return Layout(comm, region_extents(case), case.layout.placement, block_settings=block_settings(case),
                  nested=case.medium.stacking == "zones")


def _layer(medium, load):
    """Selector of the automata whose initial centres lie within the load's layer."""
    t = load.thickness

    def select(x, z):
        return {"left": x < medium.x_min + t, "right": x > medium.x_max - t,
                "bottom": z < -medium.depth + t, "top": z > -t}[load.side]
    return select


class RegionPhases:
    """Four phase methods of (part of) a region under the names the time loop uses."""

    def __init__(self, name, compute_forces, advance_velocity, advance_position, update_internal):
        self.name = name
        self.compute_forces = compute_forces
        self.advance_velocity = advance_velocity
        self.advance_position = advance_position
        self.update_internal = update_internal


class RegionStep:
    """The phase methods of one region solver under the names the time loop uses."""

    def __init__(self, name, solver, claims):
        self.name = name
        self.solver = solver
        self.compute_forces = solver.compute_forces
        self.advance_velocity = solver.advance_velocity
        self.advance_position = solver.advance_position
        self.update_internal = solver.update_internal
        self._claims = claims
        # the receivers ask for the same points every step, and which of them this region
        # claims does not change: the last answer is kept (points, their indices, the
        # claimed points as one array, which the solver's own cache then recognises)
        self._claimed = (None, None, None)
        if name == "grid":
            #: the sub-step phases of the grid's edge at a matching line (same names)
            self.fine = RegionPhases(name, solver.fine_compute_forces, solver.fine_advance_velocity,
                                     solver.fine_advance_position, solver.fine_update_internal)

    def owned_samples(self, points):
        """``(indices, values)``: the points of ``points`` (n, 2) this rank samples in this
        region, ascending, and their velocities (k, 2) (not collective). Only the points
        the region claims are asked for (a point on a matching line belongs to the grid);
        which those are is worked out once per set of points."""
        points = np.asarray(points)
        key = (points.shape, points.tobytes())
        if self._claimed[0] != key:
            idx = np.flatnonzero(self._claims(points))
            self._claimed = (key, idx, np.ascontiguousarray(points[idx]))
        _, idx, sub = self._claimed
        if not len(idx):
            return idx, np.zeros((0, 2))
        v, o = self.solver.sample_velocity(sub)
        return idx[o], v[o]

    def sample_velocity(self, points):
        """The solver's samples, restricted to the points this region claims: ``values``
        (n, 2), NaN where this rank does not sample the point, and ``owned`` (n,)."""
        points = np.asarray(points)
        idx, v = self.owned_samples(points)
        values = np.full((len(points), 2), np.nan)
        owned = np.zeros(len(points), dtype=bool)
        values[idx] = v
        owned[idx] = True
        return values, owned


class Model:
    """Everything a rank holds for one run.

    Parameters
    ----------
    case : parmca.case.Case
    comm : MPI.Comm
        The run's communicator (all ranks of the job).
    """

    def __init__(self, case, comm, build: bool = True):
        self.case = case
        self.comm = comm
        self.layout = make_layout(case, comm)
        self.dt, self.n_steps = time_step(case)
        #: MCA sub-steps per step (1: one common step)
        self.substeps = substeps(case)
        self.source_positions = np.array([(s.x, s.z) if s.kind != "plane_wave" else self._plane_wave_centre(s)
                                          for s in case.sources], dtype=float).reshape(-1, 2)
        self.regions = []
        self.solvers = {}
        self.couplings = []
        self._source_owner = {}
        if build:
            self.build()

    def build(self) -> None:
        """Allocate the solvers of this rank (after the case and layout were validated)."""
        if self.layout.has("grid"):
            self.solvers["grid"] = self._build_grid()
        if self.layout.has("mca"):
            self.solvers["mca"] = self._build_mca()
        self.regions = [RegionStep(name, s, self._claims(name)) for name, s in self.solvers.items()]
        self.couplings = build_couplings(self)
        self.edge_watch = self._edge_watch()
        if self.substeps > 1 and "grid" in self.solvers and self.case.medium.stacking == "zones":
            # the zones' edges: the nodes of their contacts (parmca.coupling.zone)
            zc = self.couplings[0]
            self.solvers["grid"].subcycle_rectangles(zc.substep_rects, self.substeps, inner=zc.substep_inner)
        elif self.substeps > 1 and "grid" in self.solvers:
            edge = {"left": "right", "right": "left", "below": "top", "above": "bottom"}
            for line in self.layout.matching_lines:
                self.solvers["grid"].subcycle_edge(edge[line.grid_side], self.substeps)
        self._check_solver_dt()

    def _edge_watch(self):
        """The watch on damage next to the matching lines (:mod:`parmca.mca.damage`): the
        automata layer on each coupled side of the automata region."""
        from .mca.damage import EdgeDamageWatch, outer_layer

        watch = EdgeDamageWatch(self.comm, self.dt / self.substeps)
        if "mca" not in self.case.medium.regions:
            return watch
        ext = next(r for r in self.layout.regions if r.name == "mca")
        ncols, nrows = ext.columns, int(ext.items_per_column)
        m = self.case.medium
        if m.stacking == "zones":
            from .coupling.zone import edge_layers

            for label, gids in edge_layers(self.case, ext):
                watch.add_edge(label, gids)
            return watch
        for side in coupled_sides(self.case, "mca"):
            # matching_lines[k] lies between regions k and k + 1
            k = m.regions.index("mca")
            line = m.matching_lines[k if side in ("right", "bottom") else k - 1]
            where = {"left": "x", "right": "x", "top": "z", "bottom": "z"}[side]
            grid = {"left": "left of it", "right": "right of it", "top": "above", "bottom": "below"}[side]
            watch.add_edge(f"matching line {where} = {line:g} m (grid {grid}, the automata's {side} side)",
                           outer_layer(ncols, nrows, side))
        return watch

    def _claims(self, name: str):
        """Which points ``(n, 2)`` a region answers for: its extent, the matching lines
        going to the grid (:meth:`parmca.case.schema.Medium.region_at`)."""
        m = self.case.medium
        k = m.regions.index(name)
        return lambda p: m.region_at(p[:, 0], p[:, 1]) == k

    def _plane_wave_centre(self, s):
        m = self.case.medium
        xc, zc = 0.5 * (m.x_min + m.x_max), -0.5 * m.depth
        return {"left": (m.x_min, zc), "right": (m.x_max, zc), "bottom": (xc, -m.depth), "top": (xc, 0.0)}[s.side]

    # -- sources: each belongs to exactly one region ------------------------------
    def _sources_for(self, name: str):
        """Indices of the case sources applied by region ``name``.

        A force on a matching line is applied once, by the grid (the interface node
        and its automaton are one material point). A plane wave belongs to the
        region that touches its side.
        """
        m = self.case.medium
        out = []
        along = ("top", "bottom") if m.stacking == "x" else ("left", "right")
        first, last = ("left", "right") if m.stacking == "x" else ("top", "bottom")
        mine = m.regions.index(name)
        for k, s in enumerate(self.case.sources):
            if s.kind == "cavity":
                # a hole in the automata, its wall all automata (parmca.case.cavities)
                if name == "mca":
                    out.append(k)
            elif s.kind == "force":
                if int(m.region_at(s.x, s.z)) == mine:
                    out.append(k)
            elif m.stacking == "zones":
                # the grid loads the side's stretches outside the zones, the automata the
                # stretch of each zone that touches it (the box's side lies on that side)
                if mine == 0 or box_sides(m)[s.side]:
                    out.append(k)
            elif s.side in along or (s.side == first and mine == 0) or (s.side == last and mine == len(m.regions) - 1):
                out.append(k)
        return out

    def _region_sources(self, name):
        """The solver loads of region ``name``: forces, plane waves and cavities (the
        order in which the solver reports them), remembering which case source each is."""
        forces, waves, cavities, order_f, order_w, order_c = [], [], [], [], [], []
        for k in self._sources_for(name):
            s = self.case.sources[k]
            if s.kind == "force":
                forces.append(Force(x=s.x, z=s.z, width=s.width, direction=tuple(s.direction),
                                    magnitude=s.magnitude, stf=time_function(s)))
                order_f.append(k)
            elif s.kind == "cavity":
                cavities.append(Cavity(x=s.x, z=s.z, radius=s.radius, magnitude=s.magnitude, stf=time_function(s)))
                order_c.append(k)
            else:
                waves.append(PlaneWave(side=s.side, component=s.component, magnitude=s.magnitude,
                                       stf=time_function(s)))
                order_w.append(k)
        self._source_owner[name] = order_f + order_w + order_c
        return forces, waves, cavities

    def _build_grid(self):
        c = self.case
        ext = next(r for r in self.layout.regions if r.name == "grid")
        dx = c.grid.dx
        nx, nz = ext.columns, int(ext.items_per_column)
        xc = ext.x_min + (np.arange(nx) + 0.5) * dx
        zc = ext.z_min + (np.arange(nz) + 0.5) * dx
        X, Z = np.meshgrid(xc, zc, indexing="ij")
        zone = {key: material_field(c, key)(X, Z) for key in ("rho", "vp", "vs", "yield_stress")}
        # automata zones are holes in the grid (their edges, on grid lines, are the matching
        # lines); grid zones inside automata share one grid over their bounding box, void
        # outside them
        void = None
        if c.medium.stacking == "zones" and c.medium.regions[0] == "grid":
            void = np.zeros((nx, nz), dtype=bool)
            for zn in c.medium.zones:
                void |= zn.contains(X, Z)
        elif c.medium.stacking == "zones" and len(c.medium.zones) > 1:
            void = ~in_zones(c.medium, X, Z)
        spec = GridSpec(nx=nx, nz=nz, dx=dx, x0=ext.x_min, z0=ext.z_min, rho=zone["rho"], vp=zone["vp"],
                        vs=zone["vs"], yield_stress=zone["yield_stress"],
                        boundaries=region_boundaries(c, "grid"),
                        absorbing_width=int(round(c.boundaries.absorbing_width / dx)),
                        viscosity_quadratic=c.grid.viscosity_quadratic, viscosity_linear=c.grid.viscosity_linear,
                        hourglass=c.grid.hourglass, mass=c.grid.mass, mass_blend=c.grid.mass_blend,
                        kinematics=c.grid.kinematics, precision=c.grid.precision, void=void,
                        strip_frame=grid_zone_strip(c) or line_grid_strip(c, ext))
        forces, waves, _ = self._region_sources("grid")  # (cavities lie in the automata)
        return GridSolver(spec, self.layout.strip("grid"), forces=forces, plane_waves=waves)

    def _build_mca(self):
        c = self.case
        ext = next(r for r in self.layout.regions if r.name == "mca")
        material = lambda key: material_field(c, key)  # noqa: E731

        z0, z1 = mca_bounds(c)
        # several zones share one packing over their bounding box, empty outside them
        # (grid zones inside automata: the automata's sites inside the zones are empty)
        present = None
        if c.medium.stacking == "zones" and c.medium.regions[0] == "mca":
            present = lambda x, z: ~in_zones(c.medium, x, z)  # noqa: E731
        elif c.medium.stacking == "zones" and len(c.medium.zones) > 1:
            present = lambda x, z: in_zones(c.medium, x, z)  # noqa: E731
        forces, waves, cavities = self._region_sources("mca")
        if cavities:
            # the cavities' sites hold no automaton (their walls carry the pressure)
            held = present

            def present(x, z):
                out = np.ones(np.shape(x), dtype=bool) if held is None else np.asarray(held(x, z), dtype=bool)
                for cav in cavities:
                    out &= ~cav.contains(x, z)
                return out
        strip = mca_strip(c, self.substeps)
        spec = MCASpec(packing=c.mca.packing, d=c.mca.d, x0=ext.x_min, x1=ext.x_max, z0=z0, z1=z1,
                       rho=material("rho"), vp=material("vp"), vs=material("vs"),
                       yield_stress=material("yield_stress"), sigma_c=material("sigma_c"),
                       sigma_t=material("sigma_t"), friction=material("friction"),
                       boundaries=region_boundaries(c, "mca"), absorbing_width=c.boundaries.absorbing_width,
                       strip=strip,
                       surface_correction=c.mca.surface_correction, coupled_sides=coupled_sides(c, "mca"),
                       mass=c.mca.mass, mass_blend=c.mca.mass_blend or None, present=present,
                       surface_load=c.mca.surface_load, surface_blend=c.mca.surface_blend)
        solver = MCASolver(spec, self.layout.strip("mca"), forces=forces, plane_waves=waves, cavities=cavities)
        for load in c.loads:
            solver.set_prescribed_velocity(_layer(c.medium, load), tuple(load.velocity),
                                           ramp=StepSource(load.rise_time) if load.rise_time > 0 else None)
        return solver

    def _check_solver_dt(self):
        worst = np.array([math.inf])
        for name, s in self.solvers.items():
            if name == "grid":
                worst[0] = min(worst[0], s.stable_dt(self.case.grid.courant))
            else:
                worst[0] = min(worst[0], self.substeps * s.stable_dt(self.case.mca.courant))
        # the solvers' stable_dt is collective over their own region ranks only
        out = np.empty(1)
        self.comm.Allreduce(worst, out, op=MPI.MIN)
        if self.dt > out[0] * (1 + 1e-9):
            raise RuntimeError(f"internal: dt {self.dt:g} exceeds a solver's stable step {out[0]:g} "
                               f"(automata: times {self.substeps} sub-steps)")

    # -- per-step services ---------------------------------------------------------
    def local_source_forces(self, t: float) -> np.ndarray:
        """This rank's part of :meth:`applied_source_forces` (NOT collective): the loads
        the first rank of each region's strip communicator reports, zeros elsewhere."""
        local = np.zeros((len(self.case.sources), 2))
        for name, solver in self.solvers.items():
            if self.layout.strip(name).index == 0:
                f = np.asarray(solver.applied_source_force(t)).reshape(-1, 2)
                for j, k in enumerate(self._source_owner[name]):
                    local[k] += f[j]  # a side load may act on both regions
        return local

    def applied_source_forces(self, t: float) -> np.ndarray:
        """(nsrc, 2) load applied by every source at ``t``, valid on rank 0 (collective).

        Only the first rank of each region's strip communicator reports, so each load
        is counted once.
        """
        local = self.local_source_forces(t)
        out = np.zeros_like(local)
        self.comm.Reduce(local, out, op=MPI.SUM, root=0)
        return out

    def output_shapes(self) -> dict:
        shapes = {"grid_nodes": None, "grid_zones": None, "mca_count": None}
        for r in self.layout.regions:
            if r.name == "grid":
                shapes["grid_nodes"] = (r.columns + 1, int(r.items_per_column) + 1)
                shapes["grid_zones"] = (r.columns, int(r.items_per_column))
        if "mca" in self.case.medium.regions:
            n = self.solvers["mca"].n_global if "mca" in self.solvers else 0
            shapes["mca_count"] = int(self.comm.allreduce(n, op=MPI.MAX))
            # several zones: one packing over their bounding box, empty between them
            # (grid zones inside automata: empty at the zones' sites)
            m = self.case.medium
            shapes["mca_sites_empty"] = m.stacking == "zones" and (len(m.zones) > 1 or m.regions[0] == "mca")
        return shapes

    def write_static(self, runfile) -> None:
        if "grid" not in self.case.medium.regions:
            return
        g = self.solvers.get("grid")
        if g is None:
            runfile.write_grid_static(0, None, None)
            return
        a, b = g.owned_node_columns
        c, d = g.owned_node_rows
        spec = g.spec
        x = spec.x0 + np.arange(a, b) * spec.dx
        z = spec.z0 + np.arange(c, d) * spec.dx
        X, Z = np.meshgrid(x, z, indexing="ij")
        runfile.write_grid_static(a, X, Z, c)

    def write_snapshot(self, runfile, index: int) -> None:
        """Every rank writes its part of snapshot ``index`` (collective)."""
        if "grid" in self.case.medium.regions:
            g = self.solvers.get("grid")
            snap = g.snapshot() if g is not None else None
            for name in ("vx", "vz"):
                runfile.write_grid_field(name, index, snap["node_column_offset"] if snap else 0,
                                         snap[name] if snap else None, snap["node_row_offset"] if snap else 0)
            for name in ("pressure", "von_mises"):
                runfile.write_grid_field(name, index, snap["zone_column_offset"] if snap else 0,
                                         snap[name] if snap else None, snap["zone_row_offset"] if snap else 0)
        if "mca" in self.case.medium.regions:
            m = self.solvers.get("mca")
            snap = m.snapshot() if m is not None else None
            gid = snap["gid"] if snap else np.zeros(0, np.int64)
            for name, key in (("x", "x"), ("z", "z"), ("vx", "vx"), ("vz", "vz"), ("omega", "omega"),
                              ("mean_stress", "mean_stress"), ("broken", "broken_pairs"), ("damage", "damage")):
                runfile.write_mca_field(name, index, gid, snap[key] if snap else np.zeros(0))

    def get_state(self) -> dict:
        """This rank's state: one dict per solver and per coupling (``coupling_K``).

        Only numpy arrays, numbers, strings and dicts of them, which is all a checkpoint
        stores (:mod:`parmca.output.checkpoint`, docs/output.md).
        """
        state = {name: s.get_state() for name, s in self.solvers.items()}
        for k, line in enumerate(self.couplings):
            state[f"coupling_{k}"] = line.get_state()
        return state

    def redistribute_state(self, states: list) -> dict:
        """This rank's state from the states of all ranks of a run on another rank count.

        Grid: the owned block (columns x rows) of the fields assembled from every part
        (strips or blocks of any shape). Automata: the records
        whose position at the last neighbour search lies in this rank's strip or block, with every
        pair record (the solver keeps those touching its automata and dedupes the copies
        that straddled strips). Contacts: each coupling's ``redistribute_state``.
        """
        out = {}
        grid_parts = [s["grid"] for s in states if "grid" in s]
        if "grid" in self.solvers and grid_parts:
            out["grid"] = _grid_share(self.solvers["grid"], grid_parts)
        mca_parts = [s["mca"] for s in states if "mca" in s]
        if "mca" in self.solvers and mca_parts:
            m = self.solvers["mca"]
            aut = np.concatenate([p["aut"] for p in mca_parts])
            xref = aut[:, AUT_SLICES["xref"]]
            mine = m.owns(xref[:, 0], xref[:, 1])
            first = m.strip.index == 0
            out["mca"] = {"aut": aut[mine], "pairs": np.concatenate([p["pairs"] for p in mca_parts]),
                          "steps": mca_parts[0]["steps"], "t": mca_parts[0]["t"],
                          # every broken pair once, on the first strip (broken_pairs gathers them all)
                          "broken_log": (np.concatenate([np.asarray(p["broken_log"], np.int64).reshape(-1, 3)
                                                         for p in mca_parts]) if first
                                         else np.zeros((0, 3), np.int64)),
                          # the energies of the last step (read by a snapshot at the restart
                          # step, before any step refreshes them): their sum, once
                          "ke": (np.sum([np.asarray(p["ke"], np.float64) for p in mca_parts], axis=0) if first
                                 else np.zeros(3))}
        for k, line in enumerate(self.couplings):
            out[f"coupling_{k}"] = line.redistribute_state([s.get(f"coupling_{k}", {}) for s in states])
        return out

    def holds(self, state: dict) -> bool:
        """Is ``state`` (one rank's, as read from a checkpoint) exactly what this rank
        owns?  False where the grid was cut otherwise, or where the automata lie outside
        this rank's strip or block (strips and blocks of the same rank count)."""
        m = self.solvers.get("mca")
        if m is not None:
            # the automata of a strip or block of the same rank count cut otherwise
            # (4 x 1 strips -> 2 x 2 blocks) lie partly outside this rank's box
            aut = state.get("mca", {}).get("aut")
            if aut is None:
                return False
            xref = aut[:, AUT_SLICES["xref"]]
            if not m.owns(xref[:, 0], xref[:, 1]).all():
                return False
        g = self.solvers.get("grid")
        if g is None:
            return "grid" not in state
        return "grid" in state and g.holds(state["grid"])

    def set_state(self, state: dict) -> None:
        for name, s in self.solvers.items():
            s.set_state(state[name])
        for k, line in enumerate(self.couplings):
            line.set_state(state.get(f"coupling_{k}", {}))

    def broken_pair_count(self) -> int:
        """This rank's share of the pairs broken so far (NOT collective).

        Every broken pair is counted once, by the rank that holds its first end
        (:meth:`parmca.mca.MCASolver.broken_count`), so the sum over the ranks is the
        medium's count on any number of ranks.
        """
        m = self.solvers.get("mca")
        return m.broken_count if m is not None else 0

    #: names of the energy terms written to /diagnostics/energy (J/m)
    ENERGY_TERMS = ("grid_kinetic", "grid_strain", "mca_kinetic", "mca_rotational", "mca_elastic", "contacts")

    def track_energy(self, on: bool) -> None:
        """Whether the automata evaluate their stored elastic energy in the next step."""
        m = self.solvers.get("mca")
        if m is not None:
            m.track_energy = bool(on)

    def energy_terms(self) -> dict:
        """Energies of the whole medium (J/m), the same on every rank (collective).

        Grid: kinetic at the current half step and strain (incl. hourglass) energy of the
        zones; automata: the time-centred kinetic and rotational energies and the stored
        elastic energy of the pairs at the start of the last step (one step earlier);
        contacts: the elastic energy of the matching-line contacts. Each term is taken once, from the first rank of
        its region, then summed over the run.
        """
        local = np.zeros(len(self.ENERGY_TERMS))
        g = self.solvers.get("grid")
        if g is not None:
            e = g.energies()
            if self.layout.strip("grid").index == 0:
                local[0], local[1] = e["kinetic"], e["strain"]
        m = self.solvers.get("mca")
        if m is not None:
            e = m.energies()
            if self.layout.strip("mca").index == 0:
                local[2:5] = e["kinetic"], e["rotational"], e["elastic"]
        for line in self.couplings:
            local[5] += line.stored_energy()
        total = np.zeros_like(local)
        self.comm.Allreduce(local, total, op=MPI.SUM)
        return dict(zip(self.ENERGY_TERMS, total))


#: Grid state entries by the axis that holds their rows (columns are on axis 0).
_GRID_ROW_AXIS = {"zone_hourglass": 2}


def _grid_share(g, parts: list) -> dict:
    """This rank's grid state from the grid states of any decomposition: every entry is
    assembled whole from the parts' columns and rows (states written before rows were
    stored hold all rows), then cut to the block ``g`` owns."""
    a, b = g.owned_node_columns
    za, zb = g.owned_zone_columns
    c, d = g.owned_node_rows
    zc, zd = g.owned_zone_rows
    st = {"node_columns": np.array([a, b]), "zone_columns": np.array([za, zb]),
          "node_rows": np.array([c, d]), "zone_rows": np.array([zc, zd])}
    nx, nz = g.spec.nx, g.spec.nz
    for key in parts[0]:
        if key in st:
            continue
        node = key.startswith("node")
        axis = _GRID_ROW_AXIS.get(key, 1)
        first = parts[0][key]
        shape = list(first.shape)
        shape[0], shape[axis] = (nx + 1, nz + 1) if node else (nx, nz)
        whole = np.empty(shape, first.dtype)
        for p in parts:
            i0, i1 = (int(x) for x in p["node_columns" if node else "zone_columns"])
            k0, k1 = (int(x) for x in p.get("node_rows" if node else "zone_rows", (0, shape[axis])))
            index = [slice(i0, i1)] + [slice(None)] * (len(shape) - 1)
            index[axis] = slice(k0, k1)
            whole[tuple(index)] = p[key]
        index = [slice(a, b) if node else slice(za, zb)] + [slice(None)] * (len(shape) - 1)
        index[axis] = slice(c, d) if node else slice(zc, zd)
        st[key] = whole[tuple(index)].copy()
    return st
