"""Logging: rank 0 prints progress (INFO), other ranks only warnings, tagged with rank/size."""
from __future__ import annotations

import logging
import sys


def setup_logging(comm, level: int = logging.INFO) -> logging.Logger:
    """Configure the ``parmca`` logger for this rank and return it."""
    rank, size = comm.Get_rank(), comm.Get_size()
    logger = logging.getLogger("parmca")
    logger.handlers.clear()
    handler = logging.StreamHandler(sys.stdout if rank == 0 else sys.stderr)
    tag = f" [{rank}/{size}]" if size > 1 else ""
    handler.setFormatter(logging.Formatter(f"%(asctime)s parmca{tag} %(levelname)s: %(message)s", "%H:%M:%S"))
    logger.addHandler(handler)
    logger.setLevel(level if rank == 0 else logging.WARNING)
    logger.propagate = False
    return logger
