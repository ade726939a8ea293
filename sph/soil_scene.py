"""Scene soil bodies → soil material and particles at geostatic rest (used by ``sph.scene.build``)."""
from __future__ import annotations

import numpy as np

from data_schemas.errors import InputError
from sph.soil import SoilParams, initial_stress


def soil_params(body, index: int = 0) -> SoilParams:
    """The ``SoilParams`` of scene soil body #index+1 (kPa → Pa, MPa → Pa; unset numerics keep their defaults)."""
    kw = dict(model=body.model, model_parameters=tuple(sorted(body.model_parameters.items())),
              density=body.density_kg_m3, friction_angle_deg=body.friction_angle_deg,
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
        raise InputError(f"[[bodies]] #{index + 1} {getattr(err, 'key', 'soil')}: {err}") from None


def soil_material(bodies) -> SoilParams | None:
    """One material for all soil bodies [(index, body), ...]; different materials are an InputError."""
    soil = None
    for n, body in bodies:
        this = soil_params(body, n)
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
