"""Reference mesh stiffness tables (:mod:`cemg.stiffness.table_file` format) and the seed Fig. 3 style figure."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from cemg.stiffness.table_file import write_table

from .geometry import GearPair
from .model import LOAD_PRESETS_NM, StiffnessOptions, compute_mesh_stiffness, default_n_points

from cemg.stiffness.table_file import REFERENCE_DIR as RESOURCE_DIR  # noqa: E402  (the shipped tables)
REFERENCE_LEVELS = (0.0, 20.0, 40.0, 60.0)
#: points per revolution of the reference tables: 200 per tooth period (a multiple of Z_p = 19, so that every
#: tooth sees the same grid and a healthy table is tooth-periodic also as the FMU interpolates it)
REFERENCE_N_POINTS = default_n_points(GearPair())


def table_name(level: float, load_tag: str = "") -> str:
    lv = f"{level:g}".replace(".", "p")
    lv = lv.zfill(2) if "p" not in lv else lv
    return f"tvms_crack{lv}{'_' + load_tag if load_tag else ''}.txt"


def stiffness_tables(levels=REFERENCE_LEVELS, pair: GearPair | None = None, options: StiffnessOptions | None = None,
                     n_points: int | None = None, mesh_force=None, gear_torque=None, pinion_torque=None) -> list:
    """StiffnessTable for each crack level (%), sharing the healthy tooth curves (n_points: default 200 Z_p)."""
    cache: dict = {}
    out = []
    for lv in levels:
        res = compute_mesh_stiffness(float(lv), pair, options, n_points, mesh_force, gear_torque, pinion_torque,
                                     _curves=cache)
        out.append(res.to_table())
    return out


def write_stiffness_tables(out_dir=RESOURCE_DIR, levels=REFERENCE_LEVELS, load_tag: str = "", **kwargs) -> list:
    """write ``tvms_crackNN[_tag].txt`` into ``out_dir``; returns the paths."""
    out_dir = Path(out_dir)
    pair = kwargs.get("pair") or GearPair()
    n = kwargs.get("n_points")
    if n is not None and n % pair.pinion.Z:
        warnings.warn(f"n_points = {n} is not a multiple of Z_p = {pair.pinion.Z}: the table values are exact, but "
                      "interpolated linearly (as the GearPair FMU does) the contact entry/exit jumps fall at "
                      "different grid phases for each tooth, a false once-per-revolution modulation of a "
                      f"healthy pair; use a multiple of Z_p (default {default_n_points(pair)})", stacklevel=2)
    paths = []
    for lv, tab in zip(levels, stiffness_tables(levels, **kwargs)):
        if load_tag:
            tab.header["load_preset"] = load_tag
        paths.append(write_table(out_dir / table_name(lv, load_tag), tab))
    return paths


def write_reference_tables(out_dir=RESOURCE_DIR, n_points: int = REFERENCE_N_POINTS) -> list:
    """the reference tables: crack 0/20/40/60 % at the '25 lb' load (tvms_crackNN.txt) and at the
    '50 lb' load (tvms_crackNN_50lb.txt)."""
    paths = write_stiffness_tables(out_dir, n_points=n_points, gear_torque=LOAD_PRESETS_NM["25lb"])
    paths += write_stiffness_tables(out_dir, load_tag="50lb", n_points=n_points, gear_torque=LOAD_PRESETS_NM["50lb"])
    return paths


def plot_stiffness(tables, path, title: str | None = None, zoom_teeth: float = 2.5) -> Path:
    """PNG like the seed paper's Fig. 3: k_mesh against the pinion angle for each table, single- and double-
    contact zones shaded (from the first table); left: one revolution, right: zoom on the cracked tooth."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tables = list(tables)
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [1.6, 1]})
    t0 = tables[0]
    deg = np.degrees(t0.theta_p)
    ncon = (t0.k_pairs > 0).sum(axis=1)
    Zp = int(t0.header.get("Z_p", 19))
    pitch_deg = 360.0 / Zp
    for ax, (lo, hi) in zip(axes, [(0, 360), (-0.5 * pitch_deg, zoom_teeth * pitch_deg)]):
        # zones
        edges = np.nonzero(np.diff(np.r_[ncon[-1], ncon]))[0]
        for kk in range(-1, 2):
            for i, j in zip(np.r_[0, edges], np.r_[edges, len(deg)]):
                if j <= i:
                    continue
                a, b = deg[i] + 360 * kk, (deg[j - 1] if j - 1 < len(deg) else 360) + 360 * kk
                if b < lo or a > hi:
                    continue
                col = "#e8eef8" if ncon[i] >= 2 else "#fbeee0"
                ax.axvspan(a, b + 360.0 / len(deg), color=col, lw=0)
        for tab in tables:
            lvl = tab.header.get("crack_level_percent", 0)
            x = np.concatenate([np.degrees(tab.theta_p) - 360, np.degrees(tab.theta_p), np.degrees(tab.theta_p) + 360])
            y = np.tile(tab.k_mesh, 3)
            m = (x >= lo) & (x <= hi)
            ax.plot(x[m], y[m] * 1e-8, lw=1.0, label=f"crack {lvl:g} %")
        ax.set_xlim(lo, hi)
        ax.set_xlabel("pinion angle theta_p (deg)")
        ax.set_ylabel("mesh stiffness (1e8 N/m)")
        ax.grid(alpha=0.3)
    axes[0].set_title(title or "IAM-TVMS, one pinion revolution (tooth 0 cracked)")
    axes[1].set_title("zoom on tooth 0 (orange: single, blue: double contact)")
    axes[0].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
