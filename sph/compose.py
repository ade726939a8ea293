"""The engine composer: which physics passes a scene runs, and in which order (the one place that says so).

``compose`` builds, once per simulation, the passes the scene's phases need, in ``ORDER``:

1. walls — place the container's particles before anything reads them; their pressure is Tait's.
2. soil — its pair pass *writes* the soil particles' accelerations, density and stress rates; the
   coupling then *adds* to them, so soil comes before coupling. Its stress update runs before the fused
   advance, which reorders every row (the rates are in the pre-advance order).
3. load — surface loads (``[[loads]]``, only when the scene has them): it *adds* the surcharge to the
   accelerations of the soil's top particles, so it comes after the soil pass has written them; it reads
   positions and volumes only, so its place among the passes that add (coupling) does not matter.
4. water — free water, only in scenes without soil.
5. coupling — soil and water in one scene: the water and walls' rates (the water pass's pair terms on
   mixture volumes), the pore-pressure gradient and drag added to the soil's accelerations; after the
   advance, porosity, pore pressure and the implicit drag (it needs the advanced positions and the
   pre-advance accelerations, ``sim.perm``).

A pass for a new kind of physics subclasses ``sph.passes.base.Pass`` (its docstring lists the stages),
declares the phases it needs in ``wanted`` (and any other input it needs in ``built``), and takes its place in ``ORDER`` here, with the reason.
A new soil model needs no pass: it is a plug-in of the soil pass (``sph.soil_models``).
"""
from __future__ import annotations

from sph.particles import PHASE_SOIL, PHASE_WATER
from sph.passes.base import Pass
from sph.passes.coupling import CouplingPass
from sph.passes.load import LoadPass
from sph.passes.soil import SoilPass
from sph.passes.walls import WallPass
from sph.passes.water import WaterPass

ORDER: tuple[type[Pass], ...] = (WallPass, SoilPass, LoadPass, WaterPass, CouplingPass)


def compose(sim, phases: frozenset[int], water, numerics, soil, coupling) -> list[Pass]:
    """The passes of a scene with ``phases``, built on ``sim`` in ``ORDER``; ValueError for what cannot run."""
    if not phases & {PHASE_WATER, PHASE_SOIL}:
        raise ValueError("Simulation: the scene has no water or soil particles")
    if sim.loads and PHASE_SOIL not in phases:
        raise ValueError("Simulation: surface loads act on soil, and the scene has no soil particles")
    if not CouplingPass.wanted(phases):
        coupling = None  # the buoyant skeleton and the pore water exist only where soil and water meet
    passes = [cls(sim, water, numerics, soil, coupling) for cls in ORDER if cls.built(phases, sim)]
    for p in passes:
        if numerics.integrator not in p.integrators:
            raise ValueError(f"Simulation: the {p.name} pass runs with integrator={p.integrators[0]!r} only "
                             f"(got {numerics.integrator!r})")
    return passes
