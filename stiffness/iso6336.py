"""ISO 6336-1:2006/2019 method B: single stiffness c' and mesh stiffness c_gamma_alpha of spur gears.

    q' = C1 + C2/z_n1 + C3/z_n2 + C4 x1 + C5 x1/z_n1 + C6 x2 + C7 x2/z_n2 + C8 x1^2 + C9 x2^2   (mm um / N)
    c'_th = 1 / q'
    c' = c'_th C_M C_R C_B cos(beta)          (F_t K_A / b >= 100 N/mm)
    c' = c'_th C_M C_R C_B cos(beta) (F_t K_A / b / 100)^0.25     (F_t K_A / b < 100 N/mm: the low-load branch)
    C_M = 0.8 (correction factor), C_R = 1 (solid gear blanks),
    C_B = [1 + 0.5 (1.2 - h_fP/m_n)] [1 - 0.02 (20 deg - alpha_Pn)]  (basic rack factor)
    c_gamma_alpha = c' (0.75 eps_alpha + 0.25)

C1..C9 = 0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182.
Values in N/(mm um) per unit face width; multiply by b (mm) * 1e3 for N/m.
"""
from __future__ import annotations

import math

from .geometry import GearPair

C_ISO = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)


def iso6336_stiffness(pair: GearPair | None = None, line_load_N_per_mm: float | None = None) -> dict:
    """c'_th, c', c_gamma_alpha (N/(mm um)) and the same per face width as N/m, plus eps_alpha.

    line_load_N_per_mm : F_t K_A / b (N/mm); None: the values of the >= 100 N/mm branch. Below 100 N/mm the
    low-load branch multiplies c' (and c_gamma_alpha) by (F_t K_A / b / 100)^0.25 (``low_load_factor``, with
    ``low_load_branch`` True). The reference study's '25 lb' load is 2.3 N/mm (factor 0.39): far below the
    loads the standard's stiffness values were derived for, so the branch is an extrapolation there."""
    pair = GearPair() if pair is None else pair
    p, g = pair.pinion, pair.gear
    C1, C2, C3, C4, C5, C6, C7, C8, C9 = C_ISO
    z1, z2, x1, x2 = p.Z, g.Z, p.profile_shift, g.profile_shift
    q = C1 + C2 / z1 + C3 / z2 + C4 * x1 + C5 * x1 / z1 + C6 * x2 + C7 * x2 / z2 + C8 * x1 ** 2 + C9 * x2 ** 2
    c_th = 1.0 / q
    C_M, C_R = 0.8, 1.0
    C_B = (1.0 + 0.5 * (1.2 - p.dedendum_coeff)) * (1.0 - 0.02 * (20.0 - p.pressure_angle_deg))
    if line_load_N_per_mm is not None and not (math.isfinite(line_load_N_per_mm) and line_load_N_per_mm > 0):
        raise ValueError(f"line_load_N_per_mm = {line_load_N_per_mm!r}: F_t K_A / b must be > 0 N/mm")
    low = line_load_N_per_mm is not None and line_load_N_per_mm < 100.0
    f_low = (line_load_N_per_mm / 100.0) ** 0.25 if low else 1.0
    c1 = c_th * C_M * C_R * C_B * f_low
    eps = pair.contact_ratio
    cg = c1 * (0.75 * eps + 0.25)
    b_mm = p.face_width * 1e3
    return {"q_prime": q, "c_prime_th": c_th, "C_B": C_B, "c_prime": c1, "c_gamma_alpha": cg,
            # N/(mm um) times the face width in mm is N/um = 1e6 N/m
            "low_load_branch": low, "low_load_factor": f_low, "line_load_N_per_mm": line_load_N_per_mm,
            "eps_alpha": eps, "c_prime_N_per_m": c1 * b_mm * 1e6, "c_gamma_N_per_m": cg * b_mm * 1e6}
