"""Time integration of the rows a pass owns (soil stresses, a model's state, the pore water's mixture volume).

The same schedules as the integrator's own rows (``sph.integrate``): a pass calls these on its rows before
the fused advance (Verlet) or after each half step (symplectic), with rates in the pre-advance order.
"""
from __future__ import annotations

from numba import prange

from sph._jit import njit


@njit(parallel=True)
def rows_verlet_update(f, phase, which, irows, iprev, rates, dt, dt2, euler):
    """Rows ``irows`` of the particles of phase ``which`` by Monaghan's Verlet (y^{n+1} = y^{n-1} + dt2 ẏ^n; Euler when ``euler``),
    the schedule of velocity and density; ``iprev`` holds y^{n-1}."""
    for i in prange(phase.shape[0]):
        if phase[i] != which:
            continue
        for k in range(irows.shape[0]):
            cur = f[irows[k], i]
            new = cur + dt * rates[k, i] if euler else f[iprev[k], i] + dt2 * rates[k, i]
            f[iprev[k], i] = cur
            f[irows[k], i] = new


@njit(parallel=True)
def rows_symplectic_update(f, phase, which, irows, isave, rates, dt, corrector):
    """Rows ``irows`` of the particles of phase ``which``, symplectic predictor (y^n saved in ``isave``, half step) or corrector
    (y^n + dt ẏ^{n+½})."""
    for i in prange(phase.shape[0]):
        if phase[i] != which:
            continue
        for k in range(irows.shape[0]):
            if corrector:
                f[irows[k], i] = f[isave[k], i] + dt * rates[k, i]
            else:
                f[isave[k], i] = f[irows[k], i]
                f[irows[k], i] += 0.5 * dt * rates[k, i]
