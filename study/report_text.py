"""The Markdown of a study report: the bottom line, the seed paper's conclusions tested, the sections of the
noise levels, the detection, the methods beside LE/CD and the VMD convergence, and the labels they share.
Every sentence with a number is computed from the tables (:mod:`cemg.study.report_tables`).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from cemg.study.bottom_line import snr_label  # noqa: F401  (the report's label of an SNR; re-exported)
from cemg.study.report_tables import _with_reference, methods_table


def classifier_missing_reason(classification: pd.DataFrame) -> str:
    """Why no cross-validated accuracy exists: stratified k-fold needs k >= 2 samples of every crack level
    (one per load and seed) and at least two crack levels."""
    if classification.empty:
        return "no classifier: no feature rows"
    r = classification.iloc[0]
    per_class = r["n_samples"] / max(r["n_classes"], 1)
    return (f"no classifier: cross-validation needs >= 2 crack levels with >= 2 samples each "
            f"(one per load x seed); this study has {int(r['n_classes'])} levels x {per_class:g} samples")


#: the seed paper's conclusions on the chaotic features (its sec. 5): both fall with crack depth
PAPER_TRENDS = (("le_per_rev", "largest Lyapunov exponent", "falls"), ("cd", "correlation dimension", "falls"))


SNR_CONVENTION = {"as_given": "on the signal as given (MATLAB awgn 'measured')",
                  "fluctuating": "on the fluctuating part (mean removed)"}


def _condition_label(r) -> str:
    return f"{snr_label(r['snr_db'], r['snr_reference'])}, {r['load']}"


def trend_claim(trend: pd.DataFrame, feature: str, channel: str, expected: str) -> tuple:
    """Status and numbers of the claim "``feature`` of the VMD-TSA signals ``expected`` (rises/falls) with
    crack depth" on one channel, from :func:`trend_table`.

    Per condition (SNR, convention, load): not testable under the minimum sample rule; else the mode with
    the smallest Holm-adjusted p confirms (significant, in the expected direction), contradicts
    (significant, the other way) or does not confirm. The claim is "not testable" when no condition is,
    "confirmed" when every testable condition confirms, "partly confirmed" when some do, "contradicted"
    when some contradict and none confirm, else "not confirmed"."""
    from cemg.analysis.statistics import format_p

    g = trend[(trend["feature"] == feature) & (trend["channel"] == channel)]
    if g.empty:
        return "not testable", "no data"
    verdicts, parts = [], []
    for _, c in g.groupby(["snr_db", "snr_reference", "load"], sort=True):
        defined = c.dropna(subset=["p_value"])
        if defined.empty:
            parts.append(f"{_condition_label(c.iloc[0])}: no variation")
            continue
        best = defined.loc[defined["p_value"].idxmin()]
        desc = (f"IMF{int(best['mode']) + 1} rho = {best['spearman_rho']:+.2f} "
                f"[{best['rho_ci_low']:+.2f}, {best['rho_ci_high']:+.2f}], J = {best['jt_statistic']:g}, "
                f"{format_p(best['p_holm'], best['p_is_bound']).replace('p', 'p_Holm', 1)} "
                f"(family {int(best['family_size'])}), n = {int(best['n_per_level'])}/level")
        if not best["testable"]:
            parts.append(f"{_condition_label(best)}: not testable, {best['why_not']} (descriptive: {desc})")
            continue
        if best["significant"]:
            v = "confirms" if best["direction"] == expected else "contradicts"
        else:
            v = "does not confirm"
        verdicts.append(v)
        parts.append(f"{_condition_label(best)}: {v}, {desc}")
    if not verdicts:
        status = "not testable"
    elif all(v == "confirms" for v in verdicts):
        status = "confirmed"
    elif "confirms" in verdicts:
        status = "partly confirmed"
    elif "contradicts" in verdicts:
        status = "contradicted"
    else:
        status = "not confirmed"
    return status, "; ".join(parts)


def conclusions(trend: pd.DataFrame, classification: pd.DataFrame) -> list:
    """The seed paper's conclusions, as claims this study can test, each with its test and numbers:
    ``(claim, status, numbers)``."""
    from cemg.analysis.statistics import MIN_REPLICATES

    out = []
    for feature, label, expected in PAPER_TRENDS:
        for channel in ("vibration", "current"):
            status, text = trend_claim(trend, feature, channel, expected)
            out.append((f"The {label} of the VMD-TSA signals {expected} with crack depth ({channel})", status, text))
    if len(classification):
        classification = _with_reference(classification)
    chaotic = (classification[classification["feature_set"] == "chaotic (LE, CD)"] if len(classification)
               else classification)
    for channel in ("vibration", "current"):
        g = chaotic[chaotic["channel"] == channel] if len(chaotic) else chaotic
        claim = f"LE and CD tell the crack levels apart ({channel})"
        g = g.dropna(subset=["accuracy"]) if len(g) else g
        g = g[g["n_samples"] / g["n_classes"] >= MIN_REPLICATES] if len(g) else g
        if g.empty:
            out.append((claim, "not testable", f"no SNR with cross-validated accuracies on >= {MIN_REPLICATES} "
                        "samples per crack level (one per load x seed)" +
                        (f"; {classifier_missing_reason(classification)}" if len(classification) else "")))
            continue
        parts = [f"{r.accuracy:.2f} +- {r.accuracy_sd:.2f} at {snr_label(r.snr_db, r.snr_reference)} "
                 f"(chance {r.chance:.2f}, {r.n_samples / r.n_classes:g} per level)" for r in g.itertuples()]
        ok = (g["accuracy"] > g["chance"] + 0.25).all()
        out.append((claim, "confirmed" if ok else "not confirmed", "cross-validated accuracy " + "; ".join(parts)))
    g = chaotic.dropna(subset=["accuracy"]) if len(chaotic) else chaotic
    g = g[g["n_samples"] / g["n_classes"] >= MIN_REPLICATES] if len(g) else g
    claim = "Current-based diagnosis is comparable to vibration-based diagnosis"
    if g.empty or not {"vibration", "current"} <= set(g["channel"]):
        out.append((claim, "not testable", "no SNR where both channels have cross-validated accuracies"))
    else:
        acc = {ch: g[g["channel"] == ch]["accuracy"].mean() for ch in ("vibration", "current")}
        beats = {ch: bool((g[g["channel"] == ch]["accuracy"] > g[g["channel"] == ch]["chance"] + 0.25).any())
                 for ch in acc}
        if not any(beats.values()):
            status, why = "not confirmed", "neither channel beats chance by 0.25 at any SNR"
        else:
            status = "confirmed" if beats["current"] and acc["current"] >= acc["vibration"] - 0.1 else "not confirmed"
            why = f"channels beating chance by 0.25: {[ch for ch, b in beats.items() if b]}"
        out.append((claim, status, f"mean CV accuracy over the SNRs: current {acc['current']:.2f}, vibration "
                    f"{acc['vibration']:.2f} (chance {g['chance'].iloc[0]:.2f}); {why}"))
    return out


def _table_md(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        cells = [format(v, floatfmt) if isinstance(v, (float, np.floating)) else str(v) for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def methods_prose(names=None) -> str:
    """One paragraph on the methods beside LE/CD, from their records: how many per channel, and that every
    AUC is oriented by the record's expected direction."""
    from cemg.analysis import registry

    records = [registry.get(n) for n in (registry.names() if names is None else names)]
    per_role = [f"{sum(role in m.roles for m in records)}{' apply' if i == 0 else ''} to a {role.value}"
                for i, role in enumerate(registry.ChannelRole)]
    return (f"The methods beside LE/CD ({len(records)}, of which {' and '.join(per_role)}; "
            "`cemg.analysis.registry`) are "
            "listed below with the way a crack is expected to move each, the direction every AUC is oriented "
            "by before the data are seen, their unit (`<signal>`: the analysed signal's) and the source each "
            "follows.")


def methods_section(names=None) -> list:
    """The report lines that describe the methods (a paragraph and the table of their records)."""
    return [methods_prose(names), "", _table_md(methods_table(names)), ""]


def methods_auc_markdown(auc: pd.DataFrame) -> str:
    """One line per channel x load x method, one column per SNR x crack level: the AUC, and its 95 %
    interval where the seeds give one."""
    if auc.empty:
        return "no method rows"
    a = auc.dropna(subset=["auc"]).copy()
    a["column"] = [f"{snr_label(s, r)}, {c} %" for s, r, c in zip(a["snr_db"], a["snr_reference"], a["crack_percent"])]
    a["cell"] = [f"{v:.2f}" + ("" if not np.isfinite(lo) else f" [{lo:.2f}, {hi:.2f}]")
                 for v, lo, hi in zip(a["auc"], a["auc_ci_low"], a["auc_ci_high"])]
    order = list(dict.fromkeys(a.sort_values(["snr_db", "crack_percent"])["column"]))
    wide = a.pivot_table(index=["channel", "load", "feature"], columns="column", values="cell", aggfunc="first")
    wide = wide.reindex(columns=order).fillna("").reset_index()
    return _table_md(wide)


def _chance_auc_note(auc: pd.DataFrame) -> str:
    """How often a method without any effect reaches AUC = 1 on these class sizes: one of the C(n_h + n_c, n_c)
    equally likely orders of the two samples puts every cracked value above every healthy one."""
    from math import comb

    a = auc.dropna(subset=["auc"])
    a = a[(a["n_healthy"] > 1) & (a["n_cracked"] > 1)]
    if a.empty:
        return ""
    n_h, n_c = int(a["n_healthy"].min()), int(a["n_cracked"].min())
    p = 1 / comb(n_h + n_c, n_c)
    return (f"With {n_h} healthy and {n_c} cracked records, a method with no effect reaches AUC = 1 with "
            f"probability {p:.2g}, so among {a['feature'].nunique()} methods some will by chance.")


def study_bottom_line(tables: dict, features: pd.DataFrame, required: bool) -> str:
    """The bottom line of the study report from its detection tables (``detection``: VMD mode x feature;
    ``methods_auc``: the methods beside LE/CD) and the feature rows' VMD convergence."""
    from cemg.study import bottom_line as bl

    parts = [t.assign(method=t["feature"] + ("_imf" + t["mode"].astype(str) if "mode" in t else ""))
             for t in (tables.get("detection"), tables.get("methods_auc")) if t is not None and len(t)]
    detection = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(
        columns=["channel", "snr_db", "snr_reference", "load", "crack_percent", "auc", "method"])
    smallest = bl.smallest_detected(detection, "load")
    n_methods = detection.dropna(subset=["auc"]).groupby("channel")["method"].nunique().to_dict() if len(detection) else {}
    sources = "`detection.csv`" + (" and `methods_auc.csv`" if "methods_auc" in tables else "")
    return bl.paragraph(sources, bl.detection_sentence(smallest, "load", "load"), n_methods,
                        bl.convergence_sentence(features, required),
                        chance=bl.chance_sentence(detection, n_methods))


def vmd_convergence_section(convergence: pd.DataFrame, required: bool) -> list:
    """The report's section on the VMD decompositions that stopped at the iteration cap, per cell."""
    if convergence.empty:
        return []
    bad = convergence[convergence["n_unconverged"] > 0]
    n, m = int(convergence["n_unconverged"].sum()), int(convergence["n_decompositions"].sum())
    lines = ["## VMD convergence", "",
             f"{n} of {m} decompositions did not reach the stopping tolerance within the cap of "
             f"{int(convergence['vmd_max_iter'].max()) - 1} sweeps (`vmd_max_iter` - 1); their features "
             + ("are left out of every table and claim (`require_vmd_convergence = true`)." if required else
                "are kept in every table (`require_vmd_convergence = true` leaves them out; `vmd_max_iter` "
                "raises the cap)."), ""]
    if len(bad):
        lines += ["Cells with unconverged decompositions (all cells: `vmd_convergence.csv`):", "",
                  _table_md(bad, ".3g"), ""]
    return lines


TITLE = "# Reference study: tooth-root crack diagnosis from stator current and vibration"


def empty_report(all_features: pd.DataFrame, convergence: pd.DataFrame, required: bool, dataset: str) -> str:
    """The report of a study whose every decomposition was left out: it says so, never a table of nothing."""
    return "\n".join([TITLE, "", " ".join(filter(None, [study_bottom_line({}, all_features, required), dataset])),
                      "", *vmd_convergence_section(convergence, required)]) + "\n"


def crack_geometry_sentence(cfg) -> str:
    """The crack geometry the study's cases simulate, as their largest crack's stiffness table states it (its
    header's ``crack_model``): the seed paper's study must say which crack it reproduces, since the FE shows the
    geometry decides how much stiffness a crack takes (docs/crack_model.md)."""
    from cemg.study.case import Case, CaseError
    from cemg.stiffness.table_file import read_table

    cracked = [float(c) for c in cfg.cracks if float(c) > 0]
    if not cracked:
        return "Crack geometry: no cracked case."
    try:
        case = Case(crack_percent=max(cracked), load=cfg.loads[0])
        model = read_table(case.table_path()).header.get("crack_model", "not stated in its table")
    except CaseError as exc:
        return f"Crack geometry: not read ({exc})."
    seed = "Tian's straight crack at 45 deg towards the tip, the geometry of the seed paper's crack model" \
        if case._default_geometry else "not the seed paper's geometry"
    return (f"Crack geometry ({seed}; the table of {case.name}): {model}. With this geometry the mesh force "
            "presses the crack faces shut over most of the path (docs/crack_model.md); `Case.crack_angle_deg` and "
            "`crack_path = \"lefm\"` give the cracks that stay open (the map v2 compares them).")


def report_markdown(cfg, tables: dict, features: pd.DataFrame, all_features: pd.DataFrame, required: bool,
                    dataset: str, figures: dict, out) -> str:
    """``report.md`` of a study: its bottom line and settings, the seed paper's claims tested, the sections of
    the tables and the figures (``figures``: key -> path under ``out``)."""
    from cemg.study.report_tables import FEATURES

    conventions = sorted(_with_reference(features)["snr_reference"].unique())
    lines = [TITLE, "", " ".join(filter(None, [study_bottom_line(tables, all_features, required), dataset])), "",
             f"Cases: loads {', '.join(cfg.loads)} x crack {', '.join(f'{c} %' for c in cfg.cracks)}; "
             f"SNR {', '.join(snr_label(s) for s in cfg.snrs_db)} "
             f"{' and '.join(SNR_CONVENTION.get(c, c) for c in conventions)}; channels "
             f"{', '.join(f'{k} (`{v}`)' for k, v in cfg.channels.items())}; noise seeds {list(cfg.seeds)}; "
             f"VMD K = {cfg.K}; TSA {cfg.points_per_rev} points per pinion revolution; LE (Rosenstein) and CD "
             "(Grassberger-Procaccia) with embedding dimension 3 and lag 1 (settings in `features.csv`).", "",
             crack_geometry_sentence(cfg), "",
             *_claims_section(tables, cfg.K, len(FEATURES))]
    lines += vmd_convergence_section(tables["vmd_convergence"], required)
    lines += _tables_sections(tables)
    lines += ["## Current against vibration", "", _table_md(tables["classification"]), "",
              f"![comparison]({figures['comparison'].relative_to(out).as_posix()})", "", "## Figures", ""]
    for key, path in figures.items():
        if key != "comparison":
            lines += [f"### {path.stem.replace('_', ' ')}", "", f"![{key}]({path.relative_to(out).as_posix()})", ""]
    lines += ["## Tables", "", "`features.csv` (every feature of every mode, case, channel, SNR and seed), "
              "`summary.csv` (mean and sd over seeds), `separation.csv` (rank correlations), "
              "`statistics.csv` (trend tests, Holm, effect sizes), `detection.csv` and `detection_summary.csv` "
              "(AUC per VMD mode x feature and crack level), `methods.csv` and `methods_auc.csv` (the methods "
              "beside LE/CD and their AUC), "
              "`noise_levels.csv` (SNR both ways), `vmd_convergence.csv` (VMD decompositions that did not "
              "converge, per cell), "
              "`classification.csv` (classifier accuracy)."]
    return "\n".join(lines) + "\n"


def _claims_section(tables: dict, K: int, n_features: int) -> list:
    """The seed paper's conclusions, each tested (:func:`conclusions`), and how they are tested."""
    from cemg.analysis.statistics import ALPHA, MIN_REPLICATES

    lines = ["## Conclusions of the seed paper, tested", "", "| claim | this study | numbers |", "|---|---|---|"]
    lines += [f"| {c} | **{s}** | {t} |" for c, s, t in conclusions(tables["trend"], tables["classification"])]
    lines += ["", f"Test of a trend: Jonckheere-Terpstra over the crack levels, two-sided, the noise seeds as "
              f"replicates, exact p-values (a seeded permutation test where values tie; printed as bounds, "
              f"never 0), per channel, SNR and load; the family of the {K} VMD modes x {n_features} features "
              f"of each is Holm-corrected, alpha = {ALPHA:g}. A claim is confirmed in a condition when its "
              f"feature's smallest Holm-adjusted p is below alpha in the paper's direction. Effect size: "
              f"Spearman rho with a 95 % bootstrap interval over the seeds. Not testable: fewer than "
              f"{MIN_REPLICATES} seeds per crack level (the noise-free baseline has one), or a family whose "
              "most extreme possible outcome cannot reach alpha after Holm. Classification is confirmed when "
              "the cross-validated accuracy beats chance by 0.25 with at least "
              f"{MIN_REPLICATES} samples per crack level. All tests: `statistics.csv`.", ""]
    return lines


def _tables_sections(tables: dict) -> list:
    """The sections of the noise levels, the detection and the methods beside LE/CD (those with rows)."""
    lines = []
    noise = tables["noise_levels"]
    if not noise.empty:
        lines += ["## Noise levels, both ways", "",
                  "The SNR each record got, measured on the signal as given (`snr_as_given_db`, the seed paper's "
                  "convention) and on its fluctuating part (`snr_fluctuating_db`, mean removed), mean over seeds "
                  "and cases; `snr_reference` is the convention the noise was scaled by.", "",
                  _table_md(noise, ".1f"), ""]
    det = tables["detection_summary"]
    if not det.empty:
        lines += ["## Detection of each crack level (AUC, healthy against the level, over seeds)", "",
                  "Per method (VMD mode x feature, oriented in the direction a crack is expected to move it), the "
                  "area under the ROC curve; `n_detecting` of `n_methods` reach AUC >= 0.9. The best method is "
                  "chosen after seeing the data, so its AUC is optimistic. A noise-free record is deterministic "
                  "(one per case, `n_seeds` = 1): its AUC is 0 or 1, the features differ or not. All values: "
                  "`detection.csv`.", "",
                  _table_md(det, ".2f"), ""]
    if "methods_auc" in tables:
        scored = list(dict.fromkeys(tables["methods_auc"]["feature"])) if len(tables["methods_auc"]) else []
        lines += ["## Methods beside LE/CD: AUC of healthy against each crack level", "",
                  *methods_section(scored),
                  "Per channel, load and method, the AUC oriented by the method's expected direction; 95 % "
                  "bootstrap intervals over the seeds in brackets. " + _chance_auc_note(tables["methods_auc"]) +
                  " All values: `methods_auc.csv`.", "",
                  methods_auc_markdown(tables["methods_auc"]), ""]
    return lines
