"""Camera-to-wall mapping: dark round markers found again in every frame, and a homography fitted to them.

In the first frame a marker is the round dark blob nearest its declared pixel; in every frame it is
located to sub-pixel precision as the centroid of darkness (window median minus grey, less three
robust noise sigmas so sand texture does not pull it) inside a disc around it. The search window
follows each marker at its last velocity, so a moving camera or box is followed.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numba
import numpy as np

from data_schemas.errors import InputError
from data_schemas.video import Video

# the kernels' fastmath flags (those they were always built with: results stay bit for bit the same);
# no "nnan"/"ninf", so NaN and inf keep their IEEE meaning and isfinite checks are not optimised away
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
MIN_CONTRAST = 30.0  # grey levels between a marker's core and its surroundings
SEARCH_PX = 25  # half-size of the first-frame search window around a declared marker pixel


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _dark_centroid(bgr, cx, cy, half, r_fit, min_contrast):
    """Sub-pixel centre of the dark blob near (cx, cy) in a BGR frame: (x, y, contrast) or NaNs if none."""
    h, w = bgr.shape[0], bgr.shape[1]
    if not (np.isfinite(cx) and np.isfinite(cy)):
        return np.nan, np.nan, 0.0
    x0, x1 = max(int(cx - half), 0), min(int(cx + half) + 1, w)
    y0, y1 = max(int(cy - half), 0), min(int(cy + half) + 1, h)
    if x1 - x0 < 3 or y1 - y0 < 3:
        return np.nan, np.nan, 0.0
    win = np.empty((y1 - y0, x1 - x0))
    for j in range(y1 - y0):
        for i in range(x1 - x0):
            px = bgr[y0 + j, x0 + i]
            win[j, i] = 0.114 * px[0] + 0.587 * px[1] + 0.299 * px[2]
    lo = win.min()
    med = np.median(win)
    contrast = med - lo
    if contrast < min_contrast:
        return np.nan, np.nan, contrast
    # start at the darkest pixel of a 3x3-smoothed window, then iterate the darkness-weighted centroid
    # inside a disc of r_fit around the estimate; weight = darkness below the median less three noise
    # sigmas (robust MAD), so background texture does not pull the centre
    tau = 3.0 * 1.4826 * np.median(np.abs(win - med))
    best, bx, by = 1e30, cx, cy
    for j in range(1, y1 - y0 - 1):
        for i in range(1, x1 - x0 - 1):
            s = 0.0
            for dj in range(-1, 2):
                for di in range(-1, 2):
                    s += win[j + dj, i + di]
            if s < best:
                best, bx, by = s, float(x0 + i), float(y0 + j)
    ex, ey = bx, by
    for _ in range(8):
        sw = sx = sy = 0.0
        for j in range(y1 - y0):
            dy = y0 + j - ey
            for i in range(x1 - x0):
                dx = x0 + i - ex
                if dx * dx + dy * dy > r_fit * r_fit:
                    continue
                wt = med - win[j, i] - tau
                if wt <= 0.0:
                    continue
                sw += wt
                sx += wt * (x0 + i)
                sy += wt * (y0 + j)
        if sw <= 0.0:
            return np.nan, np.nan, contrast
        nx, ny = sx / sw, sy / sw
        done = abs(nx - ex) + abs(ny - ey) < 1e-3
        ex, ey = nx, ny
        if done:
            break
    return ex, ey, contrast


@dataclass
class MarkerSet:
    """The declared markers, their current pixel positions and their blob radius."""

    world: np.ndarray  # (n, 2) m
    pixel: np.ndarray  # (n, 2) px, current (NaN where not found in the last frame)
    last: np.ndarray  # (n, 2) px, last position where found
    radius: np.ndarray  # (n,) px
    velocity: np.ndarray | None = None  # (n, 2) px per frame, from the last two detections

    def find(self, frame: np.ndarray) -> np.ndarray:
        """Re-detect every marker where its last position and velocity put it; (n, 2) pixels (NaN if lost)."""
        if self.velocity is None:
            self.velocity = np.zeros_like(self.last)
        for k in range(len(self.world)):
            r = float(self.radius[k])
            half = max(3.0 * r, r + 10.0)
            for cx, cy in (self.last[k] + self.velocity[k], self.last[k]):  # predicted, else where last seen
                x, y, _ = _dark_centroid(frame, float(cx), float(cy), half, r + 2.0, MIN_CONTRAST)
                if np.isfinite(x):
                    break
            seen_before = np.isfinite(self.pixel[k, 0])
            self.pixel[k] = (x, y)
            if np.isfinite(x):
                self.velocity[k] = (x - self.last[k, 0], y - self.last[k, 1]) if seen_before else 0.0
                self.last[k] = (x, y)
            else:
                self.velocity[k] = 0.0
        return self.pixel


def _round_blob(stat: np.ndarray, shape: tuple[int, int]) -> bool:
    """A dark component that can be a round marker: not tiny, about as wide as tall, filling its disc, not cut by the window."""
    x, y, w, h, area = (int(stat[k]) for k in range(5))
    if area < 4 or x == 0 or y == 0 or x + w >= shape[1] or y + h >= shape[0]:
        return False
    return 0.6 <= w / h <= 1.0 / 0.6 and area >= 0.55 * np.pi * (max(w, h) / 2) ** 2


def find_markers(frame: np.ndarray, video: Video, source: str) -> MarkerSet:
    """Locate the declared markers in the first (BGR) frame (InputError if fewer than four are found)."""
    gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    world = np.array([m.world for m in video.markers], dtype=np.float64)
    declared = np.array([m.pixel for m in video.markers], dtype=np.float64)
    n = len(world)
    pixel = np.full((n, 2), np.nan)
    radius = np.full(n, np.nan)
    h, w = gray.shape
    for k, (u, v) in enumerate(declared):
        x0, x1 = int(max(u - SEARCH_PX, 0)), int(min(u + SEARCH_PX + 1, w))
        y0, y1 = int(max(v - SEARCH_PX, 0)), int(min(v + SEARCH_PX + 1, h))
        if x1 - x0 < 5 or y1 - y0 < 5:
            continue
        win = gray[y0:y1, x0:x1]
        lo, med = float(win.min()), float(np.median(win))
        if med - lo < MIN_CONTRAST:
            continue
        dark = cv2.morphologyEx((win < 0.5 * (lo + med)).astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
        n_lab, _, stats, cents = cv2.connectedComponentsWithStats(dark, connectivity=8)
        best, best_d = -1, np.inf
        for lab in range(1, n_lab):
            if not _round_blob(stats[lab], win.shape):
                continue
            d = np.hypot(cents[lab, 0] + x0 - u, cents[lab, 1] + y0 - v)
            if d < best_d:
                best, best_d = lab, d
        if best < 0:
            continue
        r = max(np.sqrt(stats[best, cv2.CC_STAT_AREA] / np.pi), 1.5)
        cx, cy = cents[best, 0] + x0, cents[best, 1] + y0
        x, y, _ = _dark_centroid(frame, cx, cy, max(3.0 * r, r + 10.0), r + 2.0, MIN_CONTRAST)
        if np.isfinite(x):
            pixel[k], radius[k] = (x, y), r
    found = np.isfinite(pixel[:, 0])
    if found.sum() < 4:
        missing = ", ".join(f"#{k + 1} near pixel [{declared[k, 0]:g}, {declared[k, 1]:g}]" for k in np.flatnonzero(~found))
        raise InputError(
            f"{source}: [[video.markers]]: only {int(found.sum())} of {n} markers found in the first frame "
            f"(at least four needed; not found: {missing})"
        )
    # a marker not found at the start is left out for the whole video
    keep = found
    return MarkerSet(world[keep], pixel[keep].copy(), pixel[keep].copy(), radius[keep])


def fit_homography(pixel: np.ndarray, world: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Least-squares homography pixel -> wall metres from the markers found, with RMS reprojection error (px, m).

    Returns a NaN matrix and NaN errors when fewer than four markers are available.
    """
    ok = np.isfinite(pixel[:, 0])
    if ok.sum() < 4:
        return np.full((3, 3), np.nan), np.nan, np.nan
    src, dst = pixel[ok].astype(np.float64), world[ok].astype(np.float64)
    H, _ = cv2.findHomography(src, dst, 0)
    if H is None or not np.all(np.isfinite(H)):
        return np.full((3, 3), np.nan), np.nan, np.nan
    err_m = np.sqrt(np.mean(np.sum((apply(H, src) - dst) ** 2, axis=1)))
    err_px = np.sqrt(np.mean(np.sum((apply(np.linalg.inv(H), dst) - src) ** 2, axis=1)))
    return H, float(err_px), float(err_m)


def apply(H: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Map (n, 2) points through a 3x3 homography."""
    pts = np.asarray(pts, dtype=np.float64)
    if len(pts) == 0:
        return pts.reshape(0, 2)
    return cv2.perspectiveTransform(pts.reshape(-1, 1, 2), H).reshape(-1, 2)
