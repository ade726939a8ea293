"""Coloured lines: HSV segmentation, clean-up and a sub-pixel centreline, followed from frame to frame.

A vertical line is measured per image row (its centre column), a horizontal one per column (its
centre row). The HSV mask (opened along the line to remove specks) finds, in each row, the run
nearest the predicted centre; the centre is then the mean position weighted by each pixel's
coverage, its BGR colour projected on the line-minus-background colour (linear in partial-pixel
coverage, blur and chroma subsampling, so the result is sub-pixel and unbiased). Rows hidden by a
crossing line (whose colour the HSV range excludes) or rejected as outliers are filled by
interpolation. After the first frame only a band around the predicted centreline is processed.
"""
from __future__ import annotations

import cv2
import numba
import numpy as np
from scipy.ndimage import median_filter

from data_schemas.errors import InputError
from data_schemas.video import Line
from labtools.tracking import camera

# the kernels' fastmath flags (those they were always built with: results stay bit for bit the same);
# no "nnan"/"ninf", so NaN and inf keep their IEEE meaning and isfinite checks are not optimised away
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
OPEN_PX = 5  # length (along the line) of the opening that removes specks of the line's colour
EDGE_PX = 3  # pixels either side of a mask run that take part in the weighted centre (blur, chroma)
MEDIAN_PX = 31  # rows of the running median a row's centre must stay close to (longer than a speck)
SMOOTH_PX = 15  # rows of the local straight-line fit that averages texture noise along the line


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _runs(mask, pred, half_w, min_run):
    """Per row: the mask run [a, b) nearest pred[i] within half_w (a = b = -1 if none)."""
    n, m = mask.shape
    ra = np.full(n, -1, np.int64)
    rb = np.full(n, -1, np.int64)
    for i in range(n):
        p = pred[i]
        if not np.isfinite(p):
            continue
        j0 = max(int(np.floor(p - half_w)), 0)
        j1 = min(int(np.ceil(p + half_w)) + 1, m)
        best_d = 1e30
        j = j0
        while j < j1:
            if mask[i, j] != 0:
                a = j
                while j < j1 and mask[i, j] != 0:
                    j += 1
                b = j
                while a > 0 and mask[i, a - 1] != 0:  # a run cut by the window edge: take all of it
                    a -= 1
                while b < m and mask[i, b] != 0:
                    b += 1
                if b - a >= min_run:
                    d = abs(0.5 * (a + b - 1) - p)
                    if d < best_d:
                        best_d, ra[i], rb[i] = d, a, b
            else:
                j += 1
    return ra, rb


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _centres(bgr, ra, rb, edge):
    """Coverage-weighted centre of each row's run (NaN where none): line and background colours from the runs."""
    n, m = bgr.shape[0], bgr.shape[1]
    line = np.zeros(3)
    back = np.zeros(3)
    nl = 0.0
    nb = 0.0
    for i in range(n):
        a, b = ra[i], rb[i]
        if a < 0:
            continue
        lo, hi = (a + 1, b - 1) if b - a > 2 else (a, b)
        for j in range(lo, hi):
            for c in range(3):
                line[c] += bgr[i, j, c]
            nl += 1.0
        for j in range(a - 2 * edge, a - edge):
            if 0 <= j < m:
                for c in range(3):
                    back[c] += bgr[i, j, c]
                nb += 1.0
        for j in range(b + edge, b + 2 * edge):
            if 0 <= j < m:
                for c in range(3):
                    back[c] += bgr[i, j, c]
                nb += 1.0
    centre = np.full(n, np.nan)
    if nl == 0.0 or nb == 0.0:
        return centre
    d = line / nl - back / nb
    dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    if dd < 1e-6:
        return centre
    bg = back / nb
    for i in range(n):
        a, b = ra[i], rb[i]
        if a < 0:
            continue
        sw = 0.0
        sx = 0.0
        for j in range(max(a - edge, 0), min(b + edge, m)):
            cov = ((bgr[i, j, 0] - bg[0]) * d[0] + (bgr[i, j, 1] - bg[1]) * d[1] + (bgr[i, j, 2] - bg[2]) * d[2]) / dd
            cov = min(max(cov, 0.0), 1.0)
            sw += cov
            sx += cov * j
        if sw > 0.0:
            centre[i] = sx / sw
    return centre


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _local_linear(y, k):
    """Kernel of ``local_linear``: running sums of a least-squares straight line over a window of 2k+1."""
    n = len(y)
    out = np.empty(n)
    for i in range(n):
        lo, hi = max(i - k, 0), min(i + k + 1, n)
        s0 = s1 = s2 = sy = sxy = 0.0
        for j in range(lo, hi):
            x = j - i
            s0 += 1.0
            s1 += x
            s2 += x * x
            sy += y[j]
            sxy += x * y[j]
        det = s0 * s2 - s1 * s1
        slope = (s0 * sxy - s1 * sy) / det if det > 0 else 0.0
        out[i] = (sy - slope * s1) / s0
    return out


def local_linear(y: np.ndarray, k: int) -> np.ndarray:
    """Value at each sample of the least-squares straight line through the samples within k of it (ends: shorter windows)."""
    return _local_linear(np.ascontiguousarray(y, dtype=np.float64), int(k))


def colour_mask(hsv: np.ndarray, line: Line) -> np.ndarray:
    """Binary mask (0/255) of the line's HSV range; a range with hsv_min h > hsv_max h wraps round red."""
    lo, hi = np.array(line.colour.hsv_min, np.uint8), np.array(line.colour.hsv_max, np.uint8)
    if lo[0] <= hi[0]:
        mask = cv2.inRange(hsv, lo, hi)
    else:
        mask = cv2.inRange(hsv, lo, np.array([179, hi[1], hi[2]], np.uint8))
        mask |= cv2.inRange(hsv, np.array([0, lo[1], lo[2]], np.uint8), hi)
    return mask


def _extent(valid: np.ndarray, max_gap: int) -> tuple[int, int] | None:
    """The longest cluster of valid rows whose gaps are at most max_gap rows: (first, last) or None."""
    idx = np.flatnonzero(valid)
    if len(idx) == 0:
        return None
    cuts = np.flatnonzero(np.diff(idx) > max_gap)
    starts = np.r_[0, cuts + 1]
    ends = np.r_[cuts, len(idx) - 1]
    k = int(np.argmax(ends - starts))
    return int(idx[starts[k]]), int(idx[ends[k]])


class LineTracker:
    """Follows one declared line; its state is the last centreline in wall metres (so camera motion is undone)."""

    def __init__(self, line: Line, source: str):
        self.line = line
        self.vertical = line.orientation == "vertical"
        self.source = source
        self.kernel = np.ones((OPEN_PX, 1) if self.vertical else (1, OPEN_PX), np.uint8)
        self.width = 0.0
        self.world = np.zeros((0, 2))  # last centreline, wall metres, ordered along the line
        self.image = np.zeros((0, 2))  # last centreline, pixels (u, v), ordered along the line
        self.n_valid = 0
        self.lost = False

    # -- helpers on the (along, across) view: along = rows for a vertical line, columns for a horizontal one
    def _view(self, bgr: np.ndarray, mask: np.ndarray):
        if self.vertical:
            return bgr, mask
        return bgr.transpose(1, 0, 2), mask.T

    def _uv(self, along: np.ndarray, across: np.ndarray) -> np.ndarray:
        return np.column_stack([across, along] if self.vertical else [along, across])

    def _measure(self, bgr, mask, pred, half_w):
        """Centre per row of the view, outliers removed: (centre, run length, valid)."""
        img, mk = self._view(bgr, mask)
        ra, rb = _runs(mk, pred, float(half_w), 2)
        centre = _centres(img, ra, rb, EDGE_PX)
        count = (rb - ra).astype(np.float64)
        valid = np.isfinite(centre)
        if self.width > 0:
            valid &= (count >= max(2.0, 0.5 * self.width)) & (count <= 1.6 * self.width + 2.0)
        if valid.sum() >= 5:
            filled = np.interp(np.arange(len(centre)), np.flatnonzero(valid), centre[valid])
            smooth = median_filter(filled, size=MEDIAN_PX, mode="nearest")
            usual = median_filter(np.interp(np.arange(len(count)), np.flatnonzero(valid), count[valid]),
                                  size=MEDIAN_PX, mode="nearest")
            # a row off the running median, or wider than its neighbours (a speck of the same colour
            # touching the line), is an outlier; so are the two rows either side of it
            bad = valid & ((np.abs(centre - smooth) > max(0.75, 0.2 * self.width)) | (count > usual + 2.0))
            valid &= np.convolve(bad, np.ones(5), mode="same") == 0
        return centre, count, valid

    def _accept(self, centre, valid, along0, across0, H) -> bool:
        """Keep the centreline (filled across gaps) in pixels and metres; False if too little of the line is seen."""
        span = _extent(valid, max_gap=max(25, int(6 * self.width)))
        if span is None:
            return False
        a, b = span
        idx = np.arange(a, b + 1)
        ok = valid[a : b + 1]
        if ok.sum() < 5 or (self.n_valid and ok.sum() < 0.3 * self.n_valid):
            return False
        across = np.interp(idx, idx[ok], centre[a : b + 1][ok])
        if len(across) > SMOOTH_PX:  # a line is smooth over a few pixels: average the per-row texture noise
            across = local_linear(across, SMOOTH_PX // 2)
        across = across + across0
        self.image = self._uv(idx + along0, across)
        self.world = camera.apply(H, self.image)
        self.n_valid = int(ok.sum())
        return True

    def start(self, frame: np.ndarray, hsv: np.ndarray, H: np.ndarray, near_px: np.ndarray | None) -> None:
        """Find the line in the first frame (BGR and its HSV); near_px (pixel of a point on it) picks among candidates."""
        name = f"{self.source}: [[video.lines]] {self.line.id!r}"
        mask = colour_mask(hsv, self.line)
        if not mask.any():
            raise InputError(f"{name}: colour range matches no pixel in the first frame")
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self.kernel)
        n_lab, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        along_len = stats[1:, cv2.CC_STAT_HEIGHT if self.vertical else cv2.CC_STAT_WIDTH]
        across_len = stats[1:, cv2.CC_STAT_WIDTH if self.vertical else cv2.CC_STAT_HEIGHT]
        cand = np.flatnonzero((along_len >= 15) & (along_len >= 2 * across_len)) + 1
        if len(cand) == 0:
            raise InputError(f"{name}: colour range matches no {self.line.orientation} line in the first frame")
        if near_px is not None:
            x, y, w, h = (stats[cand, k] for k in (0, 1, 2, 3))
            dx = np.maximum(np.maximum(x - near_px[0], near_px[0] - (x + w)), 0)
            dy = np.maximum(np.maximum(y - near_px[1], near_px[1] - (y + h)), 0)
            seed = cand[np.lexsort((-stats[cand, cv2.CC_STAT_AREA], np.hypot(dx, dy)))[0]]
        else:
            seed = cand[np.argmax(stats[cand, cv2.CC_STAT_AREA])]
        ys, xs = np.nonzero(labels == seed)
        along, across = (ys, xs) if self.vertical else (xs, ys)
        est_width = len(ys) / max(np.ptp(along) + 1, 1)
        fit = np.polyfit(along, across, 1) if np.ptp(along) > 0 else np.array([0.0, across.mean()])
        n_along = mask.shape[0] if self.vertical else mask.shape[1]
        pred = np.polyval(fit, np.arange(n_along, dtype=np.float64))
        centre, count, valid = self._measure(frame, mask, pred, max(3 * est_width, 12.0))
        self.width = float(np.median(count[valid])) if valid.sum() >= 5 else float(est_width)
        valid &= (count >= max(2.0, 0.5 * self.width)) & (count <= 1.6 * self.width + 2.0)
        if not self._accept(centre, valid, 0, 0.0, H):
            raise InputError(f"{name}: no continuous {self.line.orientation} line of that colour in the first frame")
        # second pass around the first centreline, in the normal search band
        pred = np.full(n_along, np.nan)
        a0 = int(round(self._along(self.image)[0]))
        pred[a0 : a0 + len(self.image)] = self._across(self.image)
        centre, _, valid = self._measure(frame, mask, pred, self.half_w)
        self.n_valid = 0
        if not self._accept(centre, valid, 0, 0.0, H):
            raise InputError(f"{name}: no continuous {self.line.orientation} line of that colour in the first frame")

    @property
    def half_w(self) -> float:
        """Half-width of the search band around the predicted centre, px."""
        return 1.5 * self.width + 4.0

    def _along(self, uv):
        return uv[:, 1] if self.vertical else uv[:, 0]

    def _across(self, uv):
        return uv[:, 0] if self.vertical else uv[:, 1]

    def update(self, frame: np.ndarray, H: np.ndarray) -> bool:
        """Measure the line in a new frame (BGR) whose pixel -> wall homography is H; False if lost this frame."""
        if not np.all(np.isfinite(H)) or len(self.world) == 0:
            self.lost = True
            return False
        uv = camera.apply(np.linalg.inv(H), self.world)  # last centreline, seen from the current camera
        along, across = self._along(uv), self._across(uv)
        order = np.argsort(along)
        along, across = along[order], across[order]
        hgt, wid = frame.shape[:2]
        n_along = hgt if self.vertical else wid
        n_across = wid if self.vertical else hgt
        margin = 6
        g0 = max(int(np.floor(along[0])) - margin, 0)
        g1 = min(int(np.ceil(along[-1])) + margin + 1, n_along)
        if g1 - g0 < 5:
            self.lost = True
            return False
        grid = np.arange(g0, g1, dtype=np.float64)
        pred = np.interp(grid, along, across)
        pad = self.half_w + 3.0
        c0 = max(int(np.floor(pred.min() - pad)), 0)
        c1 = min(int(np.ceil(pred.max() + pad)) + 1, n_across)
        if c1 - c0 < 3:
            self.lost = True
            return False
        roi = frame[g0:g1, c0:c1] if self.vertical else frame[c0:c1, g0:g1]
        hsv = cv2.cvtColor(roi, cv2.COLOR_BGR2HSV)
        mask = cv2.morphologyEx(colour_mask(hsv, self.line), cv2.MORPH_OPEN, self.kernel)
        centre, _, valid = self._measure(roi, mask, pred - c0, self.half_w)
        ok = self._accept(centre, valid, g0, float(c0), H)
        self.lost = not ok
        return ok
