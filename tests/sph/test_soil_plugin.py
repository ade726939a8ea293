"""A soil model added through the plug-in interface alone (``sph.soil_models``): a toy linear-elastic soil.

The model lives in this file: its own jitted kernels, its own state row (the volumetric strain), its own
parameter, registered by name and selected by a scene's ``model`` key. Nothing in the engine knows it.
Check: an elastic column released without stress under gravity, between smooth walls, oscillates about
the oedometric settlement u(z) = (ρ g / M)(H z − z²/2), M = K + 4G/3; its state row integrates the
volumetric strain, which must equal −ln(ρ/ρ0) of the continuity equation. Measured: the top settles
13.8 % too far at H/20 and 7.5 % at H/40 (first order in dx: the floor's mirror and the free surface).
"""
from __future__ import annotations

import numba
import numpy as np
import pytest

from data_schemas.errors import InputError
from data_schemas.scene import validate_scene
from sph.particles import PHASE_SOIL
from sph.scene import build, make_simulation
from sph.soil_models import SoilModel, get, register

H, L, DX, RHO, E, NU = 0.2, 0.1, 0.01, 2000.0, 2.0e6, 0.3


@numba.njit
def _toy_rate(f, phase, isig, grad, prm, dsig):
    """Small-strain isotropic elasticity (no spin terms): dσ = λ tr(ε̇) I + 2 μ ε̇; d(ev)/dt = tr(ε̇)."""
    lam, mu = prm[0], prm[1]
    chk = 0.0
    for i in range(phase.shape[0]):
        if phase[i] != PHASE_SOIL:
            continue
        exx, ezz, exz = grad[0, i], grad[3, i], 0.5 * (grad[1, i] + grad[2, i])
        ev = exx + ezz
        dsig[0, i] = lam * ev + 2.0 * mu * exx
        dsig[1, i] = lam * ev + 2.0 * mu * ezz
        dsig[2, i] = 2.0 * mu * exz
        dsig[3, i] = lam * ev
        dsig[4, i] = ev
        chk += dsig[0, i] + dsig[1, i] + dsig[2, i] + dsig[3, i] + ev
    return chk


@numba.njit
def _no_correction(f, phase, isig, prm):
    """Elastic: every stress is admissible."""


def _pack(soil):
    scale = soil.parameter("stiffness_scale")
    e, nu = scale * soil.youngs_modulus_pa, soil.poisson_ratio
    return np.array([e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))])


def _zero_stress(depth, soil, gravity):
    z = np.zeros(np.shape(depth))
    return z, z.copy(), z.copy(), z.copy()


TOY = register(SoilModel(name="toy_linear_elastic", summary="small-strain isotropic elasticity (test)",
                         trial_rate=_toy_rate, correct=_no_correction, pack=_pack, initial_stress=_zero_stress,
                         state_fields=("volumetric_strain",), parameters={"stiffness_scale": 1.0}))


def _scene(dx=DX, **body):
    soil = dict(kind="soil", rectangle=[0.0, 0.0, L, H], model="toy_linear_elastic",
                model_parameters={"stiffness_scale": 1.0}, density_kg_m3=RHO, friction_angle_deg=30.0,
                youngs_modulus_mpa=E / 1e6, poisson_ratio=NU, wall_friction_angle_deg=0.0,
                artificial_stress_eps=0.0)
    soil.update(body)
    return validate_scene({"name": "toy", "container": {"length_m": L, "height_m": 1.2 * H},
                           "resolution": {"dx_m": dx}, "bodies": [soil], "run": {"t_end_s": 0.2, "snapshot_dt_s": 0.1}},
                          "toy.toml")


@pytest.mark.parametrize("dx, tol", [(DX, 0.16), (DX / 2, 0.09)])
def test_a_registered_model_runs_from_a_scene_and_settles_oedometrically(dx, tol):
    setup = build(_scene(dx), ".")
    assert setup.soil.constitutive is get("toy_linear_elastic") is TOY
    sim = make_simulation(setup, threads=1)
    pt = sim.particles
    assert pt.has_field("volumetric_strain") and pt.has_field("volumetric_strain_prev")
    soil = setup.particles.phase == PHASE_SOIL
    z0 = setup.particles.z[soil]
    top = z0 > H - dx
    lam, mu = _pack(setup.soil)
    m = lam + 2 * mu  # plane-strain oedometric modulus K + 4G/3
    expect = RHO * 9.81 / m * (H * z0[top] - 0.5 * z0[top] ** 2)  # settlement of the top row
    c = np.sqrt(m / RHO)
    period = 4 * H / c  # fundamental mode of the released column
    times = np.arange(2, 14) * period / 4  # quarter periods over three periods, once the start has passed
    settle = []
    for t in times:
        sim.advance_to(t)
        st = sim.state()
        settle.append(np.mean(z0[top] - st["z"][soil][top]))
    mean = np.mean(settle)  # the oscillation about the equilibrium averages out over whole periods
    assert mean == pytest.approx(expect.mean(), rel=tol), (mean, expect.mean())
    assert max(settle) > 1.3 * mean  # it did oscillate: released without stress, not placed at rest
    # the model's own state row: ∫ tr(ε̇) dt = −ln(ρ/ρ0), the continuity equation's volume change
    s = pt.phase == PHASE_SOIL
    ev = pt.field("volumetric_strain")[s]
    np.testing.assert_allclose(ev, -np.log(pt.rho[s] / RHO), atol=0.02 * np.abs(ev).max())
    assert np.abs(ev).max() > 1e-4


def test_unknown_models_and_parameters_are_one_line_errors():
    with pytest.raises(InputError, match=r"\[\[bodies\]\] #1 model: unknown soil model 'nope'.*drucker_prager"):
        build(_scene(model="nope"), ".")
    with pytest.raises(InputError, match=r"\[\[bodies\]\] #1 model_parameters.stiffnes: .*stiffness_scale"):
        build(_scene(model_parameters={"stiffnes": 2.0}), ".")
