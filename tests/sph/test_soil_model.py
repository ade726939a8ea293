"""Drucker–Prager kernels (paper Eqs. 12–23) against hand values, Hooke's law and exact rotations."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sph.soil import SoilParams, geostatic_stress, surface_height
from sph.soil_models.drucker_prager import (
    drucker_prager_constants,
    invariants,
    project_to_yield,
    return_to_yield,
    stress_rate,
    yield_function,
)
from sph.soil_models.hooke import elastic_stress_rate
from sph.soil_pass import artificial_stress, artificial_stress_tensors

RNG = np.random.default_rng(7)


def _mat(sxx, szz, sxz):
    return np.array([[sxx, sxz], [sxz, szz]])


def test_constants_match_hand_values():
    # phi = 30 deg: tan^2 = 1/3, sqrt(9 + 4) = sqrt(13)
    a, k = drucker_prager_constants(30.0, 10e3)
    assert a == pytest.approx(math.tan(math.radians(30)) / math.sqrt(13.0), rel=1e-12)
    assert a == pytest.approx(0.1601282, rel=1e-6)
    assert k == pytest.approx(30e3 / math.sqrt(13.0), rel=1e-12)
    # phi = 0: Tresca-like, alpha = 0, kc = c
    a0, k0 = drucker_prager_constants(0.0, 5e3)
    assert a0 == 0.0 and k0 == pytest.approx(5e3)
    with pytest.raises(ValueError):
        drucker_prager_constants(95.0, 0.0)


def test_invariants_hand_values():
    i1, sj2 = invariants(-30.0, -10.0, 5.0, -20.0)
    assert i1 == -60.0
    # s = (-10, 10, 0) on the diagonal, 5 off-diagonal: J2 = 0.5*(100+100) + 25
    assert sj2 == pytest.approx(math.sqrt(125.0))


@pytest.mark.parametrize("phi,c", [(30.0, 0.0), (19.8, 0.0), (25.0, 8e3), (0.0, 20e3)])
def test_outside_states_return_onto_surface(phi, c):
    a, k = drucker_prager_constants(phi, c)
    n = 4000
    s = RNG.normal(0.0, 50e3, size=(4, n)) - RNG.uniform(0, 60e3, size=n)
    f0 = yield_function(*s, a, k)
    out = project_to_yield(*s, a, k)
    f1 = yield_function(*out, a, k)
    scale = k + np.abs(a * (out[0] + out[1] + out[3])) + 1.0
    assert np.all(f1 <= 1e-10 * scale)  # every stress ends on or inside the surface
    outside = f0 > 0
    assert outside.sum() > 100
    np.testing.assert_allclose(f1[outside], 0.0, atol=1e-9 * scale.max())
    inside = ~outside
    for a_in, a_out in zip(s, out):
        np.testing.assert_array_equal(a_in[inside], a_out[inside])  # admissible states untouched
    # without tension cracking the scaling keeps the mean stress
    i1_in = s[0] + s[1] + s[3]
    i1_out = out[0] + out[1] + out[3]
    no_crack = outside & (k - a * i1_in >= 0)
    np.testing.assert_allclose(i1_out[no_crack], i1_in[no_crack], rtol=1e-12, atol=1e-6)


def test_tension_cracking_goes_to_apex():
    a, k = drucker_prager_constants(30.0, 10e3)
    sxx, szz, sxz, syy = return_to_yield(80e3, 50e3, 20e3, 60e3, a, k, 0.0)
    i1, sj2 = invariants(sxx, szz, sxz, syy)
    assert i1 == pytest.approx(k / a, rel=1e-12)
    assert sj2 == pytest.approx(0.0, abs=1e-6)
    # cohesionless: the apex is the zero stress
    a0, k0 = drucker_prager_constants(30.0, 0.0)
    assert np.allclose(return_to_yield(1e3, 2e3, 5e2, 1e3, a0, k0, 0.0), 0.0, atol=1e-9)


def test_elastic_increment_is_plane_strain_hooke():
    E, nu = 20e6, 0.3
    p = SoilParams(youngs_modulus_pa=E, poisson_ratio=nu, cohesion_pa=1e9, friction_angle_deg=30.0)
    a, k = p.alpha_kc
    G, K = p.shear_modulus, p.bulk_modulus
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    for _ in range(20):
        exx, ezz, exz = RNG.normal(0, 1e-3, 3)
        s0 = RNG.normal(0, 1e3, 4)
        d = np.array(stress_rate(*s0, exx, ezz, exz, 0.0, G, K, a, k, 0.0))
        np.testing.assert_allclose(d[0], (lam + 2 * G) * exx + lam * ezz, rtol=1e-10)
        np.testing.assert_allclose(d[1], lam * exx + (lam + 2 * G) * ezz, rtol=1e-10)
        np.testing.assert_allclose(d[2], 2 * G * exz, rtol=1e-10)
        np.testing.assert_allclose(d[3], lam * (exx + ezz), rtol=1e-10)
        # and back through 3-D Hooke: eps = ((1+nu) sigma - nu tr(sigma) I) / E, with eps_yy = 0
        tr = d[0] + d[1] + d[3]
        np.testing.assert_allclose(((1 + nu) * d[0] - nu * tr) / E, exx, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(((1 + nu) * d[3] - nu * tr) / E, 0.0, atol=1e-12)


def test_jaumann_pure_spin_is_an_exact_rotation():
    p = SoilParams(cohesion_pa=1e9)
    a, k = p.alpha_kc
    s = np.array([-30e3, -10e3, 4e3, -15e3])
    w, t_end, n = 3.0, 0.5, 2000
    dt = t_end / n

    def rate(y):
        return np.array(stress_rate(*y, 0.0, 0.0, 0.0, w, p.shear_modulus, p.bulk_modulus, a, k, 0.0))

    y = s.copy()
    for _ in range(n):  # RK4
        k1 = rate(y)
        k2 = rate(y + 0.5 * dt * k1)
        k3 = rate(y + 0.5 * dt * k2)
        k4 = rate(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    # sigma' = exp(W t) sigma exp(-W t), W = [[0, w], [-w, 0]]
    c, sn = math.cos(w * t_end), math.sin(w * t_end)
    q = np.array([[c, sn], [-sn, c]])
    exact = q @ _mat(s[0], s[1], s[2]) @ q.T
    np.testing.assert_allclose(_mat(y[0], y[1], y[2]), exact, rtol=0, atol=1e-6 * 30e3)
    assert y[3] == s[3]
    i1a, j2a = invariants(*s)
    i1b, j2b = invariants(*y)
    assert i1b == pytest.approx(i1a, rel=1e-10) and j2b == pytest.approx(j2a, rel=1e-8)


@pytest.mark.parametrize("psi", [0.0, 10.0, -3.0])
def test_plastic_flow_keeps_the_stress_on_the_surface(psi):
    # consistency (Eq. 20): on the surface under loading, df/dt = (df/dsigma) : dsigma/dt = 0
    p = SoilParams(friction_angle_deg=30.0, dilatancy_angle_deg=psi, cohesion_pa=2e3)
    a, k = p.alpha_kc
    s = np.array(return_to_yield(-10e3, -40e3, 15e3, -20e3, a, k, 0.0))
    assert float(yield_function(*s, a, k)) == pytest.approx(0.0, abs=1e-8)
    strain = (2e-3, -4e-3, 3e-3)  # shearing and compressing: loads the surface
    d = np.array(stress_rate(*s, *strain, 0.0, p.shear_modulus, p.bulk_modulus, a, k, p.sin_psi))
    i1, sj2 = invariants(*s)
    m = i1 / 3
    dev = np.array([s[0] - m, s[1] - m, s[3] - m])
    dfds = dev / (2 * sj2) + a  # on xx, zz, yy
    df = dfds[0] * d[0] + dfds[1] * d[1] + dfds[2] * d[3] + 2 * (s[2] / (2 * sj2)) * d[2]
    elastic = np.array(stress_rate(*s, *strain, 0.0, p.shear_modulus, p.bulk_modulus, 0.0, 1e12, 0.0))
    df_el = dfds[0] * elastic[0] + dfds[1] * elastic[1] + dfds[2] * elastic[3] + s[2] / sj2 * elastic[2]
    assert df_el > 0  # the trial is outward: plasticity is active
    assert abs(df) < 1e-9 * abs(df_el)
    # dilatancy: the plastic part changes the mean stress by -9 K sin(psi) lambda per component
    if psi > 0:
        assert (d[0] + d[1] + d[3]) < (elastic[0] + elastic[1] + elastic[3])
    if psi < 0:  # contraction: the plastic part makes the mean stress less compressive
        assert (d[0] + d[1] + d[3]) > (elastic[0] + elastic[1] + elastic[3])


@pytest.mark.parametrize("psi", [0.0, 10.0, -3.0])
def test_return_of_the_elastic_trial_is_eq_21_to_first_order(psi):
    # the engine's update, return_to_yield(sigma + dt * elastic rate), is backward Euler of Eq. 21: from a state on
    # the surface (no spin) it ends on the surface and equals sigma + dt * (Eq. 21 rate) - the cone is straight
    # along its meridians and the trial deviator keeps the direction of s + dt 2G e
    p = SoilParams(friction_angle_deg=30.0, dilatancy_angle_deg=psi, cohesion_pa=2e3)
    a, k = p.alpha_kc
    G, K = p.shear_modulus, p.bulk_modulus
    dil = 9 * K * p.sin_psi / G
    s = np.array(return_to_yield(-10e3, -40e3, 15e3, -20e3, a, k, 0.0))
    strain = (2e-3, -4e-3, 3e-3)
    full = np.array(stress_rate(*s, *strain, 0.0, G, K, a, k, p.sin_psi))
    el = np.array(elastic_stress_rate(*s, *strain, 0.0, G, K))
    for dt in (1e-3, 1e-4):
        new = np.array(return_to_yield(*(s + dt * el), a, k, dil))
        assert float(yield_function(*new, a, k)) == pytest.approx(0.0, abs=1e-9 * 40e3)
        np.testing.assert_allclose(new, s + dt * full, rtol=0, atol=1e-9 * np.abs(dt * full).max())
    if psi != 0:  # dilatancy: the mean stress falls (ψ > 0) or rises (ψ < 0) by 3 dil G dlambda, held elastically
        trial = s + 1e-3 * el
        new = np.array(return_to_yield(*trial, a, k, dil))
        g_dlam = float(yield_function(*trial, a, k)) / (1 + 3 * a * dil)
        i1_t, i1_n = trial[0] + trial[1] + trial[3], new[0] + new[1] + new[3]
        assert i1_n - i1_t == pytest.approx(-3 * dil * g_dlam, rel=1e-9)


def test_unloading_is_elastic():
    p = SoilParams(friction_angle_deg=30.0, cohesion_pa=0.0)
    a, k = p.alpha_kc
    s = np.array(return_to_yield(-10e3, -40e3, 15e3, -20e3, a, k, 0.0))
    strain = (-1e-3, -1e-3, 0.0)  # isotropic compression moves inside
    d = np.array(stress_rate(*s, *strain, 0.0, p.shear_modulus, p.bulk_modulus, a, k, 0.0))
    el = np.array(stress_rate(*s, *strain, 0.0, p.shear_modulus, p.bulk_modulus, 0.0, 1e12, 0.0))
    np.testing.assert_allclose(d, el, rtol=1e-12)


def test_artificial_stress_zero_in_compression_positive_part_in_tension():
    eps, rho = 0.3, 2000.0
    # compression everywhere: zero
    assert artificial_stress(-10e3, -30e3, 5e3, rho, eps) == (0.0, 0.0, 0.0)
    # principal (T, -C) rotated by theta: R = rotated diag(-eps T / rho^2, 0)
    T, C = 7e3, 20e3
    for theta in np.linspace(0, math.pi, 7):
        q = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
        sig = q @ np.diag([T, -C]) @ q.T
        r = artificial_stress(sig[0, 0], sig[1, 1], sig[0, 1], rho, eps)
        expect = q @ np.diag([-eps * T / rho**2, 0.0]) @ q.T
        np.testing.assert_allclose(_mat(*r), expect, atol=1e-12 * eps * T / rho**2)
    # biaxial tension: both axes scaled
    r = artificial_stress(4e3, 1e3, 0.0, rho, 0.5)
    np.testing.assert_allclose(r, (-0.5 * 4e3 / rho**2, -0.5 * 1e3 / rho**2, 0.0))
    # array wrapper agrees with the scalar kernel
    s = RNG.normal(0, 1e4, (3, 50))
    rr = artificial_stress_tensors(*s, np.full(50, rho), eps)
    for i in range(50):
        np.testing.assert_allclose([x[i] for x in rr], artificial_stress(s[0, i], s[1, i], s[2, i], rho, eps))


def test_k0_defaults_to_jaky(data_dir):
    tab = pd.read_csv(data_dir / "analytic_K0_coefficients.csv", comment="#")
    for phi, k0 in zip(tab["phi_deg[deg]"], tab["K0_jaky[-]"]):
        assert SoilParams(friction_angle_deg=phi).k0_value == pytest.approx(k0, abs=1e-5)
    assert SoilParams(k0=0.8).k0_value == 0.8


def test_geostatic_state_is_rho_g_depth_and_k0(data_dir):
    tab = pd.read_csv(data_dir / "analytic_gravity_column_at_rest.csv", comment="#")
    k0_tab = pd.read_csv(data_dir / "analytic_K0_coefficients.csv", comment="#")
    H, rho, g, nu = 0.4, 1800.0, 9.81, 0.3
    k0 = float(k0_tab.loc[np.isclose(k0_tab["nu[-]"], nu), "K0_elastic[-]"].iloc[0])
    depth_ratio = tab["depth_ratio_(H-y)/H[-]"].to_numpy()
    z = H * (1 - depth_ratio)
    x = np.linspace(0.0, 1.0, z.size)
    sxx, szz, sxz, syy = geostatic_stress(x, z, [0.0, 1.0], [H, H], rho, g, k0)
    np.testing.assert_allclose(szz / (rho * g * H), tab["sigma_v_over_rho_g_H[-]"], atol=1e-12)
    np.testing.assert_allclose(sxx / (rho * g * H), tab["sigma_h_over_rho_g_H_nu0.3[-]"], atol=2e-5)
    np.testing.assert_array_equal(sxz, 0.0)
    np.testing.assert_array_equal(syy, sxx)


def test_geostatic_follows_a_sloping_surface():
    # surface from (0, 1) to (2, 0.5): a point at x = 1, z = 0.25 is 0.5 deep
    sxx, szz, _, _ = geostatic_stress([1.0, 1.0], [0.25, 2.0], [0.0, 2.0], [1.0, 0.5], 2000.0, 10.0, 0.5)
    np.testing.assert_allclose(szz, [-2000 * 10 * 0.5, 0.0])
    np.testing.assert_allclose(sxx, [-0.5 * 2000 * 10 * 0.5, 0.0])
    assert surface_height(3.0, [0.0, 2.0], [1.0, 0.5]) == 0.5
    with pytest.raises(ValueError):
        surface_height(0.0, [1.0, 0.0], [0.0, 0.0])


def test_jaky_geostatic_state_vs_plane_strain_cone():
    # sigma_yy = K0 sigma_v is a triaxial-compression state: inside the plane-strain cone (Eq. 13)
    # up to phi ~ 36 deg; beyond it the initial state must be projected (the scene builder does)
    for phi, inside in ((19.8, True), (25.0, True), (32.0, True), (35.0, True), (40.0, False)):
        p = SoilParams(friction_angle_deg=phi)
        a, k = p.alpha_kc
        s = geostatic_stress(np.zeros(5), np.linspace(0, 0.75, 4).tolist() + [1.0], [0.0], [1.0], 2000.0, 9.81,
                             p.k0_value)
        f = yield_function(*s, a, k)
        assert np.all(f[:4] <= 0) == inside
        assert np.all(yield_function(*project_to_yield(*s, a, k), a, k) <= 1e-9)


def test_soil_params_validation():
    with pytest.raises(ValueError):
        SoilParams(poisson_ratio=0.5)
    with pytest.raises(ValueError):
        SoilParams(friction_angle_deg=30.0, dilatancy_angle_deg=35.0)
    with pytest.raises(ValueError):
        SoilParams(friction_angle_deg=0.0, cohesion_pa=0.0)
    p = SoilParams(youngs_modulus_pa=5.84e6, poisson_ratio=0.3, density=2650.0)
    assert p.shear_modulus == pytest.approx(5.84e6 / 2.6)
    assert p.bulk_modulus == pytest.approx(5.84e6 / 1.2)
    assert p.sound_speed == pytest.approx(math.sqrt((p.bulk_modulus + 4 / 3 * p.shear_modulus) / 2650.0))


def test_initial_stress_is_geostatic_and_admissible():
    from sph.soil import initial_stress

    depth = np.linspace(0.0, 2.0, 9)
    for phi, projected in ((30.0, False), (40.0, True)):
        p = SoilParams(density=1900.0, friction_angle_deg=phi)
        a, k = p.alpha_kc
        s = initial_stress(depth, p, 9.81)
        np.testing.assert_allclose(s[1], -1900.0 * 9.81 * depth)  # sigma_v is never changed by the projection
        assert np.all(yield_function(*s, a, k) <= 1e-9 * 1900 * 9.81 * 2)
        geo = np.array(geostatic_stress(np.zeros(9), 2.0 - depth, [0.0], [2.0], 1900.0, 9.81, p.k0_value))
        assert np.allclose(np.array(s), geo, rtol=1e-12) != projected
        if projected:  # K0 raised just onto the cone: f = 0 below the surface, sigma_h > Jaky's
            np.testing.assert_allclose(yield_function(*s, a, k)[1:], 0.0, atol=1e-9 * 1900 * 9.81 * 2)
            assert np.all(s[0][1:] < geo[0][1:])
