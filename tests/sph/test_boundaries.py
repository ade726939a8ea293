"""Prescribed wall motion: harmonic with C2 ramps, displacement records, and the wall particles following it."""
from __future__ import annotations

import math

import numpy as np
import pytest

from data_schemas.errors import InputError
from data_schemas.motion import HarmonicMotion, NoMotion, RecordMotion
from sph.boundaries import HarmonicWallMotion, RecordWallMotion, wall_motion
from sph.integrate import Numerics, Simulation, WaterParams


def _derivative(fn, t, e=1e-6):
    return (fn(t + e) - fn(t - e)) / (2 * e)


def test_harmonic_with_ramps_matches_formula():
    m = wall_motion(HarmonicMotion(kind="harmonic", amplitude_mm=8.0, frequency_hz=2.0, duration_s=3.0,
                                   start_s=0.5, ramp_s=0.5))
    a, w = 0.008, 4 * math.pi
    for t in np.linspace(1.0, 3.0, 13):  # full-amplitude plateau
        assert m.displacement(t) == pytest.approx(a * math.sin(w * (t - 0.5)), abs=1e-15)
        assert m.velocity(t) == pytest.approx(a * w * math.cos(w * (t - 0.5)), abs=1e-13)
        assert m.acceleration(t) == pytest.approx(-a * w * w * math.sin(w * (t - 0.5)), abs=1e-11)
    for t in (0.0, 0.5, 3.5, 4.0):  # zero outside [start, start + duration], including the ends
        assert (m.displacement(t), m.velocity(t)) == pytest.approx((0.0, 0.0), abs=1e-15)
    # Ramps are C2: displacement, velocity and acceleration continuous across every junction,
    # and velocity/acceleration are the derivatives of displacement/velocity.
    for t in (0.5, 1.0, 3.0, 3.5):
        for fn in (m.displacement, m.velocity, m.acceleration):
            assert fn(t - 1e-9) == pytest.approx(fn(t + 1e-9), abs=1e-6)
    for t in np.linspace(0.55, 3.45, 59):
        assert m.velocity(t) == pytest.approx(_derivative(m.displacement, t), abs=1e-7)
        assert m.acceleration(t) == pytest.approx(_derivative(m.velocity, t), abs=1e-5)
    # The ramp is monotone 0 -> 1 in amplitude: |d| never exceeds A.
    t = np.linspace(0.0, 4.0, 4001)
    assert max(abs(m.displacement(s)) for s in t) <= a + 1e-15


def test_record_interpolates_exactly_and_consistently(tmp_path):
    t = np.linspace(0.0, 2.0, 201)
    d_mm = 5.0 * np.sin(2 * math.pi * 1.5 * t) * t
    path = tmp_path / "motion.csv"
    path.write_text("# test record\ntime,disp_mm\n" + "\n".join(f"{a:.6f},{b:.9f}" for a, b in zip(t, d_mm)))
    m = wall_motion(RecordMotion(kind="record", file="motion.csv", column="disp_mm"), tmp_path)
    assert isinstance(m, RecordWallMotion)
    np.testing.assert_allclose([m.displacement(s) for s in t[1:-1]], d_mm[1:-1] * 1e-3, atol=1e-12)
    mid = np.linspace(0.3, 1.7, 41)
    exact = 5e-3 * np.sin(3 * math.pi * mid) * mid
    np.testing.assert_allclose([m.displacement(s) for s in mid], exact, atol=2e-6)
    for s in mid:
        assert m.velocity(s) == pytest.approx(_derivative(m.displacement, s), abs=1e-7)
        assert m.acceleration(s) == pytest.approx(_derivative(m.velocity, s), abs=1e-4)
    assert m.displacement(-1.0) == pytest.approx(d_mm[0] * 1e-3) and m.velocity(5.0) == 0.0


def test_record_errors_name_file_and_column(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("time,x_mm\n0,0\n1,1\n")
    with pytest.raises(InputError, match=r"m\.csv.*'disp_mm'"):
        wall_motion(RecordMotion(kind="record", file="m.csv", column="disp_mm"), tmp_path)
    with pytest.raises(InputError, match="not found"):
        wall_motion(RecordMotion(kind="record", file="missing.csv", column="x_mm"), tmp_path)
    path.write_text("time,x_mm\n0,0\n0,1\n")
    with pytest.raises(InputError, match="increase"):
        wall_motion(RecordMotion(kind="record", file="m.csv", column="x_mm"), tmp_path)
    assert wall_motion(NoMotion(kind="none")).state(1.0) == (0.0, 0.0)
    assert wall_motion(None).displacement(3.0) == 0.0


@pytest.mark.parametrize("integrator", ["verlet", "symplectic"])
def test_wall_particles_follow_the_prescribed_motion(make_water_box, tmp_path, integrator):
    dx = 0.02
    particles, domain = make_water_box(0.3, 0.3, 0.3, 0.16, dx, c0=15.0)
    walls = particles.phase == 0
    x0, z0 = particles.x[walls].copy(), particles.z[walls].copy()
    harmonic = HarmonicWallMotion(0.01, 4.0, duration_s=0.2, start_s=0.02, ramp_s=0.05)
    t = np.linspace(0, 0.3, 61)
    path = tmp_path / "rec.csv"
    path.write_text("time,d_mm\n" + "\n".join(f"{a},{1000 * harmonic.displacement(a) + 3 * a}" for a in t))
    record = wall_motion(RecordMotion(kind="record", file="rec.csv", column="d_mm"), tmp_path)
    for motion in (harmonic, record):
        sim = Simulation(particles, dx, WaterParams(c0=15.0), Numerics(integrator=integrator), motion, domain,
                         threads=1)
        for target in (0.01, 0.05, 0.071, 0.16, 0.25):
            sim.advance_to(target)
            assert sim.t == target
            s = sim.state()
            np.testing.assert_allclose(s["x"][walls], x0 + motion.displacement(target), rtol=0, atol=1e-14)
            np.testing.assert_array_equal(s["z"][walls], z0)
            np.testing.assert_allclose(s["vx"][walls], motion.velocity(target), rtol=0, atol=1e-15)
            assert np.all(s["vz"][walls] == 0.0)
        water = particles.phase == 1
        assert s["z"][water].min() > 0.0
        d = motion.displacement(sim.t)
        assert s["x"][water].min() > d and s["x"][water].max() < 0.3 + d


def test_record_reads_tab_separated_files_with_comments_and_padded_names(tmp_path):
    """Data files are CSV or TSV (contract §2), '#' comment lines allowed; spaces after a separator are not part of a name."""
    (tmp_path / "m.tsv").write_text("# logger export\ntime\t disp_mm\n0.0\t0.0\n0.5\t 2.0\n1.0\t0.0\n")
    m = wall_motion(RecordMotion(kind="record", file="m.tsv", column="disp_mm"), tmp_path)
    assert m.displacement(0.5) == pytest.approx(2e-3) and m.displacement(2.0) == 0.0
