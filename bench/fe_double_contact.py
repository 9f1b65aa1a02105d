"""Check of the double-contact tooth coupling (improvement 3) against an FE with two loaded teeth.

    python bench/fe_double_contact.py [--angles 7] [--refine 1.0] [--force 39.14]

At pinion angles over the double-contact zone where the cracked-free pinion tooth 0 leads: the FE mesh stiffness
of the pair with both pairs loaded at once (stiffness/fe.py ``fe_double_contact_stiffness``: each gear a whole
gear held at its bore, the two flank loads on one mesh, common transmission error), against the IAM-TVMS
with the coupling term (default), without it, and the uncorrected IAM-TVMS (no FE-calibrated healthy-pair
correction) with and without it. Prints the stiffnesses and the model/FE - 1 of each, and the FE's coupling ratio
C_lead,trail / C_lead,lead of the pair flexibility.
"""
import argparse
import time

import numpy as np

from cemg.stiffness import GearPair, StiffnessOptions, fe, mesh_stiffness_at


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--angles", type=int, default=7)
    ap.add_argument("--refine", type=float, default=1.0)
    ap.add_argument("--force", type=float, default=39.14, help="mesh force, N ('25 lb' load = 39.14 N)")
    a = ap.parse_args()
    pair = GearPair()
    lo, hi = pair.s_start + pair.base_pitch, pair.s_end
    s_lead = np.linspace(lo + 0.03 * (hi - lo), hi - 0.03 * (hi - lo), a.angles)
    t = time.perf_counter()
    k_fe, C = fe.fe_double_contact_stiffness(pair, s_lead, a.force, a.refine)
    print(f"FE of {a.angles} double-contact positions, two loaded teeth per gear: {time.perf_counter() - t:.1f} s")
    theta = (s_lead - pair.s_start) / pair.pinion.r_b
    models = {"IAM-TVMS (default)": StiffnessOptions(),
              "no coupling": StiffnessOptions(coupling=False),
              "uncorrected": StiffnessOptions(fe_correction=False),
              "uncorrected, no coupling": StiffnessOptions(fe_correction=False, coupling=False)}
    res = {name: mesh_stiffness_at(theta, 0.0, pair, o, mesh_force=a.force) for name, o in models.items()}
    assert all(np.all(r.n_contact == 2) for r in res.values())
    print(" s_lead (mm)  theta_p (deg)  k_FE (N/m)  C_lt/C_ll  " + "  ".join(f"{n:>24s}" for n in models))
    for i in range(a.angles):
        row = "  ".join(f"{res[n].k_mesh[i]:.4e} ({100 * (res[n].k_mesh[i] / k_fe[i] - 1):+5.1f} %)" for n in models)
        print(f"  {s_lead[i] * 1e3:8.2f}  {np.degrees(theta[i]):12.2f}  {k_fe[i]:.4e}  {C[i, 0, 1] / C[i, 0, 0]:8.3f}"
              f"   {row}")
    for n in models:
        e = 100 * (res[n].k_mesh / k_fe - 1)
        print(f"{n:>26s}: model/FE - 1 from {e.min():+.1f} to {e.max():+.1f} %")


if __name__ == "__main__":
    main()
