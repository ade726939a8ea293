"""What a physics pass declares and the stages of a step it may act at (``sph.compose`` builds the list).

A pass is built for a scene only when the scene has the phases it needs (``wanted``) and, for a pass driven
by other scene input (the surface loads), that input (``built``); it adds the
particle rows it owns when it is built, names the phases whose pressure the advance takes from the Tait
EOS and the rows snapshots carry, and gives its signal speed and any time-step limit of its own. The
integrator (``sph.integrate.Simulation``) calls, in the composer's order:

- ``prepare`` once, before the first sort (original particle order); ``start`` once after it;
- ``rates`` every (half) step: write the rates of the particles it owns into ``sim.ax, sim.az,
  sim.drho`` (and its own scratch), return the NaN/inf checksum of what it wrote;
- Verlet: ``before_advance`` (the fused advance then moves and reorders every row) and ``after_advance``
  (``sim.perm`` maps the new order to the old, where ``sim.ax`` etc. still are);
- symplectic: ``after_half`` after each of the predictor and the corrector position updates.

``sim`` is the running ``Simulation``; passes read its step arrays (``f``, ``phase``, ``cell``, ``cell_start``,
``grid``, ``ax``, ``az``, ``drho``, ``vol``, ``pr``, ``perm``, ``dt_prev``, the clock ``t``), kernel constants (``kid``,
``h``, ``dx``, ``fac``, ``nchunk``) and scene input beyond the particles (``loads``).
"""
from __future__ import annotations

from abc import ABC, abstractmethod


class Pass(ABC):
    """One physics pass: override the declarations and the stages it acts at (``wanted`` is required)."""

    name = ""
    integrators: tuple[str, ...] = ("verlet", "symplectic")
    eos_phases: tuple[int, ...] = ()  # phases whose pressure the advance sets from their density (Eq. 10)
    output: tuple[str, ...] = ()  # rows of this pass that snapshots carry
    signal_speed = 0.0  # fastest wave it carries (acoustic CFL)

    @staticmethod
    @abstractmethod
    def wanted(phases: frozenset[int]) -> bool:
        """Whether a scene with these phases needs this pass."""

    @classmethod
    def built(cls, phases: frozenset[int], sim) -> bool:
        """Whether ``sph.compose`` builds this pass on ``sim``: the phases it needs; a pass that acts on other scene
        input (``sim.loads``) adds that condition."""
        return cls.wanted(phases)

    def dt_limits(self) -> tuple[tuple[float, str], ...]:
        """Time-step limits of its own, as (dt, name of the limit)."""
        return ()

    def prepare(self, sim) -> None:
        """Before the first sort."""

    def start(self, sim) -> None:
        """After the first sort, before the first rates."""

    def rates(self, sim) -> float:
        """Rates of its particles into sim.ax, sim.az, sim.drho; returns their sum (NaN/inf check)."""
        return 0.0

    def before_advance(self, sim, dt: float, dt2: float, euler: bool) -> None:
        """Verlet, before the fused advance: dt this step, dt2 = dt_{n-1} + dt, euler on correction steps."""

    def after_advance(self, sim, dt: float, tau: float) -> None:
        """Verlet, after the advance: the step dt and the interval tau the velocities were advanced over."""

    def after_half(self, sim, dt: float, corrector: bool) -> None:
        """Symplectic, after the predictor (corrector False) or corrector position update."""
