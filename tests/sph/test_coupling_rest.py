"""A saturated soil layer under still water starts and stays at rest (hydrostatic pore water, geostatic γ')."""
import numpy as np
import pytest

from sph.coupling import CouplingParams
from sph_builders import saturated_layer
from sph.integrate import Numerics, Simulation, WaterParams
from sph.particles import PHASE_SOIL, PHASE_WATER
from sph.soil import SoilParams

DX, L, HS, HW, C0 = 0.02, 0.3, 0.16, 0.24, 20.0
SOIL = SoilParams(friction_angle_deg=30.0, youngs_modulus_pa=1e6, poisson_ratio=0.3)
CP = CouplingParams(porosity=0.4, permeability_m_s=1e-3, grain_density=2650.0)


def _sim():
    p, dom, mat = saturated_layer(L, HS, HW, DX, SOIL, CP, c0=C0)
    sim = Simulation(p, DX, WaterParams(c0=C0), Numerics(), None, dom, threads=1, soil=mat, coupling=CP)
    return sim, p.phase.copy()


@pytest.mark.slow
def test_saturated_layer_at_rest_for_two_seconds():
    sim, phase = _sim()
    soil = phase == PHASE_SOIL
    z0 = sim.state()["z"]
    sim.advance_to(2.0)
    st = sim.state()
    hyd = 1000.0 * 9.81 * (HW - z0[soil])
    # pore pressure at every soil particle within 2 % of hydrostatic (measured 1.9 % at the top corners by the
    # walls, 0.6 % elsewhere; 3.1 % before ∇W was made exact on the lattice, sph.kernels.lattice_gradient_factor)
    assert np.max(np.abs(st["p"][soil] - hyd) / hyd) < 0.02
    # effective stress within 3 % of γ' depth: row means below the surface row (whose kernel sticks out of
    # the skeleton), and every particle within 3 % of the base value γ' H (a static ±1.5 % checkerboard remains)
    gamma = CP.buoyant_density(1000.0) * 9.81
    depth = np.round(HS - z0[soil], 9)
    err = st["szz"][soil] + gamma * depth
    for d in np.unique(depth[depth > 1.5 * DX]):
        assert abs(err[depth == d].mean()) < 0.03 * gamma * d
    assert np.max(np.abs(err)) < 0.03 * gamma * HS
    # the surface does not drift
    top = soil & (z0 > HS - DX)
    assert np.max(np.abs(st["z"][top] - z0[top])) < 1e-4
    n = st["porosity"][soil]
    assert np.max(np.abs(n - CP.porosity)) < 1e-4


def test_coupling_only_for_both_phases():
    sim, phase = _sim()
    assert sim.pass_names == ("walls", "soil", "coupling")
    p, dom, mat = saturated_layer(L, HS, HW, DX, SOIL, CP, c0=C0)
    with pytest.raises(ValueError, match="coupling"):
        Simulation(p, DX, WaterParams(c0=C0), Numerics(), None, dom, threads=1, soil=mat)
    with pytest.raises(ValueError, match="verlet"):
        Simulation(p, DX, WaterParams(c0=C0), Numerics(integrator="symplectic"), None, dom, threads=1, soil=mat,
                   coupling=CP)
    # pore pressure at t = 0 is the hydrostatic one interpolated from the water (Shepard, hydrostatic part exact)
    st = sim.state()
    soil = phase == PHASE_SOIL
    assert np.allclose(st["p"][soil], 1000.0 * 9.81 * (HW - st["z"][soil]), rtol=2e-3)
    # every water particle stands for dx² of mixture: m = n ρ_w dx²
    w = phase == PHASE_WATER
    assert np.allclose(p.mass[w] / (st["porosity"][w] * p.rho[w]), DX * DX, rtol=1e-3)


def test_coupled_restart_matches_an_uninterrupted_run():
    """checkpoint()/restore() carry the coupled state (porosity row; drag sums rebuilt from it)."""
    a, _ = _sim()
    b, _ = _sim()
    for _ in range(15):
        a.step()
    state = a.checkpoint()
    for _ in range(15):
        a.step()
    b.restore(state)
    for _ in range(15):
        b.step()
    sa, sb = a.state(), b.state()
    for name in ("x", "z", "vx", "vz", "p", "porosity", "szz"):
        assert np.allclose(sa[name], sb[name], rtol=1e-12, atol=1e-12), name


@pytest.mark.slow
def test_shaken_stiff_layer_moves_with_the_container():
    """2 mm, 2 Hz shaking of the container only: a stiff saturated layer follows it rigidly (the
    coupling passes the motion through walls, skeleton and pore water), pore pressure stays hydrostatic."""
    import dataclasses
    from pathlib import Path

    from data_schemas.motion import HarmonicMotion
    from sph.boundaries import wall_motion

    motion = wall_motion(HarmonicMotion(kind="harmonic", amplitude_mm=2.0, frequency_hz=2.0, duration_s=1.0,
                                        ramp_s=0.25), Path("."))
    p, dom, mat = saturated_layer(L, HS, HW, DX, dataclasses.replace(SOIL, youngs_modulus_pa=5e6), CP, c0=C0)
    sim = Simulation(p, DX, WaterParams(c0=C0), Numerics(), motion, dom, threads=1, soil=mat, coupling=CP)
    soil = p.phase == PHASE_SOIL
    for t in (0.375, 0.625):  # the two extremes of the first full cycle
        sim.advance_to(t)
        st = sim.state()
        assert abs((st["x"][soil] - p.x[soil]).mean() - motion.displacement(t)) < 0.02 * 2e-3
        hyd = 1000.0 * 9.81 * (HW - st["z"][soil])
        assert np.max(np.abs(st["p"][soil] - hyd) / hyd) < 0.06
        assert np.max(np.abs(st["z"][soil] - p.z[soil])) < 1e-4
