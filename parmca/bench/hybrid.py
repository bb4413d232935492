"""``parmca bench hybrid``: the hybrid case's step split into its parts.

``parmca bench hybrid``
times the default hybrid case at about 10^6 zones plus 10^6 automata and splits a step
into grid, automata, coupling (the matching-line exchange, waiting included), the halo
exchanges inside the two regions' times, and output (one snapshot with its receiver
flush, written to a scratch run file, and its share per step at the case's snapshot
cadence), per rank, with the load imbalance. Run under ``mpirun -n 2`` for the
parallel figures.
"""
from __future__ import annotations

import time
from pathlib import Path


def bench_hybrid(comm, quick: bool = False, steps: int = 20) -> dict:
    """Time ``steps`` steps of lamb-hybrid at about 10^6 zones + 10^6 automata (or 10^4
    each with ``quick``); returns the per-rank timers (seconds per step), on rank 0."""
    import tempfile

    from ..case import case_toml, load_case
    from ..halo import halo_clock
    from ..model import Model
    from ..output.runfile import RunFile
    from ..stepper import Stepper

    d = 10.0 if quick else 1.0
    # the benchmark's own domain (2400 m x 800 m), whatever the case file's, and the lumped
    # masses of the figures in BENCHMARKS.md (the case file corrects both, about 1.5x the cost)
    case = load_case("lamb-hybrid", ["grid.mass=lumped", "mca.mass=lumped", f"grid.dx={d}", f"mca.d={d}",
                                     "time.duration=10.0",
                                     "medium.x_min=-1200.0", "medium.x_max=1200.0", "medium.depth=800.0",
                                     "boundaries.absorbing_width=100"])
    model = Model(case, comm)
    st = Stepper(model, progress_interval=1e9)
    for _ in range(3):  # compile and warm the caches
        st.advance()
    for k in st.timers:
        st.timers[k] = 0.0
    halo_clock.reset()
    comm.Barrier()
    t0 = time.perf_counter()
    for _ in range(steps):
        st.advance()
    local = time.perf_counter() - t0
    comm.Barrier()
    wall = time.perf_counter() - t0
    timers = {k: v / steps for k, v in st.timers.items()}
    timers["halo"] = halo_clock.seconds / steps
    timers["busy"] = local / steps
    timers["step"] = wall / steps
    # output: one snapshot and its receiver flush into a scratch file, as a run writes them
    scratch = tempfile.mkdtemp(prefix="parmca-bench-") if comm.Get_rank() == 0 else None
    scratch = comm.bcast(scratch, root=0)
    names, positions = case.receiver_points()
    runfile = RunFile(Path(scratch) / "bench.h5", comm, case_toml=case_toml(case), case_name=case.case.name,
                      layout_text=model.layout.describe(), receiver_names=names, receiver_positions=positions,
                      source_positions=model.source_positions, n_samples=st.cadence.n_samples,
                      n_snapshots=st.cadence.n_snapshots, dt=model.dt, command_line="parmca bench hybrid",
                      energy_terms=model.ENERGY_TERMS, **model.output_shapes())
    st.runfile = runfile
    comm.Barrier()
    o0 = time.perf_counter()
    st.write_snapshot()
    st.flush()
    comm.Barrier()
    timers["snapshot"] = time.perf_counter() - o0
    timers["output"] = timers["snapshot"] / st.cadence.snapshot_every
    runfile.close(False, "benchmark scratch file")
    comm.Barrier()
    if comm.Get_rank() == 0:
        import shutil
        shutil.rmtree(scratch, ignore_errors=True)
    rows = comm.gather(timers, root=0)
    sizes = {r.name: r.columns * int(r.items_per_column) for r in model.layout.regions}
    if comm.Get_rank() != 0:
        return {}
    return {"rows": rows, "sizes": sizes, "layout": model.layout.describe(), "snapshot_every": st.cadence.snapshot_every}


def report_hybrid(result: dict, comm) -> str:
    rows, sizes = result["rows"], result["sizes"]
    step = max(r["step"] for r in rows)
    out = [f"hybrid lamb case: {sizes.get('grid', 0):,} zones + {sizes.get('mca', 0):,} automata on "
           f"{comm.Get_size()} rank(s); {step * 1e3:.1f} ms per step", "",
           "| rank | grid ms | mca ms | of which halo ms | coupling ms | output ms per step | idle ms | "
           "coupling + idle |",
           "|---|---|---|---|---|---|---|---|"]
    for k, r in enumerate(rows):
        idle = step - r["busy"]
        share = (r["coupling"] + idle) / step
        out.append(f"| {k} | {r['grid'] * 1e3:.1f} | {r['mca'] * 1e3:.1f} | {r['halo'] * 1e3:.2f} | "
                   f"{r['coupling'] * 1e3:.2f} | {r['output'] * 1e3:.3f} | {idle * 1e3:.2f} | {share:.1%} |")
    out.append("")
    out.append(f"output: one snapshot with its receiver flush takes {rows[0]['snapshot'] * 1e3:.0f} ms, written "
               f"every {result['snapshot_every']} steps (the case's snapshot interval)")
    zones_per_s = (sizes.get("grid", 0) + sizes.get("mca", 0)) / step
    out.append("")
    out.append(f"items (zones + automata) per second: {zones_per_s / 1e6:.2f} M in all, "
               f"{zones_per_s / comm.Get_size() / 1e6:.2f} M per rank")
    out.append("layout: " + result["layout"].replace("\n", "\n        "))
    return "\n".join(out)

