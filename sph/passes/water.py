"""Free water: the fused water pass (``sph.water.water_rates``) for scenes without soil."""
from __future__ import annotations

from sph.particles import PHASE_SOIL, PHASE_WATER
from sph.passes.base import Pass
from sph.water import viscous_dt, water_rates


class WaterPass(Pass):
    """Continuity (Eq. 7) with δ-SPH and momentum (Eq. 8) of water particles, continuity of the walls.

    With soil in the scene the coupled pass (``sph.passes.coupling``) takes the water instead: the same pair
    terms (``sph.water.momentum_pair``) on mixture volumes.
    """

    name = "water"
    eos_phases = (PHASE_WATER,)

    @staticmethod
    def wanted(phases) -> bool:
        return PHASE_WATER in phases and PHASE_SOIL not in phases

    def __init__(self, sim, water, numerics, soil, coupling):
        self.w = water
        self.signal_speed = water.c0
        self._dt_visc = viscous_dt(water, numerics, sim.h)
        self._gx, self._gz = (float(g) for g in numerics.gravity)

    def dt_limits(self):
        return ((self._dt_visc, "viscous"),)

    def rates(self, sim) -> float:
        w, g = self.w, sim.grid
        return water_rates(sim.f, sim.phase, sim.vol, sim.pr, sim.cell, sim.cell_start, g.ncx, g.ncz, sim.nchunk,
                           sim.kid, sim.h, sim.fac, w.rho0, w.c0, w.viscosity, w.alpha, w.beta, w.delta,
                           self._gx, self._gz, sim.ax, sim.az, sim.drho)[2]
