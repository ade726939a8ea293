"""Scene soil bodies → soil material and particles at geostatic rest (used by ``sph.scene.build``)."""
from __future__ import annotations

import numpy as np

from data_schemas.errors import InputError
from sph.particles import PHASE_BOUNDARY, PHASE_SOIL, Particles
from sph.soil import SoilParams, initial_stress

#: Per-snapshot variables a soil scene writes by default (porosity comes with the soil–water coupling).
SOIL_OUTPUT = ("sxx", "szz", "sxz", "syy")


def soil_params(body) -> SoilParams:
    """The ``SoilParams`` of a scene soil body (kPa → Pa, MPa → Pa; unset numerics keep their defaults)."""
    kw = dict(density=body.density_kg_m3, friction_angle_deg=body.friction_angle_deg,
              cohesion_pa=1e3 * body.cohesion_kpa, dilatancy_angle_deg=body.dilatancy_angle_deg,
              youngs_modulus_pa=1e6 * body.youngs_modulus_mpa, poisson_ratio=body.poisson_ratio, k0=body.k0,
              wall_friction_angle_deg=body.wall_friction_angle_deg)
    for key, name in (("art_stress_eps", "artificial_stress_eps"), ("art_stress_n", "artificial_stress_n"),
                      ("av_alpha", "artificial_viscosity_alpha"), ("av_beta", "artificial_viscosity_beta")):
        if getattr(body, name) is not None:
            kw[key] = getattr(body, name)
    try:
        return SoilParams(**kw)
    except ValueError as err:  # a bound the schema cannot know (it depends on several keys)
        raise InputError(f"[[bodies]] soil: {err}") from None


def soil_material(bodies) -> SoilParams | None:
    """One material for all soil bodies [(index, body), ...]; different materials are an InputError."""
    soil = None
    for n, body in bodies:
        this = soil_params(body)
        if soil is None:
            soil, first = this, n
        elif this != soil:
            raise InputError(f"[[bodies]] #{n + 1}: every soil body must have the same material as "
                             f"[[bodies]] #{first + 1} (one soil material per scene in this engine version)")
    return soil


def soil_state(x, z, surface, soil: SoilParams, gravity: float, dx: float) -> dict[str, np.ndarray]:
    """Densities, masses (ρ dx²) and the admissible geostatic stress of soil particles at (x, z) below ``surface``."""
    x = np.asarray(x, dtype=np.float64)
    rho = np.full(x.shape, soil.density)
    sxx, szz, sxz, syy = initial_stress(np.asarray(surface) - np.asarray(z), soil, gravity)
    return {"rho": rho, "mass": rho * dx * dx, "sxx": sxx, "szz": szz, "sxz": sxz, "syy": syy}


def column_in_box(width: float, height: float, dx: float, soil: SoilParams, box_length: float | None = None,
                  box_height: float | None = None, layers: int = 3, gravity: float = 9.81):
    """Soil [0, width] x [0, height] at geostatic rest against the back wall of an open box (tests, benchmarks).

    Returns (particles, domain); the box is ``box_length`` (default: width) by ``box_height`` (1.2 height).
    """
    from sph.scene import lattice_rectangle, wall_particles  # sph.scene imports this module

    box_length = width if box_length is None else box_length
    box_height = 1.2 * height if box_height is None else box_height
    i, k = lattice_rectangle((0.0, 0.0, width, height), dx)
    xs, zs = (i + 0.5) * dx, (k + 0.5) * dx
    xb, zb = wall_particles(box_length, box_height, dx, layers, closed_top=False)
    st = soil_state(xs, zs, np.full(xs.size, height), soil, gravity, dx)
    p = Particles.from_arrays(np.concatenate([xs, xb]), np.concatenate([zs, zb]),
                              np.concatenate([np.full(xs.size, PHASE_SOIL), np.full(xb.size, PHASE_BOUNDARY)]),
                              np.concatenate([st["rho"], np.full(xb.size, 1000.0)]),
                              np.concatenate([st["mass"], np.full(xb.size, 1000.0 * dx * dx)]))
    for name in SOIL_OUTPUT:
        p.add_field(name, np.concatenate([st[name], np.zeros(xb.size)]))
    margin = (layers + 2) * dx
    return p, (-margin, box_length + margin, -margin, box_height + margin)
