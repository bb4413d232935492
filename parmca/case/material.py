"""The case's material section: an isotropic elastic(-plastic, breakable) material
(``[material]``, ``[[inclusions]]``, zone materials), with its checks.

:mod:`parmca.case.schema` re-exports :class:`Material`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .settings import CaseError, setting


@dataclass(frozen=True)
class Material:
    """An isotropic elastic(-plastic, breakable) material."""

    rho: float = setting(2500.0, unit="kg/m^3", doc="density", gt=0.0)
    vp: float = setting(3000.0, unit="m/s", doc="P-wave speed", gt=0.0)
    vs: float = setting(1732.0508, unit="m/s", doc="S-wave speed", gt=0.0)
    yield_stress: float = setting(math.inf, unit="Pa", doc="von Mises yield stress (inf: elastic)", gt=0.0)
    sigma_c: float = setting(math.inf, unit="Pa", doc="compressive strength for MCA bond breaking (inf: unbreakable)", gt=0.0)
    sigma_t: float = setting(math.inf, unit="Pa", doc="tensile strength for MCA bond breaking (inf: unbreakable)", gt=0.0)
    friction: float = setting(0.3, doc="Coulomb friction coefficient of unlinked MCA pairs", ge=0.0)

    @property
    def poisson_ratio(self) -> float:
        r2 = (self.vp / self.vs) ** 2
        return (r2 - 2.0) / (2.0 * (r2 - 1.0))

    def check(self, where: str) -> None:
        # A positive bulk modulus needs vp/vs > 2/sqrt(3) (nu > -1); the MCA many-body
        # model and the grid both accept -1 < nu < 0.5, i.e. any vp > vs*2/sqrt(3).
        if not self.vp > self.vs * 2.0 / math.sqrt(3.0):
            raise CaseError(
                f"{where}: vp = {self.vp:g} m/s and vs = {self.vs:g} m/s give a Poisson ratio "
                f"{self.poisson_ratio if self.vp > self.vs else float('nan'):.3f}; the model needs "
                f"-1 < nu < 0.5, i.e. vp > {2 / math.sqrt(3):.4f} vs = {self.vs * 2 / math.sqrt(3):.1f} m/s")
        if math.isfinite(self.sigma_c) != math.isfinite(self.sigma_t):
            raise CaseError(f"{where}: give both sigma_c and sigma_t (or neither) to make the material breakable")
