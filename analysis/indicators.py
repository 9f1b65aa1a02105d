"""Gear condition indicators: RMS, kurtosis, crest factor, FM0, FM4, NA4, M6A, M8A.

Definitions (Zakrajsek, "An investigation of gear mesh failure prediction techniques", NASA TM-102340,
1989; Zakrajsek, Townsend & Decker, "An analysis of gear fault detection methods as applied to pitting
fatigue failure data", NASA TM-105950, 1993; Zakrajsek, Handschuh & Decker, "Application of fault
detection techniques to spiral bevel gear fatigue data", NASA technical memorandum, 1994; FM0/FM4 after
Stewart 1977, M6A/M8A after Martin 1989, NA4 after Zakrajsek et al. 1993; the same definitions are
collected in Lebold et al., "Review of vibration analysis methods for gearbox diagnostics and
prognostics", Proc. 54th MFPT meeting, 2000, pp. 623-634). ``x`` is a signal of ``N`` points,
``d`` the difference signal, ``r`` the residual signal (see :mod:`cemg.analysis.tsa`), bars are means:

* RMS = sqrt(1/N sum x_i^2)                                   (not mean-removed)
* kurtosis = N sum (x_i - xbar)^4 / [sum (x_i - xbar)^2]^2     (Pearson; 3 for a Gaussian)
* crest factor = max |x_i| / RMS                              (peak taken as the largest magnitude)
* FM0 = PPX / sum_{h=1}^{H} P_h, PPX = max(x) - min(x) of the TSA, P_h = amplitude of the h-th
  gear-mesh harmonic (single-sided DFT amplitude ``2 |X_q| / N`` at shaft order ``q = h m`` of one
  revolution; ``|X_q| / N`` at the Nyquist order), all harmonics below the Nyquist order by default.
* FM4 = N sum (d_i - dbar)^4 / [sum (d_i - dbar)^2]^2
* M6A = N^2 sum (d_i - dbar)^6 / [sum (d_i - dbar)^2]^3
* M8A = N^3 sum (d_i - dbar)^8 / [sum (d_i - dbar)^2]^4
* NA4 (run-ensemble form, Zakrajsek et al. 1993):
  ``NA4 = N sum_i (r_i - rbar)^4 / [ (1/M) sum_{j=1}^{M} sum_i (r_ij - rbar_j)^2 ]^2`` where record
  ``M`` is the current one and ``j = 1 .. M`` runs over the records of the run so far (the current
  record included). With ``M = 1`` (no history) it is the single-record form, the kurtosis of the
  residual; :func:`na4` gives that form unless a history is passed, :func:`na4_ensemble` gives the
  run-ensemble form of every record of a run.

Every function takes the signal along the last axis (``axis`` to change it) and works on stacks of
signals at once. Inputs must be finite; a constant signal (zero variance) has no kurtosis-type
indicator and raises ValueError.
"""
from __future__ import annotations

import numpy as np

__all__ = ["rms", "kurtosis", "crest_factor", "fm0", "fm4", "m6a", "m8a", "na4", "na4_ensemble",
           "mesh_harmonic_amplitudes"]


def _arr(x, name="x", axis=-1, min_len=2):
    a = np.asarray(x)
    if a.ndim == 0:
        raise ValueError(f"{name} must be an array of samples (got a scalar)")
    if not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise ValueError(f"{name} must be real-valued numbers (got dtype {a.dtype})")
    a = np.moveaxis(np.asarray(a, dtype=float), axis, -1)
    if a.shape[-1] < min_len:
        raise ValueError(f"{name} needs at least {min_len} samples along axis {axis} "
                         f"(got {a.shape[-1]})")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values; allowed: finite real numbers")
    return a


def _normalised_moment(x, p, name, axis):
    """N^(p/2 - 1) sum (x - xbar)^p / [sum (x - xbar)^2]^(p/2)  (= mean(dev^p) / mean(dev^2)^(p/2))."""
    a = _arr(x, name, axis)
    dev = a - a.mean(axis=-1, keepdims=True)
    m2 = np.mean(dev * dev, axis=-1)
    if np.any(m2 == 0):
        raise ValueError(f"{name} is constant (zero variance): the normalised moment is undefined")
    return np.mean(dev ** p, axis=-1) / m2 ** (p / 2)


def rms(x, axis=-1):
    """Root mean square ``sqrt(mean(x^2))`` (units of ``x``; the mean is not removed)."""
    a = _arr(x, "x", axis, 1)
    return np.sqrt(np.mean(a * a, axis=-1))


def kurtosis(x, axis=-1):
    """Pearson kurtosis ``N sum (x - xbar)^4 / [sum (x - xbar)^2]^2`` (3 for Gaussian noise)."""
    return _normalised_moment(x, 4, "x", axis)


def crest_factor(x, axis=-1):
    """Crest factor ``max |x| / RMS`` (dimensionless; sqrt(2) for a sine)."""
    a = _arr(x, "x", axis, 1)
    r = np.sqrt(np.mean(a * a, axis=-1))
    if np.any(r == 0):
        raise ValueError("x is identically zero: the crest factor is undefined")
    return np.max(np.abs(a), axis=-1) / r


def mesh_harmonic_amplitudes(tsa_signal, mesh_order, *, n_harmonics=None, axis=-1):
    """Single-sided amplitudes of the mesh harmonics ``h * mesh_order`` of one revolution.

    Returns an array ``(..., H)``: ``2 |X_q| / N`` at shaft order ``q = h m`` (``|X_q| / N`` at the
    Nyquist order ``N/2``), ``h = 1 .. H``, ``H`` = ``n_harmonics`` or all with ``h m <= N/2``.
    """
    a = _arr(tsa_signal, "tsa_signal", axis, 4)
    if isinstance(mesh_order, bool) or not isinstance(mesh_order, (int, np.integer)) or mesh_order < 1:
        raise ValueError(f"mesh_order must be a positive integer shaft order, e.g. the tooth count "
                         f"(got {mesh_order!r})")
    N = a.shape[-1]
    nyq = N // 2
    hmax = nyq // int(mesh_order)
    if hmax < 1:
        raise ValueError(f"mesh_order = {mesh_order} is above the Nyquist order N/2 = {nyq} of the "
                         f"signal")
    if n_harmonics is not None:
        if isinstance(n_harmonics, bool) or not isinstance(n_harmonics, (int, np.integer)) \
                or not 1 <= n_harmonics <= hmax:
            raise ValueError(f"n_harmonics must be an integer in [1, {hmax}] (harmonics below the "
                             f"Nyquist order), got {n_harmonics!r}")
        hmax = int(n_harmonics)
    X = np.fft.rfft(a, axis=-1)
    q = int(mesh_order) * np.arange(1, hmax + 1)
    amp = 2.0 * np.abs(X[..., q]) / N
    if N % 2 == 0:
        amp = np.where(q == nyq, amp / 2.0, amp)
    return amp


def fm0(tsa_signal, mesh_order, *, n_harmonics=None, axis=-1):
    """FM0 = peak-to-peak of the TSA / sum of the mesh-harmonic amplitudes (Stewart; Zakrajsek 1993)."""
    a = _arr(tsa_signal, "tsa_signal", axis, 4)
    amp = mesh_harmonic_amplitudes(a, mesh_order, n_harmonics=n_harmonics)
    s = amp.sum(axis=-1)
    if np.any(s == 0):
        raise ValueError("the mesh harmonics of tsa_signal have zero amplitude: FM0 is undefined")
    return (a.max(axis=-1) - a.min(axis=-1)) / s


def fm4(difference_signal, axis=-1):
    """FM4 = N sum (d - dbar)^4 / [sum (d - dbar)^2]^2 of the difference signal (3 for Gaussian)."""
    return _normalised_moment(difference_signal, 4, "difference_signal", axis)


def m6a(difference_signal, axis=-1):
    """M6A = N^2 sum (d - dbar)^6 / [sum (d - dbar)^2]^3 of the difference signal (15 for Gaussian)."""
    return _normalised_moment(difference_signal, 6, "difference_signal", axis)


def m8a(difference_signal, axis=-1):
    """M8A = N^3 sum (d - dbar)^8 / [sum (d - dbar)^2]^4 of the difference signal (105 for Gaussian)."""
    return _normalised_moment(difference_signal, 8, "difference_signal", axis)


def na4(residual_signal, previous=None, axis=-1):
    """NA4 of one residual record.

    Without ``previous``: the single-record form (``M = 1``), the kurtosis of the residual.
    With ``previous`` (array ``(M-1, N)`` of the earlier residual records of the same run, or a list
    of them): the run-ensemble form, whose denominator is the square of the mean, over the ``M``
    records including the current one, of ``sum_i (r_ij - rbar_j)^2``.
    """
    r = _arr(residual_signal, "residual_signal", axis)
    dev = r - r.mean(axis=-1, keepdims=True)
    s2 = np.sum(dev * dev, axis=-1)
    N = r.shape[-1]
    if previous is None:
        denom = s2
    else:
        prev = _arr(previous, "previous", axis)
        if prev.ndim == 1:
            prev = prev[None, :]
        if prev.shape[-1] != N:
            raise ValueError(f"previous records must have the same length as residual_signal "
                             f"({prev.shape[-1]} != {N})")
        pdev = prev - prev.mean(axis=-1, keepdims=True)
        ps2 = np.sum(pdev * pdev, axis=-1).reshape(-1)
        denom = (ps2.sum() + s2) / (ps2.size + 1)
    if np.any(denom == 0):
        raise ValueError("the residual records have zero variance: NA4 is undefined")
    return N * np.sum(dev ** 4, axis=-1) / denom ** 2


def na4_ensemble(residual_records, axis=-1):
    """Run-ensemble NA4 of every record of a run, in time order (records along axis 0).

    ``residual_records``: array ``(M, N)``, record ``j`` of the run in row ``j``. Returns ``(M,)``:
    record ``j`` normalised by the mean of ``sum_i (r_ik - rbar_k)^2`` over ``k = 0 .. j``.
    """
    r = _arr(residual_records, "residual_records", axis)
    if r.ndim != 2:
        raise ValueError(f"residual_records must be a 2-D array (records x samples), got {r.ndim}-D")
    dev = r - r.mean(axis=-1, keepdims=True)
    s2 = np.sum(dev * dev, axis=-1)
    denom = np.cumsum(s2) / np.arange(1, r.shape[0] + 1)
    if np.any(denom == 0):
        raise ValueError("the residual records have zero variance: NA4 is undefined")
    return r.shape[-1] * np.sum(dev ** 4, axis=-1) / denom ** 2
