"""Soil failure against published numbers: a cohesive vertical cut stands below Taylor's 3.83 c/γ and
fails above it; the Bui et al. (2008) aluminium-bar column collapse (runout, undisturbed top, rest)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sph.integrate import Numerics, Simulation, WaterParams
from sph.particles import PHASE_SOIL
from sph.soil import SoilParams, yield_function
from sph_builders import column_in_box as soil_column

G = 9.81
TAYLOR_NS = 3.83  # stability number of a vertical cut in a purely cohesive (phi = 0) soil: H_c = 3.83 c / gamma


def _cut(ratio, dx=0.02, t_end=0.6, c=2e3, rho=2000.0):
    """A vertical cut of height ratio * H_c against the back wall, free on the right; returns (disp/H, vmax)."""
    hc = TAYLOR_NS * c / (rho * G)
    height, length = ratio * hc, hc
    soil = SoilParams(density=rho, friction_angle_deg=0.0, cohesion_pa=c, youngs_modulus_pa=5e6, poisson_ratio=0.3)
    p, domain = soil_column(length, height, dx, soil, box_length=length + 2.5 * height, box_height=1.2 * height)
    sim = Simulation(p, dx, WaterParams(), Numerics(), None, domain, soil=soil)
    ids = p.phase == PHASE_SOIL
    x0, z0 = p.x[ids], p.z[ids]
    sim.advance_to(t_end)
    st = sim.state()
    disp = np.hypot(st["x"][ids] - x0, st["z"][ids] - z0)
    return float(disp.max() / height), float(np.hypot(st["vx"][ids], st["vz"][ids]).max())


def test_cohesive_cut_stands_below_critical_height():
    disp, vmax = _cut(0.8)
    assert disp < 0.01  # elastic settling only
    assert vmax < 0.01


def test_cohesive_cut_fails_above_critical_height():
    disp, _ = _cut(1.2)
    assert disp > 0.1


def _setup(data_dir):
    tab = pd.read_csv(data_dir / "granular_collapse_bui_2008_setup.csv", comment="#")
    val = dict(zip(tab["parameter"], tab["value"]))
    return (val["column length (base) L0"], val["column height H0"],
            val["internal friction angle phi (Bui et al. 2008 aluminium bars)"], val["cohesion c"],
            val["Young's modulus E"], val["Poisson ratio nu"])


@pytest.mark.slow
def test_bui_2008_aluminium_bar_collapse(data_dir):
    """H0/dx = 20, default numerics. Runout (L - L0)/L0 about 1.2 (the brief's reference; the tip of the
    runout is not converged in dx - a sheet one or two particles thick, held back by the floor (the no-slip mirror by default) and by the
    artificial viscosity - while the deposit body is: see benchmarks/soil.py)."""
    L0, H0, phi, c, E, nu = _setup(data_dir)
    dx = H0 / 20
    soil = SoilParams(density=2650.0, friction_angle_deg=phi, cohesion_pa=c, youngs_modulus_pa=E, poisson_ratio=nu)
    p, domain = soil_column(L0, H0, dx, soil, box_length=0.5, box_height=0.15)
    sim = Simulation(p, dx, WaterParams(), Numerics(), None, domain, soil=soil)
    ids = p.phase == PHASE_SOIL
    start = sim.state()
    x0, z0 = start["x"][ids], start["z"][ids]
    alpha, kc = soil.alpha_kc
    worst = -np.inf
    x_mid = None
    while sim.t < 1.0:  # every stress on or inside the yield surface after every step, while it flows
        sim.step(dt_cap=1.0 - sim.t)
        pt = sim.particles
        s = pt.phase == PHASE_SOIL
        worst = max(worst, float(yield_function(*(pt.field(n)[s] for n in ("sxx", "szz", "sxz", "syy")),
                                                alpha, kc).max()))
        if x_mid is None and sim.t >= 0.9:
            x_mid = sim.state()["x"][ids]
    assert worst <= 1e-9 * soil.density * G * H0
    st = sim.state()
    x, z = st["x"][ids], st["z"][ids]
    assert np.all(np.isfinite(x)) and z.min() > 0 and x.min() > 0 and x.max() < 0.5
    front = np.sort(x)[-3:].mean() + dx / 2
    runout = (front - L0) / L0
    assert runout == pytest.approx(1.2, rel=0.10)
    top_back = z[x < dx].max() + dx / 2
    assert top_back == pytest.approx(H0, rel=0.10)  # the top next to the back wall keeps its height
    assert np.max(np.hypot(st["vx"][ids], st["vz"][ids])) < 0.01  # at rest within 1 s
    assert np.max(np.abs(x - x_mid)) < 1e-3
    # the failure surface runs from the toe up to near the top of the back wall: the particles that did not
    # move (less than dx/2) form a wedge whose top row reaches only a short way from the back wall (measured
    # 0.14 L0) while its bottom row reaches nearly the toe (measured 0.91 L0)
    still = np.hypot(x - x0, z - z0) < 0.5 * dx
    top, bottom = z0 > H0 - dx, z0 < dx
    assert still[top & (x0 < dx)].all()
    assert x0[top & still].max() < 0.25 * L0
    assert x0[bottom & still].max() > 0.75 * L0
