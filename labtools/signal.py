"""Pure signal functions on arrays sampled at ``fs`` (Hz), time along the last axis.

Detrend, baseline correction over a pre-event window, zero-phase Butterworth filters (second-order
sections run forward and backward with mirror padding, like ``scipy.signal.sosfiltfilt(padtype="even")``),
integration of acceleration with drift control, and default filter corners from the test's motion.
"""
from __future__ import annotations

import math

import numba
import numpy as np
import scipy.signal
from numba import prange

# the kernels' fastmath flags (those they were always built with: results stay bit for bit the same);
# no "nnan"/"ninf", so NaN and inf keep their IEEE meaning and isfinite checks are not optimised away
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
DEFAULT_ORDER = 4


def _as_2d(x) -> tuple[np.ndarray, tuple[int, ...]]:
    """C-contiguous float64 (or float32, kept) (channels, samples) view of ``x`` and its original shape."""
    a = as_floats(x)
    if a.ndim == 0:
        raise ValueError("signal must have at least one axis (time)")
    shape = a.shape
    return np.ascontiguousarray(a.reshape(-1, shape[-1])), shape


def _check_fs(fs: float) -> float:
    fs = float(fs)
    if not math.isfinite(fs) or fs <= 0:
        raise ValueError(f"sampling rate must be positive, got {fs}")
    return fs


def detrend(x, kind: str = "linear") -> np.ndarray:
    """Remove the least-squares line (``kind="linear"``) or the mean (``"constant"``) of each channel."""
    if kind not in ("linear", "constant"):
        raise ValueError(f"detrend kind must be 'linear' or 'constant', got {kind!r}")
    return scipy.signal.detrend(np.asarray(x, dtype=np.float64), axis=-1, type=kind)


def window_slice(n: int, fs: float, start_s: float, end_s: float) -> slice:
    """Samples i with start_s <= i/fs < end_s (times counted from the first sample), at least one."""
    fs = _check_fs(fs)
    i0 = min(max(int(math.ceil(start_s * fs - 1e-9)), 0), n - 1)
    i1 = min(max(int(math.ceil(end_s * fs - 1e-9)), i0 + 1), n)
    return slice(i0, i1)


def as_floats(x) -> np.ndarray:
    """``x`` as a float32 or float64 array (others to float64), without a copy when it is one already."""
    a = np.asarray(x)
    return a if a.dtype in (np.float32, np.float64) else a.astype(np.float64)


def window_mean(x, fs: float, start_s: float, end_s: float) -> np.ndarray:
    """Mean (float64) of each channel over the window [start_s, end_s) (NaN samples ignored)."""
    a = np.asarray(x)
    return np.nanmean(np.asarray(a[..., window_slice(a.shape[-1], fs, start_s, end_s)], dtype=np.float64), axis=-1)


def baseline_correct(x, fs: float, end_s: float, start_s: float = 0.0, out: np.ndarray | None = None) -> np.ndarray:
    """Subtract each channel's mean over the pre-event window [start_s, end_s); ``out`` to write in place.

    float32 records give float32 (the means and the subtraction are float64)."""
    a = as_floats(x)
    return np.subtract(a, window_mean(a, fs, start_s, end_s)[..., None], out=out)


def butterworth_sos(fs: float, highpass_hz: float | None = None, lowpass_hz: float | None = None,
                    order: int = DEFAULT_ORDER) -> np.ndarray:
    """Butterworth second-order sections: band-pass, high-pass or low-pass from whichever corners are given."""
    fs = _check_fs(fs)
    nyq = fs / 2
    for name, f in (("highpass_hz", highpass_hz), ("lowpass_hz", lowpass_hz)):
        if f is not None and not (0 < f < nyq):
            raise ValueError(f"{name} = {f} must lie between 0 and the Nyquist frequency {nyq} Hz")
    if highpass_hz is not None and lowpass_hz is not None:
        if highpass_hz >= lowpass_hz:
            raise ValueError(f"highpass_hz = {highpass_hz} must be below lowpass_hz = {lowpass_hz}")
        return scipy.signal.butter(order, [highpass_hz, lowpass_hz], "bandpass", fs=fs, output="sos")
    if highpass_hz is not None:
        return scipy.signal.butter(order, highpass_hz, "highpass", fs=fs, output="sos")
    if lowpass_hz is not None:
        return scipy.signal.butter(order, lowpass_hz, "lowpass", fs=fs, output="sos")
    raise ValueError("give highpass_hz, lowpass_hz or both")


def default_padlen(fs: float, highpass_hz: float | None, lowpass_hz: float | None) -> int:
    """Padding of three periods of the lowest corner: long enough for the filter's start-up to fade."""
    f = min(c for c in (highpass_hz, lowpass_hz) if c is not None)
    return int(math.ceil(3.0 * fs / f))


def zero_phase_filter(x, fs: float, highpass_hz: float | None = None, lowpass_hz: float | None = None,
                      order: int = DEFAULT_ORDER, padlen: int | None = None) -> np.ndarray:
    """Zero-phase Butterworth filter (forward-backward, squared magnitude) of every channel alike."""
    sos, zi = _sections(butterworth_sos(fs, highpass_hz, lowpass_hz, order))
    a, shape = _as_2d(x)
    if padlen is None:
        padlen = default_padlen(fs, highpass_hz, lowpass_hz)
    padlen = int(min(max(padlen, 0), a.shape[1] - 1))
    out = np.empty_like(a)
    _sosfiltfilt(a, sos, zi, padlen, out)
    return out.reshape(shape)


SWEEP = 4  # second-order sections run in one pass over a record (their states stay in registers)


def _sections(sos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sos, zi) padded with pass-through sections to a multiple of SWEEP; zi = scipy's sosfilt_zi."""
    zi = scipy.signal.sosfilt_zi(sos)
    extra = (-len(sos)) % SWEEP
    ident = np.tile([1.0, 0.0, 0.0, 1.0, 0.0, 0.0], (extra, 1))
    return np.ascontiguousarray(np.vstack([sos, ident])), np.ascontiguousarray(np.vstack([zi, np.zeros((extra, 2))]))


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _sweep(x, u, sos, zi, s0, fx, fu, reverse):
    """Sections s0 .. s0+3 in one causal pass (transposed direct form II) over two 1-D records x and u
    at once (two independent recursions keep the floating-point units busy), in place, from the
    steady state zi scaled by each cascade's first input sample ``fx``, ``fu``."""
    b00, b01, b02, a01, a02 = sos[s0, 0], sos[s0, 1], sos[s0, 2], sos[s0, 4], sos[s0, 5]
    b10, b11, b12, a11, a12 = sos[s0 + 1, 0], sos[s0 + 1, 1], sos[s0 + 1, 2], sos[s0 + 1, 4], sos[s0 + 1, 5]
    b20, b21, b22, a21, a22 = sos[s0 + 2, 0], sos[s0 + 2, 1], sos[s0 + 2, 2], sos[s0 + 2, 4], sos[s0 + 2, 5]
    b30, b31, b32, a31, a32 = sos[s0 + 3, 0], sos[s0 + 3, 1], sos[s0 + 3, 2], sos[s0 + 3, 4], sos[s0 + 3, 5]
    p0, q0, p1, q1 = zi[s0, 0] * fx, zi[s0, 1] * fx, zi[s0 + 1, 0] * fx, zi[s0 + 1, 1] * fx
    p2, q2, p3, q3 = zi[s0 + 2, 0] * fx, zi[s0 + 2, 1] * fx, zi[s0 + 3, 0] * fx, zi[s0 + 3, 1] * fx
    r0, t0, r1, t1 = zi[s0, 0] * fu, zi[s0, 1] * fu, zi[s0 + 1, 0] * fu, zi[s0 + 1, 1] * fu
    r2, t2, r3, t3 = zi[s0 + 2, 0] * fu, zi[s0 + 2, 1] * fu, zi[s0 + 3, 0] * fu, zi[s0 + 3, 1] * fu
    m = x.shape[0]
    i, step = (m - 1, -1) if reverse else (0, 1)
    for _ in range(m):
        v = x[i]
        w = u[i]
        y = b00 * v + p0
        z = b00 * w + r0
        p0 = b01 * v - a01 * y + q0
        r0 = b01 * w - a01 * z + t0
        q0 = b02 * v - a02 * y
        t0 = b02 * w - a02 * z
        v, w = y, z
        y = b10 * v + p1
        z = b10 * w + r1
        p1 = b11 * v - a11 * y + q1
        r1 = b11 * w - a11 * z + t1
        q1 = b12 * v - a12 * y
        t1 = b12 * w - a12 * z
        v, w = y, z
        y = b20 * v + p2
        z = b20 * w + r2
        p2 = b21 * v - a21 * y + q2
        r2 = b21 * w - a21 * z + t2
        q2 = b22 * v - a22 * y
        t2 = b22 * w - a22 * z
        v, w = y, z
        y = b30 * v + p3
        z = b30 * w + r3
        p3 = b31 * v - a31 * y + q3
        r3 = b31 * w - a31 * z + t3
        q3 = b32 * v - a32 * y
        t3 = b32 * w - a32 * z
        x[i] = y
        u[i] = z
        i += step


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _filtfilt_pair(x, u, padlen, sos, zi):
    """Forward and backward passes of all sections over the rows x and u, whose middles
    [padlen:-padlen] are the records: padded first by even (mirror) extension, which keeps the local
    mean of an oscillating record, where the odd extension of scipy's default puts a step of twice
    the end value's offset."""
    m = x.shape[0]
    n = m - 2 * padlen
    for row in (x, u):
        for i in range(padlen):
            row[i] = row[2 * padlen - i]
            row[n + padlen + i] = row[n + padlen - 2 - i]
    for reverse in (False, True):
        k = m - 1 if reverse else 0
        fx, fu = x[k], u[k]
        for s0 in range(0, sos.shape[0], SWEEP):
            _sweep(x, u, sos, zi, s0, fx, fu, reverse)


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _load_row(src, row, padlen, demean):
    """src into the middle of row, optionally less its mean; in float64 (a float32 record's samples
    widened explicitly, as the compiled kernel does anyway, so plain Python gives the same rows)."""
    n = src.shape[0]
    mean = 0.0
    if demean:
        for i in range(n):
            mean += float(src[i])
        mean /= n
    for i in range(n):
        row[padlen + i] = float(src[i]) - mean


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _cumtrapz_row(row, padlen, dt):
    """Running trapezoid integral of row's middle part, in place, zero at its first sample."""
    n = row.shape[0] - 2 * padlen
    prev = row[padlen]
    acc = 0.0
    row[padlen] = 0.0
    for i in range(1, n):
        cur = row[padlen + i]
        acc += 0.5 * dt * (prev + cur)
        prev = cur
        row[padlen + i] = acc


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH, parallel=True)
def _emit(ext, padlen, g0, w, project, out):
    """ext's rows (channels g0, g0+1, ...) into out: copied to out's rows g0.., or with ``project``
    added as w[:, g0..] @ rows (out (m, samples)), in cache-sized blocks."""
    n = out.shape[1]
    nk = ext.shape[0]
    block = 4096
    for b in prange((n + block - 1) // block):
        i0 = b * block
        i1 = min(n, i0 + block)
        if not project:
            for k in range(nk):
                out[g0 + k, i0:i1] = ext[k, padlen + i0:padlen + i1]
            continue
        for j in range(out.shape[0]):
            for k in range(nk):
                wjk = w[j, g0 + k]
                if wjk != 0.0:
                    out[j, i0:i1] += wjk * ext[k, padlen + i0:padlen + i1]


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
def _load_pair(x, rows, first, count, ext, k, padlen, demean):
    """Channels first+k and first+k+1 (the last one again past ``count``) of x's rows ``rows`` into
    ext rows k and k+1."""
    for j in (k, k + 1):
        _load_row(x[rows[first + min(j, count - 1)]], ext[j], padlen, demean)


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH, parallel=True)
def _sosfiltfilt(x, sos, zi, padlen, out):
    """Zero-phase filtering of each row of x, as scipy's sosfiltfilt with padtype="even"."""
    nch = x.shape[0]
    ext = np.empty((nch + nch % 2, x.shape[1] + 2 * padlen))
    rows = np.arange(nch)
    for q in prange(ext.shape[0] // 2):
        _load_pair(x, rows, 0, nch, ext, 2 * q, padlen, False)
        _filtfilt_pair(ext[2 * q], ext[2 * q + 1], padlen, sos, zi)
    _emit(ext[:nch], padlen, 0, np.empty((0, 0)), False, out)


@numba.njit(cache=True, nogil=True, fastmath=FASTMATH, parallel=True)
def _integrate(x, rows, sos, zi, sos_hp, zi_hp, padlen, dt, w_a, w_d, project, out_a, out_v, out_d, group):
    """Band-pass, integrate, high-pass, integrate, high-pass rows ``rows`` of x, ``group`` (even)
    channels at a time, two to a thread, one buffer row each (out_v empty: velocity not kept). With
    ``project``, out_a += w_a @ acceleration and out_d += w_d @ displacement: neither is stored."""
    nch = rows.shape[0]
    ext = np.empty((min(group, nch + nch % 2), x.shape[1] + 2 * padlen))
    for g0 in range(0, nch, group):
        count = min(nch, g0 + group) - g0
        pairs = (count + 1) // 2
        for q in prange(pairs):
            _load_pair(x, rows, g0, count, ext, 2 * q, padlen, True)
            _filtfilt_pair(ext[2 * q], ext[2 * q + 1], padlen, sos, zi)
        _emit(ext[:count], padlen, g0, w_a, project, out_a)
        for q in prange(pairs):
            _cumtrapz_row(ext[2 * q], padlen, dt)
            _cumtrapz_row(ext[2 * q + 1], padlen, dt)
            _filtfilt_pair(ext[2 * q], ext[2 * q + 1], padlen, sos_hp, zi_hp)
        if out_v.shape[1] == out_a.shape[1]:
            _emit(ext[:count], padlen, g0, w_a, False, out_v)
        for q in prange(pairs):
            _cumtrapz_row(ext[2 * q], padlen, dt)
            _cumtrapz_row(ext[2 * q + 1], padlen, dt)
            _filtfilt_pair(ext[2 * q], ext[2 * q + 1], padlen, sos_hp, zi_hp)
        _emit(ext[:count], padlen, g0, w_d, project, out_d)


def integrate_acceleration(acc, fs: float, highpass_hz: float, lowpass_hz: float | None = None,
                           order: int = DEFAULT_ORDER, padlen: int | None = None, keep_velocity: bool = True,
                           rows=None, weights=None, out_dtype=np.float64):
    """Velocity and displacement from acceleration: band-pass, integrate, high-pass, integrate, high-pass.

    The zero-phase high-pass after each integration removes the drift that unknown initial values
    and noise (growing as 1/f^2 per integration below the high-pass corner) would cause; integration
    adds nothing above the low-pass corner, so the low-pass is applied once. Every channel gets the
    same filters, so differences between channels (strain) carry no filter artefact.
    ``acc`` is (time,) or (channels, time); ``rows`` picks channels of a 2-D ``acc`` without copying.
    Returns (filtered acceleration, velocity, displacement); velocity is None unless ``keep_velocity``.
    ``weights`` = (W_a, W_d), matrices over the channels: returns (W_a @ filtered acceleration, None,
    W_d @ displacement) instead, summed channel by channel (e.g. stress and strain of an array);
    ``out_dtype`` (float64 or float32) is the outputs' type, the filters run in float64 either way.
    """
    if highpass_hz is None:
        raise ValueError("integrating acceleration needs a high-pass corner (highpass_hz)")
    fs = _check_fs(fs)
    sos, zi = _sections(butterworth_sos(fs, highpass_hz, lowpass_hz, order))
    sos_hp, zi_hp = _sections(butterworth_sos(fs, highpass_hz, None, order))
    a, shape = _as_2d(acc)
    if rows is None:
        rows = np.arange(a.shape[0])
    else:
        rows = np.asarray(rows, dtype=np.int64)
        if a.ndim != 2 or len(shape) != 2 or rows.size == 0 or rows.min() < 0 or rows.max() >= a.shape[0]:
            raise ValueError("rows must index channels of a (channels, time) array")
        shape = (rows.size, shape[1])
    if padlen is None:
        padlen = default_padlen(fs, highpass_hz, lowpass_hz)
    padlen = int(min(max(padlen, 0), a.shape[1] - 1))
    group = 2 * numba.get_num_threads()  # channels filtered at a time: a pair per thread
    if weights is not None:
        w_a, w_d = (np.ascontiguousarray(w, dtype=np.float64) for w in weights)
        if w_a.ndim != 2 or w_d.ndim != 2 or w_a.shape[1] != rows.size or w_d.shape[1] != rows.size:
            raise ValueError(f"weights must be two matrices with {rows.size} columns (one per channel)")
        out_a, out_d = np.zeros((w_a.shape[0], a.shape[1]), out_dtype), np.zeros((w_d.shape[0], a.shape[1]), out_dtype)
        _integrate(a, rows, sos, zi, sos_hp, zi_hp, padlen, 1.0 / fs, w_a, w_d, True, out_a, np.empty((0, 0)),
                   out_d, group)
        return out_a, None, out_d
    out_a, out_d = np.empty((rows.size, a.shape[1]), out_dtype), np.empty((rows.size, a.shape[1]), out_dtype)
    out_v = np.empty_like(out_a) if keep_velocity else np.empty((rows.size, 0), out_dtype)
    none = np.empty((0, 0))
    _integrate(a, rows, sos, zi, sos_hp, zi_hp, padlen, 1.0 / fs, none, none, False, out_a, out_v, out_d, group)
    return out_a.reshape(shape), (out_v.reshape(shape) if keep_velocity else None), out_d.reshape(shape)


def corners_harmonic(frequency_hz: float, fs: float, below: float = 4.0, above: float = 10.0):
    """Default (high-pass, low-pass) corners for a harmonic test: f/below and min(above*f, 0.4 fs)."""
    fs = _check_fs(fs)
    if frequency_hz <= 0:
        raise ValueError(f"frequency must be positive, got {frequency_hz}")
    hp = frequency_hz / below
    lp = above * frequency_hz
    return hp, (lp if lp < 0.4 * fs else None)


def corners_from_spectrum(acc, fs: float, snr_min: float = 10.0, noise_window_s: float | None = None):
    """Default (high-pass, low-pass) corners for a recorded motion, from its spectrum and noise floor.

    The noise floor is the Welch spectrum of the quietest window (lowest RMS, all channels pooled),
    the signal spectrum that of the whole record; the pass band is the contiguous band around the
    spectral peak where signal/noise power stays above ``snr_min``. Below it, double integration
    would let noise grow as 1/f^4 into the displacements.
    """
    fs = _check_fs(fs)
    a, _ = _as_2d(acc)
    a = a[np.all(np.isfinite(a), axis=1)]
    if a.shape[0] == 0:
        raise ValueError("no finite acceleration channel to choose filter corners from")
    n = a.shape[1]
    a = a - a.mean(axis=1, keepdims=True)
    win = int(round((noise_window_s or max(n / fs / 20.0, 4.0 / fs * 64)) * fs))
    win = max(min(win, n // 4), 16)
    nwin = n // win
    rms = np.sqrt((a[:, : nwin * win].reshape(a.shape[0], nwin, win) ** 2).mean(axis=(0, 2)))
    quiet = int(np.argmin(rms))
    noise = a[:, quiet * win:(quiet + 1) * win]
    f, p_sig = scipy.signal.welch(a, fs=fs, nperseg=win, axis=-1)
    _, p_noise = scipy.signal.welch(noise, fs=fs, nperseg=win, axis=-1)
    p_sig = p_sig.mean(axis=0)
    p_noise = np.maximum(p_noise.mean(axis=0), np.finfo(float).tiny)
    ok = p_sig >= snr_min * p_noise
    ok[0] = False  # the DC bin is never signal
    peak = int(np.argmax(np.where(f > 0, p_sig, 0.0)))
    if not ok[peak]:
        raise ValueError("the acceleration record has no band above its noise floor: give the corners")
    lo = peak
    while lo > 1 and ok[lo - 1]:
        lo -= 1
    hi = peak
    while hi < len(f) - 1 and ok[hi + 1]:
        hi += 1
    hp = max(f[lo] - 0.5 * (f[1] - f[0]), f[1] / 2)
    lp = f[hi] + 0.5 * (f[1] - f[0])
    return float(hp), (float(lp) if lp < 0.4 * fs else None)
