"""Fine finite-element cross-check of the IAM-TVMS single-pair stiffness (plane stress, scikit-fem, P2).

    python bench/fe_mesh_stiffness.py [--refine 1.5] [--force 39.14]

For contact positions along the whole path of contact, healthy and with the 60 % crack from the base circle at
45 deg (Tian 2004's start; the model: FE-calibrated crack increment, bench/fe_crack_model.py compares it with the
beam model): the FE pair stiffness (pinion and gear, each the whole gear held at
its bore, Hertz pressure on the flank, crack faces in frictionless contact, see stiffness/fe.py)
against the analytical one, and the FE with a free slit (faces may interpenetrate: unphysical where the load
closes the crack); also a mesh-refinement check at the pitch point.
"""
import argparse
import time

import numpy as np

from cemg.stiffness import Crack, GearPair, StiffnessOptions, ToothModel, pair_stiffness_along_path
from cemg.stiffness import fe


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--refine", type=float, default=1.5)
    ap.add_argument("--force", type=float, default=39.14, help="mesh force, N ('25 lb' load = 39.14 N)")
    a = ap.parse_args()
    pair = GearPair()
    s = np.array([-0.0075, -0.004, -0.0020, -0.0004, 0.0011, 0.004, 0.0068])
    print(f"mesh force {a.force} N, refine {a.refine}; single-tooth contact zone: "
          f"[{(pair.s_end - pair.base_pitch) * 1e3:.2f}, {(pair.s_start + pair.base_pitch) * 1e3:.2f}] mm")
    k0_fe = k0_an = None
    for level in (0.0, 60.0):
        t = time.perf_counter()
        tm = ToothModel(pair.pinion, crack=Crack(level)) if level else None
        k_fe, info = fe.fe_pair_stiffness(pair, s, a.force, tm, n_side=None, refine=a.refine)
        k_an = pair_stiffness_along_path(s, level, pair, StiffnessOptions(crack_start="base"), mesh_force=a.force)["k"]
        print(f"crack {level:.0f} % ({time.perf_counter() - t:.1f} s)")
        if level == 0.0:
            k0_fe, k0_an = k_fe, k_an
            print("   s (mm)   k_FE (N/m)   k_IAM (N/m)   IAM/FE - 1")
            for si, kf, ka in zip(s, k_fe, k_an):
                print(f"  {si * 1e3:7.2f}  {kf:.4e}   {ka:.4e}   {100 * (ka / kf - 1):+6.1f} %")
            continue
        k_free, _ = fe.fe_pair_stiffness(pair, s, a.force, tm, n_side=None, refine=a.refine, crack_contact=False)
        print("   s (mm)   k_FE (N/m)   k_IAM (N/m)   IAM/FE - 1   loss FE / IAM   (free slit: k_FE, loss)")
        for si, kf, ka, kfr, kf0, ka0 in zip(s, k_fe, k_an, k_free, k0_fe, k0_an):
            print(f"  {si * 1e3:7.2f}  {kf:.4e}   {ka:.4e}   {100 * (ka / kf - 1):+6.1f} %     "
                  f"{100 * (1 - kf / kf0):5.1f} / {100 * (1 - ka / ka0):4.1f} %    "
                  f"({kfr:.4e}, {100 * (1 - kfr / kf0):5.1f} %)")
    s0 = np.array([0.0])
    ks = [fe.fe_pair_stiffness(pair, s0, a.force, None, None, refine=r)[0][0] for r in (0.7, 1.0, 1.5, 2.0)]
    print("mesh refinement at the pitch point (refine 0.7, 1, 1.5, 2):", " ".join(f"{k:.5e}" for k in ks))
    ks2 = fe.fe_pair_stiffness(pair, s0, a.force, None, n_side=2, refine=1.0)[0][0]
    print(f"5-tooth sector with fixed cut lines instead of the whole gear: {ks2:.5e} N/m")


if __name__ == "__main__":
    main()
