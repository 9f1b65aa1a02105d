"""The report over fault types (docs/detectability_map.md, "The map over fault types (v2)"), from the v2 map
(:func:`cemg.study.fault_map.fault_detectability_map`): per fault type, the lowest SNR at which each channel
detects the fault's largest and smallest size at the base condition, whether the current matches the
vibration (within 10 dB), how that answer moves with each condition varied alone, and, where the current never
detects, whether its features move at all noise-free (noise-limited) or not (physically absent from them).

Rules (the v1 report's, :mod:`cemg.study.map_report`): "detected from an SNR" means detected at that SNR and at
every higher one, noise-free included (``lowest_snr``); SNRs are the white-noise axis (``measurement = "awgn"``)
in the map's convention (``snr_reference``, the fluctuating part for the shipped maps) and, beside it, the
mean SNR of the same noise as given (``snr_as_given_db``). "Matches" means the current's lowest SNR is at most
``MATCH_DB`` = 10 dB above the vibration's (the issue's margin).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from cemg.study.detectability import AUC_DETECTED
from cemg.study.fault_map import ANY, ANY_CORRECTED, CONDITIONS, fault_order

MATCH_DB = 10.0
AWGN = "awgn"
#: the base condition: the default scenario's direct-on-line supply (400 V, 50 Hz, 4 poles: 25 Hz synchronous
#: pinion speed, study/scenarios/default.toml) and the GearPair's default sliding friction coefficient 0.06
#: (fmu/common/gear_pair.h, after Vaishya & Singh 2001), measured through white noise
BASE = {"supply": "dol", "speed_Hz": 25.0, "friction_mu": 0.06, "measurement": AWGN}
FACTOR_WORDS = {"supply": "supply", "speed_Hz": "pinion speed (Hz)", "friction_mu": "friction mu",
                "gear_torque_Nm": "gear torque (N.m)", "record_s": "record (s)", "measurement": "sensor preset"}


def base_condition(fmap: pd.DataFrame, base: dict | None = None) -> dict:
    """The base condition over every CONDITION: ``BASE`` updated with ``base``; the load (``gear_torque_Nm``)
    defaults to the one with the most map rows (the grid's centre of the one-factor variations; ties: the
    largest) and the record to the longest. A value the map does not hold is an error naming the key and the
    values it holds."""
    b = {**BASE, **(base or {})}
    if "gear_torque_Nm" not in b:
        counts = fmap.groupby("gear_torque_Nm").size()
        b["gear_torque_Nm"] = float(counts[counts == counts.max()].index.max())
    if "record_s" not in b:   # the record most cells hold (the few long records are a variation of it)
        counts = fmap.groupby("record_s").size()
        b["record_s"] = float(counts[counts == counts.max()].index.max())
    for key in CONDITIONS:
        held = sorted(fmap[key].unique(), key=str)
        if not any(_same(v, b[key], key) for v in held):
            raise ValueError(f"fault map report: the base condition's {key} = {b[key]!r} is not in the map "
                             f"(it holds {', '.join(map(str, held))}); pass base={{'{key}': ...}}")
    return b


#: conditions compared as nominal values: a commanded speed within 1 % is the same operating point (the FOC
#: template holds 156.71 rad/s, 24.94 Hz, the speed the grid-fed motor runs at under "25 lb", against the grid's
#: 25 Hz synchronous speed: one condition, "the pinion near 25 Hz")
NOMINAL_RTOL = {"speed_Hz": 0.01}


def _same(a, b, key: str | None = None) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return bool(np.isclose(float(a), float(b), rtol=NOMINAL_RTOL.get(key, 1e-9), atol=1e-12))


def at(fmap: pd.DataFrame, cond: dict) -> pd.DataFrame:
    """The rows whose conditions equal ``cond`` (the keys it gives)."""
    keep = np.ones(len(fmap), bool)
    for key, value in cond.items():
        col = fmap[key]
        if isinstance(value, str) or col.dtype == object or pd.api.types.is_string_dtype(col):
            keep &= (col == value).to_numpy(bool)
        else:
            keep &= np.isclose(col.to_numpy(float), float(value), rtol=NOMINAL_RTOL.get(key, 1e-9), atol=1e-12)
    return fmap[keep]


def lowest_snr(rows: pd.DataFrame, size: float):
    """Of one channel x method x condition's white-noise rows: the lowest finite SNR at which a size <= ``size``
    is detected there and at every higher SNR (noise-free included), as ``(snr_db, snr_as_given_db)``; None
    when no finite SNR is."""
    r = rows[rows["measurement"] == AWGN]
    return _lowest(r["snr_db"].to_numpy(float), r["snr_as_given_db"].to_numpy(float),
                   r["smallest_size"].to_numpy(float), size)


def _lowest(snr: np.ndarray, given: np.ndarray, smallest: np.ndarray, size: float):
    order = np.argsort(snr, kind="stable")[::-1]
    best = None
    for i in order:
        if not (np.isfinite(smallest[i]) and smallest[i] <= size):
            break
        if np.isfinite(snr[i]):
            best = (float(snr[i]), float(given[i]))
    return best


def _curves(rows: pd.DataFrame) -> dict:
    """{(channel, method): (snr_db, snr_as_given_db, smallest_size)} of the white-noise rows, as arrays."""
    r = rows[rows["measurement"] == AWGN]
    cols = [r[c].to_numpy(float) for c in ("snr_db", "snr_as_given_db", "smallest_size")]
    return {key: tuple(c[idx] for c in cols) for key, idx in r.groupby(["channel", "method"], sort=False).indices.items()}


def _snr_words(found, reference: str) -> str:
    if found is None:
        return "never"
    return f"{found[0]:+g} dB ({reference.replace('_', ' ')}; {found[1]:+.1f} dB as given)"


def _size_words(size: float, unit: str) -> str:
    return "the tooth" if unit == "tooth" else f"{size:g} {unit}"


def best_single(rows: pd.DataFrame, size: float, channel: str | None = None, curves: dict | None = None):
    """The single method detecting ``size`` from the lowest SNR (registry order on ties): (name, found)."""
    curves = _curves(rows) if curves is None else curves
    best = (None, None)
    for (ch, name), arrays in curves.items():
        if name in (ANY, ANY_CORRECTED) or (channel is not None and ch != channel):
            continue
        found = _lowest(*arrays, size)
        if found is not None and (best[1] is None or found[0] < best[1][0]):
            best = (name, found)
    return best


def noise_free_auc(rows: pd.DataFrame, size_column: str = "auc_max_size") -> tuple:
    """The best single method's noise-free AUC at the largest size (1: the feature moves the expected way,
    0.5: it does not move, 0: it moves the other way): (AUC, method)."""
    free = rows[(rows["measurement"] == AWGN) & (rows["snr_db"] == np.inf)
                & ~rows["method"].isin([ANY, ANY_CORRECTED])].dropna(subset=[size_column])
    if free.empty:
        return np.nan, None
    top = free.loc[free[size_column].idxmax()]
    return float(top[size_column]), str(top["method"])


def _answer(rows: pd.DataFrame, size: float) -> dict:
    """Per channel at one condition: the best of the methods' (plain and corrected) and the best single
    method's lowest SNR for ``size``."""
    curves, out = _curves(rows), {}
    for ch in sorted(rows["channel"].unique()):
        name, single = best_single(rows, size, ch, curves)
        out[ch] = dict(any=_lowest(*curves[(ch, ANY)], size) if (ch, ANY) in curves else None,
                       corrected=_lowest(*curves[(ch, ANY_CORRECTED)], size) if (ch, ANY_CORRECTED) in curves else None,
                       method=name, single=single)
    return out


def _verdict(ans: dict) -> tuple[str, bool | None]:
    v, c = ans.get("vibration", {}).get("any"), ans.get("current", {}).get("any")
    if c is None and v is None:
        return "neither channel detects it", None
    if c is None:
        return "the current never detects it", False
    if v is None:
        return "the current detects it and the vibration never does", True
    gap = c[0] - v[0]
    ok = gap <= MATCH_DB
    need = f"{gap:g} dB more SNR than" if gap > 0 else "the same SNR as" if gap == 0 else f"{-gap:g} dB less SNR than"
    return f"the current needs {need} the vibration: {'matches' if ok else 'does not match'} within {MATCH_DB:g} dB", ok


def fault_section(fmap: pd.DataFrame, fault_type: str, base: dict, *, figure: Path | None = None,
                  out: Path | None = None) -> list:
    """The markdown lines of one fault type (module docstring)."""
    d = fmap[fmap["fault_type"] == fault_type]
    unit = d["fault_size_unit"].iloc[0]
    ref = d["snr_reference"].iloc[0]
    large = float(d["max_size"].max())
    where = {k: base[k] for k in ("supply", "speed_Hz", "friction_mu", "measurement")}
    lines = [f"### {fault_type.replace('_', ' ')}", "",
             f"Base condition: {base['supply']}, pinion speed {base['speed_Hz']:g} Hz, friction mu = "
             f"{base['friction_mu']:g}, white noise; the lowest SNR from which each channel detects the fault "
             f"(best of the methods; in brackets corrected for their number; the best single method named):", "",
             "| load | record | size | vibration | current | best vibration method | best current method | "
             "current against vibration (best of the methods, uncorrected) |", "|---|---|---|---|---|---|---|---|"]
    never, here = [], at(d, where)
    if here.empty:
        lines[2:] = [f"Not run at the base condition ({', '.join(f'{k} = {v}' for k, v in where.items())}); "
                      "the variations below are around it.", ""]
    for (_, load, T), rows in here.groupby(["gear_torque_Nm", "load", "record_s"]):
        for size in dict.fromkeys([float(rows["min_size"].min()), float(rows["max_size"].max())]):
            ans = _answer(rows, size)
            verdict, _ = _verdict(ans)
            cells = []
            for ch in ("vibration", "current"):
                a = ans.get(ch, {})
                cells.append(f"{_snr_words(a.get('any'), ref)} [{_snr_words(a.get('corrected'), ref)}]")
            for ch in ("vibration", "current"):
                a = ans.get(ch, {})
                cells.append(f"{a.get('method') or '-'}: {_snr_words(a.get('single'), ref)}")
            lines.append(f"| {load} | {T:g} s | {_size_words(size, unit)} | " + " | ".join(cells) + f" | {verdict} |")
        if _answer(rows, large).get("current", {}).get("any") is None:
            auc, name = noise_free_auc(rows[rows["channel"] == "current"])
            never.append((load, T, auc, name))
    lines.append("")
    for load, T, auc, name in never:
        lines.append(f"* {load}, {T:g} s: the current never detects {_size_words(large, unit)} at a finite SNR; "
                     + _why(auc, name))
    if never:
        lines.append("")
    lines += variations(d, base, large, unit, ref)
    if figure is not None:
        lines += [f"![{fault_type}]({figure.relative_to(out).as_posix() if out else figure})", ""]
    return lines


def _why(auc: float, name: str | None) -> str:
    if not np.isfinite(auc):
        return "no noise-free record to tell why."
    if auc == 1.0:
        return (f"noise-free its best method ({name}) moves the expected way (AUC 1): the signature is there, "
                "below the noise (noise-limited).")
    return (f"noise-free even its best method ({name}) reaches AUC {auc:g} (0.5: the feature does not move): the "
            "signature is physically absent from the current's features at this condition.")


def _variation_rows(d: pd.DataFrame, base: dict):
    """(factor, load name, rows) per condition varied alone around the base: the rows of one fault type whose
    other conditions are the base's, at each load the variation was run at (a supply variation at rated load
    is a variation of the base at rated load), where the factor takes a value besides the base's."""
    for factor in CONDITIONS:
        torques = [base["gear_torque_Nm"]] if factor == "gear_torque_Nm" else sorted(d["gear_torque_Nm"].unique())
        for torque in torques:
            others = {k: base[k] for k in CONDITIONS if k != factor}
            if factor != "gear_torque_Nm":
                others["gear_torque_Nm"] = torque
            rows = at(d, others)
            if rows.empty or all(_same(v, base[factor], factor) for v in rows[factor].unique()):
                continue   # nothing varied: the base table says it
            yield factor, str(rows["load"].iloc[0]), rows


def variations(d: pd.DataFrame, base: dict, size: float, unit: str, ref: str) -> list:
    """How the answer for ``size`` moves with each condition varied alone around ``base`` (the other
    conditions at the base): per factor and value, each channel's lowest SNR (white noise) or, for a sensor
    preset, whether it detects and the preset's SNR both ways."""
    lines = []
    for factor, load, rows in _variation_rows(d, base):
        values = sorted(rows[factor].unique(), key=lambda v: (isinstance(v, str), v))
        # the size the variation ran (a one-factor block runs a fault type's largest size, or one below it)
        size = float(rows.loc[~rows[factor].map(lambda v: _same(v, base[factor], factor)), "max_size"].max())
        where = "" if factor == "gear_torque_Nm" else f" at {load}"
        lines += [f"Varying the {FACTOR_WORDS[factor]} alone ({_size_words(size, unit)}{where}; other conditions at "
                  "the base):", ""]
        if factor == "measurement":
            lines += ["| preset | SNR (fluctuating; as given) | vibration detects | current detects |", "|---|---|---|---|"]
            for value in values:
                g = rows[rows["measurement"] == value]
                if value == AWGN:
                    continue
                cells = []
                for ch in ("vibration", "current"):
                    a = g[(g["channel"] == ch) & (g["method"] == ANY)]
                    hit = a["smallest_size"].dropna()
                    cells.append("-" if a.empty else f"{_size_words(hit.min(), unit) if len(hit) else 'nothing'}")
                snr = g[g["method"] == ANY].groupby("channel")[["snr_fluctuating_db", "snr_as_given_db"]].mean()
                snr_txt = "; ".join(f"{ch} {r.snr_fluctuating_db:+.1f} / {r.snr_as_given_db:+.1f} dB"
                                    for ch, r in snr.iloc[::-1].iterrows())
                lines.append(f"| {value} | {snr_txt} | " + " | ".join(cells) + " |")
        else:
            lines += [f"| {FACTOR_WORDS[factor]} | vibration from | current from | current against vibration (best of the methods, uncorrected) | "
                      "current noise-free AUC (best method) |", "|---|---|---|---|---|"]
            for value in values:
                here = at(rows, {factor: value})
                ans = _answer(here, size)
                verdict, _ = _verdict(ans)
                auc, name = noise_free_auc(here[here["channel"] == "current"])
                lines.append(f"| {value:g} |" if not isinstance(value, str) else f"| {value} |")
                lines[-1] += (f" {_snr_words(ans.get('vibration', {}).get('any'), ref)} | "
                              f"{_snr_words(ans.get('current', {}).get('any'), ref)} | {verdict} | "
                              + (f"{auc:g} ({name}) |" if name else "- |"))
        lines.append("")
    return lines


def heat_map(fmap: pd.DataFrame, fault_type: str, base: dict, path: Path) -> Path | None:
    """Smallest size detected, one panel per channel x load at the base condition and the base record: rows =
    methods (then any, any_bonferroni), columns = the white-noise SNR. None (no figure) where the fault was not
    run at the base condition."""
    from cemg.study.report_figures import _plt, method_snr_panel

    plt = _plt()
    d = at(fmap[(fmap["fault_type"] == fault_type) & (fmap["measurement"] == AWGN)],
           {k: base[k] for k in ("supply", "speed_Hz", "friction_mu", "record_s")})
    if d.empty:
        return None
    channels = sorted(d["channel"].unique(), reverse=True)    # vibration first
    loads = list(dict.fromkeys(d.sort_values("gear_torque_Nm")["load"]))
    unit = d["fault_size_unit"].iloc[0]
    top = float(d["max_size"].max())
    fig, axes = plt.subplots(len(channels), len(loads), figsize=(max(5.0, 3.3 * len(loads)),
                                                                 0.3 * 19 * len(channels) + 1), squeeze=False)
    for i, ch in enumerate(channels):
        for j, load in enumerate(loads):
            method_snr_panel(axes[i][j], d[(d["channel"] == ch) & (d["load"] == load)], "smallest_size", top,
                             first_column=j == 0, title=f"{ch}, {load}")
    fig.suptitle(f"{fault_type.replace('_', ' ')}: smallest size detected ({unit}, AUC >= {AUC_DETECTED:g}; '-': none)\n"
                 f"{base['supply']}, {base['speed_Hz']:g} Hz, mu {base['friction_mu']:g}, record {base['record_s']:g} s",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def chance_lines(fmap: pd.DataFrame) -> list:
    """The expected number of chance detections over the map, and what the best-of rows' rules cost."""
    from cemg.study.fault_map import expected_chance_detections

    n, expected = expected_chance_detections(fmap)
    best = fmap[(fmap["method"] == ANY_CORRECTED) & (fmap["snr_db"] != np.inf)].dropna(subset=["auc_threshold"])
    a_k = ", ".join(f"{a:.3g} for the {ch}'s {_n_methods(fmap, ch)} methods on {int(h)} against {int(f)} records"
                    for ch, a, h, f in best[["channel", "auc_threshold", "n_healthy", "n_faulty"]]
                    .drop_duplicates().sort_values(["channel", "auc_threshold"]).itertuples(index=False))
    noisy = fmap[fmap["snr_db"] != np.inf]
    bound = {m: float((g["chance_rate"] * g["n_sizes"]).sum()) for m, g in noisy.groupby("method")
             if m in (ANY, ANY_CORRECTED)}
    return [f"Among the map's {n} noisy single-method (cell, fault type, size) tests, chance alone is expected to "
            f"make about {expected:.1f} detections (the sum of the tests' exact rates of reaching AUC >= "
            f"{AUC_DETECTED:g} with no effect). The best of a channel's methods (`any`) is bounded by that many times "
            f"one method's rate (at most {bound.get(ANY, 0.0):.2g} chance detections over its rows); the corrected "
            f"best (`any_bonferroni`) asks AUC >= a_k instead ({a_k or 'no noisy cell'}), at most "
            f"{bound.get(ANY_CORRECTED, 0.0):.2g} over its rows.", ""]


def _n_methods(fmap: pd.DataFrame, channel: str) -> int:
    return int(fmap.loc[(fmap["channel"] == channel) & ~fmap["method"].isin([ANY, ANY_CORRECTED]), "method"].nunique())


def fault_map_sections(fmap: pd.DataFrame, out: Path, *, base: dict | None = None,
                       figures: bool = True) -> tuple[list, dict]:
    """The report's part over fault types: the chance count, then one section per fault type with its heat map
    (written into ``out / "figures"`` unless ``figures`` is False). Returns (markdown lines, {fault type: figure
    path})."""
    out = Path(out)
    b = base_condition(fmap, base)
    lines = ["## The map over fault types", "", *chance_lines(fmap)]
    paths = {}
    for ftype in fault_order(fmap["fault_type"].unique()):
        if figures:
            (out / "figures").mkdir(parents=True, exist_ok=True)
            path = heat_map(fmap, ftype, b, out / "figures" / f"fault_{ftype}.png")
            if path is not None:
                paths[ftype] = path
        lines += fault_section(fmap, ftype, b, figure=paths.get(ftype), out=out)
    return lines, paths


def write_fault_map(methods: pd.DataFrame, out: Path, *, base: dict | None = None, figures: bool = True) -> dict:
    """The v2 map's own outputs from a sweep's methods table: ``fault_map.csv``
    (:func:`cemg.study.fault_map.fault_detectability_map`), ``fault_aucs.csv`` (every size's AUC,
    :func:`cemg.study.fault_map.fault_auc_table`) and the heat maps; returns the paths, the map and the report
    lines (:func:`fault_map_sections`) for ``report.md``."""
    from cemg.study.fault_map import fault_auc_table, fault_detectability_map

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fmap = fault_detectability_map(methods)
    fmap.to_csv(out / "fault_map.csv", index=False)
    fault_auc_table(methods).to_csv(out / "fault_aucs.csv", index=False)
    lines, paths = fault_map_sections(fmap, out, base=base, figures=figures)
    return {"map": out / "fault_map.csv", "aucs": out / "fault_aucs.csv", "map_table": fmap, "lines": lines,
            "figures": paths}
