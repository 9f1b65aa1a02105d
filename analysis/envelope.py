"""Envelope spectrum (Hilbert demodulation), with an optional band-pass filter.

Method (Randall, *Vibration-based Condition Monitoring*, Wiley 2011, envelope analysis; MATLAB
``envspectrum``):
optionally band-pass the signal around the excited resonance, take the magnitude of the analytic signal
(``scipy.signal.hilbert``) as the envelope, remove the envelope's mean, and take its single-sided
amplitude spectrum ``2 |X_k| / N`` (``|X_k| / N`` at 0 Hz and at the Nyquist frequency).

Envelope order amplitudes (:func:`envelope_order_amplitudes`): the envelope is averaged synchronously
with the shaft (TSA by angular resampling on the shaft angle, :func:`cemg.analysis.tsa.tsa`), and the
amplitudes of shaft orders ``1 .. n`` are read from the averaged revolution's DFT (``2 |X_q| / P``; a
revolution of ``P`` points holds order ``q`` in bin ``q`` exactly). A localised tooth fault modulates the
mesh vibration once per revolution, so it appears at the shaft orders of the envelope (McFadden & Smith,
"A signal processing technique for detecting local defects in a gear from the signal average of the
vibration", Proc. IMechE C 199, 1985; Randall 2011, ch. 5); the averaging in the angle domain removes what
is not synchronous with the shaft (the supply line of a current, the other shaft).

Choices: the band-pass is a zero-phase Butterworth filter (``scipy.signal.sosfiltfilt``; the magnitude
response is the square of an order-``filter_order`` Butterworth), where MATLAB uses an FIR design; by default
no window is applied to the envelope (rectangular), so amplitudes of bin-centred components are exact.
``window="hann"`` multiplies the envelope by a Hann window and divides by its coherent gain (sum of the
window; Harris, "On the use of windows for harmonic analysis with the DFT", Proc. IEEE 66 (1978) 51-83):
a line between two bins then reads at most 1.42 dB (15 %) low, and the leakage of the envelope's mismatch
between its two ends, which puts a floor under every bin of the rectangular spectrum, falls off as the
cube of the distance instead of linearly, so that lines far below that floor can be measured.
"""
from __future__ import annotations

import numpy as np
from scipy import signal as _sig

__all__ = ["envelope", "envelope_spectrum", "envelope_order_amplitudes"]


WINDOWS = (None, "hann")


def _checks(x, fs, band, filter_order):
    a = np.asarray(x)
    if a.ndim != 1:
        raise ValueError(f"x must be a 1-D array (got shape {a.shape})")
    if not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise ValueError(f"x must be real-valued numbers (got dtype {a.dtype})")
    a = np.asarray(a, dtype=float)
    if a.size < 4:
        raise ValueError(f"x is too short: {a.size} samples, need at least 4")
    if not np.all(np.isfinite(a)):
        raise ValueError("x contains NaN or infinite values; allowed: finite real numbers")
    if not (np.isscalar(fs) and np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a finite number > 0 Hz (got {fs!r})")
    if isinstance(filter_order, bool) or not isinstance(filter_order, (int, np.integer)) \
            or not 1 <= filter_order <= 20:
        raise ValueError(f"filter_order must be an integer in [1, 20] (got {filter_order!r})")
    if band is not None:
        try:
            lo, hi = (float(v) for v in band)
        except (TypeError, ValueError):
            raise ValueError(f"band must be a pair (f_low, f_high) in Hz (got {band!r})") from None
        if not (0 < lo < hi < fs / 2):
            raise ValueError(f"band must satisfy 0 < f_low < f_high < fs/2 = {fs / 2} Hz "
                             f"(got {band!r})")
        band = (lo, hi)
    return a, float(fs), band


def envelope(x, fs, *, band=None, filter_order=4):
    """Envelope ``|hilbert(x)|`` (units of x), after an optional band-pass ``band = (f_low, f_high)`` Hz."""
    a, fs, band = _checks(x, fs, band, filter_order)
    if band is not None:
        sos = _sig.butter(filter_order, band, btype="bandpass", fs=fs, output="sos")
        a = _sig.sosfiltfilt(sos, a)
    return np.abs(_sig.hilbert(a))


def envelope_spectrum(x, fs, *, band=None, filter_order=4, window=None):
    """Single-sided amplitude spectrum of the mean-removed envelope.

    Parameters
    ----------
    x : array_like (N,)
        Signal sampled at ``fs`` Hz.
    fs : float
        Sampling rate, Hz.
    band : (float, float), optional
        Band-pass edges in Hz, ``0 < f_low < f_high < fs/2``; none by default.
    filter_order : int, default 4
        Butterworth order of the band-pass (applied forward and backward).
    window : None or "hann", default None
        None: rectangular; "hann": Hann window, amplitudes divided by its coherent gain.

    Returns
    -------
    freqs : ndarray (N//2 + 1,), Hz
    amplitude : ndarray (N//2 + 1,), units of x (peak amplitude of each envelope component)
    """
    if window not in WINDOWS:
        raise ValueError(f"window must be one of {WINDOWS} (got {window!r})")
    env = envelope(x, fs, band=band, filter_order=filter_order)
    env = env - env.mean()
    n = env.size
    if window == "hann":
        w = np.hanning(n)
        amp = np.abs(np.fft.rfft(env * w)) / w.sum()
    else:
        amp = np.abs(np.fft.rfft(env)) / n
    amp[1:(n + 1) // 2] *= 2.0
    return np.fft.rfftfreq(n, d=1.0 / float(fs)), amp


def envelope_order_amplitudes(x, fs, angle, *, orders=3, band=None, filter_order=4, points_per_rev=1000):
    """Amplitudes of the shaft orders ``1 .. orders`` of the envelope of ``x`` (units of ``x``, peak).

    ``angle``: the shaft angle at every sample, rad (unwrapped, increasing; ``mechanical.theta_p`` for
    the pinion). ``band``: optional band-pass before the envelope, Hz (around the excited mesh harmonics
    or resonance). The envelope is that of ``x - mean(x)`` (the static deflection of ``y_p`` is no
    carrier: its Hilbert envelope would be the offset itself). The mean-removed envelope is averaged over
    the whole revolutions (``points_per_rev`` points each) and the DFT amplitudes at orders
    ``1 .. orders`` returned as an array.
    """
    from .indicators import mesh_harmonic_amplitudes
    from .tsa import tsa

    if isinstance(orders, bool) or not isinstance(orders, (int, np.integer)) or not 1 <= orders < points_per_rev // 2:
        raise ValueError(f"orders = {orders!r}; allowed an integer in [1, points_per_rev / 2 = {points_per_rev // 2})")
    xa = np.asarray(x, dtype=float)
    env = envelope(xa - xa.mean(), fs, band=band, filter_order=filter_order)   # a static offset is no carrier
    avg = tsa(env - env.mean(), fs, angle=angle, points_per_rev=points_per_rev).average
    return mesh_harmonic_amplitudes(avg, 1, n_harmonics=int(orders))
