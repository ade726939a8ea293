"""A cohesive (φ = 0) vertical cut below its critical height H_c = 3.83 c/γ comes to rest; above it, it fails.

The cut is a block of undrained clay (c = 2 kPa, E = 5 MPa, ν = 0.3, ρ = 2000 kg/m³, H_c = 0.39 m, block
H_c wide) standing on the floor against the back wall of a box, its right face free, at H/Δp = 20 with the
default numerics. The crest is the particle at the top corner of the face.

Before the artificial stress was taken from the smoothed stress (``sph.soil_pass.artificial_stress_pass``)
the cut at 0.7 H_c built a particle-scale stress scatter of 0.30 c within 0.15 s and crept: its crest moved
0.13 % of H by 1 s, 0.37 % by 5 s and 0.62 % by 10 s, drifting at 3.4 % of its peak speed after 5 s, with
371 of its 580 particles still returning to the yield surface in the last 5 s. Now the crest moves
0.0065 % of H over the last 5 s and 0.10 % in all (the elastic settlement).

What still moves is the cut's elastic free vibration after the sudden release of its geostatic start (a
face carrying σ_h = γ z at t = 0): only the artificial viscosity damps it (velocity e-folding in about 2 s
at α = β = 0.1), so the crest's instantaneous speed is still up to 14 % of its peak after 5 s and 0.7 % at
10 s, oscillating about a fixed position (within 0.02 mm after 5 s). The rest criteria below are on the crest's
position and on its drift (its displacement over half-second windows, many periods of the vibration), which
is what creep is.
"""
from __future__ import annotations

import numpy as np
import pytest

from sph.integrate import Numerics, Simulation, WaterParams
from sph.particles import PHASE_SOIL
from sph.soil import SoilParams
from sph_builders import column_in_box

G = 9.81
TAYLOR_NS = 3.83  # H_c = 3.83 c / γ, a vertical cut in φ = 0 soil
C, RHO = 2e3, 2000.0
H_C = TAYLOR_NS * C / (RHO * G)
NZ = 20  # H / Δp; at 16 the old artificial stress did not creep within 10 s, at 18 and 20 it did
SAMPLE = 0.05  # s


def _cut(ratio: float):
    """The cut of height ratio · H_c and its Simulation (one thread); returns (sim, H, soil ids, crest id, lattice)."""
    height = ratio * H_C
    dx = height / NZ
    soil = SoilParams(density=RHO, friction_angle_deg=0.0, cohesion_pa=C, youngs_modulus_pa=5e6, poisson_ratio=0.3)
    p, domain = column_in_box(H_C, height, dx, soil, box_length=H_C + height, box_height=1.2 * height)
    sim = Simulation(p, dx, WaterParams(), Numerics(), None, domain, threads=1, soil=soil)
    ids = np.flatnonzero(p.phase == PHASE_SOIL)
    top = ids[p.z[ids] > p.z[ids].max() - 0.5 * dx]
    crest = top[np.argmax(p.x[top])]
    return sim, height, ids, crest, p


def _crest_history(sim, crest, t_end):
    """Crest displacement (x, z) from its start and its speed, sampled every SAMPLE s up to t_end."""
    start = sim.state()
    x0, z0 = start["x"][crest], start["z"][crest]
    t, disp, speed = [], [], []
    for tk in np.arange(1, round(t_end / SAMPLE) + 1) * SAMPLE:
        sim.advance_to(tk)
        st = sim.state()
        t.append(sim.t)
        disp.append((st["x"][crest] - x0, st["z"][crest] - z0))
        speed.append(np.hypot(st["vx"][crest], st["vz"][crest]))
    return np.array(t), np.array(disp), np.array(speed)


def _stress_scatter(sim, ids, p):
    """RMS over interior particles of √J₂ minus the mean of its four lattice neighbours', over c (the particles
    move far less than Δp, so the starting lattice indexes them)."""
    st = sim.state()
    dx = sim.dx
    ii = np.rint(p.x[ids] / dx - 0.5).astype(int)
    kk = np.rint(p.z[ids] / dx - 0.5).astype(int)
    grid = np.full((ii.max() + 1, kk.max() + 1), np.nan)
    sxx, szz, sxz, syy = (st[k][ids] for k in ("sxx", "szz", "sxz", "syy"))
    m = (sxx + szz + syy) / 3
    grid[ii, kk] = np.sqrt(0.5 * ((sxx - m) ** 2 + (szz - m) ** 2 + (syy - m) ** 2) + sxz ** 2)
    core = grid[1:-1, 1:-1]
    nbr = 0.25 * (grid[2:, 1:-1] + grid[:-2, 1:-1] + grid[1:-1, 2:] + grid[1:-1, :-2])
    d = (core - nbr)[np.isfinite(core - nbr)]
    return float(np.sqrt(np.mean(d * d)) / C)


def test_stable_cut_keeps_its_stress_field_smooth():
    """The cause of the creep, early: with R (Eq. 23) from each particle's own stress the scatter was 0.22 c
    at 0.1 s and 0.30 c at 0.15 s and 0.2 s (it grows in the cut's upper, tensile part); now it stays at 0.02 c."""
    sim, height, ids, crest, p = _cut(0.7)
    sim.advance_to(0.2)
    assert _stress_scatter(sim, ids, p) < 0.05


@pytest.mark.slow
def test_cut_at_0_7_of_critical_height_comes_to_rest():
    """10 s at 0.7 H_c (about 80 s on one core): the crest stops (before the fix: moved 2.5e-3 H over the last
    5 s, drift 3.4 % of the peak, 6.2e-3 H in all)."""
    sim, height, ids, crest, p = _cut(0.7)
    t, d, v = _crest_history(sim, crest, 10.0)
    peak = v.max()
    late = t >= 5.0 - 1e-9
    moved = np.hypot(*(d[late] - d[late][0]).T)
    assert moved.max() < 1e-3 * height  # the crest keeps its place over the last 5 s (6.5e-5 H)
    w = round(0.5 / SAMPLE)
    k5 = np.flatnonzero(late)[0]
    drift = np.hypot(*(d[k5 + w:] - d[k5:-w]).T) / (w * SAMPLE)
    assert drift.max() < 0.01 * peak  # creep speed: under 1 % of the release's peak (0.08 %)
    assert np.hypot(*d[-1]) < 2e-3 * height  # elastic settlement only (9.6e-4 H)
    assert v[-1] < 0.02 * peak  # the vibration dies out (0.7 % at 10 s)


def test_cut_at_1_1_of_critical_height_fails():
    """Above H_c the cut slumps: the crest moves 10 % of H within 0.5 s (0.1 % at 0.7 H_c), before the fix too."""
    sim, height, ids, crest, p = _cut(1.1)
    t, d, v = _crest_history(sim, crest, 1.0)
    assert np.hypot(*d[-1]) > 0.05 * height
