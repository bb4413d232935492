#!/usr/bin/env python
"""Collect the timings of parmca runs into one markdown table.

Reads run logs (files, or folders searched for ``*.log`` and ``*.out``): the line
``finished N steps in S s`` that parmca prints at the end, and the rank and thread
counts from the ``[parmca-job] ranks=R threads=T ...`` line of jobs/common.sh (or, if
absent, ``mpi_size`` of the run file named by ``output: PATH``, or ``nRANKS`` in the
log's name). Speed-up and efficiency are relative to the run on the fewest cores,
per step (so runs of different lengths compare). The ``grid`` column is the grid's
decomposition from the layout parmca logs (``P x Q`` blocks, or strips); where the log
also holds the table of ``parmca bench scaling`` (jobs/slurm/scaling.sbatch with
``PARMCA_SCALING_BENCH=1``), its worst rank's messages and bytes per step are added.

    python jobs/scaling_table.py runs/scaling-12345
    python jobs/scaling_table.py runs/scaling-12345/*.log -o scaling.md
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

FINISHED = re.compile(r"finished (\d+) steps in ([0-9.]+(?:[eE][-+]?\d+)?) s")
JOB = re.compile(r"\[parmca-job\] ranks=(\d+) threads=(\d+)(?: case=(\S+))?")
OUTPUT = re.compile(r"output: (\S+\.h5)")
NAME_RANKS = re.compile(r"n0*(\d+)")
BLOCKS = re.compile(r"grid: \d+ columns x \S+ rows in (\d+) x (\d+) blocks")
STRIPS = re.compile(r"grid: \d+ columns x \S+ items;")
#: the worst-rank row of parmca bench scaling's table: | max | messages | bytes | ...
BENCH_MAX = re.compile(r"^\| max \| ([0-9.]+) \| ([0-9.]+) \|", re.M)


def parse_log(path: Path) -> dict | None:
    """Timing record of one log, or None if it holds no ``finished`` line."""
    text = path.read_text(errors="replace")
    fin = FINISHED.findall(text)
    if not fin:
        return None
    steps, secs = fin[-1]
    rec = {"log": str(path), "steps": int(steps), "seconds": float(secs), "ranks": None, "threads": 1, "case": "",
           "grid": "-", "messages": None, "bytes": None}
    blocks = BLOCKS.findall(text)
    if blocks:
        rec["grid"] = f"{blocks[-1][0]} x {blocks[-1][1]}"
    elif STRIPS.search(text):
        rec["grid"] = "strips"
    bench = BENCH_MAX.findall(text)
    if bench:
        rec["messages"], rec["bytes"] = float(bench[-1][0]), float(bench[-1][1])
    job = JOB.findall(text)
    if job:
        r, t, c = job[-1]
        rec.update(ranks=int(r), threads=int(t), case=c)
    if rec["ranks"] is None:
        out = OUTPUT.findall(text)
        if out:
            try:
                import h5py

                with h5py.File(out[-1], "r") as f:
                    rec["ranks"] = int(f.attrs["mpi_size"])
            except (OSError, KeyError, ImportError):
                pass
    if rec["ranks"] is None:
        m = NAME_RANKS.search(path.stem)
        rec["ranks"] = int(m.group(1)) if m else 1
    return rec


def collect(paths) -> list:
    files = []
    for p in map(Path, paths):
        if p.is_dir():
            files += sorted(list(p.rglob("*.log")) + list(p.rglob("*.out")))
        else:
            files.append(p)
    recs = [r for r in (parse_log(f) for f in files) if r is not None]
    return sorted(recs, key=lambda r: (r["ranks"] * r["threads"], r["ranks"]))


def table(recs) -> str:
    """Markdown table: ranks, threads, cores, steps, wall time, steps/s, speed-up, efficiency, the
    grid's decomposition and (from parmca bench scaling) messages and bytes per rank per step."""
    head = ("| ranks | threads | cores | steps | wall time (s) | steps/s | speed-up | efficiency | grid "
            "| messages per rank per step (max) | bytes per rank per step (max) | log |\n"
            "|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---|")
    if not recs:
        return head + "\n"
    base = recs[0]
    base_cores = base["ranks"] * base["threads"]
    base_tps = base["seconds"] / base["steps"]
    rows = [head]
    for r in recs:
        cores = r["ranks"] * r["threads"]
        tps = r["seconds"] / r["steps"]
        speedup = base_tps / tps if tps > 0 else float("nan")
        eff = speedup * base_cores / cores
        rows.append(f"| {r['ranks']} | {r['threads']} | {cores} | {r['steps']} | {r['seconds']:.1f} | "
                    f"{r['steps'] / r['seconds']:.2f} | {speedup:.2f} | {100 * eff:.0f} % | {r.get('grid', '-')} | "
                    f"{'-' if r.get('messages') is None else format(r['messages'], '.0f')} | "
                    f"{'-' if r.get('bytes') is None else format(r['bytes'], '.0f')} | {Path(r['log']).name} |")
    return "\n".join(rows) + "\n"


def main(argv=None) -> str:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("paths", nargs="+", help="log files or folders holding them")
    p.add_argument("-o", "--out", default=None, help="write the table to this file as well")
    args = p.parse_args(argv)
    recs = collect(args.paths)
    text = table(recs)
    if not recs:
        print("no 'finished N steps in S s' line found in " + ", ".join(args.paths), file=sys.stderr)
    sys.stdout.write(text)
    if args.out:
        Path(args.out).write_text(text)
    return text


if __name__ == "__main__":
    main()
