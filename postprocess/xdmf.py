#!/usr/bin/env python
"""Write (or rewrite) the ParaView XDMF description beside an existing run file.

    python postprocess/xdmf.py RUN/parmca.h5              # RUN/parmca.xdmf
    python postprocess/xdmf.py RUN/parmca.h5 -o other.xdmf

Open the .xdmf file in ParaView (reader "XDMF Reader" / "Xdmf3ReaderS"): the grid is a
structured mesh with node fields vx, vz and cell fields pressure, von_mises; the
automata are points; both have one time step per snapshot.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

from parmca.output.xdmf import write_xdmf  # noqa: E402


def main(argv=None):
    """Write the XDMF file; returns its path."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("file", help="run file written by parmca (RUN/parmca.h5)")
    p.add_argument("-o", "--out", default=None, help="XDMF file (default: FILE with suffix .xdmf)")
    args = p.parse_args(argv)
    path = write_xdmf(args.file, args.out)
    print(path)
    return path


if __name__ == "__main__":
    main()
