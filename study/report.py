"""Tables, figures and the Markdown report of a study (:mod:`cemg.study.study`).

Tables (CSV, one row per group, tidy):

* ``summary.csv``: mean, standard deviation and count over the noise seeds of every feature, per load,
  crack level, channel, SNR and VMD mode;
* ``separation.csv``: Spearman rank correlation (scipy.stats.spearmanr) of each feature with the crack
  level, per channel, SNR, mode and load (``all`` = both loads pooled), over every seed;
* ``classification.csv``: cross-validated accuracy of a logistic regression (scikit-learn, standardised
  features) that tells the crack levels apart from one channel's features, per channel and SNR, for the
  chaotic feature set (LE and CD of every mode) and for all features of every mode.

Figures in the manner of the seed paper (PNG): stiffness (Fig. 3), responses (Fig. 4), VMD modes
(Figs. 5-6), TSA of the modes (Figs. 7-9), LE bars (Figs. 10-11), CD bars (Figs. 12-13) with error bars
from the seeds, envelope spectra, and the channel comparison.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

FEATURES = ("le_per_rev", "cd", "rms", "kurtosis", "crest_factor", "fm0", "fm4", "na4", "m6a", "m8a")
CHAOTIC = ("le_per_rev", "cd")
GROUP = ["load", "crack_pct", "channel", "snr_db", "mode"]


def summary_table(features: pd.DataFrame) -> pd.DataFrame:
    agg = features.groupby(GROUP, sort=True)[list(FEATURES)].agg(["mean", "std", "count"])
    agg.columns = [f"{f}_{s}" for f, s in agg.columns]
    return agg.reset_index()


def separation_table(features: pd.DataFrame) -> pd.DataFrame:
    from scipy.stats import spearmanr

    rows = []
    for load in ["all", *sorted(features["load"].unique())]:
        sub = features if load == "all" else features[features["load"] == load]
        for (channel, snr, mode), g in sub.groupby(["channel", "snr_db", "mode"], sort=True):
            for f in FEATURES:
                x, y = g["crack_pct"].to_numpy(float), g[f].to_numpy(float)
                ok = np.isfinite(y)
                if ok.sum() < 3 or np.unique(x[ok]).size < 2 or np.ptp(y[ok]) == 0:
                    rho, p = np.nan, np.nan
                else:
                    rho, p = spearmanr(x[ok], y[ok])
                rows.append(dict(load=load, channel=channel, snr_db=snr, mode=mode, feature=f,
                                 spearman_rho=float(rho), p_value=float(p), n=int(ok.sum())))
    return pd.DataFrame(rows)


def classification_table(features: pd.DataFrame) -> pd.DataFrame:
    """Cross-validated accuracy of telling the crack levels apart, per channel and SNR.

    Samples: one per (load, crack, seed); features: the chosen features of every VMD mode (modes ordered
    by VMD), standardised; logistic regression (lbfgs, C = 1); stratified k-fold, k = min(5, smallest
    class), shuffled with random_state 0. NaN where a class has fewer than 2 samples."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import StratifiedKFold, cross_val_score
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    rows = []
    for (channel, snr), g in features.groupby(["channel", "snr_db"], sort=True):
        for set_name, cols in (("chaotic (LE, CD)", CHAOTIC), ("all features", FEATURES)):
            wide = g.pivot_table(index=["load", "crack_pct", "seed"], columns="mode", values=list(cols))
            wide = wide.dropna(axis=1)
            y = wide.index.get_level_values("crack_pct").to_numpy()
            classes, counts = np.unique(y, return_counts=True)
            acc = acc_sd = np.nan
            k = int(min(5, counts.min())) if classes.size > 1 else 0
            if k >= 2 and wide.shape[1] > 0:
                model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=5000))
                cv = StratifiedKFold(n_splits=k, shuffle=True, random_state=0)
                scores = cross_val_score(model, wide.to_numpy(), y, cv=cv)
                acc, acc_sd = float(scores.mean()), float(scores.std())
            rows.append(dict(channel=channel, snr_db=snr, feature_set=set_name, accuracy=acc, accuracy_sd=acc_sd,
                             chance=1.0 / max(classes.size, 1), n_samples=int(y.size), n_classes=int(classes.size),
                             n_features=int(wide.shape[1]), cv_folds=k))
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------------- figures

def snr_label(snr_db: float) -> str:
    """'+10 dB', or 'noise-free' for the +inf baseline."""
    return "noise-free" if snr_db == np.inf else f"{snr_db:+g} dB"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig_feature_bars(summary: pd.DataFrame, feature: str, channel: str, path: Path, label: str) -> Path:
    """Bars of one feature per VMD mode, one bar per crack level, error bars = 1 sd over the seeds;
    one panel per load and SNR (seed paper Figs. 10-13)."""
    plt = _plt()
    sub = summary[summary["channel"] == channel]
    loads, snrs = sorted(sub["load"].unique()), sorted(sub["snr_db"].unique())
    cracks = sorted(sub["crack_pct"].unique())
    fig, axes = plt.subplots(len(loads), len(snrs), figsize=(5.5 * len(snrs), 3.2 * len(loads)), squeeze=False)
    width = 0.8 / max(len(cracks), 1)
    for i, load in enumerate(loads):
        for j, snr in enumerate(snrs):
            ax = axes[i][j]
            g = sub[(sub["load"] == load) & (sub["snr_db"] == snr)]
            modes = sorted(g["mode"].unique())
            for c, crack in enumerate(cracks):
                gc = g[g["crack_pct"] == crack].set_index("mode").reindex(modes)
                ax.bar(np.arange(len(modes)) + (c - (len(cracks) - 1) / 2) * width, gc[f"{feature}_mean"],
                       width, yerr=gc[f"{feature}_std"].fillna(0), capsize=2, label=f"{crack} %")
            ax.set_xticks(np.arange(len(modes)), [f"IMF{m + 1}" for m in modes])
            ax.set_title(f"{channel}, {load}, SNR {snr_label(snr)}", fontsize=9)
            ax.set_ylabel(label)
    axes[0][0].legend(title="crack", fontsize=7, title_fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_stiffness(runs: dict, path: Path) -> Path | None:
    """Mesh stiffness against pinion angle for the crack levels of the study, single- and double-contact
    zones shaded (seed paper Fig. 3; :func:`cemg.stiffness.plot_stiffness`), from the tables the
    runs used."""
    from cemg.stiffness import plot_stiffness
    from cemg.stiffness.table_file import read_table

    load = sorted({l for _, l in runs})[0]
    tables = [read_table(t) for t in (_table_of_run(r) for (c, l), r in sorted(runs.items()) if l == load) if t]
    if not tables:
        return None
    return plot_stiffness(tables, path, title=f"mesh stiffness of the study's runs, {load}")


def _table_of_run(run: Path):
    """The stiffness table a run's GearPair FMU read (the one resolver, :func:`cemg.stiffness.table_file.resolve_table`)."""
    from cemg.cosim.results import read_metadata
    from cemg.stiffness.table_file import TableNotFoundError, resolve_table

    for spec in read_metadata(run)["fmus"].values():
        name = spec["parameters"].get("stiffness_table")
        if name:
            try:
                return resolve_table(name)
            except TableNotFoundError:
                return None
    return None


def fig_responses(runs: dict, channels: dict, path: Path, span_s: float = 0.1) -> Path:
    """First ``span_s`` of the logged vibration and current for each crack level (seed paper Fig. 4)."""
    from cemg.cosim.results import read_results

    plt = _plt()
    load = sorted({l for _, l in runs})[0]
    cases = sorted((c, r) for (c, l), r in runs.items() if l == load)
    fig, axes = plt.subplots(len(channels), 1, figsize=(9, 2.6 * len(channels)), squeeze=False)
    for (crack, run) in cases:
        df, _ = read_results(run, columns=list(channels.values()))
        t = df["time"].to_numpy()
        keep = t < t[0] + span_s
        for i, (name, col) in enumerate(channels.items()):
            axes[i][0].plot(t[keep] - t[0], df[col].to_numpy()[keep], lw=0.6, label=f"{crack} %")
            axes[i][0].set_ylabel(f"{name}\n{col}")
    axes[-1][0].set_xlabel("time after settling (s)")
    axes[0][0].legend(title=f"crack, {load}", fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def decompose_examples(runs: dict, channels: dict, cfg, snr_db: float, seed: int = 0) -> dict:
    """The chain (:func:`cemg.analysis.pipeline.analyse_signal`) on the healthy and the most cracked case of
    the first load, keeping the VMD modes and their TSA for the figures; ``snr_db = inf``: no noise."""
    from cemg.analysis.sampling import sampling_rate
    from cemg.analysis.pipeline import analyse_signal
    from cemg.cosim.results import read_results
    from cemg.study.run_analysis import mesh_order_of

    load = sorted({l for _, l in runs})[0]
    cracks = sorted(c for c, l in runs if l == load)
    out = {}
    for name, col in channels.items():
        for crack in sorted({cracks[0], cracks[-1]}):
            df, meta = read_results(runs[(crack, load)], columns=[col, "mechanical.theta_p"])
            table, dec = analyse_signal(df[col].to_numpy(), sampling_rate(df["time"].to_numpy()),
                                        df["mechanical.theta_p"].to_numpy(),
                                        snr_db=snr_db if np.isfinite(snr_db) else None, seed=seed, K=cfg.K,
                                        vmd_options=cfg.vmd_options, points_per_rev=cfg.points_per_rev,
                                        channel=name, mesh_order=mesh_order_of(meta), return_decomposition=True)
            out[(name, crack)] = dict(dec, f=dec["centre_freqs_hz"], load=load, table=table, snr_db=snr_db)
    return out


def fig_vmd_modes(ex: dict, channel: str, path: Path, span_s: float = 0.08) -> Path:
    plt = _plt()
    crack = max(c for (ch, c) in ex if ch == channel)
    d = ex[(channel, crack)]
    n = int(span_s * d["fs"])
    k = d["modes"].shape[0]
    fig, axes = plt.subplots(k + 1, 1, figsize=(8, 1.3 * (k + 1)), sharex=True)
    t = np.arange(n) / d["fs"]
    axes[0].plot(t, d["x"][:n], lw=0.5, color="k")
    axes[0].set_ylabel("noisy", fontsize=7)
    for i in range(k):
        axes[i + 1].plot(t, d["modes"][i, :n], lw=0.5)
        axes[i + 1].set_ylabel(f"IMF{i + 1}\n{d['f'][i]:.0f} Hz", fontsize=7)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"VMD of the {channel} signal, crack {crack} %, {d['load']}, SNR {snr_label(d['snr_db'])}",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_tsa(ex: dict, channel: str, path: Path) -> Path:
    plt = _plt()
    cracks = sorted(c for (ch, c) in ex if ch == channel)
    k = ex[(channel, cracks[0])]["tsa"].shape[0]
    fig, axes = plt.subplots(k, 1, figsize=(8, 1.4 * k), sharex=True)
    for crack in cracks:
        d = ex[(channel, crack)]
        ang = np.linspace(0, 360, d["tsa"].shape[1], endpoint=False)
        for i in range(k):
            axes[i].plot(ang, d["tsa"][i], lw=0.6, label=f"{crack} %")
            axes[i].set_ylabel(f"IMF{i + 1}", fontsize=7)
    axes[0].legend(fontsize=7, ncol=len(cracks), title="crack", title_fontsize=7)
    axes[-1].set_xlabel("pinion angle (deg)")
    d = ex[(channel, cracks[0])]
    fig.suptitle(f"TSA of the VMD modes, {channel}, {d['load']}, SNR {snr_label(d['snr_db'])}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_envelope(runs: dict, channels: dict, path: Path) -> Path:
    """Envelope spectra (Hilbert) of the noise-free channels, healthy against the most cracked case,
    with the pinion shaft harmonics marked."""
    from cemg.analysis.envelope import envelope_spectrum
    from cemg.analysis.sampling import sampling_rate
    from cemg.cosim.results import read_results

    plt = _plt()
    load = sorted({l for _, l in runs})[0]
    cracks = sorted(c for c, l in runs if l == load)
    fig, axes = plt.subplots(len(channels), 1, figsize=(9, 2.8 * len(channels)), squeeze=False)
    for crack in sorted({cracks[0], cracks[-1]}):
        df, _ = read_results(runs[(crack, load)], columns=[*channels.values(), "mechanical.w_p"])
        fs = sampling_rate(df["time"].to_numpy())
        f_p = df["mechanical.w_p"].mean() / (2 * np.pi)
        for i, (name, col) in enumerate(channels.items()):
            x = df[col].to_numpy()
            f, a = envelope_spectrum(x - x.mean(), fs)
            keep = f <= 200
            axes[i][0].plot(f[keep], a[keep], lw=0.7, label=f"{crack} %")
            axes[i][0].set_ylabel(f"{name} envelope")
            for h in range(1, 8):
                axes[i][0].axvline(h * f_p, color="0.8", lw=0.5, zorder=0)
    axes[-1][0].set_xlabel("frequency (Hz); grey lines: pinion shaft harmonics")
    axes[0][0].legend(title=f"crack, {load}", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_comparison(separation: pd.DataFrame, classification: pd.DataFrame, path: Path) -> Path:
    """Current against vibration: best |Spearman rho| of each feature over the modes, and the accuracy of
    the classifier, per SNR."""
    plt = _plt()
    sep = separation[separation["load"] == "all"].copy()
    sep["abs_rho"] = sep["spearman_rho"].abs()
    best = sep.groupby(["channel", "snr_db", "feature"])["abs_rho"].max().reset_index()
    snrs = sorted(best["snr_db"].unique())
    fig, axes = plt.subplots(1, len(snrs) + 1, figsize=(4.5 * (len(snrs) + 1), 3.6), squeeze=False)
    channels = sorted(best["channel"].unique())
    width = 0.8 / max(len(channels), 1)
    for j, snr in enumerate(snrs):
        ax = axes[0][j]
        for c, ch in enumerate(channels):
            g = best[(best["channel"] == ch) & (best["snr_db"] == snr)].set_index("feature").reindex(FEATURES)
            ax.bar(np.arange(len(FEATURES)) + (c - (len(channels) - 1) / 2) * width, g["abs_rho"], width, label=ch)
        ax.set_xticks(np.arange(len(FEATURES)), FEATURES, rotation=60, fontsize=7)
        ax.set_ylim(0, 1.05)
        ax.set_title(f"SNR {snr_label(snr)}: best |rank corr.| with crack", fontsize=9)
    axes[0][0].legend(fontsize=7)
    ax = axes[0][-1]
    labels = []
    for i, ((ch, snr, fs), g) in enumerate(classification.groupby(["channel", "snr_db", "feature_set"], sort=True)):
        ax.bar(i, g["accuracy"].iloc[0], yerr=np.nan_to_num(g["accuracy_sd"].iloc[0]), capsize=2,
               color="C0" if ch == channels[0] else "C1")
        labels.append(f"{ch}\n{snr_label(snr)}\n{fs.split(' ')[0]}")
    if len(classification):
        ax.axhline(classification["chance"].iloc[0], color="k", lw=0.6, ls="--")
    if classification["accuracy"].isna().all():   # say why the panel is empty, never leave it blank
        ax.text(0.5, 0.5, classifier_missing_reason(classification), ha="center", va="center", wrap=True,
                fontsize=8, transform=ax.transAxes)
    ax.set_xticks(np.arange(len(labels)), labels, fontsize=6)
    ax.set_ylim(0, 1.05)
    ax.set_title("logistic regression, CV accuracy (dashed: chance)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------------- report

def classifier_missing_reason(classification: pd.DataFrame) -> str:
    """Why no cross-validated accuracy exists: stratified k-fold needs k >= 2 samples of every crack level
    (one per load and seed) and at least two crack levels."""
    if classification.empty:
        return "no classifier: no feature rows"
    r = classification.iloc[0]
    per_class = r["n_samples"] / max(r["n_classes"], 1)
    return (f"no classifier: cross-validation needs >= 2 crack levels with >= 2 samples each "
            f"(one per load x seed); this study has {int(r['n_classes'])} levels x {per_class:g} samples")

def conclusions(summary: pd.DataFrame, separation: pd.DataFrame, classification: pd.DataFrame) -> list:
    """The seed paper's conclusions, as claims this study can test, each with its numbers.

    A feature "tracks the crack" on a channel at an SNR when, in some VMD mode, its Spearman
    correlation with the crack level over every load and seed has |rho| >= 0.7 and p < 0.05."""
    sep = separation[separation["load"] == "all"].dropna(subset=["spearman_rho"])
    out = []

    def best(feature, channel, snr=None):
        g = sep[(sep["feature"] == feature) & (sep["channel"] == channel)]
        if snr is not None:
            g = g[g["snr_db"] == snr]
        if g.empty:
            return None
        return g.loc[g["spearman_rho"].abs().idxmax()]

    def verdict(row):
        return row is not None and abs(row["spearman_rho"]) >= 0.7 and row["p_value"] < 0.05

    def describe(row):
        if row is None:
            return "no data"
        trend = "rises" if row["spearman_rho"] > 0 else "falls"
        return (f"{trend} with crack depth in IMF{int(row['mode']) + 1} at {snr_label(row['snr_db'])} "
                f"(rho = {row['spearman_rho']:+.2f}, p = {row['p_value']:.2g}, n = {int(row['n'])})")

    snrs = sorted(sep["snr_db"].unique())
    for feature, label in (("le_per_rev", "largest Lyapunov exponent"), ("cd", "correlation dimension")):
        for channel in ("vibration", "current"):
            rows = [r for r in (best(feature, channel, s) for s in snrs) if r is not None]
            ok = [verdict(r) for r in rows]
            if not rows:
                status, text = "not testable", "fewer than 3 finite samples per group"
            else:
                status = "confirmed" if all(ok) else ("partly confirmed" if any(ok) else "not confirmed")
                text = "; ".join(describe(r) for r in rows)
            out.append((f"The {label} of the VMD-TSA signals changes monotonically with crack depth "
                        f"({channel})", status, text))
    for channel in ("vibration", "current"):
        g = classification[(classification["channel"] == channel) & (classification["feature_set"] == "chaotic (LE, CD)")]
        if g.empty or g["accuracy"].isna().all():
            out.append((f"LE and CD tell the crack levels apart ({channel})", "not testable",
                        "too few samples for cross-validation"))
            continue
        parts = [f"{r.accuracy:.2f} +- {r.accuracy_sd:.2f} at {snr_label(r.snr_db)} (chance {r.chance:.2f})"
                 for r in g.itertuples()]
        ok = (g["accuracy"] > g["chance"] + 0.25).all()
        out.append((f"LE and CD tell the crack levels apart ({channel})", "confirmed" if ok else "not confirmed",
                    "cross-validated accuracy " + "; ".join(parts)))
    g = classification[classification["feature_set"] == "chaotic (LE, CD)"].dropna(subset=["accuracy"])
    if not g.empty and {"vibration", "current"} <= set(g["channel"]):
        v = g[g["channel"] == "vibration"]["accuracy"].mean()
        c = g[g["channel"] == "current"]["accuracy"].mean()
        out.append(("Current-based diagnosis is comparable to vibration-based diagnosis",
                    "confirmed" if c >= v - 0.1 else "not confirmed",
                    f"mean CV accuracy over the SNRs: current {c:.2f}, vibration {v:.2f}"))
    return out


def _table_md(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        cells = [format(v, floatfmt) if isinstance(v, (float, np.floating)) else str(v) for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_all(features: pd.DataFrame, runs: dict, cfg, out: Path) -> dict:
    out = Path(out)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    summary = summary_table(features)
    separation = separation_table(features)
    classification = classification_table(features)
    summary.to_csv(out / "summary.csv", index=False)
    separation.to_csv(out / "separation.csv", index=False)
    classification.to_csv(out / "classification.csv", index=False)

    written = {}
    stiff = fig_stiffness(runs, figs / "fig03_mesh_stiffness.png")
    if stiff:
        written["fig03"] = stiff
    written["fig04"] = fig_responses(runs, cfg.channels, figs / "fig04_responses.png")
    finite = [s for s in cfg.snrs_db if np.isfinite(s)]
    ex = decompose_examples(runs, cfg.channels, cfg, snr_db=max(finite) if finite else np.inf)
    for i, ch in enumerate(cfg.channels):
        written[f"fig0{5 + i}"] = fig_vmd_modes(ex, ch, figs / f"fig0{5 + i}_vmd_modes_{ch}.png")
        written[f"fig0{7 + i}"] = fig_tsa(ex, ch, figs / f"fig0{7 + i}_tsa_{ch}.png")
    for i, ch in enumerate(cfg.channels):
        written[f"fig{10 + i}"] = fig_feature_bars(summary, "le_per_rev", ch, figs / f"fig{10 + i}_le_{ch}.png",
                                                   "LE (1/rev)")
        written[f"fig{12 + i}"] = fig_feature_bars(summary, "cd", ch, figs / f"fig{12 + i}_cd_{ch}.png", "CD")
    written["envelope"] = fig_envelope(runs, cfg.channels, figs / "envelope_spectra.png")
    written["comparison"] = fig_comparison(separation, classification, figs / "current_vs_vibration.png")

    claims = conclusions(summary, separation, classification)
    lines = ["# Reference study: tooth-root crack diagnosis from stator current and vibration", "",
             f"Cases: loads {', '.join(cfg.loads)} x crack {', '.join(f'{c} %' for c in cfg.cracks)}; "
             f"SNR {', '.join(snr_label(s) for s in cfg.snrs_db)}; channels "
             f"{', '.join(f'{k} (`{v}`)' for k, v in cfg.channels.items())}; noise seeds {list(cfg.seeds)}; "
             f"VMD K = {cfg.K}; TSA {cfg.points_per_rev} points per pinion revolution; LE (Rosenstein) and CD "
             "(Grassberger-Procaccia) with embedding dimension 3 and lag 1 (settings in `features.csv`).", "",
             "## Conclusions of the seed paper, tested", "",
             "| claim | this study | numbers |", "|---|---|---|"]
    lines += [f"| {c} | **{s}** | {t} |" for c, s, t in claims]
    lines += ["", "A feature tracks the crack when, in some VMD mode, |Spearman rho| >= 0.7 with p < 0.05 over all "
              "loads and seeds; classification is confirmed when the cross-validated accuracy beats chance by 0.25.",
              "", "## Current against vibration", "", _table_md(classification), "",
              f"![comparison]({written['comparison'].relative_to(out).as_posix()})", "", "## Figures", ""]
    for key, path in written.items():
        if key != "comparison":
            lines += [f"### {path.stem.replace('_', ' ')}", "", f"![{key}]({path.relative_to(out).as_posix()})", ""]
    lines += ["## Tables", "", "`features.csv` (every feature of every mode, case, channel, SNR and seed), "
              "`summary.csv` (mean and sd over seeds), `separation.csv` (rank correlations), "
              "`classification.csv` (classifier accuracy)."]
    report = out / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return {"report": report, "summary": summary, "separation": separation, "classification": classification,
            "figures": written}
