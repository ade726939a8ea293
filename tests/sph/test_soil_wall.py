"""The Coulomb wall of the soil pass (sph.soil_pass.wall_friction): a thin cohesionless layer sliding on the floor
decelerates at tan(phi_w) g, the analytic rate of a block on a plane with Coulomb friction (none on a smooth floor)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sph.integrate import Numerics, Simulation, WaterParams
from sph.particles import PHASE_SOIL
from sph.soil import SoilParams
from sph_builders import column_in_box

G = 9.81


def _deceleration(wall_friction_angle_deg, dx=0.005, rows=3, v0=1.0):
    """Mean deceleration of a 0.1 m x rows*dx layer launched at v0 along a 0.4 m floor (no artificial viscosity,
    whose own drag would add to the wall's), fitted over t = 0.05-0.15 s, while it still slides."""
    soil = SoilParams(density=2650.0, friction_angle_deg=19.8, cohesion_pa=0.0, youngs_modulus_pa=5.84e6,
                      poisson_ratio=0.3, av_alpha=0.0, av_beta=0.0, wall_friction_angle_deg=wall_friction_angle_deg)
    p, domain = column_in_box(0.1, rows * dx, dx, soil, box_length=0.4, box_height=0.05)
    ids = p.phase == PHASE_SOIL
    p.vx[ids] = v0
    sim = Simulation(p, dx, WaterParams(), Numerics(), None, domain, soil=soil)
    ts = (0.05, 0.1, 0.15)
    vs = []
    for t in ts:
        sim.advance_to(t)
        vs.append(sim.state()["vx"][ids].mean())
    assert vs[-1] > 0.2 * v0  # still sliding at the end of the fit
    return -np.polyfit(ts, vs, 1)[0]


def test_sliding_layer_decelerates_at_mu_g():
    mu = math.tan(math.radians(19.8))  # phi_w = phi: a fully rough wall
    assert _deceleration(19.8) == pytest.approx(mu * G, rel=0.10)
    assert _deceleration(10.0) == pytest.approx(math.tan(math.radians(10.0)) * G, rel=0.10)


def test_smooth_floor_does_not_brake():
    """φ_w = 0: smooth (free-slip) walls take no shear, the layer slides on (no artificial viscosity either)."""
    assert _deceleration(0.0) < 0.02 * G


def test_mirror_alone_holds_less_than_coulomb():
    """Unset (the default) leaves the no-slip mirror: its shear is the particle's own, below the Coulomb force."""
    assert _deceleration(None) < 0.8 * math.tan(math.radians(19.8)) * G


def test_wall_friction_angle_is_checked():
    with pytest.raises(ValueError, match="wall friction"):
        SoilParams(wall_friction_angle_deg=90.0)
    assert SoilParams(friction_angle_deg=25.0).wall_friction == 0.0
    assert SoilParams(wall_friction_angle_deg=25.0).wall_friction == pytest.approx(math.tan(math.radians(25.0)))
