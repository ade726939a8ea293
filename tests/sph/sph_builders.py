"""Engine test fixtures and analytic references: particle sets at rest built without a scene file, Terzaghi's isochrone.

Shared by the tests and ``benchmarks/`` (which put this folder on sys.path).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from data_schemas.scene import STRESS_VARIABLES
from sph.coupling import CouplingParams
from sph.coupling_scene import pore_water_porosity, saturated_soil
from sph.geometry import lattice_rectangle, wall_particles
from sph.particles import PHASE_BOUNDARY, PHASE_SOIL, PHASE_WATER, Particles
from sph.soil import SoilParams, initial_stress
from sph.soil_scene import soil_state
from sph.water import tait_density


def column_in_box(width: float, height: float, dx: float, soil: SoilParams, box_length: float | None = None,
                  box_height: float | None = None, layers: int = 3, gravity: float = 9.81):
    """Soil [0, width] x [0, height] at geostatic rest against the back wall of an open box (tests, benchmarks).

    Returns (particles, domain); the box is ``box_length`` (default: width) by ``box_height`` (1.2 height).
    """
    box_length = width if box_length is None else box_length
    box_height = 1.2 * height if box_height is None else box_height
    i, k = lattice_rectangle((0.0, 0.0, width, height), dx)
    xs, zs = (i + 0.5) * dx, (k + 0.5) * dx
    xb, zb = wall_particles(box_length, box_height, dx, layers, closed_top=False)
    st = soil_state(xs, zs, np.full(xs.size, height), soil, gravity, dx)
    p = Particles.from_arrays(np.concatenate([xs, xb]), np.concatenate([zs, zb]),
                              np.concatenate([np.full(xs.size, PHASE_SOIL), np.full(xb.size, PHASE_BOUNDARY)]),
                              np.concatenate([st["rho"], np.full(xb.size, 1000.0)]),
                              np.concatenate([st["mass"], np.full(xb.size, 1000.0 * dx * dx)]))
    for name in STRESS_VARIABLES:
        p.add_field(name, np.concatenate([st[name], np.zeros(xb.size)]))
    margin = (layers + 2) * dx
    return p, (-margin, box_length + margin, -margin, box_height + margin)


def saturated_layer(length: float, soil_height: float, water_depth: float, dx: float, soil: SoilParams,
                    coupling: CouplingParams, rho0: float = 1000.0, c0: float = 55.0, gravity: float = 9.81,
                    box_height: float | None = None, layers: int = 3, h_factor: float = 1.3, kernel: str = "cubic",
                    excess_pa=0.0):
    """A saturated soil layer [0, length] x [0, soil_height] under still water up to ``water_depth``, at rest.

    Returns (particles, domain, soil material for the skeleton). Pore pressure hydrostatic, effective
    stress geostatic with γ' = (1 − n0)(ρ_grain − ρ_w) g (``sph.soil.initial_stress``). ``excess_pa``
    (Pa, a number or a function of the depth below the soil surface) is an excess pore pressure u in
    1-D equilibrium, as during consolidation under a surface load: pore pressure + u in the soil,
    effective stress relieved by u vertically and ν/(1−ν) u laterally (oedometric), so that the
    drained end state is the geostatic one. A depth-dependent excess starts in steady 1-D seepage:
    Darcy flux q = −(k0/γ_w) ∂u/∂z, skeleton velocity −q and water velocity q (1 − n0)/n0 (no net
    volume flux through a horizontal plane above an impermeable floor), so nothing starts off balance.
    """
    if not (0 < soil_height <= water_depth):
        raise ValueError("saturated_layer: need 0 < soil_height <= water_depth (the soil is under water)")
    mat = saturated_soil(soil, coupling)
    box_height = 1.2 * water_depth if box_height is None else box_height
    i, k = lattice_rectangle((0.0, 0.0, length, soil_height), dx)
    xs, zs = (i + 0.5) * dx, (k + 0.5) * dx
    i, k = lattice_rectangle((0.0, 0.0, length, water_depth), dx)
    xw, zw = (i + 0.5) * dx, (k + 0.5) * dx
    xb, zb = wall_particles(length, box_height, dx, layers, closed_top=False)

    buoyant = dataclasses.replace(mat, density=coupling.buoyant_density(rho0))
    sig = list(initial_stress(soil_height - zs, buoyant, gravity))
    in_soil = zw < soil_height
    u_s, u_w = (np.broadcast_to(np.asarray(excess_pa(soil_height - zz) if callable(excess_pa) else excess_pa,
                                           dtype=np.float64), zz.shape) for zz in (zs, zw))
    p_w = rho0 * gravity * (water_depth - zw) + u_w * in_soil
    lateral = soil.poisson_ratio / (1.0 - soil.poisson_ratio) * u_s
    sig = [sig[0] + lateral, sig[1] + u_s, sig[2], sig[3] + lateral]
    rho_w = tait_density(p_w, rho0, c0)
    u_b = excess_pa(soil_height - zb) if callable(excess_pa) else np.full(zb.shape, float(excess_pa))
    p_b = rho0 * gravity * np.clip(water_depth - zb, 0.0, None) + np.where(zb < soil_height, u_b, 0.0)
    rho_b = tait_density(p_b, rho0, c0)
    ms = np.full(xs.size, mat.density * dx * dx)
    n_w = pore_water_porosity(xw, zw, in_soil, xs, zs, ms, dx, h_factor * dx, kernel, coupling)
    mw = n_w * rho_w * dx * dx
    vz_s, vz_w = np.zeros(xs.size), np.zeros(xw.size)
    if callable(excess_pa):
        eps = 1e-4 * dx  # ∂u/∂z = −∂u/∂depth, by a central difference of the given profile
        q = lambda zz: coupling.permeability_m_s / (rho0 * gravity) * (
            excess_pa(soil_height - zz + eps) - excess_pa(soil_height - zz - eps)) / (2 * eps)
        vz_s = -q(zs)
        vz_w = np.where(in_soil, q(zw) * (1.0 - coupling.porosity) / coupling.porosity, 0.0)

    x = np.concatenate([xs, xw, xb])
    z = np.concatenate([zs, zw, zb])
    phase = np.concatenate([np.full(xs.size, PHASE_SOIL), np.full(xw.size, PHASE_WATER),
                            np.full(xb.size, PHASE_BOUNDARY)])
    p = Particles.from_arrays(x, z, phase, np.concatenate([np.full(xs.size, mat.density), rho_w, rho_b]),
                              np.concatenate([ms, mw, rho0 * dx * dx * np.ones(xb.size)]),
                              vz=np.concatenate([vz_s, vz_w, np.zeros(xb.size)]))
    zeros_w, zeros_b = np.zeros(xw.size), np.zeros(xb.size)
    for name, values in zip(STRESS_VARIABLES, sig):
        p.add_field(name, np.concatenate([values, zeros_w, zeros_b]))
    p.add_field("porosity", np.concatenate([np.full(xs.size, coupling.porosity), n_w, np.ones(xb.size)]))
    margin = (layers + 2) * dx
    return p, (-margin, length + margin, -margin, box_height + margin), mat


def terzaghi_excess(z_over_hdr, tv: float, terms: int = 400) -> np.ndarray:
    """Terzaghi's 1-D consolidation isochrone u/u0 = Σ (2/M) sin(M z/H_dr) e^{−M² Tv}, M = π(2m+1)/2.

    z from the drained face; used for a consolidation start past the initial discontinuity (Tv > 0).
    """
    if not tv > 0:
        raise ValueError("terzaghi_excess: Tv must be > 0 (the series does not converge at Tv = 0)")
    m = np.pi * (2 * np.arange(terms) + 1) / 2
    z = np.clip(np.asarray(z_over_hdr, dtype=np.float64), 0.0, None)
    return (2.0 / m * np.sin(np.multiply.outer(z, m)) * np.exp(-m * m * tv)).sum(-1)
