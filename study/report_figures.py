"""The figures of a study report (PNG, matplotlib's Agg backend), in the manner of the seed paper: stiffness
(Fig. 3), responses (Fig. 4), VMD modes (Figs. 5-6), TSA of the modes (Figs. 7-9), LE bars (Figs. 10-11), CD
bars (Figs. 12-13) with error bars from the seeds, envelope spectra, and the channel comparison.

The signals come from the runs' results files; which column is the shaft angle and which the shaft speed is
each run's ``[channels]`` (:mod:`cemg.study.channels`), never a name guessed here.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from cemg.study.report_tables import FEATURES
from cemg.study.report_text import classifier_missing_reason, snr_label


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def method_snr_panel(ax, g: pd.DataFrame, value: str, vmax: float, *, first_column: bool, title: str) -> None:
    """One heat-map panel of a detectability map: rows = the methods of ``g`` (in their order), columns = its SNRs
    (``snr_db``; +inf "free"), colour and text = ``value`` (the smallest level or size detected; "-" none), the
    method names only in the first column of panels."""
    plt = _plt()
    snrs = sorted(g["snr_db"].unique())
    meths = list(dict.fromkeys(g["method"]))
    grid = g.pivot_table(index="method", columns="snr_db", values=value, aggfunc="first",
                         dropna=False).reindex(index=meths, columns=snrs).to_numpy(float)
    ax.imshow(np.ma.masked_invalid(grid), cmap=plt.get_cmap("viridis_r").with_extremes(bad="0.85"), vmin=0,
              vmax=vmax, aspect="auto")
    for (r, c), v in np.ndenumerate(grid):
        ax.text(c, r, "-" if not np.isfinite(v) else f"{v:g}", ha="center", va="center", fontsize=6,
                color="w" if np.isfinite(v) and v > 0.6 * vmax else "k")   # readable on the dark end
    ax.set_xticks(range(len(snrs)), ["free" if not np.isfinite(s) else f"{s:+g}" for s in snrs], fontsize=6)
    ax.set_yticks(range(len(meths)), meths if first_column else [""] * len(meths), fontsize=6)
    ax.set_title(title, fontsize=8)
    ref = g["snr_reference"].iloc[0]
    ax.set_xlabel(f"SNR, dB ({ref.replace('_', ' ')}{' part' if ref == 'fluctuating' else ''})", fontsize=7)


def fig_feature_bars(summary: pd.DataFrame, feature: str, channel: str, path: Path, label: str) -> Path:
    """Bars of one feature per VMD mode, one bar per crack level, error bars = 1 sd over the seeds;
    one panel per load and SNR (seed paper Figs. 10-13)."""
    plt = _plt()
    sub = summary[summary["channel"] == channel]
    loads, snrs = sorted(sub["load"].unique()), sorted(sub["snr_db"].unique())
    cracks = sorted(sub["crack_percent"].unique())
    fig, axes = plt.subplots(len(loads), len(snrs), figsize=(5.5 * len(snrs), 3.2 * len(loads)), squeeze=False)
    width = 0.8 / max(len(cracks), 1)
    for i, load in enumerate(loads):
        for j, snr in enumerate(snrs):
            ax = axes[i][j]
            g = sub[(sub["load"] == load) & (sub["snr_db"] == snr)]
            modes = sorted(g["mode"].unique())
            for c, crack in enumerate(cracks):
                gc = g[g["crack_percent"] == crack].set_index("mode").reindex(modes)
                ax.bar(np.arange(len(modes)) + (c - (len(cracks) - 1) / 2) * width, gc[f"{feature}_mean"],
                       width, yerr=gc[f"{feature}_std"].fillna(0), capsize=2, label=f"{crack} %")
            ax.set_xticks(np.arange(len(modes)), [f"IMF{m + 1}" for m in modes])
            ref = g["snr_reference"].iloc[0] if len(g) else None
            ax.set_title(f"{channel}, {load}, SNR {snr_label(snr, ref)}", fontsize=9)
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
    from cemg.cosim.results import read_metadata, read_results
    from cemg.study.channels import channels_of_results, mesh_order_of, role

    load = sorted({l for _, l in runs})[0]
    cracks = sorted(c for c, l in runs if l == load)
    out = {}
    for name, col in channels.items():
        for crack in sorted({cracks[0], cracks[-1]}):
            run = runs[(crack, load)]
            angle = role(channels_of_results(read_metadata(run)), "angle", f"results file {run}")
            df, meta = read_results(run, columns=[col, angle])
            table, dec = analyse_signal(df[col].to_numpy(), sampling_rate(df["time"].to_numpy()),
                                        df[angle].to_numpy(),
                                        snr_db=snr_db if np.isfinite(snr_db) else None, seed=seed, K=cfg.K,
                                        snr_reference=getattr(cfg, "snr_reference", None),
                                        vmd_options=cfg.vmd_options, points_per_rev=cfg.points_per_rev,
                                        channel=name, mesh_order=mesh_order_of(meta), return_decomposition=True)
            out[(name, crack)] = dict(dec, f=dec["centre_freqs_hz"], load=load, table=table, snr_db=snr_db,
                                      snr_reference=table["snr_reference"].iloc[0])
    return out


def example_title(what: str, channel: str, d: dict, crack=None) -> str:
    """Title of a figure of :func:`decompose_examples`: what it shows, the channel, the case and the SNR
    with its convention (the figures once left the SNR out)."""
    case = f", crack {crack} %" if crack is not None else ""
    return f"{what} {channel} signal{case}, {d['load']}, SNR {snr_label(d['snr_db'], d['snr_reference'])}"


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
    fig.suptitle(example_title("VMD of the", channel, d, crack), fontsize=9)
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
    fig.suptitle(example_title("TSA of the VMD modes of the", channel, d), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_envelope(runs: dict, channels: dict, path: Path) -> Path:
    """Envelope spectra (Hilbert) of the noise-free channels, healthy against the most cracked case,
    with the pinion shaft harmonics marked."""
    from cemg.analysis.envelope import envelope_spectrum
    from cemg.analysis.sampling import sampling_rate
    from cemg.cosim.results import read_metadata, read_results
    from cemg.study.channels import channels_of_results, role

    plt = _plt()
    load = sorted({l for _, l in runs})[0]
    cracks = sorted(c for c, l in runs if l == load)
    fig, axes = plt.subplots(len(channels), 1, figsize=(9, 2.8 * len(channels)), squeeze=False)
    for crack in sorted({cracks[0], cracks[-1]}):
        run = runs[(crack, load)]
        speed = role(channels_of_results(read_metadata(run)), "speed", f"results file {run}")
        df, _ = read_results(run, columns=[*channels.values(), speed])
        fs = sampling_rate(df["time"].to_numpy())
        f_p = df[speed].mean() / (2 * np.pi)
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
    fig.suptitle("envelope spectra of the noise-free records", fontsize=9)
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
    best = sep.groupby(["channel", "snr_db", "snr_reference", "feature"])["abs_rho"].max().reset_index()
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
        ref = best[best["snr_db"] == snr]["snr_reference"].iloc[0]
        ax.set_title(f"SNR {snr_label(snr, ref)}: best |rank corr.| with crack", fontsize=9)
    axes[0][0].legend(fontsize=7)
    ax = axes[0][-1]
    labels = []
    for i, ((ch, snr, ref, fs), g) in enumerate(classification.groupby(["channel", "snr_db", "snr_reference",
                                                                         "feature_set"], sort=True)):
        ax.bar(i, g["accuracy"].iloc[0], yerr=np.nan_to_num(g["accuracy_sd"].iloc[0]), capsize=2,
               color="C0" if ch == channels[0] else "C1")
        labels.append(f"{ch}\n{snr_label(snr)}\n{'' if snr == np.inf else ref.replace('_', ' ')}\n{fs.split(' ')[0]}")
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


def write_figures(runs: dict, cfg, tables: dict, figs: Path) -> dict:
    """Every figure of the study report into the folder ``figs``; returns key -> path (``fig03`` ... ``fig13``,
    ``envelope``, ``comparison``; ``fig03`` only when the runs' stiffness table is found)."""
    summary, separation, classification = tables["summary"], tables["separation"], tables["classification"]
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
    return written
