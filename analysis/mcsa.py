"""Motor current signature analysis (MCSA) as practitioners do it: the sidebands of the supply line in the
stator current's spectrum, in dB relative to the line.

Physics (Bloedt, Granjon, Raison & Rostaing, "Models for bearing damage detection in induction motors
using stator current monitoring", IEEE Trans. Ind. Electron. 55(4), 2008): a load torque that oscillates
at a shaft frequency ``f_p`` modulates the rotor speed and so the phase of the stator current, which puts
sidebands at ``f_s +- k f_p`` around the supply frequency ``f_s``; a cracked pinion tooth, meshing once per
pinion revolution, is such a torque oscillation. Practice (Benbouzid, "A review of induction motors
signature analysis as a medium for faults detection", IEEE Trans. Ind. Electron. 47(5), 2000; Thomson &
Fenger, "Current signature analysis to detect induction motor faults", IEEE Ind. Appl. Mag. 7(4), 2001):
a long record (frequency resolution ``1 / T`` well below ``f_p``), a window, the amplitude spectrum, and
each sideband's level read in dB below the supply component (dBc).

Amplitudes (Harris, "On the use of windows for harmonic analysis with the discrete Fourier transform",
Proc. IEEE 66(1), 1978): with window ``w`` of ``N`` points, a sinusoid of amplitude ``A`` puts
``(A/2)^2 N sum(w^2)`` of energy into the bins of its main lobe (Parseval on the window's transform), so
``A = 2 sqrt(sum_lobe |X_k|^2 / (N sum w^2))``. Summing the lobe makes the reading independent of where
the frequency falls between bins (no scalloping loss), for any window. Where noise dominates a lobe, the
same sum reads the noise in the lobe's bandwidth, i.e. what a practitioner sees at that frequency; the
local floor is given beside it (the median level of the bins around the sideband outside the lobes).

Windows (Harris 1978): ``"hann"`` (main lobe +-2 bins, sidelobes falling 60 dB per decade: the
practitioners' default), ``"flattop"`` (scipy's 5-term flat top, +-5 bins), and ``"chebwin"``
(Dolph-Chebyshev, sidelobes 200 dB down, +-8 bins at N >= 4096): the leakage of a 5.8 A line 25 Hz away
must stay below sidebands of 1e-7 A (-155 dBc) in noise-free simulations, which only the last one does.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.signal import get_window

__all__ = ["WINDOWS", "line_amplitudes", "sideband_levels", "remove_line", "min_record_s"]

#: window -> (scipy window spec, main-lobe half-width in bins summed for an amplitude)
WINDOWS = {"hann": ("hann", 2), "flattop": ("flattop", 5), "chebwin": (("chebwin", 200), 8)}


def _check(x, fs, window):
    a = np.asarray(x)
    if a.ndim != 1 or a.size < 64:
        raise ValueError(f"x must be a 1-D record of at least 64 samples (got shape {a.shape})")
    if not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a) or not np.all(np.isfinite(a)):
        raise ValueError("x must be finite real numbers")
    if not (np.isscalar(fs) and np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a finite number > 0 Hz (got {fs!r})")
    if window not in WINDOWS:
        raise ValueError(f"window = {window!r}; allowed {sorted(WINDOWS)}")
    return np.asarray(a, dtype=float), float(fs)


@lru_cache(maxsize=8)
def _window(spec, n: int) -> np.ndarray:
    """The window ``spec`` of ``n`` points, computed once per size (a 200 dB Dolph-Chebyshev window of
    800,000 points costs an FFT of its own, 0.4 s, as much as the spectrum it weights); read-only."""
    w = get_window(spec, n, fftbins=True)
    w.setflags(write=False)
    return w


def _spectrum(a, window):
    spec, _ = WINDOWS[window]
    w = _window(spec, a.size)
    X = np.fft.rfft((a - a.mean()) * w)
    return np.abs(X) ** 2, a.size * np.sum(w * w)


def line_amplitudes(x, fs, freqs_hz, *, window="hann"):
    """Amplitudes (units of ``x``, peak) of the sinusoids at ``freqs_hz`` in the record ``x`` sampled at
    ``fs`` Hz: the energy of each frequency's main lobe (module docstring), and the local noise floor
    there (the same lobe-sum scale, from the median bin energy within +-20 lobe widths outside the
    lobes of ``freqs_hz``). Returns ``(amplitudes, floors)``, arrays like ``freqs_hz``."""
    a, fs = _check(x, fs, window)
    f = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    df = fs / a.size
    half = WINDOWS[window][1]
    if np.any(~np.isfinite(f)) or np.any(f < (half + 1) * df) or np.any(f > fs / 2 - (half + 1) * df):
        raise ValueError(f"freqs_hz {f.tolist()} must lie within ({(half + 1) * df:g}, {fs / 2 - (half + 1) * df:g}) "
                         f"Hz for this record ({a.size} samples at {fs:g} Hz, window {window!r})")
    P, norm = _spectrum(a, window)
    centre = np.rint(f / df).astype(int)
    amp = np.array([2 * np.sqrt(P[c - half:c + half + 1].sum() / norm) for c in centre])
    lobes = np.zeros(P.size, dtype=bool)
    for c in centre:
        lobes[max(c - half, 0):c + half + 1] = True
    floors = []
    for c in centre:
        lo, hi = max(1, c - 20 * (2 * half + 1)), min(P.size, c + 20 * (2 * half + 1) + 1)
        near = P[lo:hi][~lobes[lo:hi]]
        floors.append(2 * np.sqrt(np.median(near) * (2 * half + 1) / norm) if near.size else np.nan)
    return amp, np.array(floors)


def min_record_s(shaft_freq_hz, window="hann") -> float:
    """Shortest record, s, whose resolution separates the sidebands ``f_p`` apart: three main lobes of the
    window (``3 (half-width + 1)`` bins) between neighbours."""
    if window not in WINDOWS:
        raise ValueError(f"window = {window!r}; allowed {sorted(WINDOWS)}")
    return 3 * (WINDOWS[window][1] + 1) / float(shaft_freq_hz)


def sideband_levels(current, fs, *, supply_freq_hz, shaft_freq_hz, k=(1, 2, 3), window="hann"):
    """The sidebands ``f_s +- k f_p`` of the supply line in a stator current record, in dB re the line.

    Parameters
    ----------
    current : array_like (N,)
        Stator current of one phase, A, uniformly sampled; a long record (resolution ``fs / N`` Hz,
        which must separate the sidebands: ``f_p >= 3 (half-width + 1) fs / N``).
    fs : float
        Sampling rate, Hz.
    supply_freq_hz : float
        Supply frequency ``f_s``, Hz (the inverter's or grid's, 50 Hz for the default motor).
    shaft_freq_hz : float
        Rotation frequency ``f_p`` of the shaft whose fault is sought, Hz (the pinion's mean speed).
    k : sequence of int
        Sideband orders.
    window : {"hann", "flattop", "chebwin"}

    Returns
    -------
    dict: ``line_a`` (A, the supply component's amplitude), ``lower_db``, ``upper_db`` (arrays over
    ``k``: 20 log10 of the sideband amplitude over the line's, dBc; NaN for a lower sideband within a
    few bins of 0 Hz), ``floor_lower_db``,
    ``floor_upper_db`` (the local noise floor there, dBc), ``k``, ``resolution_hz``, ``window``.
    """
    a, fs = _check(current, fs, window)
    for name, v in (("supply_freq_hz", supply_freq_hz), ("shaft_freq_hz", shaft_freq_hz)):
        if not (np.isscalar(v) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite frequency > 0 Hz (got {v!r})")
    ks = np.asarray(k, dtype=int).ravel()
    if ks.size == 0 or np.any(ks < 1):
        raise ValueError(f"k must be positive sideband orders (got {k!r})")
    res = fs / a.size
    if a.size / fs < min_record_s(shaft_freq_hz, window):
        raise ValueError(f"the record is too short to separate the sidebands: resolution {res:g} Hz, the "
                         f"{window!r} lobes need shaft_freq_hz >= {3 * (WINDOWS[window][1] + 1) * res:g} Hz (got "
                         f"{shaft_freq_hz:g}); use a record longer than {min_record_s(shaft_freq_hz, window):g} s")
    lower = supply_freq_hz - ks * shaft_freq_hz
    freqs = np.concatenate([[supply_freq_hz], lower, supply_freq_hz + ks * shaft_freq_hz])
    # a lower sideband at or below a few bins above 0 Hz (f_s - 2 f_p = 0.7 Hz for 50 Hz and 24.6 Hz) is no
    # readable line: NaN there
    readable = (freqs >= (WINDOWS[window][1] + 1) * 3 * res) & (freqs < fs / 2 - (WINDOWS[window][1] + 1) * res)
    if not readable[0]:
        raise ValueError(f"supply_freq_hz = {supply_freq_hz:g} Hz is outside the readable band of the record")
    amp, floor = np.full(freqs.size, np.nan), np.full(freqs.size, np.nan)
    amp[readable], floor[readable] = line_amplitudes(a, fs, freqs[readable], window=window)
    line = amp[0]
    if not line > 0:
        raise ValueError(f"no supply component at {supply_freq_hz:g} Hz in the record")
    db = 20 * np.log10(np.maximum(amp, 1e-300) / line)
    fdb = 20 * np.log10(np.maximum(floor, 1e-300) / line)
    n = ks.size
    return dict(line_a=float(line), lower_db=db[1:1 + n], upper_db=db[1 + n:], floor_lower_db=fdb[1:1 + n],
                floor_upper_db=fdb[1 + n:], k=ks, resolution_hz=res, window=window)



def remove_line(current, fs, *, supply_freq_hz):
    """The current with its supply line taken out: the least-squares fit of ``c + a cos(2 pi f_s t) +
    b sin(2 pi f_s t)`` (known ``f_s``, Hz) subtracted, so that what is left (sidebands, harmonics, noise)
    can be averaged on the pinion angle without the line's 5.8 A dominating (the line sits at
    ``f_s / f_p`` = 2.005 pinion orders at 50 Hz and 24.9 Hz, too close to an integer order for 4 s of
    averaging to remove it). Returns ``(residual, line_amplitude_a)``."""
    a, fs = _check(current, fs, "hann")
    if not (np.isscalar(supply_freq_hz) and np.isfinite(supply_freq_hz) and 0 < supply_freq_hz < fs / 2):
        raise ValueError(f"supply_freq_hz must be a frequency in (0, fs/2) Hz (got {supply_freq_hz!r})")
    w = 2 * np.pi * supply_freq_hz * np.arange(a.size) / fs
    cols = (np.ones(a.size), np.cos(w), np.sin(w))
    # least squares by its 3 x 3 normal equations: the columns are nearly orthogonal over the record's many
    # supply periods, so the system is well conditioned, and dot products cost a fraction of np.linalg.lstsq's
    # SVD of the N x 3 matrix (a tenth of a current record's methods)
    coef = np.linalg.solve(np.array([[np.dot(u, v) for v in cols] for u in cols]), np.array([np.dot(u, a) for u in cols]))
    return a - (coef[0] + coef[1] * cols[1] + coef[2] * cols[2]), float(np.hypot(coef[1], coef[2]))
