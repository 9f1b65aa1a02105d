"""Structural coupling of adjacent teeth through the gear body (improvement 3, seed eqs. (25)-(26), the
term delta_f12 = c_12 F_2: the load on one tooth deflects the foundation of its neighbour).

Formulation: the deflection along its line of action of the contact point of tooth A caused by a unit load
on the neighbouring tooth B (Xie, Hua, Lan, Han, Wan & Xiong, MSSP 111 (2018) 331-347, "structure
coupling effect"). Xie et al. fit their coupled term by polynomials that we could not verify, so the
coefficient is derived here from a finite-element computation of the gear body (``fe.py``: plane stress,
the whole gear held at its bore) and written in a Sainsot-like bilinear form in the load features of both teeth:

    c_12 = g_A^T B g_B / (E L),   g = [cos(a1) u_f / m, cos(a1), sin(a1)]

(u_f: distance from the root circle to the point where the load line meets the tooth centreline; a1: the
load angle; m: module). B (3 x 3, dimensionless) depends on the tooth shape and nu only; it is fitted by
least squares to 8 x 8 FE samples over the flanks of a tooth and its neighbour on the loaded-flank side
('+' neighbour). By reciprocity the '-' neighbour gives c^-(a, b) = c^+(b, a). For the pinion (driving) the
leading tooth is the '+' neighbour of the trailing one, for the driven gear it is the '-' neighbour
(``model.py`` uses this). Coefficients of the default pair ship in
``stiffness/resources/coupling_coefficients.txt``; other geometries are computed on first use
(a few seconds) and kept for the process.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from .geometry import Gear

RESOURCE = Path(__file__).resolve().parent / "resources" / "coupling_coefficients.txt"
FE_SETTINGS = {"n_side": None, "n_pos": 8, "refine": 1.0}


def coupling_key(gear: Gear) -> str:
    return (f"Z={gear.Z};alpha={gear.pressure_angle_deg:.6g};ha={gear.addendum_coeff:.6g};"
            f"hf={gear.dedendum_coeff:.6g};rho={gear.rack_tip_radius_coeff:.6g};x={gear.profile_shift:.6g};"
            f"rint_m={gear.r_int / gear.module:.6g};nu={gear.nu:.6g}")


def features(gear: Gear, r_c):
    """g = [cos(a1) u_f/m, cos(a1), sin(a1)] for contact radii r_c on the involute flank."""
    r_c = np.asarray(r_c, float)
    psi = gear.psi(r_c)
    a1 = np.arccos(gear.r_b / r_c) - psi
    x_c, y_c = r_c * np.sin(psi), r_c * np.cos(psi)
    u_f = y_c - x_c * np.tan(a1) - gear.r_f
    return np.stack([np.cos(a1) * u_f / gear.module, np.cos(a1), np.sin(a1)], axis=-1)


class CouplingModel:
    """c^+(a, b) = g_a^T B g_b / (E L) for one gear."""

    def __init__(self, gear: Gear, B: np.ndarray, fit_rms: float = float("nan")):
        self.gear = gear
        self.B = np.asarray(B, float).reshape(3, 3)
        self.fit_rms = fit_rms

    def c_plus(self, g_a, g_b):
        """coupling compliance (m/N) between tooth 0 loaded with features g_a and its '+' neighbour with
        features g_b (arrays (..., 3))."""
        return np.einsum("...i,ij,...j->...", g_a, self.B, g_b) / (self.gear.E * self.gear.face_width)


def fe_coupling_samples(gear: Gear, n_pos: int = 8, n_side: int = 3, refine: float = 1.0):
    """FE coupling samples: radii r (n_pos,) and C[a, b] = displacement of tooth 0 at r[a] along its load
    direction for a unit load on the '+' neighbour at r[b] (m/N)."""
    from . import fe
    r_lo = gear.form_radius + 0.05 * (gear.r_a - gear.form_radius)
    r_hi = gear.r_a - 0.05 * (gear.r_a - gear.form_radius)
    r = np.linspace(r_lo, r_hi, n_pos)
    b = gear.module / 30.0
    pts0 = [fe.contact_on_tooth(gear, float(ri), 0) for ri in r]
    pts1 = [fe.contact_on_tooth(gear, float(ri), 1) for ri in r]
    size = fe.default_size(gear, [p for p, _ in pts0 + pts1], b / 2.0, refine, None, tooth_js=(0, 1))
    gm = fe.build_gear_mesh(gear, n_side, size)
    model = fe.GearFE(gear, gm)
    f0 = np.column_stack([model.hertz_load(p, d, b) for p, d in pts0])
    f1 = np.column_stack([model.hertz_load(p, d, b) for p, d in pts1])
    u1 = model.solve(f1)
    C = f0.T @ u1
    return r, C


def fit_coupling(gear: Gear, r, C):
    """least-squares B of c E L = g_a^T B g_b; returns (B, relative rms residual)."""
    g = features(gear, r)
    A = np.einsum("ai,bj->abij", g, g).reshape(-1, 9)
    y = (C * gear.E * gear.face_width).reshape(-1)
    B, *_ = np.linalg.lstsq(A, y, rcond=None)
    res = A @ B - y
    return B.reshape(3, 3), float(np.sqrt(np.mean(res ** 2)) / np.sqrt(np.mean(y ** 2)))


def read_resource(path: Path = RESOURCE) -> dict:
    out = {}
    if not path.is_file():
        return out
    for line in path.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        key, rest = line.split("|", 1)
        vals = [float(v) for v in rest.split()]
        out[key.strip()] = (np.array(vals[:9]).reshape(3, 3), vals[9])
    return out


def write_resource(gears, path: Path = RESOURCE) -> Path:
    """compute (FE) and write the coupling coefficients of ``gears``."""
    lines = ["# Tooth-coupling coefficients B (row-major 3x3, dimensionless) and relative rms of the fit,",
             "# c_12 = g_A^T B g_B / (E L), g = [cos(a1) u_f/m, cos(a1), sin(a1)]; A = tooth 0, B = its neighbour",
             "# on the loaded-flank side. Plane-stress FE (stiffness/fe.py), settings "
             + ", ".join(f"{k}={v}" for k, v in FE_SETTINGS.items()) + ".",
             "# Regenerate: python -m cemg.stiffness --coupling"]
    for g in gears:
        r, C = fe_coupling_samples(g, FE_SETTINGS["n_pos"], FE_SETTINGS["n_side"], FE_SETTINGS["refine"])
        B, rms = fit_coupling(g, r, C)
        lines.append(coupling_key(g) + " | " + " ".join(f"{v:.10e}" for v in B.ravel()) + f" {rms:.4e}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    _cached.cache_clear()
    return path


@functools.lru_cache(maxsize=64)
def _cached(key: str, gear: Gear):
    stored = read_resource()
    if key in stored:
        B, rms = stored[key]
        return B, rms
    r, C = fe_coupling_samples(gear, FE_SETTINGS["n_pos"], FE_SETTINGS["n_side"], FE_SETTINGS["refine"])
    return fit_coupling(gear, r, C)


def coupling_model(gear: Gear, options=None) -> CouplingModel:
    """coupling model of ``gear`` (stored coefficients, or FE on first use)."""
    B, rms = _cached(coupling_key(gear), gear)
    return CouplingModel(gear, B, rms)
