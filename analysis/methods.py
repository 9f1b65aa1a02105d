"""Diagnosis methods beside the seed paper's LE/CD of VMD-TSA modes, on one record of either channel.

One record (vibration or stator current, with the pinion angle) gives one row of features, each a method
a condition-monitoring engineer would use, scored later by the AUC of healthy against each crack level
(:func:`cemg.study.report.detection_table`):

* TSA on the pinion angle (:mod:`cemg.analysis.tsa`, :mod:`cemg.analysis.indicators`; Zakrajsek et al.
  1993): ``tsa_kurtosis`` of the average, ``tsa_fm4`` of its difference signal, ``tsa_na4``
  (single-record form) of its residual signal, and ``tsa_order_1 ..`` the amplitudes of pinion orders
  1 .. n of the average (units of the signal). For the current this is the current's TSA against the
  pinion angle, after its supply line is taken out (:func:`cemg.analysis.mcsa.remove_line`): the
  sidebands ``f_s +- k f_p`` of a torque oscillation fall at ``f_s / f_p +- k`` pinion orders, close to
  integer orders at the reference speeds (2.005 +- k), so they appear at ``tsa_order_1`` and ``_3``,
  attenuated by their phase drift over the averaged revolutions (a Dirichlet kernel, 0.67 for 4 s);
* envelope order amplitudes ``env_order_1 ..``: the envelope averaged on the pinion angle, at pinion
  orders 1 .. n (:func:`cemg.analysis.envelope.envelope_order_amplitudes`), units of the signal;
* for the current only (``supply_freq_hz`` given): MCSA (:mod:`cemg.analysis.mcsa`): the sidebands
  ``f_s +- k f_p`` in dBc (``mcsa_lower_k_db``, ``mcsa_upper_k_db``; ``mcsa_sideband_db`` = the stronger
  first sideband, the practitioners' reading) and the local floor beside it (``mcsa_floor_db``). A record
  too short to resolve the sidebands (:func:`cemg.analysis.mcsa.min_record_s`, 1.1 s at 24.9 Hz with the
  Dolph-Chebyshev window) gets NaN there and ``mcsa_readable = 0``: it is no MCSA record.

``f_p`` is the mean pinion frequency over the record, from the angle.
"""
from __future__ import annotations

import numpy as np

from . import indicators
from .envelope import envelope_order_amplitudes
from .mcsa import min_record_s, remove_line, sideband_levels
from .tsa import tsa, tsa_difference, tsa_residual

__all__ = ["diagnosis_methods", "method_names"]


def method_names(*, current: bool, n_orders: int = 3, mcsa_k=(1, 2), scored=False) -> list:
    """The feature names :func:`diagnosis_methods` returns for a channel, in its order; ``scored=True``
    leaves out ``mcsa_floor_db`` (the reference a sideband is read against) and ``mcsa_readable``, which are
    no methods."""
    names = ["tsa_kurtosis", "tsa_fm4", "tsa_na4"] + [f"tsa_order_{q}" for q in range(1, n_orders + 1)]
    names += [f"env_order_{q}" for q in range(1, n_orders + 1)]
    if current:
        names += ["mcsa_sideband_db"] + ([] if scored else ["mcsa_floor_db"])
        names += [f"mcsa_{side}_{k}_db" for k in mcsa_k for side in ("lower", "upper")]
        names += [] if scored else ["mcsa_readable"]
    return names


def diagnosis_methods(x, fs, angle, *, mesh_order, supply_freq_hz=None, n_orders=3, mcsa_k=(1, 2),
                      window="chebwin", points_per_rev=4000) -> dict:
    """Every method's feature of one record (see the module docstring); a dict name -> value.

    Parameters
    ----------
    x : array_like (N,)
        The record (m, m/s^2 or A), sampled at ``fs`` Hz, noise already added if any.
    angle : array_like (N,)
        Pinion angle at every sample, rad, unwrapped and increasing.
    mesh_order : int
        Pinion tooth count (mesh order of the pinion TSA).
    supply_freq_hz : float, optional
        Supply frequency, Hz: given for a stator current (adds the MCSA features and takes the line out
        before the TSA), None for vibration.
    n_orders : int
        Pinion orders read from the TSA and the envelope average.
    mcsa_k : sequence of int
        Sideband orders of the MCSA.
    window : str
        MCSA window (:data:`cemg.analysis.mcsa.WINDOWS`); Dolph-Chebyshev by default because a
        noise-free record's sidebands lie 140 dB or more below the line, under a Hann window's leakage.
    """
    a = np.asarray(x, dtype=float)
    th = np.asarray(angle, dtype=float)
    if a.ndim != 1 or th.shape != a.shape:
        raise ValueError(f"x and angle must be 1-D arrays of the same length (got {a.shape} and {th.shape})")
    if isinstance(n_orders, bool) or not isinstance(n_orders, (int, np.integer)) or n_orders < 1:
        raise ValueError(f"n_orders = {n_orders!r}; allowed an integer >= 1")
    out = {}
    f_p = (th[-1] - th[0]) / (2 * np.pi) * fs / (a.size - 1)
    if supply_freq_hz is not None and a.size / fs < min_record_s(f_p, window):
        out = dict.fromkeys([n for n in method_names(current=True, n_orders=n_orders, mcsa_k=mcsa_k)
                             if n.startswith("mcsa_")], np.nan)
        out["mcsa_readable"] = 0
    elif supply_freq_hz is not None:
        sb = sideband_levels(a, fs, supply_freq_hz=supply_freq_hz, shaft_freq_hz=f_p, k=mcsa_k, window=window)
        first = [sb["lower_db"][0], sb["upper_db"][0]]
        pick = int(np.nanargmax(first))
        out["mcsa_sideband_db"] = float(first[pick])
        out["mcsa_floor_db"] = float((sb["floor_lower_db"][0], sb["floor_upper_db"][0])[pick])
        for i, k in enumerate(sb["k"]):
            out[f"mcsa_lower_{k}_db"] = float(sb["lower_db"][i])
            out[f"mcsa_upper_{k}_db"] = float(sb["upper_db"][i])
        out["mcsa_readable"] = 1
    signal = a if supply_freq_hz is None else remove_line(a, fs, supply_freq_hz=supply_freq_hz)[0]
    avg = tsa(signal, fs, angle=th, points_per_rev=points_per_rev).average
    orders = indicators.mesh_harmonic_amplitudes(avg, 1, n_harmonics=int(n_orders))
    env = envelope_order_amplitudes(a, fs, th, orders=int(n_orders), points_per_rev=points_per_rev)
    res = dict(tsa_kurtosis=float(indicators.kurtosis(avg)),
               tsa_fm4=float(indicators.fm4(tsa_difference(avg, mesh_order))),
               tsa_na4=float(indicators.na4(tsa_residual(avg, mesh_order))),
               **{f"tsa_order_{q}": float(v) for q, v in enumerate(orders, start=1)},
               **{f"env_order_{q}": float(v) for q, v in enumerate(env, start=1)})
    return {**res, **out}
