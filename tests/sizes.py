"""The size switch of the physics tests: CI size by default, the full size on request.

CI runs the whole suite in 15 minutes on two cores (tests/README.md, "The budget").
Some verifications are most convincing at sizes that do not fit that budget: the
paper's full domains, the finest step of a convergence study. Those tests run a smaller
window of the same problem in CI, at the same resolution and with the same criterion
wherever the physics allows; where a criterion depends on the size (a convergence
ratio, a misfit that falls with the cell size), the CI size has its own bound,
derived in the test's docstring. ``PARMCA_TEST_FULL=1`` runs the full sizes instead::

    PARMCA_TEST_FULL=1 python -m pytest tests/physics/test_coupling_lamb.py -q

(about 10 CPU minutes for that module; see tests/README.md for the rest).
"""
import os

import pytest

#: True when ``PARMCA_TEST_FULL=1``: the tests run their full sizes.
FULL = os.environ.get("PARMCA_TEST_FULL", "0") == "1"

#: Marks a test that runs only at the full size (it has no CI-size version: its whole
#: point is the size).
full_only = pytest.mark.skipif(not FULL, reason="a full-size verification: set PARMCA_TEST_FULL=1")


def ci_or_full(ci, full):
    """``full`` when the full sizes are asked for, ``ci`` otherwise."""
    return full if FULL else ci
