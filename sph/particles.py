"""Struct-of-arrays particle set: named float64 rows of one (n_fields, N) matrix, reordered together.

Every per-particle float lives in one row of ``data``, so one gather (``reorder``) moves the whole
state, including fields added later (integrator history, soil stresses), when the engine sorts the
particles by cell. ``pid`` keeps each particle's original index (the output order).
"""
from __future__ import annotations

import numpy as np
from numba import prange

from sph._jit import njit

PHASE_BOUNDARY = 0
PHASE_WATER = 1
PHASE_SOIL = 2

# Core rows of ``Particles.data``; kernels index the matrix with these compile-time constants.
CORE_FIELDS = ("x", "z", "vx", "vz", "rho", "p", "mass", "x0", "z0")
IX, IZ, IVX, IVZ, IRHO, IP, IMASS, IX0, IZ0 = range(len(CORE_FIELDS))


class _Row:
    """A named row of ``Particles.data``: reading gives the live view, assigning copies values in."""

    def __init__(self, index: int):
        self.index = index

    def __get__(self, obj, objtype=None):
        return self if obj is None else obj.data[self.index]

    def __set__(self, obj, values):
        obj.data[self.index][:] = values


class Particles:
    """Particle state as rows of ``data`` (float64, C order), plus ``phase`` (int8) and ``pid`` (int64)."""

    x = _Row(IX)
    z = _Row(IZ)
    vx = _Row(IVX)
    vz = _Row(IVZ)
    rho = _Row(IRHO)
    p = _Row(IP)
    mass = _Row(IMASS)
    x0 = _Row(IX0)
    z0 = _Row(IZ0)

    def __init__(self, data: np.ndarray, phase: np.ndarray, pid: np.ndarray, names: tuple[str, ...]):
        if data.ndim != 2 or data.shape[0] != len(names) or tuple(names[: len(CORE_FIELDS)]) != CORE_FIELDS:
            raise ValueError("Particles: data must have one row per name, core fields first")
        self.data = np.ascontiguousarray(data, dtype=np.float64)
        self.phase = np.ascontiguousarray(phase, dtype=np.int8)
        self.pid = np.ascontiguousarray(pid, dtype=np.int64)
        self.names = tuple(names)
        if self.phase.shape != (self.n,) or self.pid.shape != (self.n,):
            raise ValueError("Particles: phase and pid must have one entry per particle")

    @classmethod
    def from_arrays(cls, x, z, phase, rho, mass, vx=None, vz=None) -> "Particles":
        """Build a particle set (pid = arange, x0/z0 = x/z, p = 0 until the engine applies the EOS)."""
        x = np.asarray(x, dtype=np.float64).ravel()
        n = x.size
        cols = {"x": x, "z": z, "rho": rho, "mass": mass, "vx": 0.0 if vx is None else vx,
                "vz": 0.0 if vz is None else vz}
        data = np.zeros((len(CORE_FIELDS), n))
        for name, values in cols.items():
            arr = np.asarray(values, dtype=np.float64)
            if arr.ndim > 0 and arr.size != n:
                raise ValueError(f"Particles.from_arrays: {name} has {arr.size} values, x has {n}")
            data[CORE_FIELDS.index(name)] = arr.ravel() if arr.ndim else arr
        if not np.all(np.isfinite(data)):
            raise ValueError("Particles.from_arrays: positions, velocities, densities and masses must be finite")
        if np.any(data[IRHO] <= 0) or np.any(data[IMASS] <= 0):
            raise ValueError("Particles.from_arrays: rho and mass must be positive")
        ph = np.asarray(phase)
        if ph.ndim == 0:
            ph = np.full(n, ph)
        if ph.size != n or not np.all(np.isin(ph, (PHASE_BOUNDARY, PHASE_WATER, PHASE_SOIL))):
            raise ValueError("Particles.from_arrays: phase must be 0 (boundary), 1 (water) or 2 (soil) per particle")
        data[IX0] = data[IX]
        data[IZ0] = data[IZ]
        return cls(data, ph.astype(np.int8), np.arange(n, dtype=np.int64), CORE_FIELDS)

    @property
    def n(self) -> int:
        """Number of particles."""
        return self.data.shape[1]

    def has_field(self, name: str) -> bool:
        """Whether a row of this name exists."""
        return name in self.names

    def row(self, name: str) -> int:
        """Row index of a field in ``data`` (for kernels)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"Particles has no field {name!r}; fields: {', '.join(self.names)}") from None

    def field(self, name: str) -> np.ndarray:
        """Live view of a field (core or extra) in the current internal order."""
        return self.data[self.row(name)]

    def add_field(self, name: str, values=0.0) -> int:
        """Add an extra per-particle row (e.g. soil stress, integrator history); returns its row index."""
        if name in self.names:
            raise ValueError(f"Particles already has a field {name!r}")
        new = np.empty((self.data.shape[0] + 1, self.n))
        new[:-1] = self.data
        new[-1] = values
        self.data = new
        self.names = self.names + (name,)
        return len(self.names) - 1

    def copy(self) -> "Particles":
        """Deep copy."""
        return Particles(self.data.copy(), self.phase.copy(), self.pid.copy(), self.names)

    def reorder(self, perm: np.ndarray) -> None:
        """Apply a permutation (new[k] = old[perm[k]]) to every row, phase and pid."""
        perm = np.ascontiguousarray(perm, dtype=np.int64)
        if perm.shape != (self.n,):
            raise ValueError("Particles.reorder: permutation length differs from the particle count")
        data = np.empty_like(self.data)
        phase = np.empty_like(self.phase)
        pid = np.empty_like(self.pid)
        _gather(self.data, self.phase, self.pid, perm, data, phase, pid)
        self.data, self.phase, self.pid = data, phase, pid

    def in_original_order(self, name: str) -> np.ndarray:
        """Copy of a field with particles in original (pid) order."""
        out = np.empty(self.n)
        out[self.pid] = self.field(name)
        return out


def flat_float64(*arrays) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast per-particle arguments to one shape; return it and contiguous float64 1-D copies (safe to
    modify) for the array wrappers of scalar kernels."""
    b = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in arrays))
    return b[0].shape, [np.array(a, dtype=np.float64).ravel() for a in b]


@njit(parallel=True)
def _gather(data, phase, pid, perm, out, out_phase, out_pid):
    """Gather every row by a permutation (one pass over the state)."""
    nf = data.shape[0]
    for k in prange(perm.size):
        s = perm[k]
        for r in range(nf):
            out[r, k] = data[r, s]
        out_phase[k] = phase[s]
        out_pid[k] = pid[s]

