"""numba kernels of the MCA time step (no Python loop over automata or pairs): the one
namespace through which the solver calls them.

The kernels live by job in :mod:`.pair_kernels` (per-pass pair response, forces,
stress, plasticity, fracture, energy), :mod:`.fused_kernels` (the fused elastic step),
:mod:`.automaton_kernels` (velocity and position updates, receivers) and
:mod:`.search_kernels` (neighbour search, pair keys, CSR); the scalar formulas they
share are in :mod:`.formulas`.

Array conventions (local arrays of one rank; owned automata first, then ghosts; the
columns are named in :mod:`.records`):

``kin``  (n_tot, 5)  x, z, vx, vz, omega                      (``KIN_*``)
``mat``  (n_tot, 8)  G, K, D, yield_stress, sigma_c, sigma_t, friction, rho (``MAT_*``)
``st5``  (n_tot, 5)  averaged stress xx, zz, xz, yy (out of plane), mean stress (``ST_*``)
``dth``  (n_tot,)    volumetric strain increment of the current step
pairs    ``pa, pb`` local indices with gid[pa] < gid[pb]; ``pn`` (np, 2) unit vector
         from a to b; ``pr`` distance; ``psig, ptau`` specific normal and tangential
         force (Pa, tension positive; tau along t = (-n_z, n_x)); ``pstate`` LINKED,
         CONTACT (unlinked), BROKEN (unlinked, was linked); ``pdr, pdl`` increments.
CSR      ``ptr`` (n_own+1), ``ent``: entry ``c >= 0`` is pair c seen from its a-end,
         ``c < 0`` pair ``-c-1`` seen from its b-end; entries of one automaton are sorted
         by the neighbour's gid, which fixes every summation order.
``pend``  (n_own,)  pair cursor of the fused elastic walks (:func:`kinematics_mean_strain`,
         :func:`pair_stress_sums`): pairs before ``pend[i]`` have a-end gid <= gid_i. The
         fused walks scatter each pair's contributions to its owned ends in pair order,
         which is each automaton's neighbour-gid order, so they sum exactly as the
         per-pass kernels do: pair_forces (still used for the first step and after a
         neighbour search), pair_stress (still used with plasticity/fracture), and the
         per-pass reference kernels of the kinematics and the volumetric strain, which
         parmca no longer calls (tests/mca_oracles.py; tests/unit/test_mca_api.py checks
         the fused walk against them to the bit).
``pfirst`` (n_own,)  first pair of each owned automaton (:func:`first_pairs`): the fused
         walks start an automaton's sums there instead of zeroing them in a pass of
         their own.

Elastic step of :meth:`MCASolver.step`: the two fused pair walks, then ONE pass over the
automata, :func:`advance_automata` (pair-sum install, sources, velocity, position),
instead of install_pair_sums, advance_velocity and advance_position; the phase API
(which couplings use to add forces in between) keeps these three.
"""
from __future__ import annotations

from .automaton_kernels import advance_position, advance_velocity, sample_velocity, sample_weights
from .fused_kernels import (advance_automata, first_pairs, install_pair_sums, kinematics_mean_strain, pair_cursor,
                            pair_stress_sums, uniform_material)
from .pair_kernels import averaged_stress, elastic_energy, pair_forces, pair_stress, plastic_fracture, surface_stress
from .records import BROKEN, CONTACT, LINKED
from .search_kernels import build_csr, cell_search, first_of_sorted, in_sorted, merge_order, strictly_increasing

__all__ = ["advance_automata", "advance_position", "advance_velocity", "averaged_stress", "build_csr",
           "cell_search", "elastic_energy", "first_of_sorted", "first_pairs", "in_sorted", "install_pair_sums",
           "kinematics_mean_strain", "merge_order", "pair_cursor", "pair_forces", "pair_stress", "pair_stress_sums",
           "plastic_fracture", "sample_velocity", "sample_weights", "strictly_increasing", "surface_stress",
           "uniform_material", "LINKED", "CONTACT", "BROKEN"]
