"""Hertzian contact stiffness of one tooth pair (secant stiffness F / delta, N/m; the tangent stiffness
dF/d(delta) is the secant one over ``HERTZ_TANGENT_FACTOR``: 1/0.9 = +11 % for Palmgren's law).

* ``'linear'``: k_h = pi E L / (4 (1 - nu^2)), load independent (Yang & Sun, J. Mech. Trans. Autom. Des. 107
  (1985) 306-311; Tian 2004; Chen & Shao 2011).
* ``'nonlinear'`` (improvement 4): k_h = E^0.9 L^0.8 F^0.1 / 1.275, from Palmgren's roller approach
  delta = 1.275 F^0.9 / (E^0.9 L^0.8) (Palmgren, *Ball and Roller Bearing Engineering*, 1959; used for gear
  teeth by Ma, Zeng, Feng, Pang & Wen, Mech. Mach. Theory 98 (2016) 64-80 and the IAM papers that follow it;
  the reference was not re-read here: formula as widely quoted). The plane-stress FE of ``fe.py`` agrees with
  it within 5 % at the '25 lb' load, the linear formula is 15-20 % too stiff there. F is the force carried by the pair, so the stiffness rises slowly with load.
* ``'off'``: no contact compliance.

Both formulas are written for equal materials of pinion and gear; for unequal ones the harmonic mean of the
two Young's moduli (and the mean Poisson ratio) is used (stated choice: the references give one E).
"""
from __future__ import annotations

import math

import numpy as np

HERTZ_MODELS = ("nonlinear", "linear", "off")
#: d(delta_h)/dF * k_h: the tangent compliance of the contact over its secant one (Palmgren: delta_h ~ F^0.9)
HERTZ_TANGENT_FACTOR = {"nonlinear": 0.9, "linear": 1.0, "off": 1.0}


def hertz_stiffness(model: str, E: float, nu: float, L: float, force=None):
    """Hertzian stiffness (N/m) of one pair for the force ``force`` (N) that pair carries."""
    if model == "off":
        return np.inf if force is None else np.full(np.shape(force), np.inf)
    if model == "linear":
        k = math.pi * E * L / (4.0 * (1.0 - nu * nu))
        return k if force is None else np.full(np.shape(force), k)
    if model == "nonlinear":
        if force is None:
            raise ValueError("the nonlinear Hertz model needs the pair force")
        f = np.maximum(np.asarray(force, dtype=float), 1e-9)
        return E ** 0.9 * L ** 0.8 * f ** 0.1 / 1.275
    raise ValueError(f"hertz = {model!r}: allowed values are {HERTZ_MODELS}")
