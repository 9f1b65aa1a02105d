"""The report of a methods-only sweep (``[analysis] chain = false``, e.g. the shipped detectability map):
``map.csv`` (:func:`cemg.study.detectability.detectability_map`), heat maps and ``report.md`` with the map's
numbers and the physics of where the stator current sees the crack and where it does not.

Heat maps: one figure per record length, one panel per channel x load, rows = methods, columns = SNR
(with its convention), colour and text = the smallest crack level detected ("-" = none).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from cemg.study.detectability import AUC_DETECTED, detectability_map


def is_fault_map(spec) -> bool:
    """Whether a methods-only sweep is a map over fault types or conditions (several [[grid]] tables, or a
    fault axis besides the crack level): its report is the v2 map's (:mod:`cemg.study.fault_map_report`)."""
    from cemg.study.sweep_spec import FAULT_AXES

    return len(spec.grids) > 1 or any(a in spec.grid for a in FAULT_AXES if a != "crack_percent")


def write_map_report(spec, res) -> dict:
    """Write ``map.csv``, ``figures/detectability_T<s>s.png`` and ``report.md`` into the sweep's output
    folder (a map over fault types: ``fault_map.csv``, ``fault_aucs.csv``, ``figures/fault_<type>.png``);
    returns their paths and the map."""
    from cemg.study.dataset import dataset_sentence

    if is_fault_map(spec):
        return write_fault_map_report(spec, res)
    return write_map_outputs(res.methods, Path(res.output_dir), source=str(spec.source),
                             snr_reference=spec.snr_reference, dataset=dataset_sentence(res),
                             transfer=transfer_cases(spec, res.methods) if spec.transfer else None)


def transfer_cases(spec, methods: pd.DataFrame) -> dict:
    """The cases whose linearised paths the report prints (``[report] transfer = true``): the largest crack of
    the map at each of its gear torques, on the sweep's scenario (other case axes at their defaults)."""
    from cemg.study.case import Case

    crack = float(methods["crack_percent"].max())
    return {f"{crack:g} % at {t:g} N.m": Case(crack_percent=crack, gear_torque_Nm=float(t), template=spec.scenario)
            for t in sorted(methods["gear_torque_Nm"].unique())}


#: the Case knobs a methods row carries as labels, from which a fault's transfer case is rebuilt
_CASE_LABELS = ("crack_percent", "crack_start", "crack_angle_deg", "crack_path", "gear_torque_Nm", "V_ll_V",
                "f_s_Hz", "speed_Hz", "friction_mu", "template", "spall_depth_um", "spall_length_mm",
                "spall_position_mm", "missing_tooth", "broken_tooth", "pinion_runout_um", "gear_runout_um",
                "pitch_error_um")


def fault_transfer_cases(methods: pd.DataFrame, base: dict) -> dict:
    """The cases whose linearised paths the v2 report prints: per fault type, its largest size at the base
    condition's supply, speed and friction and at the largest load of the base, rebuilt from the labels of
    its rows (every fault decomposed on equal terms: stiffness, transmission error, friction, the mode)."""
    from cemg.study.case import Case

    m = methods[(methods["supply"] == base["supply"]) & np.isclose(methods["speed_Hz"], base["speed_Hz"])
                & np.isclose(methods["friction_mu"], base["friction_mu"])]
    if m.empty:
        return {}
    torque = float(m["gear_torque_Nm"].max())
    m = m[np.isclose(m["gear_torque_Nm"], torque)]
    cases = {}
    for fault in sorted(set(m["fault_type"]) - {"healthy", "mixed"}):
        rows = m[m["fault_type"] == fault]
        row = rows.loc[rows["fault_size"].idxmax()]
        knobs = {k: row[k] for k in _CASE_LABELS if k in row.index and not _missing(row[k])}
        knobs = {k: (v.item() if hasattr(v, "item") else v) for k, v in knobs.items()}
        if "load" in row.index and isinstance(row["load"], str):   # the preset the map ran (its shipped table)
            knobs.pop("gear_torque_Nm")
            knobs["load"] = row["load"]
        for k in ("missing_tooth", "broken_tooth"):
            if k in knobs:
                knobs[k] = bool(knobs[k])
        cases[f"{fault} {row['fault_size']:g} {row['fault_size_unit']} at {torque:g} N.m"] = Case(**knobs)
    return cases


def _missing(v) -> bool:
    return v is None or (isinstance(v, float) and np.isnan(v))


def write_fault_map_report(spec, res) -> dict:
    """The v2 map's ``report.md`` (:func:`cemg.study.fault_map_report.write_fault_map`) with the linearised
    paths of each fault type at the base condition (``[report] transfer = true``)."""
    from cemg.study.dataset import dataset_sentence
    from cemg.study.fault_map_report import base_condition, write_fault_map

    out = Path(res.output_dir)
    written = write_fault_map(res.methods, out)
    transfer = None
    if spec.transfer:
        transfer = fault_transfer_cases(res.methods, base_condition(written["map_table"]))
    lines = [f"# Detectability map over fault types ({spec.source})", "", dataset_sentence(res), ""] + \
        written["lines"] + [""] + paths_section(transfer)
    report = out / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return {"report": report, "map": written["map"], "map_table": written["map_table"], "figures": written["figures"]}


def write_map_outputs(methods: pd.DataFrame, out: Path, *, source: str = "", snr_reference: str = "",
                      dataset: str = "", transfer: dict | None = None) -> dict:
    """The map's outputs from a methods table (``methods.parquet`` of a sweep); ``dataset``: the sentence
    on the sweep's labelled data set, after the bottom line; ``transfer``: label -> Case whose linearised
    paths (:func:`cemg.study.transfer.decomposition_table`) the report prints, or None (a pointer instead)."""
    out = Path(out)
    dmap = detectability_map(methods)
    dmap.to_csv(out / "map.csv", index=False)
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    figures = {f"T{T:g}s": heat_map(dmap, T, figs / f"detectability_T{T:g}s.png") for T in sorted(dmap["record_s"].unique())}
    lines = [f"# Detectability map ({source})", "", " ".join(filter(None, [map_bottom_line(dmap, methods), dataset])),
             ""] + \
        map_section(dmap, methods, figures, out) + paths_section(transfer)
    report = out / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return {"report": report, "map": out / "map.csv", "map_table": dmap, "figures": figures}


def paths_section(transfer: dict | None) -> list:
    """Why the current sees what it sees, computed: the linearised model's paths (docs/linearised_model.md)."""
    head = ["## Paths from the mesh to the stator current (linearised model)", ""]
    if not transfer:
        return head + ["Not computed for this map: set `[report] transfer = true` in the spec (it linearises the "
                       "coupled FMUs at each load, about a minute per case; `cemg.study.transfer`, "
                       "docs/linearised_model.md).", ""]
    from cemg.study.transfer import decomposition_table

    return head + ["The coupled FMUs linearised at each case's operating point (saved FMU states, central "
                   "differences of the stepped co-simulation): each path's share of the current's sidebands, the "
                   "electromechanical mode and what it adds; a crack's own sidebands with the sliding friction on "
                   "and off (mu = 0), each turned into the gear-shaft torque line that gives it.", "",
                   decomposition_table(transfer), ""]


def map_bottom_line(dmap: pd.DataFrame, methods: pd.DataFrame) -> str:
    """The bottom line of the map, from ``map.csv``'s ``method = any`` rows at the longest record: the
    smallest crack level some method of each channel detects, per SNR, over the loads; and the VMD (a
    methods-only sweep makes no decomposition; a methods table with a ``vmd_converged`` column is counted)."""
    from cemg.study import bottom_line as bl

    T = float(dmap["record_s"].max())
    a = dmap[(dmap["method"] == "any") & (dmap["record_s"] == T)]
    smallest = a[["channel", "snr_db", "snr_reference", "load", "smallest_crack_percent"]]
    n_methods = dmap[dmap["method"] != "any"].groupby("channel")["method"].nunique().to_dict()
    pointer = ("The heat maps below are the detectability map (`cemg study --map`; docs/detectability_map.md): "
               "every method, load, record length and SNR.")
    return bl.paragraph(f"`map.csv` at {T:g} s records, over the loads "
                        f"({', '.join(dict.fromkeys(a.sort_values('gear_torque_Nm')['load']))})",
                        bl.detection_sentence(smallest, "load", "load"), n_methods,
                        bl.convergence_sentence(methods if "vmd_converged" in methods else None, False),
                        pointer=pointer, threshold=AUC_DETECTED,
                        chance=bl.chance_sentence(dmap[(dmap["method"] != "any") & (dmap["record_s"] == T)],
                                                  n_methods, AUC_DETECTED))


def _snr_text(snr_db: float, reference: str) -> str:
    from cemg.study.bottom_line import snr_label

    return snr_label(snr_db, reference)


def heat_map(dmap: pd.DataFrame, record_s: float, path: Path) -> Path:
    """One panel per channel x load: methods x SNR, the smallest detected crack level (%)."""
    from cemg.study.report_figures import _plt, method_snr_panel

    plt = _plt()
    d = dmap[dmap["record_s"] == record_s]
    channels = sorted(d["channel"].unique(), reverse=True)   # vibration first
    loads = list(dict.fromkeys(d.sort_values("gear_torque_Nm")["load"]))
    levels = sorted({c for c in d["smallest_crack_percent"].dropna()})
    fig, axes = plt.subplots(len(channels), len(loads), figsize=(3.3 * len(loads), 0.32 * 14 * len(channels) + 1),
                             squeeze=False)
    for i, ch in enumerate(channels):
        for j, load in enumerate(loads):
            method_snr_panel(axes[i][j], d[(d["channel"] == ch) & (d["load"] == load)], "smallest_crack_percent",
                             max(levels or [60]), first_column=j == 0, title=f"{ch}, {load}")
    fig.suptitle(f"Smallest crack level (%) detected, AUC >= {AUC_DETECTED:g}, record {record_s:g} s "
                 "('-': none up to the largest level)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _md(df: pd.DataFrame) -> str:
    from cemg.study.report_text import _table_md

    return _table_md(df)


def summary_table(dmap: pd.DataFrame) -> pd.DataFrame:
    """Best method per channel, load, record length: the smallest crack level per SNR (columns)."""
    a = dmap[dmap["method"] == "any"].copy()
    a["column"] = [_snr_text(s, r) for s, r in zip(a["snr_db"], a["snr_reference"])]
    order = list(dict.fromkeys(a.sort_values("snr_db")["column"]))
    wide = a.pivot_table(index=["channel", "load", "record_s"], columns="column", values="smallest_detected",
                         aggfunc="first").reindex(columns=order).reset_index()
    return wide


def noise_levels(dmap: pd.DataFrame) -> pd.DataFrame:
    """Per channel and nominal SNR: the mean SNR of the added noise on the fluctuating part and as given, dB."""
    a = dmap[(dmap["method"] == "any") & np.isfinite(dmap["snr_db"])]
    t = a.groupby(["channel", "snr_reference", "snr_db"])[["snr_fluctuating_db", "snr_as_given_db"]].mean()
    return t.round(1).reset_index()


def lowest_snr(dmap: pd.DataFrame, channel: str, crack: float, load: str, record_s: float):
    """The lowest finite SNR at which some method of ``channel`` detects ``crack`` (or less) and every higher
    SNR does too; None when no SNR (noise-free aside) does."""
    a = dmap[(dmap["method"] == "any") & (dmap["channel"] == channel) & (dmap["load"] == load)
             & (dmap["record_s"] == record_s)].sort_values("snr_db")
    ok = [(s, np.isfinite(v) and v <= crack) for s, v in zip(a["snr_db"], a["smallest_crack_percent"])]
    best = None
    for s, hit in reversed(ok):
        if not hit:
            break
        if np.isfinite(s):
            best = s
    return best


def map_section(dmap: pd.DataFrame, methods: pd.DataFrame, figures: dict, out: Path) -> list:
    """The report section: settings, the summary table, the numbers of current against vibration and why."""
    from cemg.analysis.statistics import auc_chance_rate

    ref = dmap["snr_reference"].iloc[0]
    n_h = int(dmap.loc[np.isfinite(dmap["snr_db"]), "n_healthy"].max())
    n_c = int(dmap.loc[np.isfinite(dmap["snr_db"]), "n_cracked"].max())
    n_methods = dmap[dmap["method"] != "any"].groupby("channel")["method"].nunique().to_dict()
    n_cells = int(((dmap["method"] != "any") & np.isfinite(dmap["snr_db"])).sum()) * \
        (len([c for c in dmap.columns if c.startswith("auc_")]))
    chance = auc_chance_rate(AUC_DETECTED, n_h, n_c)
    loads = list(dict.fromkeys(dmap.sort_values("gear_torque_Nm")["load"]))
    lengths = sorted(dmap["record_s"].unique())
    lines = ["## The detectability map", "",
             f"Smallest crack level detected by each channel x method (AUC >= {AUC_DETECTED:g} of {n_h} healthy "
             f"against {n_c} cracked records, one per noise seed), per load ({', '.join(loads)}), record length "
             f"({', '.join(f'{T:g} s' for T in lengths)}; the shorter record is the first part of the longer "
             f"run) and SNR. **SNR convention: relative to the {ref.replace('_', ' ')} "
             f"{'part of each channel (the mean removed)' if ref == 'fluctuating' else 'signal'}**; "
             "`map.csv` gives every cell's SNR both ways (`snr_as_given_db`, `snr_fluctuating_db`).", "",
             f"The AUC's resolution is 1/{n_h * n_c} = {1 / (n_h * n_c):.3g}; a method with no effect reaches "
             f"AUC >= {AUC_DETECTED:g} with probability {chance:.2g} on these sizes, so among the map's "
             f"{n_cells} finite-SNR (cell, level) tests about {chance * n_cells:.1f} detections are expected by "
             f"chance ({', '.join(f'{k}: {v} methods' for k, v in n_methods.items())}; the 'any' row takes the "
             "best of them). Noise-free cells have one record per level: there a detection means only that "
             "the feature moves the expected way (deterministic, no statistics).", ""]
    for key, path in figures.items():
        lines += [f"![detectability {key}]({path.relative_to(out).as_posix()})", ""]
    from cemg.study.report_text import methods_section

    lines += ["### The methods", "", *methods_section(list(dict.fromkeys(dmap.loc[dmap["method"] != "any", "method"])))]
    lines += ["Best method per channel (`method = any`), smallest crack detected:", "", _md(summary_table(dmap)), ""]
    lines += [f"The noise levels both ways (mean over the map's records): SNR on the fluctuating part and as "
              f"given, dB, per channel (the map's axis is the {ref.replace('_', ' ')} one):", "",
              _md(noise_levels(dmap)), ""]
    lines += _comparison(dmap, methods, loads, lengths, ref)
    return lines


def _comparison(dmap, methods, loads, lengths, ref) -> list:
    """Where current-based diagnosis matches vibration-based diagnosis, where it fails, and why."""
    T = max(lengths)
    lines = ["### Current against vibration", ""]
    matches, fails = [], []
    for load in loads:
        for crack in sorted(c for c in dmap["smallest_crack_percent"].dropna().unique() if c > 0) or [60.0]:
            v = lowest_snr(dmap, "vibration", crack, load, T)
            c = lowest_snr(dmap, "current", crack, load, T)
            txt = (f"{load}, crack <= {crack:g} %, {T:g} s: vibration from "
                   f"{'never' if v is None else _snr_text(v, ref)}, current from "
                   f"{'never' if c is None else _snr_text(c, ref)}")
            (matches if (c is not None and v is not None and c <= v + 10) else fails).append(txt)
    lines += ["Lowest SNR from which some method detects the crack at every higher SNR (record "
              f"{T:g} s):", ""]
    lines += [f"* {t}" for t in matches + fails] + [""]
    lines += [f"Current matches vibration (within 10 dB) in {len(matches)} of {len(matches) + len(fails)} "
              f"(load, level) pairs; it fails in {len(fails)}.", ""]
    lines += _physics(methods, T)
    return lines


def _physics(methods: pd.DataFrame, T: float) -> list:
    """The sideband levels that decide the current: noise-free dBc of f_s +- f_p per load and crack, against
    the floor of a noisy record of length T."""
    cur = methods[(methods["channel"] == "current") & (methods["record_s"].round(6) == round(T, 6))]
    lines = ["In the current the crack is a pair of sidebands at f_s +- f_p; a method sees it only where those "
             "sidebands stand above the noise floor of the record, which falls by 10 log10(T) dB per bin with the "
             "record length T and rises 1 dB per dB of SNR lost. By which paths the crack reaches them (the "
             "stiffness change, the sliding friction, the electromechanical mode) is computed, not described: "
             "the section on the paths below.", ""]
    if cur.empty or "mcsa_sideband_db" not in cur:
        return lines
    free = cur[~np.isfinite(cur["snr_db"])]
    rows = []
    for (torque, crack), g in free.groupby(["gear_torque_Nm", "crack_percent"]):
        rows.append(dict(gear_torque_Nm=torque, crack_percent=crack, sideband_dbc=g["mcsa_sideband_db"].mean()))
    tab = pd.DataFrame(rows)
    if not tab.empty:
        wide = tab.pivot_table(index="gear_torque_Nm", columns="crack_percent", values="sideband_dbc").round(1)
        wide.columns = [f"crack {c:g} %" for c in wide.columns]
        lines += [f"Noise-free first sideband f_s +- f_p of the current, dBc ({T:g} s record), by gear torque "
                  "(N.m):", "", _md(wide.reset_index()), ""]
    noisy = cur[np.isfinite(cur["snr_db"]) & (cur["crack_percent"] == 0)]
    if not noisy.empty:
        fl = noisy.groupby("snr_db")["mcsa_floor_db"].mean().round(1)
        lines += ["Noise floor beside the sideband (healthy records, mean over seeds and loads), dBc: "
                  + ", ".join(f"{_snr_text(s, cur['snr_reference'].iloc[0])}: {v:g}" for s, v in fl.items()), ""]
        if not tab.empty:
            # white noise: the floor per bin falls 1 dB per dB of SNR and 10 log10 per factor of record length
            s_top, floor_top = float(fl.index.max()), float(fl.loc[fl.index.max()])
            big = tab[tab["crack_percent"] == tab["crack_percent"].max()]
            need = [(t, s_top + (floor_top - sb), T * 10 ** ((floor_top - sb) / 10))
                    for t, sb in zip(big["gear_torque_Nm"], big["sideband_dbc"])]
            lines += [f"So the {tab['crack_percent'].max():g} % crack's sideband reaches the floor of a {T:g} s record "
                      f"only at an SNR of about " + ", ".join(f"{s:+.0f} dB ({t:g} N.m)" for t, s, _ in need)
                      + f", or, at {_snr_text(s_top, cur['snr_reference'].iloc[0])}, with a record of about "
                      + ", ".join(f"{L:.3g} s ({t:g} N.m)" for t, _, L in need)
                      + " (the floor extrapolated from the map's highest SNR, white noise).", ""]
    return lines
