"""A saturated layer carrying an excess pore pressure: Terzaghi's isochrone and the 1-D equilibrium it starts in.

In 1-D (oedometric) equilibrium under a surface load q with an excess pore pressure u (Terzaghi 1943) the
total vertical stress is the geostatic one plus q, so the effective stress is σ′_v = γ′ depth + q − u; with
no lateral strain the lateral increment is ν/(1−ν) of the vertical one. Where u varies with depth the pore
water seeps steadily: Darcy flux q_D = −(k/γ_w) ∂u/∂z, the skeleton moving at −q_D and the pore water at
q_D (1 − n)/n, so no net volume crosses a horizontal plane above an impermeable floor. Used by the scene
builder (``[bodies.initial_excess]``, loads acting at t = 0) and the engine tests.
"""
from __future__ import annotations

import numpy as np

from sph.coupling import G_STD, CouplingParams

PROFILES = ("uniform", "terzaghi")


def terzaghi_excess(z_over_hdr, tv: float, terms: int = 400, derivative: bool = False) -> np.ndarray:
    """Terzaghi's isochrone u/u0 = Σ (2/M) sin(M ζ) e^{−M² Tv}, M = π(2m+1)/2, ζ = z/H_dr from the drained face
    (an impermeable face at ζ = 1; 0 above ζ = 0); ``derivative``: d(u/u0)/dζ = Σ 2 cos(M ζ) e^{−M² Tv}."""
    if not tv > 0:
        raise ValueError("terzaghi_excess: Tv must be > 0 (the series does not converge at Tv = 0)")
    m = np.pi * (2 * np.arange(terms) + 1) / 2
    z = np.asarray(z_over_hdr, dtype=np.float64)
    zc = np.clip(z, 0.0, None)
    decay = np.exp(-m * m * tv)
    if derivative:
        return np.where(z > 0, (2.0 * np.cos(np.multiply.outer(zc, m)) * decay).sum(-1), 0.0)
    return (2.0 / m * np.sin(np.multiply.outer(zc, m)) * decay).sum(-1)


def excess_profile(depth, thickness, u0: float, profile: str = "uniform",
                   tv: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(u, ∂u/∂depth) in Pa and Pa/m at ``depth`` below the soil surface of a layer ``thickness`` thick.

    ``uniform``: u0 at every depth; ``terzaghi``: u0 times Terzaghi's isochrone at ``tv`` (draining at the top,
    impermeable at the floor; depths below the floor take the mirror image, as walls there do). 0 above the surface.
    """
    depth = np.asarray(depth, dtype=np.float64)
    if profile == "uniform":
        return np.where(depth >= 0, float(u0), 0.0), np.zeros(depth.shape)
    if profile != "terzaghi":
        raise ValueError(f"excess_profile: profile must be one of {PROFILES}, got {profile!r}")
    thickness = np.broadcast_to(np.asarray(thickness, dtype=np.float64), depth.shape)
    zeta = depth / thickness
    return (u0 * terzaghi_excess(zeta, tv),
            u0 * terzaghi_excess(zeta, tv, derivative=True) / thickness)


def oedometric_stress(sig, dsv, poisson_ratio: float) -> tuple[np.ndarray, ...]:
    """Effective stress (sxx, szz, sxz, syy), tension positive, plus a vertical compression ``dsv`` (Pa, may be
    negative) without lateral strain: σ_zz − dsv, σ_xx and σ_yy − ν/(1−ν) dsv."""
    dsv = np.asarray(dsv, dtype=np.float64)
    lateral = poisson_ratio / (1.0 - poisson_ratio) * dsv
    sxx, szz, sxz, syy = sig
    return sxx - lateral, szz - dsv, sxz, syy - lateral


def seepage_velocities(du_ddepth, coupling: CouplingParams, rho_w: float) -> tuple[np.ndarray, np.ndarray]:
    """(skeleton, pore-water) vertical velocities of steady 1-D seepage where the excess pore pressure varies with
    depth: Darcy flux q_D = (k/γ_w) ∂u/∂depth (upward where u grows downward), −q_D and q_D (1 − n)/n."""
    q = coupling.permeability_m_s / (rho_w * G_STD) * np.asarray(du_ddepth, dtype=np.float64)
    return -q, q * (1.0 - coupling.porosity) / coupling.porosity
