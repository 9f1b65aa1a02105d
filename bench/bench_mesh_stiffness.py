"""Benchmark of the IAM-TVMS tables: four crack levels (0/20/40/60 %) at 3800 points per revolution (200 Z_p).

    python bench/bench_mesh_stiffness.py [--points 3800] [--figure tvms.png]

Prints the wall time of the four tables, the single- and double-contact stiffness, the tooth periodicity of the
healthy table, the loss of stiffness per crack level beside the published model (Tian 2004 settings) and the
published range, the contact ratio and the ISO 6336-1 comparison, and writes the seed Fig. 3 style figure.
"""
import argparse
import math
import time

import numpy as np

from cemg.stiffness import (GearPair, StiffnessOptions, compute_mesh_stiffness, default_n_points,
                                  iso6336_stiffness, literature_options, pair_stiffness_along_path, plot_stiffness,
                                  stiffness_tables)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=default_n_points())
    ap.add_argument("--figure", default="results/tvms_fig3.png", help="where the Fig. 3 PNG goes (default: results/, not tracked)")
    a = ap.parse_args()
    stiffness_tables(n_points=64)                      # warm-up (imports, coupling coefficients)
    t = time.perf_counter()
    tabs = stiffness_tables(n_points=a.points)
    dt = time.perf_counter() - t
    print(f"four tables (0/20/40/60 %), {a.points} points each: {dt:.3f} s")
    pair = GearPair()
    print(f"contact ratio eps_alpha = {pair.contact_ratio:.4f}")
    th = tabs[0].theta_p
    per = np.max(np.abs(tabs[0].at(th) - tabs[0].at(th + 2 * math.pi / pair.pinion.Z))) / tabs[0].k_mesh.max()
    print(f"healthy table, max |k(theta) - k(theta + 2 pi/Z_p)| / max k (linear interpolation) = {per:.2e}")
    tian = literature_options("tian2004")
    h_t = compute_mesh_stiffness(0.0, options=tian, n_points=a.points)
    nc0 = (tabs[0].k_pairs > 0).sum(axis=1)
    single = np.any(compute_mesh_stiffness(0.0, n_points=a.points).tooth_of_slot == 0, axis=1) & (nc0 == 1)
    for tab in tabs:
        nc = (tab.k_pairs > 0).sum(axis=1)
        lv = tab.header["crack_level_percent"]
        loss = 1 - tab.k_mesh / tabs[0].k_mesh
        line = (f"crack {lv:4.0f} %: single {tab.k_mesh[nc == 1].min():.4e}..{tab.k_mesh[nc == 1].max():.4e} N/m, "
                f"double {tab.k_mesh[nc == 2].min():.4e}..{tab.k_mesh[nc == 2].max():.4e} N/m, "
                f"mean {tab.k_mesh.mean():.4e} N/m  (F = {tab.header['mesh_force_N']:.2f} N)")
        if lv > 0:
            c_t = compute_mesh_stiffness(lv, options=tian, n_points=a.points)
            loss_t = 1 - c_t.k_mesh / h_t.k_mesh
            line += (f"\n            loss: single-pair {100 * loss[single].max():.1f} %, revolution max "
                     f"{100 * loss.max():.1f} %; Tian 2004 model: {100 * loss_t[single].max():.1f} % / "
                     f"{100 * loss_t.max():.1f} % (published: roughly 10-30 % at 50-75 %)")
        print(line)
    iso = iso6336_stiffness(pair)
    b = pair.pinion.face_width
    print(f"ISO 6336-1 method B: c'_th = {iso['c_prime_th']:.3f}, c' = {iso['c_prime']:.3f}, "
          f"c_gamma = {iso['c_gamma_alpha']:.3f} N/(mm um)")
    s = np.linspace(pair.s_start, pair.s_end, 801)
    for ftb in (100.0, 300.0):
        F = ftb * b * 1e3 / math.cos(pair.alpha)
        for opts, name in ((StiffnessOptions(), "IAM-TVMS"), (StiffnessOptions(coupling=False), "no coupling")):
            c1 = pair_stiffness_along_path(s, 0.0, pair, opts, mesh_force=F)["k"].max() / (b * 1e9)
            cg = compute_mesh_stiffness(0.0, pair, opts, mesh_force=F).k_mesh.mean() / (b * 1e9)
            print(f"  F_t/b = {ftb:.0f} N/mm, {name:11s}: c' = {c1:.3f} ({100 * (c1 / iso['c_prime'] - 1):+.1f} %), "
                  f"c_gamma = {cg:.3f} ({100 * (cg / iso['c_gamma_alpha'] - 1):+.1f} %)")
    print("figure:", plot_stiffness(tabs, a.figure))


if __name__ == "__main__":
    main()
