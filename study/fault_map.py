"""The detectability map over fault types and operating conditions (docs/detectability_map.md, "The map over
fault types (v2)"): per channel x cell x fault type x method, the smallest fault size detected against the
healthy records of the same cell.

A **cell** is one operating condition and one measurement: ``supply``, ``speed_Hz``, ``friction_mu``,
``gear_torque_Nm``, ``record_s``, ``measurement`` (``"awgn"``: white noise at ``snr_db``; a sensor/DAQ preset:
``snr_db`` NaN) and ``snr_db`` (+inf: noise-free). Within a cell, each fault type (``fault_type``, not
``"healthy"`` nor ``"mixed"``, which has no single size) is scored size by size (``fault_size`` in
``fault_size_unit``) against the cell's healthy rows, by the rule of :mod:`cemg.study.detectability`: the AUC of
healthy against faulty over the noise seeds, the feature oriented by its method's registered
``expected_direction`` (:mod:`cemg.analysis.registry`), detected at ``AUC >= threshold`` (0.9). On a table with
one fault type (the root crack of the v1 map) the rows of a method are those of
:func:`cemg.study.detectability.detectability_map`, AUC for AUC.

Best of the methods. The ``any`` row takes the smallest size over the channel's methods; it is chosen after
seeing the data, so its chance rate is bounded by Bonferroni, ``n_methods`` times a single method's
(Bonferroni's inequality, P(any of m events) <= sum of their probabilities). The ``any_bonferroni`` row is the
best of the methods **corrected** for their number: a size counts only where some method's AUC reaches
``a_k``, the smallest attainable AUC (a multiple of ``1 / (n_healthy n_faulty)``) with
``n_methods P(AUC >= a_k) <= P(AUC >= threshold)``, so that the family of methods fires by chance no more often
than one method does at the plain threshold (exact Mann-Whitney null, :func:`auc_chance_rate`). Where no
attainable AUC meets that bound (too few records), the corrected row detects nothing (``auc_threshold`` NaN).
Noise-free cells are deterministic (one record per size, no chance to correct for): there ``any_bonferroni``
equals ``any``.
"""
from __future__ import annotations

import re

import numpy as np
import pandas as pd

from cemg.study.detectability import AUC_DETECTED, load_name, scored_methods

#: the conditions of a cell, then the measurement (the map's axes besides the fault)
CONDITIONS = ["supply", "speed_Hz", "friction_mu", "gear_torque_Nm", "record_s", "measurement"]
CELL = CONDITIONS + ["snr_db"]
HEALTHY, MIXED = "healthy", "mixed"
ANY, ANY_CORRECTED = "any", "any_bonferroni"
#: the fault types the map scores, in the report's order; a straight crack of another angle matches CRACK_ANGLE
FAULT_TYPES = ["crack_straight_45deg", "crack_lefm", "broken_tooth", "missing_tooth", "spall", "pinion_runout",
               "gear_runout", "pitch_error"]
CRACK_ANGLE = re.compile(r"crack_straight_\d+(\.\d+)?deg$")
_NEED = set(CELL) | {"channel", "seed", "snr_reference", "snr_as_given_db", "snr_fluctuating_db", "fault_type",
                     "fault_size", "fault_size_unit"}


def is_fault_type(name: str) -> bool:
    """A label of ``fault_type`` that the map knows (healthy and mixed included)."""
    return name in FAULT_TYPES or name in (HEALTHY, MIXED) or bool(CRACK_ANGLE.match(str(name)))


def fault_order(names) -> list:
    """The fault types among ``names`` (not healthy, not mixed) in the report's order: FAULT_TYPES, then
    the other straight-crack angles by name."""
    names = set(names) - {HEALTHY, MIXED}
    return [f for f in FAULT_TYPES if f in names] + sorted(names - set(FAULT_TYPES))


def _checked(methods: pd.DataFrame) -> pd.DataFrame:
    missing = _NEED - set(methods.columns)
    if missing:
        raise ValueError(f"fault_detectability_map: the methods table lacks the column(s) {sorted(missing)}")
    bad = sorted({str(f) for f in methods["fault_type"].unique() if not is_fault_type(f)})
    if bad:
        raise ValueError(f"fault_detectability_map: fault_type {bad} unknown; allowed {[HEALTHY, *FAULT_TYPES, MIXED]} "
                         "or crack_straight_<angle>deg")
    return methods.assign(record_s=methods["record_s"].round(6))


def _scored(methods: pd.DataFrame):
    """Per channel x cell x fault type: (the row's labels, the sizes, the method names, the AUC matrix
    [method, size], the healthy and faulty record counts [method, size]) (module docstring)."""
    from cemg.analysis import registry
    from cemg.analysis import statistics as st

    m = _checked(methods)
    for channel in sorted(m["channel"].unique()):
        names = scored_methods(m, channel)
        signs = np.array([registry.get(n).expected_direction for n in names], float)
        ch = m[m["channel"] == channel]
        # plain arrays once per channel (pandas indexing per cell dominated the cost)
        features = ch[names].to_numpy(float) * signs
        ftypes = ch["fault_type"].astype(str).to_numpy()
        fsizes = ch["fault_size"].to_numpy(float)
        funits = ch["fault_size_unit"].astype(str).to_numpy()
        refs_all = ch["snr_reference"].astype(str).to_numpy()
        given, fluct = ch["snr_as_given_db"].to_numpy(float), ch["snr_fluctuating_db"].to_numpy(float)
        for cell, idx in ch.groupby(CELL, sort=True, dropna=False).indices.items():
            refs = set(refs_all[idx])
            if len(refs) != 1:
                raise ValueError(f"fault_detectability_map: cell {dict(zip(CELL, cell))} mixes SNR conventions {refs}")
            base = dict(channel=channel, **dict(zip(CELL, cell)), load=load_name(cell[3]), snr_reference=refs.pop(),
                        snr_as_given_db=float(given[idx].mean()), snr_fluctuating_db=float(fluct[idx].mean()))
            kinds = ftypes[idx]
            healthy = features[idx[kinds == HEALTHY]]
            h_ok = [healthy[:, j][np.isfinite(healthy[:, j])] for j in range(len(names))]
            for ftype in sorted(set(kinds) - {HEALTHY, MIXED}):
                rows = idx[kinds == ftype]
                units = set(funits[rows])
                if len(units) != 1:
                    raise ValueError(f"fault_detectability_map: fault_type {ftype!r} mixes size units {units}")
                sizes = sorted(set(fsizes[rows].tolist()))
                auc = np.full((len(names), len(sizes)), np.nan)
                n_h = np.zeros(auc.shape, int)
                n_f = np.zeros(auc.shape, int)
                for k, size in enumerate(sizes):
                    values = features[rows[fsizes[rows] == size]]
                    for j, h in enumerate(h_ok):
                        v = values[:, j][np.isfinite(values[:, j])]
                        n_h[j, k], n_f[j, k] = h.size, v.size
                        if h.size and v.size:
                            auc[j, k] = st.auc(h, v)
                yield dict(base, fault_type=ftype, fault_size_unit=units.pop()), sizes, names, auc, n_h, n_f


def fault_auc_table(methods: pd.DataFrame) -> pd.DataFrame:
    """The AUC of healthy against each size of each fault type, per channel x cell x method (single methods
    only; module docstring): columns ``channel``, the CELL, ``load``, ``snr_reference``, ``snr_as_given_db``,
    ``snr_fluctuating_db`` (means over the cell's records, dB), ``fault_type``, ``fault_size_unit``,
    ``fault_size``, ``method``, ``auc`` (NaN: no finite record on a side), ``n_healthy``, ``n_faulty``."""
    rows = [dict(labels, fault_size=size, method=name, auc=auc[j, k], n_healthy=int(n_h[j, k]),
                 n_faulty=int(n_f[j, k]))
            for labels, sizes, names, auc, n_h, n_f in _scored(methods)
            for j, name in enumerate(names) for k, size in enumerate(sizes)]
    return pd.DataFrame(rows)


def corrected_threshold(threshold: float, n_methods: int, n_healthy: int, n_faulty: int) -> float:
    """``a_k``: the smallest attainable AUC (``u / (n_healthy n_faulty)``) at which ``n_methods`` methods with no
    effect reach the rule together no more often than one method reaches ``threshold``:
    ``n_methods P(AUC >= a_k) <= P(AUC >= threshold)`` (Bonferroni; module docstring). NaN where no AUC <= 1
    meets it."""
    from cemg.analysis.statistics import auc_chance_rate

    n = n_healthy * n_faulty
    single = auc_chance_rate(threshold, n_healthy, n_faulty)
    for u in range(int(np.ceil(threshold * n - 1e-9)), n + 1):
        if n_methods * auc_chance_rate(u / n, n_healthy, n_faulty) <= single * (1 + 1e-12):
            return u / n
    return np.nan


def _size_text(size: float, unit: str) -> str:
    if not np.isfinite(size):
        return "none"
    return "tooth" if unit == "tooth" else f"{size:g} {unit}"


def fault_detectability_map(methods: pd.DataFrame, *, threshold: float = AUC_DETECTED) -> pd.DataFrame:
    """The v2 map (module docstring): one row per channel x cell x fault type x method, plus ``any`` and
    ``any_bonferroni``. Columns: ``channel``, ``method``, ``fault_type``, the CELL, ``load``, the SNR both ways,
    ``smallest_detected`` (text, ``"none"``), ``smallest_size`` (in ``fault_size_unit``; NaN: none),
    ``min_size`` and ``max_size`` (the sizes run), ``n_sizes``, ``auc_min_size``, ``auc_max_size`` (the AUC at
    those sizes; the best method's for the best-of rows), ``n_healthy``, ``n_faulty`` (the most records of one size), ``auc_threshold`` (the rule's AUC:
    ``threshold``, or ``a_k`` for ``any_bonferroni``), ``chance_rate`` (P(a method with no effect reaches the
    row's rule) per size: exact for one method, the Bonferroni bound for ``any``, at most the single rate for
    ``any_bonferroni``)."""
    from cemg.analysis.statistics import auc_chance_rate

    rows = []
    for labels, sizes, names, auc, n_hs, n_fs in _scored(methods):
        # the best-of rows: the counts of the fault type's largest samples
        n_h, n_f = int(n_hs.max(initial=0)), int(n_fs.max(initial=0))
        single = auc_chance_rate(threshold, n_h, n_f) if n_h and n_f else np.nan
        common = dict(labels, min_size=sizes[0], max_size=sizes[-1], n_sizes=len(sizes), n_healthy=n_h, n_faulty=n_f)

        def row(method, a, rule, chance, **counts):
            hit = [s for s, v in zip(sizes, a) if np.isfinite(v) and v >= rule]
            return dict(common, method=method, smallest_size=min(hit) if hit else np.nan,
                        auc_min_size=a[0], auc_max_size=a[-1], auc_threshold=rule, chance_rate=chance,
                        **counts)
        for j, name in enumerate(names):   # a method's own counts (fewer where its feature is NaN)
            nh, nf = int(n_hs[j].max()), int(n_fs[j].max())
            rows.append(row(name, auc[j], threshold, auc_chance_rate(threshold, nh, nf) if nh and nf else np.nan,
                            n_healthy=nh, n_faulty=nf))
        best = np.array([np.nanmax(c) if np.isfinite(c).any() else np.nan for c in auc.T]) if names else \
            np.full(len(sizes), np.nan)
        rows.append(row(ANY, best, threshold, min(1.0, len(names) * single)))
        if labels["snr_db"] == np.inf:      # deterministic: no chance to correct for (module docstring)
            rows.append(dict(rows[-1], method=ANY_CORRECTED))
        else:
            a_k = corrected_threshold(threshold, len(names), n_h, n_f) if n_h and n_f else np.nan
            rows.append(row(ANY_CORRECTED, best, a_k if np.isfinite(a_k) else np.inf,
                            len(names) * auc_chance_rate(a_k, n_h, n_f) if np.isfinite(a_k) else 0.0))
            rows[-1]["auc_threshold"] = a_k
    if not rows:
        return pd.DataFrame()
    out = pd.DataFrame(rows)
    out["smallest_detected"] = [_size_text(s, u) for s, u in zip(out["smallest_size"], out["fault_size_unit"])]
    first_cols = ["channel", "method", "fault_type", *CONDITIONS[:4], "load", *CONDITIONS[4:], "snr_db",
                  "snr_reference", "snr_as_given_db", "snr_fluctuating_db", "smallest_detected", "smallest_size",
                  "fault_size_unit"]
    return out[first_cols + [c for c in out.columns if c not in first_cols]]


def expected_chance_detections(fmap: pd.DataFrame) -> tuple[int, float]:
    """The map's noisy (cell, fault type, size) tests of single methods and the number of detections chance
    alone is expected to make among them: the sum of their chance rates (each test fires with its rate when
    the method has no effect; the expectation of a sum is the sum, whatever the dependence). Noise-free cells
    are deterministic and not counted; preset cells (``snr_db`` NaN) are noisy and counted."""
    single = fmap[~fmap["method"].isin([ANY, ANY_CORRECTED]) & (fmap["snr_db"] != np.inf)
                  & fmap["chance_rate"].notna()]
    return int(single["n_sizes"].sum()), float((single["chance_rate"] * single["n_sizes"]).sum())
