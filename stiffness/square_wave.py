"""The classic piecewise-constant (square-wave) mesh stiffness table of a spur gear pair.

This is the textbook idealisation of the time-varying mesh stiffness (e.g. Chaari, Fakhfakh & Haddar,
Eur. J. Mech. A/Solids 28 (2009) 461-468, Fig. 1; Mohammed, Rantatalo & Aidanpaa, MSSP 54-55 (2015)):
the stiffness takes one value while one tooth pair carries the load and another while two pairs do,
switching where a pair enters at the start of the path of contact and where a pair leaves at its
end. It stands in for the improved analytical model (IAM-TVMS, docs/architecture.md, "Mesh stiffness") until its tables
``tvms_crackNN.txt`` are in ``fmu/GearPair/resources/``; the scenario files name both
(``"tvms_crack20.txt;square_crack20.txt"``) and the GearPair FMU takes the first that exists, so the
switch needs no edit.

Values (ISO 6336-1:2019, 9.3 and 10, for standard solid spur gears without profile shift):

* single stiffness ``c' = c'_th C_M C_R C_B`` with ``1/c'_th = q' = 0.04723 + 0.15551/z_1 + 0.25791/z_2``
  (mm um/N), ``C_M = 0.8``, ``C_R = 1`` (solid blanks), ``C_B = 1 + 0.5 (1.2 - h_fP/m) = 0.975``
  (dedendum 1.25 m); the single-contact mesh stiffness is ``c' b``;
* mesh stiffness ``c_gamma_alpha = c' (0.75 eps_alpha + 0.25)``: the mean over a mesh period; the
  double-contact value is chosen so that the mean of the square wave equals ``c_gamma_alpha b``, i.e.
  ``k_double = (c_gamma_alpha b - c' b (2 - eps_alpha)) / (eps_alpha - 1)``.
  (ISO's reduction of ``c'`` for specific loads below 100 N/mm models real gear errors at low load and
  is not applied: the table describes ideal involute teeth, like the IAM tables.)

Geometry of the path of contact (pinion driving; e.g. Maitra, Handbook of Gear Design, or any gear
text): approach length ``g_f = sqrt(r_ag^2 - r_bg^2) - r_g sin(alpha)``, recess length
``g_a = sqrt(r_ap^2 - r_bp^2) - r_p sin(alpha)``, base pitch ``p_b = pi m cos(alpha)``, contact ratio
``eps_alpha = (g_f + g_a)/p_b``. Pinion tooth ``i`` enters contact at ``theta_p = 2 pi i/Z_p`` and its
contact point is at ``s = -g_f + r_bp (theta_p - 2 pi i/Z_p)`` from the pitch point (negative in the
approach), until ``s = g_a``.

Tooth-pair slots: slot ``k`` (1-based) holds the pair whose contact point lies in
``[-g_f + (k-1) p_b, -g_f + k p_b)``: slot 1 is the pair that entered last.

Crack placeholder: a crack of level ``q`` % on pinion tooth 0 multiplies the stiffness of the pairs that
tooth 0 is in by ``1 - 0.5 q/100``. This is **not** a crack model (that is the IAM-TVMS's job); it only
makes tooth 0 softer so that the crack scenarios exercise the chain (once-per-revolution modulation)
before the real tables exist.

    python -m cemg.stiffness.square_wave            # writes fmu/GearPair/resources/square_crack{00,20,40,60}.txt
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cemg.stiffness import GearPair, iso6336_stiffness
from cemg.stiffness.table_file import StiffnessTable, write_table

from cemg.stiffness.table_file import REFERENCE_DIR as STIFFNESS_DIR  # noqa: E402
CRACK_LEVELS = (0, 20, 40, 60)


def iso_stiffness(pair: GearPair) -> tuple[float, float]:
    """ISO 6336-1 single stiffness c' b and mesh stiffness c_gamma_alpha b (N/m) of the pair
    (:func:`cemg.stiffness.iso6336_stiffness`)."""
    iso = iso6336_stiffness(pair)
    return iso["c_prime_N_per_m"], iso["c_gamma_N_per_m"]


def square_wave_table(crack_level_percent: float = 0.0, pair: GearPair | None = None,
                      n_points: int = 3800, k_single: float | None = None,
                      k_double: float | None = None) -> StiffnessTable:
    """The square-wave table over one pinion revolution (see the module docstring); ``pair``: the
    geometry (:class:`cemg.stiffness.GearPair`, default the pair of docs/architecture.md, "GearPair")."""
    pair = pair or GearPair()
    pin = pair.pinion
    if not 0.0 <= crack_level_percent <= 100.0:
        raise ValueError(f"crack_level_percent = {crack_level_percent} is out of range [0, 100]")
    eps = pair.contact_ratio
    if not 1.0 < eps < 2.0:
        raise ValueError(f"contact ratio {eps:.4f}: the square wave needs 1 < eps_alpha < 2")
    ks_iso, kmean_iso = iso_stiffness(pair)
    k_s = ks_iso if k_single is None else float(k_single)
    k_d = (kmean_iso - k_s * (2.0 - eps)) / (eps - 1.0) if k_double is None else float(k_double)
    factor = 1.0 - 0.5 * crack_level_percent / 100.0
    theta_z = 2.0 * math.pi / pin.Z
    g_f, p_b = -pair.s_start, pair.base_pitch
    j = np.arange(n_points)
    theta = 2.0 * math.pi * j / n_points
    k_pairs = np.zeros((n_points, 2))
    s_pairs = np.zeros((n_points, 2))
    tooth0 = np.zeros((n_points, 2), dtype=bool)
    for i in range(pin.Z):
        # pinion rotation since tooth i entered, from exact integers (theta_j - 2 pi i/Z_p = 2 pi
        # (j Z_p - i n)/(n Z_p)), so that every tooth sees the same grid phases: with n_points a
        # multiple of Z_p the healthy table is exactly periodic over a mesh period
        phi = 2.0 * math.pi * np.mod(j * pin.Z - i * n_points, n_points * pin.Z) / (n_points * pin.Z)
        on = phi < eps * theta_z
        s = -g_f + pin.r_b * phi
        slot = np.where(s < -g_f + p_b, 0, 1)
        for k in (0, 1):
            sel = on & (slot == k)
            s_pairs[sel, k] = s[sel]
            k_pairs[sel, k] = 1.0
            tooth0[sel, k] |= i == 0
    n_in = k_pairs.sum(axis=1)
    if np.any(n_in < 1):
        raise RuntimeError("square wave: an angle with no pair in contact")
    per_pair = np.where(n_in > 1.5, 0.5 * k_d, k_s)
    k_pairs *= per_pair[:, None]
    k_pairs[tooth0] *= factor
    header = {
        "Z_p": pin.Z, "Z_g": pair.gear.Z, "module_m": pin.module, "pressure_angle_deg": pin.pressure_angle_deg,
        "face_width_m": pin.face_width, "E_Pa": pin.E, "nu": pin.nu,
        "crack_level_percent": float(crack_level_percent), "n_points": n_points, "n_pairs": 2,
        "model": "square-wave (piecewise-constant single/double contact), ISO 6336-1 c' and c_gamma_alpha",
        "k_single_N_per_m": k_s, "k_double_N_per_m": k_d, "contact_ratio": eps,
        "crack_model": "placeholder: pairs of pinion tooth 0 scaled by 1 - 0.5*crack/100 (not a crack model)",
        "source": "stiffness/square_wave.py",
    }
    return StiffnessTable(theta_p=theta, k_mesh=k_pairs.sum(axis=1), k_pairs=k_pairs, s_pairs=s_pairs,
                          header=header)


def table_name(crack_level_percent: float) -> str:
    return f"square_crack{int(round(crack_level_percent)):02d}.txt"


def write_reference_tables(directory: str | Path = STIFFNESS_DIR, levels=CRACK_LEVELS) -> list[Path]:
    """Write square_crack00/20/40/60.txt (the reference study's levels) into ``directory``."""
    return [write_table(Path(directory) / table_name(q), square_wave_table(q)) for q in levels]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="square_wave_stiffness", description=__doc__.split("\n\n")[0])
    p.add_argument("--dir", default=str(STIFFNESS_DIR), help="output folder (default: %(default)s)")
    args = p.parse_args(argv)
    pair = GearPair()
    ks, km = iso_stiffness(pair)
    for path in write_reference_tables(args.dir):
        print(f"wrote {path}")
    print(f"contact ratio {pair.contact_ratio:.4f}, k_single {ks:.4e} N/m, mean {km:.4e} N/m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
