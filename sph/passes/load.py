"""Surface loads: a vertical surcharge carried by the soil's free top surface as it moves (scene ``[[loads]]``).

Each (half) step the pass finds the soil particles at the free top surface inside each load's x-range and adds
the load's force to their accelerations, so that the total is exactly pressure × loaded width. The surface is
where the kernel support is cut off: d_i = −Σ_j V_j ∇_i W_ij over soil AND wall particles (walls complete the
support, so they make no surface; water is ignored, so a submerged soil surface is one) points out of the soil;
d_z Δp is 0.45 on a flat top row, 0.05 on the row below and 0 deeper (cubic spline, h = 1.3 Δp). The force is
shared in proportion to V_i d_z,i, the share of the surface the symmetric stress divergence gives a particle:
a compressed top layer's own outward push (2σ_zz Σ_j V_j ∇W per unit volume, which integrates to σ_zz × width)
is cancelled particle by particle, so a layer at rest under its surcharge stays at rest. On saturated soil the
load goes to the skeleton and the pore water takes its share through the coupling (a drained loading plate).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import prange

from sph._jit import njit
from sph.boundaries import smoothstep
from sph.kernels import g_of_q
from sph.neighbours import row_range
from sph.particles import IMASS, IRHO, IX, IZ, PHASE_BOUNDARY, PHASE_SOIL
from sph.passes.base import Pass

# d_z Δp of a top particle (the flat top row's is 0.45, a 45° slope's about 0.3); particles within 2h of one take a
# share of the load once their own d_z Δp passes SURFACE_LO, in full from SURFACE_HI (the row below the top: 0.05)
SURFACE_TOP, SURFACE_LO, SURFACE_HI = 0.2, 0.01, 0.02


@dataclass(frozen=True)
class SurfaceLoad:
    """A vertical surcharge of ``pressure_pa`` on the soil surface over [x0, x1] (m), from ``start_s``, reaching
    full load over ``ramp_s`` along the C2 quintic ramp of the wall motion (0: at once)."""

    pressure_pa: float
    x0: float
    x1: float
    start_s: float = 0.0
    ramp_s: float = 0.0

    def __post_init__(self):
        if not (self.pressure_pa > 0 and self.x1 > self.x0 and self.start_s >= 0 and self.ramp_s >= 0):
            raise ValueError("SurfaceLoad: need pressure_pa > 0, x0 < x1, start_s >= 0 and ramp_s >= 0")

    def fraction(self, t: float) -> float:
        """The share of the full load acting at time t (0 before start_s, 1 after the ramp)."""
        tau = t - self.start_s
        if tau < 0.0:
            return 0.0
        if tau >= self.ramp_s:
            return 1.0
        return smoothstep(tau / self.ramp_s)[0]

    def force_per_width(self, t: float) -> float:
        """Vertical force per metre out of plane (N/m, downward positive) at time t."""
        return self.pressure_pa * (self.x1 - self.x0) * self.fraction(t)


def surcharge_at_start(loads, x) -> np.ndarray:
    """The surface load (Pa) acting at t = 0 above each x: the part of the initial state (``sph.scene.build``)."""
    x = np.asarray(x, dtype=np.float64)
    q = np.zeros(x.shape)
    for ld in loads:
        q += ld.pressure_pa * ld.fraction(0.0) * ((x >= ld.x0) & (x <= ld.x1))
    return q


@njit(parallel=True)
def surface_weights(f, phase, cell, cell_start, ncx, ncz, kid, h, fac, dx, xlo, xhi, d, w):
    """Load shares w_i = V_i d_z,i s(d_z,i Δp) of the soil particles with x in [xlo, xhi] near the top surface.

    d = −Σ_j V_j ∇_i W_ij over soil and wall particles (``d`` holds d_z Δp, for x within 2h of the range);
    the surface zone is the support of the top particles (d_z Δp ≥ SURFACE_TOP), so deeper particles never share
    the load, however disordered; s ramps from 0 at SURFACE_LO to 1 at SURFACE_HI.
    """
    inv_h = 1.0 / h
    r2max = 4.0 * h * h
    reach = 2.0 * h
    for i in prange(f.shape[1]):
        d[i] = 0.0
        xi = f[IX, i]
        if phase[i] != PHASE_SOIL or xi < xlo - reach or xi > xhi + reach:
            continue
        zi = f[IZ, i]
        dz_sum = 0.0
        c = cell[i]
        for dz in range(-1, 2):
            s, e = row_range(c, dz, ncx, ncz, cell_start)
            for j in range(s, e):
                ph = phase[j]
                if ph != PHASE_SOIL and ph != PHASE_BOUNDARY:
                    continue
                zij = zi - f[IZ, j]
                xij = xi - f[IX, j]
                r2 = xij * xij + zij * zij
                if r2 >= r2max:
                    continue
                dz_sum -= f[IMASS, j] / f[IRHO, j] * zij * fac * g_of_q(kid, math.sqrt(r2) * inv_h)
        d[i] = dz_sum * dx
    for i in prange(f.shape[1]):
        w[i] = 0.0
        xi = f[IX, i]
        if d[i] <= SURFACE_LO or xi < xlo or xi > xhi:
            continue
        near = d[i] >= SURFACE_TOP
        c = cell[i]
        zi = f[IZ, i]
        for dz in range(-1, 2):
            if near:
                break
            s, e = row_range(c, dz, ncx, ncz, cell_start)
            for j in range(s, e):
                xij = xi - f[IX, j]
                zij = zi - f[IZ, j]
                if d[j] >= SURFACE_TOP and xij * xij + zij * zij < r2max:
                    near = True
                    break
        if near:
            w[i] = f[IMASS, i] / f[IRHO, i] * d[i] / dx * min((d[i] - SURFACE_LO) / (SURFACE_HI - SURFACE_LO), 1.0)


@njit(parallel=True)
def apply_load(f, phase, w, x0, x1, force, az):
    """Adds −force w_i / (m_i Σ w) to az of the soil particles with x in [x0, x1] (Σ over them); returns the
    force applied (0 where no surface particle is in the range)."""
    n = f.shape[1]
    total = 0.0
    for i in prange(n):
        if phase[i] == PHASE_SOIL and x0 <= f[IX, i] <= x1:
            total += w[i]
    if not total > 0.0:
        return 0.0
    scale = force / total
    for i in prange(n):
        if phase[i] == PHASE_SOIL and x0 <= f[IX, i] <= x1:
            az[i] -= scale * w[i] / f[IMASS, i]
    return force


class LoadPass(Pass):
    """Vertical surcharges on the soil surface (``SurfaceLoad``); built when the scene has soil and loads."""

    name = "load"

    @staticmethod
    def wanted(phases) -> bool:
        return PHASE_SOIL in phases

    @classmethod
    def built(cls, phases, sim) -> bool:
        return cls.wanted(phases) and bool(sim.loads)

    def __init__(self, sim, water, numerics, soil, coupling):
        self.loads = sim.loads
        self.xlo = min(ld.x0 for ld in self.loads)
        self.xhi = max(ld.x1 for ld in self.loads)
        self.d, self.w = np.zeros(sim.particles.n), np.zeros(sim.particles.n)
        self.applied = np.zeros(len(self.loads))  # force per width of each load in the last rates (N/m)

    def rates(self, sim) -> float:
        forces = [ld.force_per_width(sim.t) for ld in self.loads]
        self.applied[:] = 0.0
        if not any(forces):
            return 0.0
        g = sim.grid
        surface_weights(sim.f, sim.phase, sim.cell, sim.cell_start, g.ncx, g.ncz, sim.kid, sim.h, sim.fac, sim.dx,
                        self.xlo, self.xhi, self.d, self.w)
        for k, (ld, force) in enumerate(zip(self.loads, forces)):
            if force > 0.0:
                self.applied[k] = apply_load(sim.f, sim.phase, self.w, ld.x0, ld.x1, force, sim.az)
        return float(self.applied.sum())
