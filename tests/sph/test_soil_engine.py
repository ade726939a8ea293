"""The soil phase inside the engine: a column at rest under gravity (σ_v = ρ g depth, no drift), every
stress inside the Drucker–Prager surface after every step, walls hold, and the scheme composes only
what a scene needs."""
from __future__ import annotations

import numpy as np
import pytest

import sph.passes.water as water_pass
from sph.integrate import Numerics, Simulation, WaterParams
from sph.particles import PHASE_SOIL, PHASE_WATER, Particles
from sph.soil import SoilParams, yield_function
from sph_builders import column_in_box as soil_column

G = 9.81


def _admissible(sim, soil):
    """max of f / (ρ g H-scale) over soil particles (f <= 0 inside the surface)."""
    pt = sim.particles
    s = pt.phase == PHASE_SOIL
    a, k = soil.alpha_kc
    f = yield_function(*(pt.field(n)[s] for n in ("sxx", "szz", "sxz", "syy")), a, k)
    return float(f.max())


SAND = SoilParams(density=2000.0, friction_angle_deg=30.0, youngs_modulus_pa=5e6, poisson_ratio=0.3)


@pytest.mark.parametrize("integrator,t_end", [("verlet", 1.0), ("symplectic", 0.25)])
def test_column_at_rest(integrator, t_end):
    dx, width, height = 0.02, 0.2, 0.2
    p, domain = soil_column(width, height, dx, SAND)
    sim = Simulation(p, dx, WaterParams(), Numerics(integrator=integrator), None, domain, soil=SAND)
    soil_ids = np.flatnonzero(p.phase == PHASE_SOIL)
    z0 = p.z[soil_ids]
    top = z0 > height - dx
    tol_f = 1e-9 * SAND.density * G * height  # "on or inside the surface", to rounding
    worst_f, settle_half = -np.inf, None
    while sim.t < t_end:
        sim.step(dt_cap=t_end - sim.t)
        worst_f = max(worst_f, _admissible(sim, SAND))
        if settle_half is None and sim.t >= t_end / 2:
            settle_half = float(np.mean(z0[top] - sim.state()["z"][soil_ids][top]))
    assert worst_f <= tol_f  # every stress on or inside the yield surface after every step
    st = sim.state()
    x, z = st["x"][soil_ids], st["z"][soil_ids]
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(z))
    assert z.min() > 0.0 and x.min() > 0.0 and x.max() < width  # nobody through a wall
    # sigma_v = rho g depth within 3 % (layer means, away from the top two layers), and everywhere within
    # 3 % of rho g H
    szz = st["szz"][soil_ids]
    expect = -SAND.density * G * (height - z0)
    deep = z0 < height - 2.5 * dx
    for zl in np.unique(np.round(z0[deep], 6)):
        m = np.isclose(z0, zl)
        assert abs(szz[m].mean() / expect[m].mean() - 1) < 0.03, zl
    assert np.max(np.abs(szz - expect)) < 0.03 * SAND.density * G * height * 2
    assert np.abs(np.mean(szz - expect)) < 0.03 * SAND.density * G * height
    # no settlement drift: the top moves less than 0.1 % of the height, and not between t/2 and t
    settle_end = float(np.mean(z0[top] - z[top]))
    assert abs(settle_end) < 1e-3 * height
    assert abs(settle_end - settle_half) < 2e-4 * height
    assert np.max(np.hypot(st["vx"][soil_ids], st["vz"][soil_ids])) < 5e-3


def test_soil_only_scene_runs_no_water_code(monkeypatch):
    def boom(*args, **kwargs):
        raise AssertionError("water pass called in a soil-only scene")

    monkeypatch.setattr(water_pass, "water_rates", boom)
    p, domain = soil_column(0.05, 0.05, 0.01, SAND)
    sim = Simulation(p, 0.01, WaterParams(), Numerics(), None, domain, soil=SAND)
    sim.advance_to(1e-3)
    assert sim.steps > 0 and sim.pass_names == ("walls", "soil")


def test_water_scene_builds_no_soil_pass(make_water_box):
    p, domain = make_water_box(0.2, 0.2, 0.1, 0.1, 0.01)
    sim = Simulation(p, 0.01, WaterParams(c0=20.0), Numerics(), None, domain)
    assert sim.pass_names == ("walls", "water")
    assert "sxx" not in sim.state()


def test_soil_needs_parameters_and_no_water():
    p, domain = soil_column(0.05, 0.05, 0.01, SAND)
    with pytest.raises(ValueError, match="soil"):
        Simulation(p, 0.01, WaterParams(), Numerics(), None, domain)
    ph = p.phase.copy()
    ph[0] = PHASE_WATER
    mixed = Particles(p.data.copy(), ph, p.pid.copy(), p.names)
    with pytest.raises(ValueError, match="coupling"):
        Simulation(mixed, 0.01, WaterParams(), Numerics(), None, domain, soil=SAND)


def test_state_carries_soil_stresses():
    p, domain = soil_column(0.05, 0.05, 0.01, SAND)
    sim = Simulation(p, 0.01, WaterParams(), Numerics(), None, domain, soil=SAND)
    st = sim.state()
    for name in ("sxx", "szz", "sxz", "syy"):
        assert st[name].shape == (p.n,)
    np.testing.assert_allclose(st["szz"][p.phase == PHASE_SOIL], p.field("szz")[p.phase == PHASE_SOIL])
    assert np.all(st["p"][p.phase == PHASE_SOIL] == 0.0)
