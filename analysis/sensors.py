"""Measurement chains: a current sensor or an accelerometer, then a data-acquisition (DAQ) channel.

A simulated record (sampled at ``fs_in``, 100 kHz in the project's runs) stands for the continuous quantity
(A, or m/s^2). :func:`measure` passes it through (docs/sensors.md gives the equations and sources)

1. the sensor: its analog transfer ``H(s)`` (a low-pass for a current transducer, the mounting resonance for
   an accelerometer), its sensitivity (V per unit), its output offset (V) and its white output noise;
2. the DAQ: its white input noise, its anti-alias filter and the decimation to its sample rate, and its
   quantiser (:func:`adc`);
3. back to the input's units through the sensor's nominal sensitivity, as acquisition software does.

Analog transfers are applied as digital IIR filters from the bilinear (Tustin) transform, prewarped at
``f_w = min(f_c, fs_in / 4)`` (Oppenheim & Schafer, "Discrete-Time Signal Processing", 3rd ed., 2010,
sec. 7.2.2): the digital response equals the analog one at ``f_w`` (the corner or the resonance when it
lies in the lower half of the record's band) and the bilinear map keeps every gain value, only warping the
frequency axis, so a resonance's peak gain is exact. A corner above ``fs_in / 4`` (a 393 kHz current
transducer pole, a 50 kHz stud-mounted resonance at 100 kHz) is matched at ``fs_in / 4`` = 25 kHz, the top
of the widest DAQ passband here (0.45 x 51.2 kS/s = 23 kHz); below it the warping lowers the gain of a
50 kHz, Q = 30 resonance by at most 3.3 % up to 23 kHz (1.8 % up to 11.5 kHz; docs/sensors.md), within
the data sheet's +-5 % frequency-response band.

Each :class:`Record` states the SNR the chain's random part (sensor and DAQ noise, quantisation, clipping)
has against the clean input through the chain's linear part, both ways of :mod:`cemg.analysis.noise` (on
the whole signal, ``as_given``; on its fluctuating part), and the SNR of the white noise that
:func:`cemg.analysis.noise.awgn` would have to add at the input rate for the same noise density in the
record's band (the record's SNR minus ``10 log10(fs_in / fs_out)``): the record's place on the study's
SNR axis.

Noise from ``numpy.random.default_rng(seed)``: a seed gives the same record.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache

import numpy as np
from scipy import signal

__all__ = ["G_N", "CurrentSensor", "Accelerometer", "DecimationFIR", "Daq", "Quantised", "Record", "adc",
           "measure", "LA_55_P", "PCB_352C33", "NI_9234", "NI_9215", "IDEAL_DAQ", "PresetChain", "PRESET_CHAINS",
           "preset_chain"]

#: standard acceleration of gravity, m/s^2 per g (3rd CGPM 1901; ISO 80000-3)
G_N = 9.80665

#: largest denominator of the rate ratio fs_out / fs_in (up-sampling factor of the polyphase resampler)
_MAX_UP = 1000


def _positive(name, v, *, allow_inf=False, allow_zero=False):
    ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) \
        and (math.isfinite(v) or (allow_inf and v == math.inf)) and (v > 0 or (allow_zero and v == 0))
    if not ok:
        what = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} = {v!r}; allowed: a finite number {what}" + (" or inf" if allow_inf else ""))


def _finite(name, v):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
        raise ValueError(f"{name} = {v!r}; allowed: a finite number")


@dataclass(frozen=True)
class CurrentSensor:
    """A current transducer: ``v = sensitivity * H(s) i + offset + noise``.

    Attributes
    ----------
    name : str
    sensitivity_v_per_a : float
        Output volts per primary ampere (> 0), the burden resistor included for a current-output transducer.
    offset_v : float
        Output at zero primary current, V.
    noise_density_a_per_rthz : float
        White output noise referred to the primary, A/sqrt(Hz) (one-sided, >= 0).
    bandwidth_hz : float
        -3 dB corner of ``H`` (inf: no low-pass).
    order : {1, 2}
        1: a single pole ``H = 1 / (1 + s / w_c)``, the simplest model consistent with a data sheet's one
        bandwidth figure (a modelling choice, no source: the data sheet states the bandwidth, not the
        response's order; a -1 dB bandwidth ``f_1`` is a -3 dB corner ``f_1 / sqrt(10^0.1 - 1)``);
        2: a second-order Butterworth ``H = w_c^2 / (s^2 + sqrt(2) w_c s + w_c^2)`` (Butterworth, "On the
        theory of filter amplifiers", Wireless Engineer 7, 1930), for a transducer followed by a
        conditioning filter.
    """
    name: str
    sensitivity_v_per_a: float
    offset_v: float = 0.0
    noise_density_a_per_rthz: float = 0.0
    bandwidth_hz: float = math.inf
    order: int = 1

    def __post_init__(self):
        _positive("sensitivity_v_per_a", self.sensitivity_v_per_a)
        _finite("offset_v", self.offset_v)
        _positive("noise_density_a_per_rthz", self.noise_density_a_per_rthz, allow_zero=True)
        _positive("bandwidth_hz", self.bandwidth_hz, allow_inf=True)
        if self.order not in (1, 2) or isinstance(self.order, bool):
            raise ValueError(f"order = {self.order!r}; allowed: 1 (single pole) or 2 (Butterworth)")

    @property
    def volts_per_unit(self) -> float:
        return float(self.sensitivity_v_per_a)

    @property
    def noise_density_v_per_rthz(self) -> float:
        return float(self.noise_density_a_per_rthz * self.sensitivity_v_per_a)

    def analog_zpk(self):
        """Zeros, poles (rad/s) and gain of ``H(s)`` (unit DC gain), and its characteristic frequency, Hz;
        None where there is no low-pass."""
        if self.bandwidth_hz == math.inf:
            return None
        wc = 2 * math.pi * self.bandwidth_hz
        if self.order == 1:
            return np.array([]), np.array([-wc]), wc, self.bandwidth_hz
        z, p, k = signal.butter(2, wc, analog=True, output="zpk")
        return z, p, k, self.bandwidth_hz


@dataclass(frozen=True)
class Accelerometer:
    """A piezoelectric (ICP/IEPE) accelerometer on its mounting: ``v = S H(s) a / g_n + noise``.

    The mounted sensor is a base-excited single-degree-of-freedom system whose output follows the relative
    displacement of its seismic mass, so its acceleration response is
    ``H(s) = w_n^2 / (s^2 + (w_n / Q) s + w_n^2)``, unit gain well below the mounted resonance ``f_n``,
    peak ``Q / sqrt(1 - 1 / (4 Q^2))`` at ``f_n sqrt(1 - 1 / (2 Q^2))`` (Serridge & Licht,
    "Piezoelectric accelerometer and vibration preamplifier handbook", Bruel & Kjaer, 1987, ch. 2). The
    mounting (stud, adhesive, magnet, probe) sets ``f_n``: ISO 5348:2021 "Mechanical vibration and shock -
    Mechanical mounting of accelerometers"; a data sheet gives the stud-mounted value. The low-frequency
    roll-off of the ICP coupling (below 1 Hz) is not modelled.

    Attributes
    ----------
    name : str
    sensitivity_v_per_g : float
        V per g (g = 9.80665 m/s^2), > 0 (100 mV/g -> 0.1).
    noise_density_g_per_rthz : float
        White output noise referred to the input, g/sqrt(Hz), >= 0.
    resonance_hz : float
        Mounted resonance ``f_n``, Hz (inf: none).
    q : float
        Quality factor of the resonance (> 1/sqrt(2) for a peak).
    """
    name: str
    sensitivity_v_per_g: float
    noise_density_g_per_rthz: float = 0.0
    resonance_hz: float = math.inf
    q: float = 30.0

    def __post_init__(self):
        _positive("sensitivity_v_per_g", self.sensitivity_v_per_g)
        _positive("noise_density_g_per_rthz", self.noise_density_g_per_rthz, allow_zero=True)
        _positive("resonance_hz", self.resonance_hz, allow_inf=True)
        _positive("q", self.q)

    @property
    def volts_per_unit(self) -> float:
        """V per m/s^2."""
        return float(self.sensitivity_v_per_g / G_N)

    @property
    def offset_v(self) -> float:
        return 0.0   # ICP output is AC-coupled

    @property
    def noise_density_v_per_rthz(self) -> float:
        return float(self.noise_density_g_per_rthz * self.sensitivity_v_per_g)

    def peak_gain(self) -> float:
        """Analytic peak of ``|H(j w)|`` (Serridge & Licht 1987), 1 where there is no peak."""
        return self.q / math.sqrt(1 - 1 / (4 * self.q ** 2)) if self.q > 1 / math.sqrt(2) else 1.0

    def analog_zpk(self):
        if self.resonance_hz == math.inf:
            return None
        wn = 2 * math.pi * self.resonance_hz
        p = np.roots([1.0, wn / self.q, wn * wn])
        return np.array([]), p, wn * wn, self.resonance_hz


@dataclass(frozen=True)
class DecimationFIR:
    """The anti-alias filter of a delta-sigma ADC: a near-brickwall linear-phase FIR ahead of the decimation,
    here a Kaiser-window design (Kaiser, "Nonrecursive digital filter design using the I0-sinh window
    function", Proc. IEEE ISCAS 1974; order and window from :func:`scipy.signal.kaiserord`, which gives equal
    ripple ``10^(-A/20)`` in pass and stop band). Band edges as fractions of the output rate: the
    alias-free band ends at ``passband_edge``, content above ``stopband_edge`` is attenuated by at least
    ``stopband_attenuation_db`` (what lies between aliases into ``(passband_edge, 1/2)`` only)."""
    passband_edge: float = 0.45
    stopband_edge: float = 0.55
    stopband_attenuation_db: float = 100.0

    def __post_init__(self):
        for name in ("passband_edge", "stopband_edge", "stopband_attenuation_db"):
            _positive(name, getattr(self, name))
        if not self.passband_edge < 0.5 <= self.stopband_edge < 1:
            raise ValueError(f"passband_edge = {self.passband_edge!r}, stopband_edge = {self.stopband_edge!r}; "
                             f"allowed: passband_edge < 0.5 <= stopband_edge < 1 (fractions of the output rate)")
        if self.stopband_attenuation_db < 21:
            raise ValueError(f"stopband_attenuation_db = {self.stopband_attenuation_db!r}; allowed: >= 21 dB")

    def taps(self, rate_hz: float, fs_out_hz: float) -> np.ndarray:
        """FIR taps at ``rate_hz`` (the up-sampled rate of the resampler) for output rate ``fs_out_hz``; odd
        length, unit DC gain."""
        return _kaiser_taps(float(rate_hz), float(fs_out_hz), self.passband_edge, self.stopband_edge,
                            float(self.stopband_attenuation_db))


@lru_cache(maxsize=16)
def _kaiser_taps(rate, fs_out, f_pass, f_stop, att_db):
    width = (f_stop - f_pass) * fs_out
    # kaiserord's order and beta formulas are empirical (Kaiser 1974) and fall up to ~0.05 dB short: designing
    # for 0.5 dB more makes the stated attenuation a bound (tests/analysis/test_analysis_sensors.py measures it)
    numtaps, beta = signal.kaiserord(att_db + 0.5, width / (rate / 2))
    numtaps += 1 - numtaps % 2    # odd: the resampler centres a symmetric filter of odd length exactly
    h = signal.firwin(numtaps, 0.5 * (f_pass + f_stop) * fs_out, window=("kaiser", beta), fs=rate)
    h.setflags(write=False)
    return h


@dataclass(frozen=True)
class Daq:
    """One DAQ channel: white input noise, anti-alias filter and resampling to ``sample_rate_hz``, then
    the quantiser :func:`adc` (``bits``, input range ``+-full_scale_v``).

    ``anti_alias`` None is a successive-approximation ADC without filter: it samples every
    ``fs_in / sample_rate_hz``-th value (which must then be an integer), aliasing what lies above the
    output Nyquist frequency. A :class:`DecimationFIR` resamples by the rational ratio ``up / down =
    sample_rate_hz / fs_in`` (polyphase, :func:`scipy.signal.resample_poly`, the FIR designed at
    ``up fs_in``), as a delta-sigma ADC's decimator does from its modulator rate."""
    name: str
    bits: int
    full_scale_v: float
    sample_rate_hz: float
    anti_alias: DecimationFIR | None = field(default_factory=DecimationFIR)
    noise_density_v_per_rthz: float = 0.0

    def __post_init__(self):
        _check_bits(self.bits)
        _positive("full_scale_v", self.full_scale_v)
        _positive("sample_rate_hz", self.sample_rate_hz)
        _positive("noise_density_v_per_rthz", self.noise_density_v_per_rthz, allow_zero=True)
        if self.anti_alias is not None and not isinstance(self.anti_alias, DecimationFIR):
            raise ValueError(f"anti_alias = {self.anti_alias!r}; allowed: a DecimationFIR or None")

    def rate_ratio(self, fs_in_hz: float) -> tuple[int, int]:
        """``(up, down)``: ``sample_rate_hz / fs_in_hz`` as a ratio of integers, ValueError if there is none
        (with ``up <= 1000``), if it is above 1, or if the channel has no filter and ``up`` is not 1."""
        _positive("fs_in_hz", fs_in_hz)
        r = Fraction(self.sample_rate_hz / fs_in_hz).limit_denominator(_MAX_UP)
        exact = abs(float(r) * fs_in_hz - self.sample_rate_hz) <= 1e-9 * self.sample_rate_hz
        if not exact or r > 1:
            raise ValueError(f"sample_rate_hz = {self.sample_rate_hz!r} of DAQ {self.name!r} for a record at "
                             f"{fs_in_hz:g} Hz: allowed fs_in_hz * up / down <= fs_in_hz for integers "
                             f"up <= {_MAX_UP} and down >= up (e.g. {fs_in_hz / 2:g}, {fs_in_hz / 4:g}, "
                             f"{fs_in_hz * 64 / 125:g} Hz)")
        if self.anti_alias is None and r.numerator != 1:
            raise ValueError(f"sample_rate_hz = {self.sample_rate_hz!r} of DAQ {self.name!r} without anti-alias "
                             f"filter: allowed fs_in_hz / n for an integer n (fs_in_hz = {fs_in_hz:g} Hz)")
        return r.numerator, r.denominator

    def resample(self, x, fs_in_hz: float) -> np.ndarray:
        """``x`` (sampled at ``fs_in_hz``) through the anti-alias filter and decimated to
        ``sample_rate_hz``; sample ``k`` of the output lies at ``k / sample_rate_hz`` s from ``x[0]``."""
        up, down = self.rate_ratio(fs_in_hz)
        a = np.asarray(x, dtype=float)
        if up == down == 1:
            return a.copy()
        if self.anti_alias is None:
            return a[::down].copy()
        h = self.anti_alias.taps(fs_in_hz * up, self.sample_rate_hz)
        # padtype 'line': the record is continued by its end trend, not by zeros (no start/end step)
        return signal.resample_poly(a, up, down, window=np.array(h), padtype="line")

    def lsb_v(self) -> float:
        return 2.0 * self.full_scale_v / 2.0 ** self.bits


def _check_bits(bits):
    if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or not 1 <= bits <= 32:
        raise ValueError(f"bits = {bits!r}; allowed: an integer from 1 to 32")


@dataclass(frozen=True, eq=False)
class Quantised:
    """Output of :func:`adc`: ``values`` (units of the input, multiples of ``lsb``), ``lsb`` (the step q),
    ``n_clipped`` (samples outside the range, set to the end codes)."""
    values: np.ndarray
    lsb: float
    n_clipped: int


def adc(x, bits: int, full_scale: float) -> Quantised:
    """Mid-tread uniform quantiser of a bipolar input range ``[-full_scale, full_scale)`` with ``bits`` bits,
    two's-complement codes ``k`` from ``-2^(bits-1)`` to ``2^(bits-1) - 1``: ``q = 2 full_scale / 2^bits``,
    ``k = round(x / q)`` clipped to the codes, output ``k q`` (Widrow & Kollar, "Quantization noise",
    Cambridge 2008, ch. 1; mid-tread: zero is a code, the input range's top code is ``full_scale - q``).
    An input whose code lies outside is clipped to the end code and counted in ``n_clipped``. Error power
    ``q^2 / 12`` for a busy input that does not clip (Widrow & Kollar ch. 4)."""
    _check_bits(bits)
    _positive("full_scale", full_scale)
    a = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError("x contains NaN or infinite values; allowed: finite numbers")
    q = 2.0 * float(full_scale) / 2.0 ** int(bits)
    k = np.rint(a / q)
    lo, hi = -(2.0 ** (int(bits) - 1)), 2.0 ** (int(bits) - 1) - 1
    n_clipped = int(np.count_nonzero((k < lo) | (k > hi)))
    return Quantised(np.clip(k, lo, hi) * q, q, n_clipped)


@dataclass(frozen=True, eq=False)
class Record:
    """A measured record, units of the input (A, or m/s^2), sampled at ``fs_hz``.

    ``reference`` is the clean input through the chain's linear part (sensor transfer and sensitivity,
    offset, anti-alias filter and decimation, no noise, no quantiser), in the same units and samples;
    ``values - reference`` is what the chain adds at random. ``snr_as_given_db`` and
    ``snr_fluctuating_db`` are ``10 log10(P / P_err)`` with ``P`` the mean square of ``reference`` as given
    and of its fluctuating part (:func:`cemg.analysis.noise.snr_both_ways`). ``rate_offset_db`` =
    ``10 log10(fs_in / fs_hz)``; ``awgn_*_db`` = the record's SNR minus it: the SNR at which
    :func:`cemg.analysis.noise.awgn` on the input record gives the same noise density in the record's band.
    """
    values: np.ndarray
    fs_hz: float
    reference: np.ndarray
    n_clipped: int
    snr_as_given_db: float
    snr_fluctuating_db: float
    rate_offset_db: float
    chain: str

    @property
    def time_s(self) -> np.ndarray:
        """Sample times, s, from the input record's first sample."""
        return np.arange(self.values.size) / self.fs_hz

    @property
    def awgn_as_given_db(self) -> float:
        return self.snr_as_given_db - self.rate_offset_db

    @property
    def awgn_fluctuating_db(self) -> float:
        return self.snr_fluctuating_db - self.rate_offset_db


def _digital_sos(zpk, fs_hz):
    z, p, k, f_c = zpk
    f_w = min(f_c, fs_hz / 4)
    # prewarp (Oppenheim & Schafer 2010, sec. 7.2.2): the bilinear transform at fs2 maps digital f_w onto
    # analog f_w exactly
    fs2 = math.pi * f_w / math.tan(math.pi * f_w / fs_hz)
    zd, pd, kd = signal.bilinear_zpk(z, p, k, fs2)
    return signal.zpk2sos(zd, pd, kd)


def sensor_response(sensor, x, fs_hz: float) -> np.ndarray:
    """``x`` through the sensor's analog transfer ``H`` (unit DC gain), started in its steady state for
    ``x[0]``; units of ``x``."""
    _positive("fs_hz", fs_hz)
    a = np.asarray(x, dtype=float)
    zpk = sensor.analog_zpk()
    if zpk is None:
        return a.copy()
    sos = _digital_sos(zpk, float(fs_hz))
    y, _ = signal.sosfilt(sos, a, zi=signal.sosfilt_zi(sos) * a[0])
    return y


def measure(x, fs_hz: float, sensor: CurrentSensor | Accelerometer, daq: Daq, *, seed) -> Record:
    """The record ``x`` (A for a :class:`CurrentSensor`, m/s^2 for an :class:`Accelerometer`, sampled at
    ``fs_hz``) as the chain ``sensor`` -> ``daq`` measures it (module docstring); noise from
    ``numpy.random.default_rng(seed)`` (keyword, required; None for fresh noise). A clipped record warns
    (RuntimeWarning) and counts its clipped samples in ``n_clipped``."""
    if not isinstance(sensor, (CurrentSensor, Accelerometer)):
        raise ValueError(f"sensor = {sensor!r}; allowed: a CurrentSensor or an Accelerometer")
    if not isinstance(daq, Daq):
        raise ValueError(f"daq = {daq!r}; allowed: a Daq")
    _positive("fs_hz", fs_hz)
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)):
        raise ValueError(f"x must be a finite 1-D record of at least 2 samples (got shape {a.shape})")
    fs = float(fs_hz)
    daq.rate_ratio(fs)
    sens = sensor.volts_per_unit
    clean_v = sens * sensor_response(sensor, a, fs) + sensor.offset_v
    rng = np.random.default_rng(seed)
    # white noise of one-sided density D at rate fs has variance D^2 fs / 2
    sigma_v = math.sqrt((sensor.noise_density_v_per_rthz ** 2 + daq.noise_density_v_per_rthz ** 2) * fs / 2)
    noisy_v = clean_v + sigma_v * rng.standard_normal(a.size) if sigma_v > 0 else clean_v
    ref_v = daq.resample(clean_v, fs)
    quant = adc(daq.resample(noisy_v, fs), daq.bits, daq.full_scale_v)
    if quant.n_clipped:
        warnings.warn(f"measure: {quant.n_clipped} of {quant.values.size} samples clipped at the +-"
                      f"{daq.full_scale_v:g} V range of {daq.name!r} ({sensor.name!r}, {sens:g} V per unit)",
                      RuntimeWarning, stacklevel=2)
    values, reference = quant.values / sens, ref_v / sens
    p_err = float(np.mean((values - reference) ** 2))
    with np.errstate(divide="ignore"):
        snr = [float(10 * np.log10(p / p_err)) if p_err > 0 else math.inf
               for p in (np.mean(reference ** 2), np.var(reference))]
    return Record(values, float(daq.sample_rate_hz), reference, quant.n_clipped, snr[0], snr[1],
                  float(10 * np.log10(fs / daq.sample_rate_hz)), f"{sensor.name} -> {daq.name}")


# ---- presets (values and their sources: docs/sensors.md) ----

#: LEM LA 55-P closed-loop Hall-effect current transducer (LEM data sheet "Current Transducer LA 55-P"):
#: conversion ratio 1:1000 (taken), measuring resistor R_M = 100 ohm (an assumption: the user's choice
#: within the data sheet's range), so 0.1 V/A; offset current +-0.2 mA at 25 C (taken, its maximum) -> 20 mV
#: at R_M; bandwidth DC-200 kHz at -1 dB (taken) -> a single pole at 200 kHz / sqrt(10^0.1 - 1) = 393 kHz;
#: noise density: not on the data sheet as I know it, 10 uA/sqrt(Hz) referred to the primary is an assumption.
LA_55_P = CurrentSensor("LEM LA 55-P (R_M 100 ohm)", sensitivity_v_per_a=1e-3 * 100.0, offset_v=0.2e-3 * 100.0,
                        noise_density_a_per_rthz=10e-6, bandwidth_hz=200e3 / math.sqrt(10 ** 0.1 - 1), order=1)

#: PCB Piezotronics 352C33 ICP accelerometer (PCB data sheet "Model 352C33"): sensitivity 100 mV/g
#: (taken), measurement range +-50 g pk (taken; 5 V of output), mounted (stud) resonant frequency
#: >= 50 kHz (taken as 50 kHz), broadband resolution 0.00015 g rms over 1 Hz - 10 kHz (taken) -> a white
#: density of 0.00015 / sqrt(9999 Hz) = 1.5 ug/sqrt(Hz) (an assumption: the data sheet's spectral noise
#: rises below 100 Hz); Q = 30 is an assumption (no data sheet gives it; about +30 dB, typical of undamped
#: piezoelectric accelerometers per Serridge & Licht 1987).
PCB_352C33 = Accelerometer("PCB 352C33 (stud)", sensitivity_v_per_g=0.100,
                           noise_density_g_per_rthz=0.00015 / math.sqrt(9999.0), resonance_hz=50e3, q=30.0)

#: NI 9234 (NI data sheet "NI 9234"): 24-bit delta-sigma, +-5 V input range, 51.2 kS/s maximum (taken;
#: 51.2 kS/s / n), alias-free bandwidth 0.45 fs, stopband 0.55 fs, rejection 100 dB (taken, from memory of the
#: data sheet: check before citing in a paper); input noise: an assumption derived from a 102 dB dynamic
#: range re the full-scale sine's RMS over the 0.45 fs band: 3.54 V x 10^(-102/20) / sqrt(23.04 kHz) =
#: 0.19 uV/sqrt(Hz).
NI_9234 = Daq("NI 9234", bits=24, full_scale_v=5.0, sample_rate_hz=51_200.0, anti_alias=DecimationFIR(0.45, 0.55, 100.0),
              noise_density_v_per_rthz=(5.0 / math.sqrt(2)) * 10 ** (-102 / 20) / math.sqrt(0.45 * 51_200.0))

#: NI 9215 (NI data sheet "NI 9215"): 16-bit successive-approximation ADC, +-10 V, 100 kS/s per channel
#: simultaneous (taken), no anti-alias filter (taken); input noise: 1 LSB rms over 0-50 kHz is an assumption
#: (0.305 mV / sqrt(50 kHz) = 1.36 uV/sqrt(Hz)).
NI_9215 = Daq("NI 9215", bits=16, full_scale_v=10.0, sample_rate_hz=100_000.0, anti_alias=None,
              noise_density_v_per_rthz=(20.0 / 2 ** 16) / math.sqrt(50_000.0))

#: a channel that adds nothing measurable at 100 kHz: 32 bits over +-100 V (q = 47 nV), no noise, no filter
IDEAL_DAQ = Daq("ideal", bits=32, full_scale_v=100.0, sample_rate_hz=100_000.0, anti_alias=None)


# ---- measurement chains by name (the sweep's measurement axis, docs/sweeps.md) ----

@dataclass(frozen=True)
class PresetChain:
    """A named measurement chain: ``sensor`` -> ``daq`` (:func:`measure`). ``quantity`` is what the sensor
    measures: ``"current"`` (A, a :class:`CurrentSensor`) or ``"acceleration"`` (m/s^2, an
    :class:`Accelerometer`)."""
    name: str
    sensor: CurrentSensor | Accelerometer
    daq: Daq

    @property
    def quantity(self) -> str:
        return "current" if isinstance(self.sensor, CurrentSensor) else "acceleration"

    def parameters(self) -> dict:
        """Every parameter of the chain (a JSON-able dict: the class and fields of the sensor and the DAQ, the
        anti-alias filter's included), so that a cache key changes with any of them, not only the name."""
        def of(obj):
            return {"type": type(obj).__name__, **dataclasses.asdict(obj)}

        return {"name": self.name, "sensor": of(self.sensor), "daq": of(self.daq)}

    def measure(self, x, fs_hz: float, *, seed) -> Record:
        """:func:`measure` of ``x`` through this chain."""
        return measure(x, fs_hz, self.sensor, self.daq, seed=seed)


#: the measurement chains a sweep's ``[noise] presets`` may name: each sensor preset on each DAQ preset
#: (values and sources above and in docs/sensors.md); "ideal" is :data:`IDEAL_DAQ` (the sensor alone)
PRESET_CHAINS = {c.name: c for c in (
    PresetChain("LA55P_NI9234", LA_55_P, NI_9234),
    PresetChain("LA55P_NI9215", LA_55_P, NI_9215),
    PresetChain("LA55P_ideal", LA_55_P, IDEAL_DAQ),
    PresetChain("PCB352C33_NI9234", PCB_352C33, NI_9234),
    PresetChain("PCB352C33_NI9215", PCB_352C33, NI_9215),
    PresetChain("PCB352C33_ideal", PCB_352C33, IDEAL_DAQ),
)}


def preset_chain(name: str) -> PresetChain:
    """The chain of :data:`PRESET_CHAINS` called ``name``; ValueError listing the allowed names."""
    try:
        return PRESET_CHAINS[name]
    except (KeyError, TypeError):
        raise ValueError(f"measurement preset {name!r}; allowed {sorted(PRESET_CHAINS)}") from None
