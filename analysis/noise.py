"""Additive white Gaussian noise at a given signal-to-noise ratio.

MATLAB ``awgn(x, snr, 'measured')`` semantics (Communications Toolbox): the signal power is measured as
the mean square of the samples as given, ``P_s = sum |x_i|^2 / N``; the noise power is
``P_n = P_s / 10^(snr/10)``; real signals get ``sqrt(P_n) * randn``, complex signals
``sqrt(P_n / 2) * (randn + 1j randn)``.

Two conventions for what the SNR is relative to (``reference``):

* ``"as_given"``: the mean square of the signal as given (MATLAB's ``'measured'``; the seed paper's
  convention, kept for its reproduction);
* ``"fluctuating"``: the power of the signal with its mean removed (its variance). A diagnosis sees only
  the fluctuation; on a displacement with a static deflection (``y_p`` at 25 lb: mean -6.0e-8 m against
  6.75e-9 m RMS of fluctuation) the two differ by ``10 log10(P_as_given / P_fluctuating)`` = 19.0 dB
  (:func:`reference_offset_db`), so "+10 dB" as given is -9.0 dB on the fluctuation, while on a zero-mean
  current they agree. Channels meet on equal terms only on the fluctuating part.

``remove_mean=True`` is the older spelling of ``reference="fluctuating"``. :func:`snr_both_ways` states
the SNR of the noise actually added both ways.

The noise comes from ``numpy.random.default_rng(seed)`` (PCG64), so a given seed always gives the same
noise; MATLAB's stream is not reproduced.
"""
from __future__ import annotations

import numpy as np

__all__ = ["awgn", "signal_power", "measured_snr_db", "snr_both_ways", "reference_offset_db", "REFERENCES"]

#: what an SNR is relative to: the signal as given (MATLAB 'measured') or its fluctuating part
REFERENCES = ("as_given", "fluctuating")


def _signal(x):
    a = np.asarray(x)
    if a.size == 0:
        raise ValueError("x is empty: need at least one sample")
    if not np.issubdtype(a.dtype, np.number):
        raise ValueError(f"x must be numbers (got dtype {a.dtype})")
    if not np.all(np.isfinite(a)):
        raise ValueError("x contains NaN or infinite values; allowed: finite numbers")
    return a.astype(np.complex128 if np.iscomplexobj(a) else np.float64, copy=False)


def signal_power(x, *, remove_mean=False):
    """Mean-square power ``sum |x_i|^2 / N`` (units of x squared), of ``x - mean(x)`` if ``remove_mean``."""
    a = _signal(x)
    if remove_mean:
        a = a - a.mean()
    return float(np.mean(np.abs(a) ** 2))


def _remove_mean(reference, remove_mean):
    if reference is None:
        return bool(remove_mean)
    if reference not in REFERENCES:
        raise ValueError(f"reference = {reference!r}; allowed {list(REFERENCES)}")
    if remove_mean and reference == "as_given":
        raise ValueError("remove_mean=True contradicts reference='as_given'; give one of them")
    return reference == "fluctuating"


def awgn(x, snr_db, *, seed, remove_mean=False, reference=None):
    """``x`` plus white Gaussian noise at ``snr_db`` dB (MATLAB ``awgn(x, snr, 'measured')``).

    Parameters
    ----------
    x : array_like
        Signal (any shape, real or complex, finite), in any unit.
    snr_db : float
        Signal-to-noise ratio in dB, finite (any sign).
    seed : int, numpy.random.Generator, numpy.random.SeedSequence or None (keyword, required)
        Source of the noise: ``numpy.random.default_rng(seed)``. ``None`` is accepted explicitly for
        non-reproducible noise.
    remove_mean : bool, default False
        Measure the signal power after removing its mean (variance) instead of MATLAB's mean square
        (the same as ``reference="fluctuating"``).
    reference : {"as_given", "fluctuating"}, optional
        What the SNR is relative to (module docstring); default: ``"as_given"`` unless ``remove_mean``.

    Returns
    -------
    ndarray, same shape and kind (real/complex) as ``x``.
    """
    remove_mean = _remove_mean(reference, remove_mean)
    a = _signal(x)
    if isinstance(snr_db, bool) or not np.isscalar(snr_db) or not np.isreal(snr_db) \
            or not np.isfinite(snr_db):
        raise ValueError(f"snr_db must be a finite real number of dB (got {snr_db!r})")
    p_sig = signal_power(a, remove_mean=remove_mean)
    if p_sig == 0:
        what = "its mean removed" if remove_mean else "the signal as given"
        raise ValueError(f"x has zero power ({what}): the SNR is undefined")
    p_noise = p_sig / 10.0 ** (float(snr_db) / 10.0)
    rng = np.random.default_rng(seed)
    if np.iscomplexobj(a):
        noise = np.sqrt(p_noise / 2.0) * (rng.standard_normal(a.shape)
                                           + 1j * rng.standard_normal(a.shape))
    else:
        noise = np.sqrt(p_noise) * rng.standard_normal(a.shape)
    return a + noise


def measured_snr_db(clean, noisy, *, remove_mean=False):
    """SNR in dB of ``noisy`` relative to ``clean``: ``10 log10(P(clean) / P(noisy - clean))``."""
    c = _signal(clean)
    n = _signal(noisy)
    if c.shape != n.shape:
        raise ValueError(f"clean and noisy must have the same shape ({c.shape} != {n.shape})")
    return 10.0 * np.log10(signal_power(c, remove_mean=remove_mean) / signal_power(n - c))


def snr_both_ways(clean, noisy) -> dict:
    """The SNR of the noise in ``noisy`` (``noisy - clean``) relative to ``clean`` both ways, dB:
    ``as_given_db`` (mean square of ``clean``) and ``fluctuating_db`` (its variance). ``inf`` where
    ``noisy`` equals ``clean``."""
    c, n = _signal(clean), _signal(noisy)
    if c.shape != n.shape:
        raise ValueError(f"clean and noisy must have the same shape ({c.shape} != {n.shape})")
    p_noise = signal_power(n - c)
    with np.errstate(divide="ignore"):
        return {f"{ref}_db": float(10.0 * np.log10(signal_power(c, remove_mean=ref == "fluctuating") / p_noise))
                if p_noise > 0 else np.inf for ref in REFERENCES}


def reference_offset_db(x) -> float:
    """``10 log10(P_as_given / P_fluctuating)`` of a signal, dB (>= 0): an SNR stated on the signal as
    given is this much lower on its fluctuating part (19.0 dB for the default run's ``y_p``; 0 for a
    zero-mean signal)."""
    a = _signal(x)
    p_fluct = signal_power(a, remove_mean=True)
    if p_fluct == 0:
        raise ValueError("x is constant: it has no fluctuating part")
    return float(10.0 * np.log10(signal_power(a) / p_fluct))
