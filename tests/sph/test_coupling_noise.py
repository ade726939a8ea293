"""Grid-scale pore-pressure noise dies out; without δ-SPH in the pores it would not.

An alternating (checkerboard) pore-pressure pattern on the soil lattice is a zero mode of the symmetric SPH
pressure gradient: it pushes no particle, so nothing but density diffusion removes it. Water landing on a
saturated layer excited one of ±2 kPa that the skeleton then carried as extra effective stress
(issue 11). δ-SPH between pore-water particles, less the renormalised linear part of the density field
(sph.coupling_pass.density_gradient), damps it; Terzaghi's smooth excess still drains at c_v
(tests/sph/test_coupling_consolidation.py) and the sinking plug still follows Darcy (test_coupling_darcy.py).
Measured (dx 0.02, c0 20): with the default δ_pore = 0.01, 300 Pa fall to 0.7 Pa in 0.2 s (48 Pa at 0.05 s;
δ_pore = 0.1 takes them to 0.1 Pa in 0.05 s but drains Terzaghi's top rows and the sinking plug a few per
cent fast); with δ_pore = 0, 295 Pa remain.
"""
import numpy as np
import pytest

from sph.coupling import CouplingParams
from sph.integrate import Numerics, Simulation, WaterParams
from sph.particles import PHASE_WATER
from sph.soil import SoilParams
from sph.water import tait_density
from sph_builders import saturated_layer

DX, L, HS, HW, C0, AMP = 0.02, 0.3, 0.16, 0.24, 20.0, 300.0
SOIL = SoilParams(friction_angle_deg=30.0, youngs_modulus_pa=5e6, poisson_ratio=0.3)
CP = CouplingParams(porosity=0.4, permeability_m_s=1e-4, grain_density=2650.0)


def _checkerboard_amplitude(delta: float, t_end: float) -> tuple[float, float]:
    """Amplitude (Pa) of the alternating pore-pressure pattern at the start and at t_end."""
    p, dom, mat = saturated_layer(L, HS, HW, DX, SOIL, CP, c0=C0)
    pore = (p.phase == PHASE_WATER) & (p.z < HS - 2 * DX)
    sign = np.where((np.round(p.x / DX - 0.5) + np.round(p.z / DX - 0.5)) % 2 == 0, 1.0, -1.0)
    hyd = 1000.0 * 9.81 * (HW - p.z)
    p.rho[pore] = tait_density(hyd[pore] + AMP * sign[pore], 1000.0, C0)
    sim = Simulation(p, DX, WaterParams(c0=C0, delta_pore=delta), Numerics(), None, dom, threads=1, soil=mat, coupling=CP)

    def amplitude():
        st = sim.state()
        return float(np.mean((st["p"][pore] - hyd[pore]) * sign[pore]))

    start = amplitude()
    sim.advance_to(t_end)
    return start, amplitude()


def test_pore_pressure_checkerboard_is_damped():
    start, end = _checkerboard_amplitude(WaterParams().delta_pore, 0.2)
    assert start == pytest.approx(AMP, rel=0.01)
    assert abs(end) < 0.1 * start, end


def test_without_density_diffusion_the_checkerboard_stays():
    start, end = _checkerboard_amplitude(0.0, 0.2)
    assert end > 0.5 * start, end  # the zero mode: nothing else removes it
