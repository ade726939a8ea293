"""Weakly compressible water: Tait EOS (Eq. 10), continuity (Eq. 7) with δ-SPH, momentum (Eq. 8).

One fused pass per particle (``water_rates``) gathers the density rate and the acceleration of a
water particle from all its neighbours, and the continuity sum over water neighbours for a
boundary particle (boundary–boundary pairs are never visited). Viscosity: the paper's Eq. 8
viscous term is implemented in the consistent Morris (1997) form
m_j (μ_i + μ_j)/(ρ_i ρ_j) (x_ij·∇_iW)/(r² + η²) v_ij, plus Monaghan's artificial viscosity
(Eqs. 24–27). Density diffusion: Molteni–Colagrossi δ-SPH with the hydrostatic part of the density
difference removed (Fourtakas et al. 2019, as in DualSPHysics), fluid–fluid pairs only.
"""
from __future__ import annotations

import numpy as np
from numba import prange

from sph._jit import njit
from sph.kernels import g_inside, g_of_q
from sph.particles import IMASS, IP, IRHO, IVX, IVZ, IX, IZ, PHASE_BOUNDARY, PHASE_WATER

ETA2 = 0.01  # η² = 0.01 h² regularisation of Eqs. 27 and the viscous term


def tait_b(rho0: float, c0: float, gamma: float) -> float:
    """Tait stiffness B = ρ0 c0² / γ (Eq. 10 with γ = 7)."""
    return rho0 * c0 * c0 / gamma


def tait_pressure(rho, rho0: float, c0: float, gamma: float = 7.0, background: float = 0.0):
    """p = B((ρ/ρ0)^γ - 1) + p_b (Eq. 10)."""
    return tait_b(rho0, c0, gamma) * ((np.asarray(rho, dtype=np.float64) / rho0) ** gamma - 1.0) + background


def tait_density(p, rho0: float, c0: float, gamma: float = 7.0, background: float = 0.0):
    """Inverse of Eq. 10: ρ = ρ0 (1 + (p - p_b)/B)^(1/γ) (hydrostatic initial densities)."""
    return rho0 * (1.0 + (np.asarray(p, dtype=np.float64) - background) / tait_b(rho0, c0, gamma)) ** (1.0 / gamma)


@njit(inline="always")
def tait(rho, rho0, b, gamma, background):
    """p = B((ρ/ρ0)^γ - 1) + p_b (Eq. 10); γ = 7 by multiplications (pow is slow in the update pass)."""
    r = rho / rho0
    if gamma == 7.0:
        r2 = r * r
        return b * (r2 * r2 * r2 * r - 1.0) + background
    return b * (r ** gamma - 1.0) + background


@njit(parallel=True)
def _eos(f, phase, rho0, b, gamma, background):
    """Pressure of every particle from its density (Eq. 10); boundary pressure clamped at >= 0."""
    for i in prange(f.shape[1]):
        p = tait(f[IRHO, i], rho0, b, gamma, background)
        if phase[i] == PHASE_BOUNDARY and p < 0.0:
            p = 0.0
        f[IP, i] = p


@njit(inline="always")
def momentum_pair(pp, mj, volj, vr, dvx, dvz, ddx, ddz, r2, fr, inv, h, rhoi, rhoj, ci, cj, vmu, alpha, beta):
    """Acceleration of water particle i from neighbour j (Eq. 8): pressure, Monaghan's Π, Morris viscosity.

    The one home of the water pair terms, read by the water-only pass and by the coupled pass. ``pp``: the
    pressure term per unit m_j (p_i/ρ_i² + p_j/ρ_j² in free water; the caller's porosity-weighted form in
    the pores); Π = (−α c̄ μ_ij + β μ_ij²)/ρ̄ on approaching pairs (Eqs. 24, 27; c = c0 (ρ/ρ0)³ given as
    ci, cj); viscosity m_j 2μ/(ρ_i ρ_j) (x·∇W)/(r² + η²) v_ij as vmu volj with vmu = 2μ/ρ_i, volj the
    neighbour's volume; ``inv`` = 1/(r² + η²), ∇_i W = x_ij fr.
    """
    muij = h * min(vr, 0.0) * inv
    pterm = pp + (-alpha * 0.5 * (ci + cj) * muij + beta * muij * muij) / (0.5 * (rhoi + rhoj))
    lam = vmu * volj * r2 * fr * inv
    return lam * dvx - mj * pterm * ddx * fr, lam * dvz - mj * pterm * ddz * fr


@njit(inline="always")
def delta_pair(rhoi, rhoj, dgx, dgz, ddx, ddz, r2, fr, inv, volj):
    """δ-SPH density diffusion of pair ij, per δ h c0, less the linear part of the density field: (dgx, dgz) is
    its gradient, the hydrostatic ρ0 g/c0² (Fourtakas et al. 2019) or the pair mean of a measured one (Antuono
    et al. 2010), so a linear density field does not diffuse."""
    return 2.0 * (rhoi - rhoj - (dgx * ddx + dgz * ddz)) * r2 * fr * inv * volj


def viscous_dt(water, numerics, h: float) -> float:
    """The viscous time-step limit C_v h²/ν of the water (∞ without viscosity)."""
    nu = water.viscosity / water.rho0
    return numerics.viscous_coeff * h * h / nu if nu > 0 else np.inf


BOUNDARY_COST = 0.25  # work of a boundary particle relative to a water particle in the water pass


@njit
def balanced_chunks(phase, nchunk, boundary_cost):
    """Chunk bounds over the cell-sorted particles with equal estimated work per chunk.

    Equal particle counts would not do: sorted by cell, the upper rows are mostly cheap (dry) wall
    particles, so with static scheduling one thread would get most of the water.
    """
    n = phase.size
    total = 0.0
    for i in range(n):
        total += boundary_cost if phase[i] == PHASE_BOUNDARY else 1.0
    bounds = np.empty(nchunk + 1, dtype=np.int64)
    bounds[0] = 0
    c = 1
    acc = 0.0
    for i in range(n):
        acc += boundary_cost if phase[i] == PHASE_BOUNDARY else 1.0
        while c < nchunk and acc >= total * c / nchunk:
            bounds[c] = i + 1
            c += 1
    while c <= nchunk:
        bounds[c] = n
        c += 1
    return bounds


@njit
def reduce_chunks(part, nchunk):
    """Max |a|², max |v|² and the NaN/inf checksum over the per-thread partials of a pair pass."""
    amax2 = 0.0
    vmax2 = 0.0
    chk = 0.0
    for ch in range(nchunk):
        amax2 = max(amax2, part[ch, 0])
        vmax2 = max(vmax2, part[ch, 1])
        chk += part[ch, 2]
    return amax2, vmax2, chk


@njit(parallel=True)
def water_rates(f, phase, vol, pr, cell, cell_start, ncx, ncz, nchunk, kid, h, fac,
                rho0, c0, mu, alpha, beta, delta, gx, gz, ax, az, drho):
    """dρ/dt (Eq. 7 + δ-SPH) and dv/dt (Eq. 8, Eqs. 24–27, gravity) into ax, az, drho.

    ``vol`` = m/ρ and ``pr`` = p/ρ² per particle (precomputed: fewer divisions per pair);
    ``fac`` = norm/h² so that ∇_i W_ij = x_ij fac g(q). Returns (max |a|², max |v|², checksum) over
    water particles, reduced from per-chunk partials (the checksum is NaN/inf if any rate is).
    """
    n = f.shape[1]
    X = f[IX]
    Z = f[IZ]
    VX = f[IVX]
    VZ = f[IVZ]
    RHO = f[IRHO]
    M = f[IMASS]
    inv_h = 1.0 / h
    sup2 = 4.0 * h * h
    eta2 = ETA2 * h * h
    dhc = delta * h * c0
    dgx = rho0 / (c0 * c0) * gx  # hydrostatic density gradient, taken out of δ-SPH
    dgz = rho0 / (c0 * c0) * gz
    inv_rho0 = 1.0 / rho0
    part = np.zeros((nchunk, 3))
    wet = np.zeros(cell_start.size, dtype=np.int32)  # non-boundary particles per cell: dry walls skip the gather
    for i in range(n):
        if phase[i] != PHASE_BOUNDARY:
            wet[cell[i]] += 1
    wmask = np.empty(n)  # 1 for water, 0 otherwise: δ-SPH pairs without a branch
    for i in range(n):
        wmask[i] = 1.0 if phase[i] == PHASE_WATER else 0.0
    bounds = balanced_chunks(phase, nchunk, BOUNDARY_COST)
    for ch in prange(nchunk):
        lo = bounds[ch]
        hi = bounds[ch + 1]
        buf = np.empty(256, dtype=np.int64)
        amax2 = 0.0
        vmax2 = 0.0
        chk = 0.0
        for i in range(lo, hi):
            xi = X[i]
            zi = Z[i]
            vxi = VX[i]
            vzi = VZ[i]
            rhoi = RHO[i]
            c = cell[i]
            cz0 = c // ncx
            cx = c - cz0 * ncx
            clo = max(cx - 1, 0)
            chi = min(cx + 1, ncx - 1)
            if phase[i] == PHASE_BOUNDARY:
                # Boundary particle: continuity sum over water neighbours only (Eq. 7).
                sd = 0.0
                nwet = 0
                for cz in range(max(cz0 - 1, 0), min(cz0 + 2, ncz)):
                    for cc in range(cz * ncx + clo, cz * ncx + chi + 1):
                        nwet += wet[cc]
                for cz in range(max(cz0 - 1, 0), min(cz0 + 2, ncz) if nwet > 0 else 0):
                    for j in range(cell_start[cz * ncx + clo], cell_start[cz * ncx + chi + 1]):
                        if phase[j] != PHASE_BOUNDARY:
                            ddx = xi - X[j]
                            ddz = zi - Z[j]
                            r2 = ddx * ddx + ddz * ddz
                            if r2 < sup2:
                                fr = fac * g_of_q(kid, np.sqrt(r2) * inv_h)
                                sd += vol[j] * ((vxi - VX[j]) * ddx + (vzi - VZ[j]) * ddz) * fr
                ax[i] = 0.0
                az[i] = 0.0
                drho[i] = rhoi * sd
                chk += sd
                continue
            # Stage 1: indices of the candidates inside the support, compacted without branches.
            ncand = 0
            for cz in range(max(cz0 - 1, 0), min(cz0 + 2, ncz)):
                ncand += int(cell_start[cz * ncx + chi + 1] - cell_start[cz * ncx + clo])
            if ncand > buf.size:  # crowded edge cells (particles clamped into the grid)
                buf = np.empty(2 * ncand, dtype=np.int64)
            m = 0
            for cz in range(max(cz0 - 1, 0), min(cz0 + 2, ncz)):
                for j in range(cell_start[cz * ncx + clo], cell_start[cz * ncx + chi + 1]):
                    ddx = xi - X[j]
                    ddz = zi - Z[j]
                    buf[m] = j
                    m += 1 if ddx * ddx + ddz * ddz < sup2 else 0
            # Stage 2: the pair sums over those, branch-free (the self pair adds exact zeros: x_ij = 0).
            pri = pr[i]
            t3 = rhoi * inv_rho0
            ci = c0 * t3 * t3 * t3
            vmu = 2.0 * mu / rhoi
            sd = 0.0
            sdiff = 0.0
            sax = 0.0
            saz = 0.0
            for k in range(m):
                j = buf[k]
                ddx = xi - X[j]
                ddz = zi - Z[j]
                r2 = ddx * ddx + ddz * ddz
                fr = fac * g_inside(kid, np.sqrt(r2) * inv_h)
                mj = M[j]
                rhoj = RHO[j]
                volj = vol[j]
                dvx = vxi - VX[j]
                dvz = vzi - VZ[j]
                vr = dvx * ddx + dvz * ddz
                inv = 1.0 / (r2 + eta2)
                sd += volj * vr * fr  # Eq. 7
                tj = rhoj * inv_rho0
                cj = c0 * tj * tj * tj
                pax, paz = momentum_pair(pri + pr[j], mj, volj, vr, dvx, dvz, ddx, ddz, r2, fr, inv, h, rhoi, rhoj,
                                         ci, cj, vmu, alpha, beta)
                sax += pax
                saz += paz
                # δ-SPH between water particles, minus the hydrostatic density difference
                sdiff += wmask[j] * delta_pair(rhoi, rhoj, dgx, dgz, ddx, ddz, r2, fr, inv, volj)
            axi = sax + gx
            azi = saz + gz
            ax[i] = axi
            az[i] = azi
            drho[i] = rhoi * sd + dhc * sdiff
            a2 = axi * axi + azi * azi
            v2 = vxi * vxi + vzi * vzi
            if a2 > amax2:
                amax2 = a2
            if v2 > vmax2:
                vmax2 = v2
            chk += a2 + v2 + sd + sdiff
        part[ch, 0] = amax2
        part[ch, 1] = vmax2
        part[ch, 2] = chk
    return reduce_chunks(part, nchunk)
