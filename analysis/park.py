"""Current-based diagnoses beside MCSA: the stator current space (Park's) vector's modulus and instantaneous
frequency, and the estimated electromagnetic torque.

All read the three stator currents at once (MCSA, :mod:`cemg.analysis.mcsa`, reads one phase), and all move
a mechanical fault's signature from the sidebands ``f_s +- k f_r`` of the supply line down to the shaft
frequencies ``k f_r`` themselves. Kia, Henao & Capolino ("Gear tooth surface damage fault detection using
induction machine stator current space vector analysis", IEEE Trans. Ind. Electron. 62(3), 2015) read a
gear fault's torque oscillation in the space vector's instantaneous frequency
(:func:`park_instantaneous_frequency`): the phase modulation that a speed oscillation puts into the
current becomes a frequency modulation ``f_s + beta f_m cos(2 pi f_m t)``, a line of ``beta f_m`` Hz at
``f_m``.

Clarke transform, amplitude-invariant (Clarke, "Circuit analysis of A-C power systems", vol. 1, Wiley 1943;
Krause, Wasynczuk & Sudhoff, "Analysis of Electric Machinery and Drive Systems", 3rd ed., Wiley 2013,
ch. 3, with the factor 2/3)::

    i_alpha = (2/3) (i_a - i_b / 2 - i_c / 2),   i_beta = (i_b - i_c) / sqrt(3)

so a balanced set of amplitude ``I`` gives the space vector ``I exp(j w t)`` of modulus ``I``. Cardoso's
Park's vector approach (Cardoso, Cruz & Fonseca, "Inter-turn stator winding fault diagnosis in three-phase
induction motors, by Park's vector approach", IEEE Trans. Energy Convers. 14(3), 1999) and its extension, the
spectrum of the modulus (Cruz & Cardoso, "Stator winding fault diagnosis in three-phase synchronous and
asynchronous motors, by the extended Park's vector approach", IEEE Trans. Ind. Appl. 37(5), 2001), use the
power-invariant factor sqrt(2/3) instead: their modulus is sqrt(3/2) times this one, the same in dB re its
mean. The modulus is constant for a balanced sinusoidal set; an amplitude modulation ``1 + m cos(w_m t)`` of
all three phases appears in it as a line at ``f_m`` of ``m`` times its mean. A pure phase (speed)
modulation leaves it constant: the modulus sees a torque oscillation only through the current amplitude it
changes.

Torque from terminal quantities (Krause et al. 2013, ch. 6, torque in stationary-frame variables; the
q axis on phase a, ``i_q = i_alpha``, ``i_d = -i_beta``)::

    T_e = (3/2) (P/2) (lambda_alpha i_beta - lambda_beta i_alpha),   lambda = integral (v - R_s i) dt

The open-loop integral drifts with any offset and starts from an unknown constant (Holtz & Quan,
"Drift- and parameter-compensated flux estimator for persistent zero-stator-frequency operation of
sensorless-controlled induction motors", IEEE Trans. Ind. Appl. 39(4), 2003). Two drift-free integrators:

* :class:`Detrended` (the default, for a record analysed offline): the trapezoidal integral, less its
  constant and linear trend, fitted by least squares jointly with the supply line at ``f_s`` so that the
  line does not bias them; a high-pass of zero phase whose only error is the part of the flux a line
  ``c0 + c1 t`` fits over the record;
* :class:`LowPassIntegrator` (causal, as a drive runs it): ``1 / (s + w_c)`` in place of ``1 / s``, then the
  space vector multiplied by ``1 - j w_c / w_s``, which makes it exact at the supply frequency (Hu & Wu,
  "A new integration algorithm for estimating motor flux over a wide speed range", IEEE Trans. Power
  Electron. 13(5), 1998); a component at ``w != w_s`` keeps a relative error of about
  ``w_c |1/w - 1/w_s|``, and the start decays as ``exp(-w_c t)``.

The motor FMU outputs the three stator currents and the torque but not the voltages; its supply is
:func:`balanced_supply` with its parameters ``V_ll`` and ``f_s``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal
from scipy.integrate import cumulative_trapezoid

from .mcsa import WINDOWS, line_amplitudes

__all__ = ["clarke", "park_modulus", "park_instantaneous_frequency", "fundamental_frequency", "shaft_lines", "balanced_supply", "Detrended", "LowPassIntegrator",
           "stator_flux", "electromagnetic_torque"]


def _phases(a, b, c, name):
    x = [np.asarray(v, dtype=float) for v in (a, b, c)]
    if x[0].ndim != 1 or any(v.shape != x[0].shape for v in x) or x[0].size < 2:
        raise ValueError(f"{name}: three 1-D records of the same length (>= 2) are needed "
                         f"(got shapes {[np.shape(v) for v in (a, b, c)]})")
    if not all(np.all(np.isfinite(v)) for v in x):
        raise ValueError(f"{name} contain NaN or infinite values; allowed: finite numbers")
    return x


def clarke(a, b, c):
    """Amplitude-invariant Clarke transform (module docstring): ``(alpha, beta)``, units of the phases."""
    a, b, c = _phases(a, b, c, "phases")
    return (2.0 / 3.0) * (a - 0.5 * b - 0.5 * c), (b - c) / math.sqrt(3.0)


def park_modulus(i_a, i_b, i_c):
    """``|i_alpha + j i_beta|`` of the three stator currents, A (module docstring)."""
    al, be = clarke(i_a, i_b, i_c)
    return np.hypot(al, be)


def park_instantaneous_frequency(i_a, i_b, i_c, fs):
    """Instantaneous frequency of the space vector ``i_alpha + j i_beta``, Hz: ``(1 / 2 pi) d/dt`` of its
    unwrapped angle (Kia, Henao & Capolino 2015), by second-order central differences
    (:func:`numpy.gradient`; one-sided at the ends), at the samples of the currents (``fs`` Hz)."""
    if isinstance(fs, bool) or not np.isscalar(fs) or not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs = {fs!r}; allowed: a finite frequency > 0 Hz")
    al, be = clarke(i_a, i_b, i_c)
    if np.any(np.hypot(al, be) == 0):
        raise ValueError("the space vector of the currents is zero at some sample: its angle is undefined there")
    return np.gradient(np.unwrap(np.arctan2(be, al)), 1.0 / float(fs)) / (2 * math.pi)


def fundamental_frequency(i_a, i_b, i_c, fs) -> float:
    """The currents' fundamental frequency, Hz: the mean rotation rate of their space vector, the slope of its
    unwrapped angle fitted by least squares over the record (Kia, Henao & Capolino 2015 read the same angle's
    derivative; its mean over the record is the supply's frequency, with the fault's phase ripple averaging out).
    Where a drive sets the frequency itself (a field-oriented drive adds the slip frequency to the speed's), MCSA
    reads its sidebands around this frequency, as an analyser reads the line off the current's spectrum."""
    if isinstance(fs, bool) or not np.isscalar(fs) or not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs = {fs!r}; allowed: a finite frequency > 0 Hz")
    al, be = clarke(i_a, i_b, i_c)
    if al.size < 2 or np.any(np.hypot(al, be) == 0):
        raise ValueError("the space vector of the currents is zero at some sample (or the record has under 2 "
                         "samples): its angle is undefined")
    phase = np.unwrap(np.arctan2(be, al))
    t = np.arange(phase.size) / float(fs)
    tc = t - t.mean()
    return float(np.dot(tc, phase - phase.mean()) / np.dot(tc, tc) / (2 * math.pi))


def shaft_lines(x, fs, shaft_freq_hz, *, k=(1, 2, 3), window="hann") -> dict:
    """The lines at ``k f_r`` of a record (a Park modulus or a torque estimate) sampled at ``fs`` Hz:
    ``mean`` (units of x), ``amplitude`` and ``floor`` (peak amplitude and local floor at each ``k f_r``,
    :func:`cemg.analysis.mcsa.line_amplitudes`), ``relative_db`` (``20 log10(amplitude / |mean|)``, dB re the
    mean: the reading of the extended Park's vector approach), ``freqs_hz``."""
    if not (np.isscalar(shaft_freq_hz) and np.isfinite(shaft_freq_hz) and shaft_freq_hz > 0):
        raise ValueError(f"shaft_freq_hz = {shaft_freq_hz!r}; allowed: a finite frequency > 0 Hz")
    if window not in WINDOWS:
        raise ValueError(f"window = {window!r}; allowed {sorted(WINDOWS)}")
    ks = np.asarray(k, dtype=int).ravel()
    if ks.size == 0 or np.any(ks < 1):
        raise ValueError(f"k = {k!r}; allowed: positive integers")
    a = np.asarray(x, dtype=float)
    f = ks * float(shaft_freq_hz)
    amp, floor = line_amplitudes(a, fs, f, window=window)
    mean = float(np.mean(a))
    with np.errstate(divide="ignore"):
        rel = 20 * np.log10(amp / abs(mean)) if mean != 0 else np.full(f.size, np.nan)
    return dict(mean=mean, amplitude=amp, floor=floor, relative_db=rel, freqs_hz=f)


def balanced_supply(t_s, v_ll_rms: float, f_s_hz: float):
    """The motor FMU's supply (fmu/InductionMotor/model.c): ``v_a = sqrt(2/3) V_ll cos(2 pi f_s t)``,
    ``v_b``, ``v_c`` lagging by 2 pi / 3 and 4 pi / 3; V, at times ``t_s`` (s)."""
    t = np.asarray(t_s, dtype=float)
    amp = math.sqrt(2.0 / 3.0) * float(v_ll_rms)
    ph = 2 * math.pi * float(f_s_hz) * t
    return amp * np.cos(ph), amp * np.cos(ph - 2 * math.pi / 3), amp * np.cos(ph + 2 * math.pi / 3)


@dataclass(frozen=True)
class Detrended:
    """Offline drift-free integration (module docstring): the integral less its least-squares constant and
    linear trend, fitted together with the supply line."""


@dataclass(frozen=True)
class LowPassIntegrator:
    """Causal low-pass integrator ``1 / (s + w_c)``, ``w_c = 2 pi cutoff_hz``, compensated at the supply
    frequency (Hu & Wu 1998; module docstring)."""
    cutoff_hz: float = 1.0

    def __post_init__(self):
        v = self.cutoff_hz
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise ValueError(f"cutoff_hz = {v!r}; allowed: a finite frequency > 0 Hz")


def stator_flux(v_abc, i_abc, fs, *, r_s_ohm, supply_freq_hz, integrator=Detrended()):
    """Stator flux linkage space vector ``(lambda_alpha, lambda_beta)``, V.s, of the phase voltages ``v_abc``
    (V) and currents ``i_abc`` (A), three records each sampled at ``fs`` Hz, stator resistance ``r_s_ohm``
    and supply frequency ``supply_freq_hz`` (module docstring)."""
    va, vb, vc = _phases(*v_abc, "v_abc")
    ia, ib, ic = _phases(*i_abc, "i_abc")
    if va.shape != ia.shape:
        raise ValueError(f"v_abc and i_abc must have the same length ({va.size} != {ia.size})")
    for name, val in (("fs", fs), ("supply_freq_hz", supply_freq_hz)):
        if isinstance(val, bool) or not np.isscalar(val) or not (np.isfinite(val) and val > 0):
            raise ValueError(f"{name} = {val!r}; allowed: a finite frequency > 0 Hz")
    if isinstance(r_s_ohm, bool) or not np.isscalar(r_s_ohm) or not (np.isfinite(r_s_ohm) and r_s_ohm >= 0):
        raise ValueError(f"r_s_ohm = {r_s_ohm!r}; allowed: a finite resistance >= 0 ohm")
    if not isinstance(integrator, (Detrended, LowPassIntegrator)):
        raise ValueError(f"integrator = {integrator!r}; allowed: Detrended() or LowPassIntegrator(cutoff_hz)")
    v_al, v_be = clarke(va, vb, vc)
    i_al, i_be = clarke(ia, ib, ic)
    emf = (v_al - r_s_ohm * i_al) + 1j * (v_be - r_s_ohm * i_be)   # space vector, V
    t = np.arange(emf.size) / float(fs)
    ws = 2 * math.pi * float(supply_freq_hz)
    if isinstance(integrator, Detrended):
        lam = cumulative_trapezoid(emf, dx=1.0 / float(fs), initial=0.0)
        # least squares of (constant, centred ramp, the supply's cosine and sine) by its normal equations, built
        # from dot products: the four columns are nearly orthogonal over many supply periods, so the 4 x 4
        # system is well conditioned, and no N x 4 matrix or complex temporary is made (an SVD of the stacked
        # basis, np.linalg.lstsq, took a third of a current record's methods)
        tc = t - t.mean()
        cols = (np.ones_like(t), tc, np.cos(ws * t), np.sin(ws * t))
        gram = np.array([[np.dot(a, b) for b in cols] for a in cols])
        rhs = np.array([[np.dot(a, lam.real), np.dot(a, lam.imag)] for a in cols])
        coef = np.linalg.solve(gram, rhs)
        return lam.real - (coef[0, 0] + coef[1, 0] * tc), lam.imag - (coef[0, 1] + coef[1, 1] * tc)
    else:
        wc = 2 * math.pi * integrator.cutoff_hz
        b, a = signal.bilinear([1.0], [1.0, wc], fs=float(fs))    # 1 / (s + w_c), trapezoidal
        lam = signal.lfilter(b, a, emf) * (1 - 1j * wc / ws)      # exact at w_s (Hu & Wu 1998)
    return lam.real, lam.imag


def electromagnetic_torque(v_abc, i_abc, fs, *, r_s_ohm, poles, supply_freq_hz, integrator=Detrended()):
    """Electromagnetic torque, N.m, from the stator voltages (V) and currents (A) (module docstring):
    ``T_e = (3/2) (P/2) (lambda_alpha i_beta - lambda_beta i_alpha)``; ``poles`` = P, an even integer."""
    if isinstance(poles, bool) or not isinstance(poles, (int, np.integer)) or poles < 2 or poles % 2:
        raise ValueError(f"poles = {poles!r}; allowed: an even integer >= 2")
    lam_al, lam_be = stator_flux(v_abc, i_abc, fs, r_s_ohm=r_s_ohm, supply_freq_hz=supply_freq_hz,
                                 integrator=integrator)
    i_al, i_be = clarke(*i_abc)
    return 1.5 * (poles / 2) * (lam_al * i_be - lam_be * i_al)
