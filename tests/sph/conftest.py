"""Water test scenes from arrays (helper A): a box tank with a rectangle of still water at rest."""
from __future__ import annotations

import numpy as np
import pytest

from sph.particles import PHASE_BOUNDARY, PHASE_WATER, Particles
from sph.geometry import lattice_rectangle, wall_particles
from sph.water import tait_density


def water_box(length, height, water_width, water_depth, dx, rho0=1000.0, c0=20.0, g=9.81, layers=3):
    """Open tank [0, length] x [0, height], water [0, water_width] x [0, water_depth], hydrostatic.

    Walls under and beside the water start at the hydrostatic density of their depth (no initial
    impact); masses ρ dx², so every particle's volume is its lattice cell. Returns (particles, domain); water particles first, then the walls.
    """
    i, k = lattice_rectangle((0.0, 0.0, water_width, water_depth), dx)
    xw, zw = (i + 0.5) * dx, (k + 0.5) * dx
    xb, zb = wall_particles(length, height, dx, layers, closed_top=False)
    rho_w = tait_density(rho0 * g * (water_depth - zw), rho0, c0)
    rho_b = tait_density(rho0 * g * np.clip(water_depth - zb, 0.0, None) * (xb <= water_width), rho0, c0)
    x, z = np.concatenate([xw, xb]), np.concatenate([zw, zb])
    phase = np.concatenate([np.full(xw.size, PHASE_WATER), np.full(xb.size, PHASE_BOUNDARY)])
    rho = np.concatenate([rho_w, rho_b])
    particles = Particles.from_arrays(x, z, phase, rho, rho * dx * dx)  # each particle fills its dx² cell
    margin = (layers + 2) * dx
    return particles, (-margin, length + margin, -margin, height + margin)


@pytest.fixture
def make_water_box():
    """The ``water_box`` scene builder."""
    return water_box
