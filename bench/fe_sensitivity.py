"""Sensitivity of the pair stiffness to the bore radius and to the FE boundary conditions.

    python bench/fe_sensitivity.py [--refine 1.0] [--force 39.14]

The literature on this pair does not give the bore radii (``geometry.default_bore_radius``: half the root
radius, rounded down to the mm: 13 mm pinion, 36 mm gear). For bore radii of 0.35, 0.5 and 0.65 r_f on both
gears, at three contact positions (start of the path of contact, pitch point, end), this prints the FE
single-pair stiffness (whole gear held at its bore) beside the bare IAM-TVMS (no FE correction; Sainsot's
gear-body term depends on r_f / r_int), both relative to the default bore. Then, at the default bore, the FE
with other boundary conditions: a sector of 2 or 3 teeth each side of the loaded one, held on its bore arc and
its two radial cut lines, against the whole gear.
"""
import argparse
import time
from dataclasses import replace

import numpy as np

from cemg.stiffness import GearPair, StiffnessOptions, fe, pair_stiffness_along_path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--refine", type=float, default=1.0)
    ap.add_argument("--force", type=float, default=39.14, help="mesh force, N ('25 lb' load = 39.14 N)")
    a = ap.parse_args()
    base = GearPair()
    L = base.s_end - base.s_start
    s = np.array([base.s_start + 0.01 * L, 0.0, base.s_end - 0.01 * L])
    raw = StiffnessOptions(fe_correction=False)
    t = time.perf_counter()
    k_fe0 = fe.fe_pair_stiffness(base, s, a.force, None, None, a.refine)[0]
    k_an0 = pair_stiffness_along_path(s, 0.0, base, raw, mesh_force=a.force)["k"]
    print(f"positions s = {', '.join(f'{v * 1e3:.2f}' for v in s)} mm; default bores {base.pinion.r_int * 1e3:.0f} / "
          f"{base.gear.r_int * 1e3:.0f} mm")
    print(" bore / r_f  bores (mm)     FE k / k(default bore) - 1 (%)     IAM-TVMS (bare) (%)")
    for f in (0.35, 0.5, 0.65):
        p = replace(base.pinion, bore_radius=f * base.pinion.r_f)
        g = replace(base.gear, bore_radius=f * base.gear.r_f)
        pair = GearPair(p, g)
        k_fe = fe.fe_pair_stiffness(pair, s, a.force, None, None, a.refine)[0]
        k_an = pair_stiffness_along_path(s, 0.0, pair, raw, mesh_force=a.force)["k"]
        print(f"   {f:5.2f}   {p.r_int * 1e3:5.1f} / {g.r_int * 1e3:5.1f}   "
              + "  ".join(f"{100 * (v - 1):+6.2f}" for v in k_fe / k_fe0) + "        "
              + "  ".join(f"{100 * (v - 1):+6.2f}" for v in k_an / k_an0))
    print(" boundary conditions (default bore)           FE k / k(whole gear) - 1 (%)")
    for n_side in (2, 3):
        k = fe.fe_pair_stiffness(base, s, a.force, None, n_side, a.refine)[0]
        print(f"   sector of {2 * n_side + 1} teeth, bore arc + cut lines held      "
              + "  ".join(f"{100 * (v - 1):+6.2f}" for v in k / k_fe0))
    print(f"({time.perf_counter() - t:.0f} s)")


if __name__ == "__main__":
    main()
