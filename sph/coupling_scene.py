"""Saturated soil at rest: the initial state of the coupled phases (hydrostatic pore water, geostatic γ' skeleton).

Soil and water particles share the lattice inside the soil (Bui & Fukagawa 2013); water continues
above it to the free surface. Water masses are n ρ_w dx² with n the porosity the coupled pass
interpolates at each water particle (so every particle stands for dx² of mixture from the start).
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import cKDTree

from sph.coupling import CouplingParams
from sph.kernels import SUPPORT, kernel_w
from sph.soil import SoilParams


def saturated_soil(soil: SoilParams, coupling: CouplingParams) -> SoilParams:
    """The soil material of the skeleton particles: density = dry bulk density (1 − n0) ρ_grain."""
    return dataclasses.replace(soil, density=coupling.dry_density)


def water_porosity(xw, zw, xs, zs, ms, mw_over_rhow, h: float, kernel: str, rho_g: float) -> np.ndarray:
    """The porosity ``sph.coupling_pass.porosity_pass`` gives water particles: Σ_w (m/ρ_w)W / (Σ_w (m/ρ_w)W + Σ_s (m/ρ_g)W)."""
    pw = np.column_stack([xw, zw])
    sw = _kernel_sum(pw, pw, mw_over_rhow, h, kernel)
    ss = _kernel_sum(pw, np.column_stack([xs, zs]), ms / rho_g, h, kernel)
    return sw / (sw + ss)


def pore_water_porosity(xw, zw, in_soil, xs, zs, ms, dx: float, h: float, kernel: str,
                        coupling: CouplingParams, rounds: int = 8) -> np.ndarray:
    """Water-particle porosity consistent with its own mass n ρ_w dx² (fixed point of ``water_porosity``)."""
    n_w = np.where(in_soil, coupling.porosity, 1.0)
    for _ in range(rounds):
        n_w = water_porosity(xw, zw, xs, zs, ms, n_w * dx * dx, h, kernel, coupling.grain_density)
    return n_w


def _kernel_sum(pi, pj, vj, h: float, kernel: str) -> np.ndarray:
    """Σ_j v_j W(|x_i − x_j|) for every point i (neighbours within the support, self pairs included)."""
    out = np.zeros(len(pi))
    if len(pj) == 0:
        return out
    lists = cKDTree(pj).query_ball_point(pi, SUPPORT * h)
    rows = np.repeat(np.arange(len(pi)), [len(js) for js in lists])
    cols = np.fromiter((j for js in lists for j in js), dtype=np.int64, count=rows.size)
    r = np.hypot(*(pi[rows] - pj[cols]).T)
    np.add.at(out, rows, vj[cols] * kernel_w(r, h, kernel))
    return out
