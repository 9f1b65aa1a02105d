"""Figures of co-simulation results (matplotlib, Agg backend: no display needed)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

# (column, label, scale to the plotted unit)
FIRST_WINDOW_PANELS = (
    ("mechanical.y_p", "pinion $y_p$ (µm)", 1e6),
    ("electrical.T_e", "motor torque $T_e$ (N·m)", 1.0),
    ("mechanical.w_m", "rotor speed $\\omega_m$ (rad/s)", 1.0),
    ("electrical.i_as", "stator current $i_{as}$ (A)", 1.0),
)


def plot_first_window(df, path: str | Path, window_s: float = 0.2, title: str | None = None) -> Path:
    """The first ``window_s`` of the logged window: y_p, T_e, w_m and i_as, one panel each, against
    the time from the start of the logged window (ms). ``df`` has the ``time`` column and the columns of
    FIRST_WINDOW_PANELS (those missing are skipped). Writes a PNG; returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    t = np.asarray(df["time"], dtype=float)
    if t.size == 0:
        raise ValueError("plot_first_window: the results are empty")
    sel = t <= t[0] + window_s + 1e-12
    panels = [p for p in FIRST_WINDOW_PANELS if p[0] in df]
    if not panels:
        raise ValueError(f"plot_first_window: none of {[p[0] for p in FIRST_WINDOW_PANELS]} in the results")
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.1 * len(panels) + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    tm = (t[sel] - t[0]) * 1e3
    for ax, (col, label, scale) in zip(axes, panels):
        ax.plot(tm, np.asarray(df[col], dtype=float)[sel] * scale, lw=0.6)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, lw=0.3)
        ax.ticklabel_format(axis="y", useOffset=False)
    axes[-1].set_xlabel(f"time from the start of the logged window, t0 = {t[0]:.3f} s (ms)")
    axes[-1].set_xlim(tm[0], tm[-1])
    fig.suptitle(title or f"first {window_s:g} s of the logged window", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
