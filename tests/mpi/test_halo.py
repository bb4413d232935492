"""Halo exchange on 1, 2 and 4 ranks against a serial reference (bit-for-bit)."""
import pytest

from tests.conftest import run_mpi


@pytest.mark.parametrize("nranks", [1, 2, 4])
def test_strip_exchange_matches_serial(nranks):
    """Reference: the same smoothing iterated on the undivided array."""
    proc = run_mpi(nranks, ["tests/mpi/halo_case.py"], timeout=120)
    assert f"halo ok on {nranks} ranks" in proc.stdout
