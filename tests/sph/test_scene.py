"""Scene TOML validation and scene -> particles: lattice, walls, hydrostatic start."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from data_schemas.errors import InputError
from data_schemas.scene import json_schema, load_scene
from sph.particles import PHASE_BOUNDARY, PHASE_WATER
from sph.geometry import free_surface_height, lattice_polygon, points_in_polygon
from sph.scene import build
from sph.water import tait_pressure

ROOT = Path(__file__).resolve().parents[2]
DAM = ROOT / "examples" / "dam_break" / "scene.toml"
TINY = Path(__file__).resolve().parents[1] / "data" / "scenes" / "tiny_dam.toml"


def _write(tmp_path, text: str, name="scene.toml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


@pytest.mark.parametrize(
    "old, new, where",
    [
        ("length_m = 0.3", "lenght_m = 0.3\nlength_m = 0.3", "[container] lenght_m: unknown key"),
        ("dx_m = 0.02", "dx_m = 'fine'", "[resolution] dx_m: Input should be a valid number"),
        ("rectangle = [0.0, 0.0, 0.1, 0.2]", "rectangle = [0.0, 0.0, 0.4, 0.2]",
         "[[bodies]] #1 rectangle: point (0.4, 0) is outside the container"),
        ("rectangle = [0.0, 0.0, 0.1, 0.2]", "rectangle = [0.0, 0.0, 0.1]", "[[bodies]] #1 rectangle: List should have at least 4"),
        ('kind = "water"', 'kind = "lava"', "[[bodies]] #1: Input tag 'lava'"),
        ("t_end_s = 0.1", "t_end_s = -1.0", "[run] t_end_s: Input should be greater than 0"),
        ("snapshot_dt_s = 0.02", "snapshot_dt_s = 0.5", "[run] snapshot_dt_s: 0.5 s is longer than t_end_s"),
        ("[water]", "[water]\nviscosity = 1e-3", "[water] viscosity: unknown key"),
    ],
)
def test_scene_errors_are_one_line_naming_the_key(tmp_path, old, new, where):
    text = TINY.read_text()
    assert old in text
    f = _write(tmp_path, text.replace(old, new, 1))
    with pytest.raises(InputError) as exc:
        load_scene(f)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(str(f)) and where in msg, msg


def test_polygon_and_rectangle_are_exclusive(tmp_path):
    text = TINY.read_text().replace("rectangle = [0.0, 0.0, 0.1, 0.2]",
                                    "rectangle = [0.0, 0.0, 0.1, 0.2]\npolygon = [[0, 0], [0.1, 0], [0, 0.1]]")
    with pytest.raises(InputError, match=r"\[\[bodies\]\] #1: give exactly one of"):
        load_scene(_write(tmp_path, text))


def test_json_schema_describes_the_tables():
    schema = json_schema()
    assert {"container", "resolution", "bodies", "water", "numerics", "motion", "run"} <= set(schema["properties"])
    assert "WaterBody" in schema["$defs"]


def test_dam_break_lattice_counts_and_spacing():
    """Lobovsky tank at dx = 1 cm: 60 x 30 water particles, 3 wall layers, nothing closer than dx."""
    setup = build(load_scene(DAM), DAM.parent)
    p, dx = setup.particles, setup.dx
    water, wall = p.phase == PHASE_WATER, p.phase == PHASE_BOUNDARY
    assert dx == 0.01 and water.sum() == 60 * 30
    assert wall.sum() == 3 * (161 + 6) + 2 * 3 * 60  # floor with corners + two side walls
    np.testing.assert_allclose(np.unique(np.round(p.x[water] / dx, 9)), np.arange(60) + 0.5)
    np.testing.assert_allclose(np.unique(np.round(p.z[water] / dx, 9)), np.arange(30) + 0.5)
    # walls lie outside the inside faces (x < 0, x > L or z < 0); no two particles closer than dx
    xb, zb = p.x[wall], p.z[wall]
    assert np.all((xb < 0) | (xb > 1.61) | (zb < 0))
    assert xb.min() == pytest.approx(-2.5 * dx) and xb.max() == pytest.approx(1.61 + 2.5 * dx)
    assert zb.min() == pytest.approx(-2.5 * dx) and zb.max() < 0.6
    pairs = cKDTree(np.stack([p.x, p.z], axis=1)).query_pairs(dx * (1 - 1e-9))
    assert not pairs
    np.testing.assert_allclose(p.mass, p.rho * dx * dx, rtol=1e-14)


def test_hydrostatic_initial_density():
    """Water starts at p = rho0 g (H - z) through the Tait EOS (Eq. 10); walls below it likewise."""
    setup = build(load_scene(DAM), DAM.parent)
    p, w = setup.particles, setup.water
    water = p.phase == PHASE_WATER
    pressure = tait_pressure(p.rho, w.rho0, w.c0, w.gamma)
    np.testing.assert_allclose(pressure[water], 997.0 * 9.81 * (0.3 - p.z[water]), rtol=1e-9, atol=1e-9)
    floor_under_water = (p.phase == PHASE_BOUNDARY) & (p.z < 0) & (p.x > 0) & (p.x < 0.6)
    np.testing.assert_allclose(pressure[floor_under_water], 997.0 * 9.81 * (0.3 - p.z[floor_under_water]), rtol=1e-9)
    far_wall = (p.phase == PHASE_BOUNDARY) & (p.x > 1.61)
    np.testing.assert_allclose(p.rho[far_wall], w.rho0)


def test_dx_override_and_too_coarse(tmp_path):
    scene = load_scene(TINY)
    coarse = build(scene, TINY.parent, dx=0.05)
    assert coarse.dx == 0.05 and (coarse.particles.phase == PHASE_WATER).sum() == 2 * 4
    with pytest.raises(InputError, match="too coarse"):
        build(scene, TINY.parent, dx=0.2)


def test_default_sound_speed_is_ten_times_free_fall_speed(tmp_path):
    f = _write(tmp_path, TINY.read_text().replace("sound_speed_m_s = 20.0\n", ""))
    setup = build(load_scene(f), tmp_path)
    assert setup.water.c0 == pytest.approx(10 * math.sqrt(2 * 9.81 * 0.2))


def test_polygon_fill_matches_area_and_stays_inside():
    tri = [(0.0, 0.0), (1.0, 0.0), (0.0, 0.5)]
    dx = 0.01
    i, k = lattice_polygon(tri, dx)
    x, z = (i + 0.5) * dx, (k + 0.5) * dx
    assert np.all(z < 0.5 * (1.0 - x) + 1e-12)
    assert len(i) == pytest.approx(0.25 / dx**2, rel=0.02)
    assert len(np.unique(np.stack([i, k], 1), axis=0)) == len(i)
    assert points_in_polygon(np.array([0.2, 0.9]), np.array([0.1, 0.4]), tri).tolist() == [True, False]


def test_free_surface_of_stacked_columns():
    """Each particle's surface is the top of its own contiguous column (a gap starts a new one)."""
    i = np.array([0, 0, 0, 0, 1])
    k = np.array([0, 1, 3, 4, 0])
    np.testing.assert_allclose(free_surface_height(i, k, 0.1), [0.2, 0.2, 0.5, 0.5, 0.1])


def test_overlapping_water_bodies_do_not_double_particles(tmp_path):
    text = TINY.read_text() + '\n[[bodies]]\nkind = "water"\nrectangle = [0.0, 0.0, 0.06, 0.1]\n'
    setup = build(load_scene(_write(tmp_path, text.replace("[water]", "[water]", 1))), tmp_path)
    assert (setup.particles.phase == PHASE_WATER).sum() == 50


def test_domain_covers_the_shaken_container(tmp_path):
    motion = '\n[motion]\nkind = "harmonic"\namplitude_mm = 30.0\nfrequency_hz = 2.0\nduration_s = 0.1\n'
    setup = build(load_scene(_write(tmp_path, TINY.read_text() + motion)), tmp_path)
    xmin, xmax, zmin, zmax = setup.domain
    p = setup.particles
    assert xmin < p.x.min() - 0.03 and xmax > p.x.max() + 0.03 and zmin < p.z.min() and zmax > 0.3


def test_record_motion_file_is_relative_to_the_scene(tmp_path):
    (tmp_path / "shake.csv").write_text("# displacement in mm\ntime,disp\n0,0\n0.05,1\n0.1,0\n")
    motion = '\n[motion]\nkind = "record"\nfile = "shake.csv"\ncolumn = "disp"\n'
    f = _write(tmp_path, TINY.read_text() + motion)
    setup = build(load_scene(f), f.parent)
    assert setup.motion.displacement(0.05) == pytest.approx(1e-3)
    bad = _write(tmp_path, TINY.read_text() + motion.replace('"disp"', '"nope"'), "bad.toml")
    with pytest.raises(InputError, match="shake.csv: column 'nope' not found"):
        build(load_scene(bad), bad.parent)


def test_output_variables(tmp_path):
    setup = build(load_scene(_write(tmp_path, TINY.read_text() + '\n[output]\nvariables = ["x", "z", "p"]\n')), tmp_path)
    assert setup.output_variables == ("x", "z", "p")
    soil = _write(tmp_path, TINY.read_text() + '\n[output]\nvariables = ["x", "porosity"]\n', "soil.toml")
    with pytest.raises(InputError, match=r"\[output\] variables: 'porosity' needs soil bodies"):
        build(load_scene(soil), tmp_path)


def test_body_smaller_than_the_lattice_is_an_error(tmp_path):
    f = _write(tmp_path, TINY.read_text().replace("rectangle = [0.0, 0.0, 0.1, 0.2]", "rectangle = [0.0, 0.0, 0.005, 0.005]"))
    with pytest.raises(InputError, match=r"\[\[bodies\]\] #1 rectangle: no particle fits in it at dx = 0.02 m"):
        build(load_scene(f), tmp_path)


def test_bodies_the_lattice_cannot_fill_to_their_edges_get_one_note_each(tmp_path):
    """A rectangle edge between lattice lines is filled to the nearest line, a polygon's sharp tip not at all:
    ``Setup.notes`` says, per body, what was filled of what was declared; exact bodies get no note."""
    text = TINY.read_text().replace("rectangle = [0.0, 0.0, 0.1, 0.2]", "rectangle = [0.0, 0.0, 0.205, 0.1]")
    text += ('\n[[bodies]]\nkind = "water"\nrectangle = [0.22, 0.0, 0.3, 0.1]\n'  # exact at dx 0.01
             '\n[[bodies]]\nkind = "water"\npolygon = [[0.0, 0.1], [0.1, 0.1], [0.0, 0.125]]\n')  # 1 : 4 wedge
    scene = load_scene(_write(tmp_path, text))
    notes = build(scene, tmp_path, dx=0.01).notes
    assert notes == [
        "[[bodies]] #1 rectangle: filled x 0 to 0.2 m, z 0 to 0.1 m of the declared x 0 to 0.205 m, z 0 to 0.1 m "
        "(particle spacing dx = 0.01 m)",
        "[[bodies]] #3 polygon: filled x 0 to 0.08 m, z 0.1 to 0.12 m of the declared x 0 to 0.1 m, z 0.1 to 0.125 m "
        "(particle spacing dx = 0.01 m)",
    ]
    fine = build(scene, tmp_path, dx=0.005).notes  # 0.205 = 41 dx: only the wedge's tip is short
    assert len(fine) == 1 and fine[0].startswith("[[bodies]] #3 polygon: filled x 0 to 0.09 m")
    assert build(load_scene(TINY), tmp_path).notes == []
