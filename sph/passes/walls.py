"""Walls: the container's boundary particles move rigidly with it (``sph.boundaries``) and take Tait pressure."""
from __future__ import annotations

from sph.boundaries import place_boundary
from sph.particles import PHASE_BOUNDARY
from sph.passes.base import Pass


class WallPass(Pass):
    """Places the wall particles at the container's position; the advance moves them (prescribed motion) and
    their density follows the continuity sums of the water or coupled pass."""

    name = "walls"
    eos_phases = (PHASE_BOUNDARY,)

    @staticmethod
    def wanted(phases) -> bool:
        return True  # every scene has its container

    def __init__(self, sim, water, numerics, soil, coupling):
        self.motion = sim.motion

    def prepare(self, sim) -> None:
        place_boundary(sim.f, sim.phase, *self.motion.state(sim.t))
