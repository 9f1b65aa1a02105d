"""Independent reference implementations (numpy + numba) of the two FMUs' right-hand sides, and a
monolithic RK4 integrator of the coupled system, for the tests.

Written from the equations (Krause, Wasynczuk & Sudhoff, *Analysis of Electric Machinery and Drive
Systems*, 3rd ed., ch. 6 for the machine; seed paper eqs. (16)-(24) as docs/architecture.md, "GearPair" states them and
fmu/GearPair/model.c documents them for the gears), not translated from the C code, so that agreement
cross-checks the C code:

* ``gear_rk4``: the mechanical model alone, driven by a given motor torque sequence held over each
  step (what the GearPair FMU does under any master) -> must equal the FMU to round-off;
* ``coupled_rk4``: the motor and the gears as *one* ODE system, one RK4 step for both (the two
  right-hand sides called together at every stage), so that the motor torque and the speed are exact
  at every stage -> the reference the co-simulation error is measured against.

Both end a step on every kink angle of the stiffness table that the pinion reaches within it, as the
GearPair FMU does with ``split_at_kinks`` (docs/kinks.md): the cut is the time to the first kink ahead at the
current pinion speed; here by a linear scan of the kinks, where the FMU searches them by bisection.

The state layouts: machine ``[lambda_as, lambda_bs, lambda_cs, lambda_ar, lambda_br, lambda_cr]`` (Wb);
gears ``[x_p, y_p, x_g, y_g, theta_m, theta_p, theta_g, and their 7 rates]``. The electrical rotor angle
is ``(P/2) (theta_m - theta_m(0))``: the machine FMU starts its own rotor angle at 0, and a cage rotor
started from zero flux does not depend on the angle offset anyway.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from cemg.stiffness.table_file import read_table

# ------------------------------------------------------------------ parameters


@dataclass
class MotorParams:
    """The InductionMotor FMU's parameters (defaults: the FMU's)."""

    V_ll: float = 400.0
    f_s: float = 50.0
    P: int = 4
    R_s: float = 1.405
    R_r: float = 1.395
    L_ls: float = 0.005839
    L_lr: float = 0.005839
    L_m: float = 0.1722

    def vector(self) -> np.ndarray:
        return np.array([self.V_ll, self.f_s, self.P, self.R_s, self.R_r, self.L_ls, self.L_lr, self.L_m], float)


GEAR_FIELDS = ("Z_p", "Z_g", "module", "pressure_angle", "face_width", "m_p", "m_g", "I_p", "I_g", "J_m",
               "k_px", "k_py", "k_gx", "k_gy", "c_px", "c_py", "c_gx", "c_gy", "K_t", "C_t", "B_v", "B_p", "B_g",
               "zeta", "mu", "backlash", "T_L", "w_m0", "theta_p0")


@dataclass
class GearParams:
    """The GearPair FMU's parameters (defaults: the FMU's) and its stiffness table."""

    Z_p: int = 19
    Z_g: int = 48
    module: float = 3.2e-3
    pressure_angle: float = 20.0
    face_width: float = 0.016
    m_p: float = 0.96
    m_g: float = 2.88
    I_p: float = 4.3659e-4
    I_g: float = 8.3602e-3
    J_m: float = 0.0131
    k_px: float = 6.56e8
    k_py: float = 6.56e8
    k_gx: float = 6.56e8
    k_gy: float = 6.56e8
    c_px: float = 1.8e3
    c_py: float = 1.8e3
    c_gx: float = 1.8e3
    c_gy: float = 1.8e3
    K_t: float = 1.0e4
    C_t: float = 10.0
    B_v: float = 0.002985
    B_p: float = 0.0
    B_g: float = 0.0
    zeta: float = 0.07
    mu: float = 0.06
    backlash: float = 1.0e-4
    T_L: float = 2.825
    w_m0: float = 156.71
    theta_p0: float = 0.0
    start_static: bool = True
    offsets: tuple = (0.0, 0.0, 0.0, 0.0)   # x_p0, y_p0, x_g0, y_g0
    table_path: str = ""
    split_at_kinks: bool = True
    _table: tuple | None = field(default=None, repr=False)

    def kinks(self) -> np.ndarray:
        """The kink angles (rad) of the table where the step is cut (none with split_at_kinks off)."""
        return read_table(self.table_path).kink_angles if self.split_at_kinks else np.zeros(0)

    @property
    def r_bp(self) -> float:
        return 0.5 * self.module * self.Z_p * math.cos(math.radians(self.pressure_angle))

    @property
    def r_bg(self) -> float:
        return 0.5 * self.module * self.Z_g * math.cos(math.radians(self.pressure_angle))

    def table(self):
        """(K, a, b) on the grid, each with the periodic extra entry: the total stiffness and the
        stiffness-weighted friction direction sum k_i sgn(s_i)/sum k_i and arm sum k_i sgn(s_i) s_i/sum k_i."""
        if self._table is None:
            t = read_table(self.table_path)
            sk = t.k_pairs.sum(axis=1)
            sg = np.sign(t.s_pairs)
            with np.errstate(invalid="ignore", divide="ignore"):
                a = np.where(sk > 0, (t.k_pairs * sg).sum(axis=1) / sk, 0.0)
                b = np.where(sk > 0, (t.k_pairs * sg * t.s_pairs).sum(axis=1) / sk, 0.0)
            self._table = tuple(np.append(v, v[0]) for v in (t.k_mesh, a, b))
        return self._table

    def vector(self) -> np.ndarray:
        v = [float(getattr(self, f)) for f in GEAR_FIELDS]
        return np.array(v + [self.r_bp, self.r_bg], float)


# indices into the gear parameter vector
(_ZP, _ZG, _MOD, _ALPHA, _BW, _MP, _MG, _IP, _IG, _JM, _KPX, _KPY, _KGX, _KGY, _CPX, _CPY, _CGX, _CGY, _KT, _CT,
 _BV, _BP, _BG, _ZETA, _MU, _BL, _TL, _WM0, _TH0, _RBP, _RBG) = range(31)


# ------------------------------------------------------------------ right-hand sides


@njit(cache=True)
def _table_at(K, A, B, theta):
    n = K.size - 1
    u = theta * n / (2.0 * math.pi)
    u = u - n * math.floor(u / n)
    j = int(u)
    if j >= n:
        j = n - 1
    f = u - j
    k = K[j] + f * (K[j + 1] - K[j])
    dk = (K[j + 1] - K[j]) * n / (2.0 * math.pi)
    return k, dk, A[j] + f * (A[j + 1] - A[j]), B[j] + f * (B[j + 1] - B[j])


@njit(cache=True)
def gear_rhs(p, K, A, B, x, T_e, dx):
    """Gear pair: dx = f(x) for the motor torque T_e; returns (N, K, delta)."""
    tan_a = math.tan(p[_ALPHA] * math.pi / 180.0)
    r_bp, r_bg = p[_RBP], p[_RBG]
    xp, yp, xg, yg, thm, thp, thg = x[0], x[1], x[2], x[3], x[4], x[5], x[6]
    vxp, vyp, vxg, vyg, wm, wp, wg = x[7], x[8], x[9], x[10], x[11], x[12], x[13]
    k, dk, a, b = _table_at(K, A, B, thp)
    delta = (yp - yg) + (r_bp * thp - r_bg * thg)
    rate = (vyp - vyg) + (r_bp * wp - r_bg * wg)
    c_mesh = 2.0 * p[_ZETA] * math.sqrt(k * p[_MP] * p[_MG] / (p[_MP] + p[_MG]))
    N = 0.0
    Ff = 0.0
    Mp = 0.0
    Mg = 0.0
    if delta > 0.0:
        N = max(k * delta + c_mesh * rate, 0.0)
        Ff = p[_MU] * N * a
        Mp = p[_MU] * N * (r_bp * tan_a * a + b)
        Mg = p[_MU] * N * (r_bg * tan_a * a - b)
    elif delta < -p[_BL]:
        N = min(k * (delta + p[_BL]) + c_mesh * rate, 0.0)
    Ts = p[_KT] * (thm - thp) + p[_CT] * (wm - wp)
    for i in range(7):
        dx[i] = x[7 + i]
    dx[7] = (-p[_KPX] * xp - p[_CPX] * vxp - Ff) / p[_MP]
    dx[8] = (-p[_KPY] * yp - p[_CPY] * vyp - N) / p[_MP]
    dx[9] = (-p[_KGX] * xg - p[_CGX] * vxg + Ff) / p[_MG]
    dx[10] = (-p[_KGY] * yg - p[_CGY] * vyg + N) / p[_MG]
    dx[11] = (T_e - Ts - p[_BV] * wm) / p[_JM]
    dx[12] = (Ts - r_bp * N - Mp - p[_BP] * wp) / p[_IP]
    dx[13] = (r_bg * N + Mg - p[_TL] - p[_BG] * wg) / p[_IG]
    return N, k, delta


@njit(cache=True)
def motor_rhs(q, t, lam, theta_e, w_m, dlam, i_out):
    """Induction machine in abc coordinates with flux-linkage states (Krause 6.2-1 to 6.2-9, 6.4-2):
    dlam = v - R i, i = L(theta_e)^-1 lam; returns T_e. ``w_m`` is unused here (the angle carries it)."""
    V_ll, f_s, P, R_s, R_r, L_ls, L_lr, L_m = q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7]
    Lms = 2.0 * L_m / 3.0
    L = np.empty((6, 6))
    dM = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            mut = Lms if r == c else -0.5 * Lms
            L[r, c] = mut + (L_ls if r == c else 0.0)
            L[3 + r, 3 + c] = mut + (L_lr if r == c else 0.0)
            # stator phase r to rotor phase c: L_ms cos(theta_e + 2 pi (c - r)/3)
            ang = theta_e + 2.0 * math.pi * (c - r) / 3.0
            L[r, 3 + c] = Lms * math.cos(ang)
            L[3 + c, r] = Lms * math.cos(ang)
            dM[r, c] = -Lms * math.sin(ang)
    cur = np.linalg.solve(L, lam)
    amp = math.sqrt(2.0 / 3.0) * V_ll
    ph = 2.0 * math.pi * f_s * t
    for r in range(3):
        v = amp * math.cos(ph - 2.0 * math.pi * r / 3.0)
        dlam[r] = v - R_s * cur[r]
        dlam[3 + r] = -R_r * cur[3 + r]
        i_out[r] = cur[r]
        i_out[3 + r] = cur[3 + r]
    te = 0.0
    for r in range(3):
        for c in range(3):
            te += cur[r] * dM[r, c] * cur[3 + c]
    return 0.5 * P * te


# ------------------------------------------------------------------ integrators

# a cut shorter than this fraction of the step is not taken (the FMU's layer: MIN_CUT_FRACTION)
_MIN_CUT = 1e-9


@njit(cache=True)
def _step_to_kink(kinks, theta, w, h):
    """Length (s, <= h) of the next step from the pinion angle theta (rad) at the speed w (rad/s): the time
    theta needs at speed w to reach the first kink angle more than 1e-6 of the step's rotation ahead."""
    rot = abs(w) * h
    if kinks.size == 0 or not rot > 0.0:
        return h
    two_pi = 2.0 * math.pi
    u = theta - two_pi * math.floor(theta / two_pi)
    best = np.inf
    for k in range(kinks.size):
        d = kinks[k] - u if w > 0.0 else u - kinks[k]
        if d <= 1e-6 * rot:
            d += two_pi
        best = min(best, d)
    return h * (best / rot) if best < rot else h


@njit(cache=True)
def _cut(kinks, theta, w, rest, h):
    hs = _step_to_kink(kinks, theta, w, rest)
    if not hs > _MIN_CUT * h or hs > rest or rest - hs < _MIN_CUT * h:
        hs = rest
    return hs


@njit(cache=True)
def _gear_rk4_loop(p, K, A, B, kinks, x0, T_e, h, out):
    n = T_e.size
    x = x0.copy()
    k1 = np.empty(14)
    k2 = np.empty(14)
    k3 = np.empty(14)
    k4 = np.empty(14)
    xs = np.empty(14)
    for s in range(n):
        te = T_e[s]
        done = 0.0
        while done < h:
            rest = h - done
            hs = _cut(kinks, x[5], x[12], rest, h)
            gear_rhs(p, K, A, B, x, te, k1)
            for i in range(14):
                xs[i] = x[i] + 0.5 * hs * k1[i]
            gear_rhs(p, K, A, B, xs, te, k2)
            for i in range(14):
                xs[i] = x[i] + 0.5 * hs * k2[i]
            gear_rhs(p, K, A, B, xs, te, k3)
            for i in range(14):
                xs[i] = x[i] + hs * k3[i]
            gear_rhs(p, K, A, B, xs, te, k4)
            for i in range(14):
                x[i] += hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            done = h if hs == rest else done + hs
        N, k, d = gear_rhs(p, K, A, B, x, te, k1)
        for i in range(14):
            out[s, i] = x[i]
        out[s, 14] = N
        out[s, 15] = k
        out[s, 16] = k1[8]   # a_yp
    return out


@njit(cache=True)
def _coupled_rk4_loop(p, q, K, A, B, kinks, x0, h, n, t0, out):
    x = x0.copy()
    m = x.size            # 6 flux linkages + 14 gear states
    P2 = 0.5 * q[2]
    thm0 = x0[6 + 4]
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    xs = np.empty(m)
    cur = np.empty(6)
    g = np.empty(14)
    dl = np.empty(6)

    def f(t, y, dy):
        te = motor_rhs(q, t, y[:6], P2 * (y[10] - thm0), y[17], dl, cur)
        N, k, d = gear_rhs(p, K, A, B, y[6:], te, g)
        for i in range(6):
            dy[i] = dl[i]
        for i in range(14):
            dy[6 + i] = g[i]
        return te, N, k

    for s in range(n):
        t = t0 + s * h
        done = 0.0
        while done < h:
            rest = h - done
            hs = _cut(kinks, x[6 + 5], x[6 + 12], rest, h)
            ts = t + done
            f(ts, x, k1)
            for i in range(m):
                xs[i] = x[i] + 0.5 * hs * k1[i]
            f(ts + 0.5 * hs, xs, k2)
            for i in range(m):
                xs[i] = x[i] + 0.5 * hs * k2[i]
            f(ts + 0.5 * hs, xs, k3)
            for i in range(m):
                xs[i] = x[i] + hs * k3[i]
            f(ts + hs, xs, k4)
            for i in range(m):
                x[i] += hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            done = h if hs == rest else done + hs
        te, N, k = f(t + h, x, k1)
        for i in range(m):
            out[s, i] = x[i]
        out[s, m] = te
        out[s, m + 1] = cur[0]
        out[s, m + 2] = N
    return out


GEAR_COLUMNS = ["x_p", "y_p", "x_g", "y_g", "theta_m", "theta_p", "theta_g", "vx_p", "vy_p", "vx_g", "vy_g",
                "w_m", "w_p", "w_g", "N_mesh", "K_mesh", "a_yp"]


def gear_initial_state(gp: GearParams) -> np.ndarray:
    """The start state of the GearPair FMU: speeds w_m0, consistent angles and, with start_static, the
    static deflection of every elastic element under T_L (the viscous and friction torques at w_m0
    included), then the offsets."""
    K, A, B = gp.table()
    k, _, a, b = _table_at(K, A, B, gp.theta_p0)
    tan_a = math.tan(math.radians(gp.pressure_angle))
    wp = gp.w_m0
    wg = gp.w_m0 * gp.r_bp / gp.r_bg
    x = np.zeros(14)
    if gp.start_static:
        Tg = gp.T_L + gp.B_g * wg
        if Tg >= 0:
            N = Tg / (gp.r_bg + gp.mu * (gp.r_bg * tan_a * a - b))
            Ff, Mp = gp.mu * N * a, gp.mu * N * (gp.r_bp * tan_a * a + b)
            delta = N / k
        else:
            N, Ff, Mp = Tg / gp.r_bg, 0.0, 0.0
            delta = N / k - gp.backlash
        x[0], x[1], x[2], x[3] = -Ff / gp.k_px, -N / gp.k_py, Ff / gp.k_gx, N / gp.k_gy
        x[5] = gp.theta_p0
        x[6] = (gp.r_bp * gp.theta_p0 + x[1] - x[3] - delta) / gp.r_bg
        x[4] = gp.theta_p0 + (gp.r_bp * N + Mp + gp.B_p * wp) / gp.K_t
    else:
        x[5] = x[4] = gp.theta_p0
        x[6] = gp.theta_p0 * gp.r_bp / gp.r_bg
    x[:4] += np.asarray(gp.offsets, float)
    x[11], x[12], x[13] = wp, wp, wg
    return x


def gear_rk4(gp: GearParams, T_e: np.ndarray, h: float) -> dict:
    """The gear model alone under the torque sequence T_e[n] held over step n; returns arrays of the
    states after each step plus N_mesh, K_mesh, a_yp."""
    K, A, B = gp.table()
    T_e = np.ascontiguousarray(T_e, dtype=float)
    out = np.empty((T_e.size, len(GEAR_COLUMNS)))
    _gear_rk4_loop(gp.vector(), K, A, B, gp.kinks(), gear_initial_state(gp), T_e, float(h), out)
    return {c: out[:, i] for i, c in enumerate(GEAR_COLUMNS)}


def coupled_rk4(gp: GearParams, mp: MotorParams, n_steps: int, h: float, t0: float = 0.0) -> dict:
    """Motor and gears as one system, classical RK4 on the joint state; the machine starts from zero
    flux (as the FMU). Returns time (the points after each step) and the states, T_e, i_as, N_mesh."""
    K, A, B = gp.table()
    x0 = np.concatenate([np.zeros(6), gear_initial_state(gp)])
    out = np.empty((n_steps, x0.size + 3))
    _coupled_rk4_loop(gp.vector(), mp.vector(), K, A, B, gp.kinks(), x0, float(h), int(n_steps), float(t0), out)
    res = {c: out[:, 6 + i] for i, c in enumerate(GEAR_COLUMNS[:14])}
    res["time"] = t0 + h * np.arange(1, n_steps + 1)
    res["T_e"], res["i_as"], res["N_mesh"] = out[:, 20], out[:, 21], out[:, 22]
    return res


# ------------------------------------------------------------------ linear model (modal check)


def mass_stiffness(gp: GearParams, k_mesh: float):
    """Mass and stiffness matrices of the linearised model (constant mesh stiffness, no friction, the
    contact closed) in the coordinates (x_p, y_p, x_g, y_g, theta_m, theta_p, theta_g)."""
    M = np.diag([gp.m_p, gp.m_p, gp.m_g, gp.m_g, gp.J_m, gp.I_p, gp.I_g])
    Kb = np.diag([gp.k_px, gp.k_py, gp.k_gx, gp.k_gy, 0.0, 0.0, 0.0])
    e = np.zeros(7)
    e[4], e[5] = 1.0, -1.0
    v = np.array([0.0, 1.0, 0.0, -1.0, 0.0, gp.r_bp, -gp.r_bg])   # d delta / dq
    return M, Kb + gp.K_t * np.outer(e, e) + k_mesh * np.outer(v, v)


def natural_frequencies(gp: GearParams, k_mesh: float) -> np.ndarray:
    """Undamped natural frequencies (Hz), ascending, of the generalized eigenproblem K v = w^2 M v."""
    from scipy.linalg import eigh

    M, Kmat = mass_stiffness(gp, k_mesh)
    w2 = eigh(Kmat, M, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * np.pi)


def resolve_table_spec(spec: str, resources=None) -> str:
    """The table the GearPair FMU takes for its ``stiffness_table`` parameter (the project's resolver)."""
    from pathlib import Path

    from cemg.stiffness.table_file import resolve_table

    return str(resolve_table(spec, None if resources is None else [Path(resources), Path.cwd()]))


def stored_energy(gp: GearParams, x: np.ndarray) -> float:
    """Kinetic + potential energy of the gear model in state x (the mesh term with the contact law)."""
    K, A, B = gp.table()
    k, _, _, _ = _table_at(K, A, B, x[5])
    delta = x[1] - x[3] + gp.r_bp * x[5] - gp.r_bg * x[6]
    d_e = delta if delta > 0 else (delta + gp.backlash if delta < -gp.backlash else 0.0)
    kin = 0.5 * (gp.m_p * (x[7] ** 2 + x[8] ** 2) + gp.m_g * (x[9] ** 2 + x[10] ** 2) + gp.J_m * x[11] ** 2
                 + gp.I_p * x[12] ** 2 + gp.I_g * x[13] ** 2)
    pot = 0.5 * (gp.k_px * x[0] ** 2 + gp.k_py * x[1] ** 2 + gp.k_gx * x[2] ** 2 + gp.k_gy * x[3] ** 2
                 + gp.K_t * (x[4] - x[5]) ** 2 + k * d_e ** 2)
    return kin + pot
