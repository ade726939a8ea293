"""The fused water pass equals a slow all-pairs reference of Eqs. 7, 8, 10, 24–27 and δ-SPH."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sph.integrate import Numerics, Simulation, WaterParams
from sph.kernels import kernel_f, lattice_gradient_factor
from sph.water import tait_density, tait_pressure


def reference_rates(x, z, vx, vz, rho, p, m, phase, h, kernel, wp: WaterParams, g, h_factor=1.3):
    """All pairs, written from the equations (x_ij = x_i - x_j, ∇_i W = x_ij F(r) / M, M the lattice moment)."""
    n = x.size
    ax, az, drho = np.zeros(n), np.zeros(n), np.zeros(n)
    eta2 = 0.01 * h * h
    c = wp.c0 * (rho / wp.rho0) ** 3
    for i in range(n):
        rx, rz = x[i] - x, z[i] - z
        r2 = rx * rx + rz * rz
        nb = (r2 < 4 * h * h) & (r2 > 0)
        if phase[i] == 0:
            nb &= phase != 0
        f = kernel_f(np.sqrt(r2[nb]), h, kernel) * lattice_gradient_factor(kernel, h_factor)
        rx, rz, r2 = rx[nb], rz[nb], r2[nb]
        dvx, dvz = vx[i] - vx[nb], vz[i] - vz[nb]
        vdotr = dvx * rx + dvz * rz
        drho[i] = rho[i] * np.sum(m[nb] / rho[nb] * vdotr * f)  # Eq. 7
        if phase[i] == 0:
            continue
        mu = h * np.minimum(vdotr, 0.0) / (r2 + eta2)  # Eq. 27
        pi_ij = (-wp.alpha * 0.5 * (c[i] + c[nb]) * mu + wp.beta * mu ** 2) / (0.5 * (rho[i] + rho[nb]))  # Eq. 24
        pterm = p[i] / rho[i] ** 2 + p[nb] / rho[nb] ** 2 + pi_ij
        visc = m[nb] * 2 * wp.viscosity / (rho[i] * rho[nb]) * r2 * f / (r2 + eta2)  # Morris form of Eq. 8
        ax[i] = np.sum(-m[nb] * pterm * rx * f + visc * dvx) + g[0]
        az[i] = np.sum(-m[nb] * pterm * rz * f + visc * dvz) + g[1]
        water = phase[nb] == 1
        rho_h = wp.rho0 / wp.c0 ** 2 * (g[0] * rx + g[1] * rz)  # hydrostatic part ρ_i^H - ρ_j^H
        psi = 2 * (rho[i] - rho[nb] - rho_h) * r2 * f / (r2 + eta2) * m[nb] / rho[nb]
        drho[i] += wp.delta * h * wp.c0 * np.sum(psi[water])
    return ax, az, drho


@pytest.mark.parametrize("kernel, tight", [("cubic", False), ("wendland", False), ("cubic", True)])
def test_fused_pass_matches_reference(make_water_box, kernel, tight):
    dx = 0.02
    particles, domain = make_water_box(0.3, 0.3, 0.2, 0.16, dx, c0=15.0)
    if tight:  # a grid far smaller than the tank: hundreds of particles clamped into each edge cell
        domain = (0.1, 0.15, 0.05, 0.1)
    rng = np.random.default_rng(7)
    water = particles.phase == 1
    nw = water.sum()
    particles.x[water] += rng.uniform(-0.2, 0.2, nw) * dx
    particles.z[water] += rng.uniform(-0.2, 0.2, nw) * dx
    particles.vx[water] = rng.normal(0, 0.3, nw)
    particles.vz[water] = rng.normal(0, 0.3, nw)
    particles.rho[:] *= 1 + rng.uniform(-0.003, 0.003, particles.n)
    wp = WaterParams(c0=15.0, alpha=0.05, beta=0.2, viscosity=0.05, delta=0.1)
    sim = Simulation(particles, dx, wp, Numerics(kernel=kernel), None, domain, threads=1)
    amax2, vmax2, chk = sim._rates()
    pt = sim.particles
    # EOS (Eq. 10) applied at set-up; boundary pressure clamped at 0.
    p_eos = tait_pressure(pt.rho, wp.rho0, wp.c0)
    np.testing.assert_allclose(pt.p, np.where(pt.phase == 0, np.maximum(p_eos, 0), p_eos), rtol=1e-12, atol=1e-9)
    assert tait_density(tait_pressure(1003.0, 1000.0, 15.0), 1000.0, 15.0) == pytest.approx(1003.0)
    ax, az, drho = reference_rates(pt.x, pt.z, pt.vx, pt.vz, pt.rho, pt.p, pt.mass, pt.phase, sim.h, kernel, wp,
                                   (0.0, -9.81))
    scale = np.abs(ax).max()
    np.testing.assert_allclose(sim.ax, np.where(pt.phase == 0, 0.0, ax), atol=1e-9 * scale)
    np.testing.assert_allclose(sim.az, np.where(pt.phase == 0, 0.0, az), atol=1e-9 * scale)
    np.testing.assert_allclose(sim.drho, drho, atol=1e-9 * np.abs(drho).max())
    fluid = pt.phase == 1
    assert amax2 == pytest.approx(np.max(ax[fluid] ** 2 + az[fluid] ** 2))
    assert vmax2 == pytest.approx(np.max(pt.vx[fluid] ** 2 + pt.vz[fluid] ** 2))
    assert np.isfinite(chk)


def test_kernels_give_the_same_answers_without_jit():
    # The jitted kernels read as plain Python too (NUMBA_DISABLE_JIT=1): the water, soil and coupled passes'
    # reference checks pass.
    here = Path(__file__).resolve().parent
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                          f"{here / 'test_water_rates.py'}::test_fused_pass_matches_reference",
                          f"{here / 'test_soil_pass.py'}::test_pass_matches_reference",
                          f"{here / 'test_coupling_rates.py'}::test_coupled_pass_matches_reference",
                          str(here / "test_neighbours.py")], env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
