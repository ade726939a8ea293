"""Geometry of a scene on the dx lattice: filled rectangles and polygons, free-surface heights, container walls.

Pure numpy: imports nothing else of the engine, so scene building has no import cycle. Particle centres
sit at ((i + 0.5) dx, (k + 0.5) dx); walls are layers of boundary particles outside the inside faces.
"""
from __future__ import annotations

import math

import numpy as np

_EPS = 1e-9  # lattice tolerance, in units of dx


def lattice_rectangle(rect, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Integer lattice indices (i, k) whose centres ((i+.5)dx, (k+.5)dx) lie in [x0, x1) x [z0, z1)."""
    x0, z0, x1, z1 = (float(v) / dx for v in rect)
    i = np.arange(math.ceil(x0 - 0.5 - _EPS), math.ceil(x1 - 0.5 - _EPS))
    k = np.arange(math.ceil(z0 - 0.5 - _EPS), math.ceil(z1 - 0.5 - _EPS))
    ii, kk = np.meshgrid(i, k, indexing="ij")
    return ii.ravel(), kk.ravel()


def points_in_polygon(x: np.ndarray, z: np.ndarray, polygon) -> np.ndarray:
    """Even-odd rule: True where (x, z) is inside the closed polygon [[x, z], ...]."""
    poly = np.asarray(polygon, dtype=np.float64)
    inside = np.zeros(x.shape, dtype=bool)
    for (xa, za), (xb, zb) in zip(poly, np.roll(poly, -1, axis=0)):
        if za == zb:
            continue
        crosses = (za > z) != (zb > z)
        x_cross = xa + (z - za) * (xb - xa) / (zb - za)
        inside ^= crosses & (x < x_cross)
    return inside


def lattice_polygon(polygon, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Integer lattice indices whose centres lie inside the polygon."""
    pts = np.asarray(polygon, dtype=np.float64)
    xmin, zmin = pts.min(axis=0)
    xmax, zmax = pts.max(axis=0)
    i, k = lattice_rectangle((xmin, zmin, xmax + dx, zmax + dx), dx)
    keep = points_in_polygon((i + 0.5) * dx, (k + 0.5) * dx, pts)
    return i[keep], k[keep]


def body_lattice(body, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Lattice indices of one scene body (rectangle or polygon)."""
    if body.rectangle is not None:
        return lattice_rectangle(body.rectangle, dx)
    return lattice_polygon(body.polygon, dx)


def declared_extent(body) -> tuple[float, float, float, float]:
    """(x0, z0, x1, z1) of one scene body: its rectangle, or the bounding box of its polygon."""
    if body.rectangle is not None:
        return tuple(float(v) for v in body.rectangle)
    pts = np.asarray(body.polygon, dtype=np.float64)
    return (*(float(v) for v in pts.min(axis=0)), *(float(v) for v in pts.max(axis=0)))


def filled_extent(i: np.ndarray, k: np.ndarray, dx: float) -> tuple[float, float, float, float]:
    """(x0, z0, x1, z1) the lattice cells (i, k) cover: their centres' bounding box widened by dx/2 each way."""
    return float(i.min()) * dx, float(k.min()) * dx, float(i.max() + 1) * dx, float(k.max() + 1) * dx


def free_surface_height(i: np.ndarray, k: np.ndarray, dx: float) -> np.ndarray:
    """Height H of the free surface above each lattice particle: the top of its contiguous column of water."""
    order = np.lexsort((-k, i))
    i_s, k_s = i[order], k[order]
    starts = np.ones(len(i_s), dtype=bool)
    starts[1:] = (i_s[1:] != i_s[:-1]) | (k_s[:-1] - k_s[1:] != 1)
    seg = np.cumsum(starts) - 1
    top = (k_s[starts][seg] + 1) * dx
    out = np.empty(len(i), dtype=np.float64)
    out[order] = top
    return out


def wall_particles(length: float, height: float, dx: float, layers: int, closed_top: bool):
    """Boundary particle centres outside the inside faces: floor, two side walls, corners, optional lid."""
    nx = max(1, round(length / dx))
    nz = max(1, round(height / dx))
    x_in = (np.arange(nx) + 0.5) * (length / nx)
    z_in = (np.arange(nz) + 0.5) * (height / nz)
    off = (np.arange(layers) + 0.5) * dx
    x_all = np.concatenate([-off[::-1], x_in, length + off])
    xs, zs = [], []
    for zc in [-off] + ([height + off] if closed_top else []):  # floor (and lid), corners included
        xx, zz = np.meshgrid(x_all, zc, indexing="ij")
        xs.append(xx.ravel())
        zs.append(zz.ravel())
    for xc in (-off, length + off):  # side walls
        xx, zz = np.meshgrid(xc, z_in, indexing="ij")
        xs.append(xx.ravel())
        zs.append(zz.ravel())
    return np.concatenate(xs), np.concatenate(zs)


def cell_index(i, k, si, sk) -> np.ndarray:
    """Index into (si, sk) of each lattice cell (i, k); −1 where it is none of them."""
    if len(si) == 0:
        return np.full(len(i), -1, dtype=np.int64)
    every = np.concatenate([i, k, si, sk])
    off = int(every.min()) - 1
    span = int(every.max()) - off + 1
    keys = (np.asarray(si) - off) * span + (np.asarray(sk) - off)
    order = np.argsort(keys)
    sorted_keys = keys[order]
    want = (np.asarray(i) - off) * span + (np.asarray(k) - off)
    pos = np.minimum(np.searchsorted(sorted_keys, want), len(keys) - 1)
    return np.where(sorted_keys[pos] == want, order[pos], -1).astype(np.int64)


def cells_in(i, k, si, sk) -> np.ndarray:
    """True where lattice cell (i, k) is one of the cells (si, sk)."""
    return cell_index(i, k, si, sk) >= 0
