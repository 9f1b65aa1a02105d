/*
 * The gear pair's equations, shared by the GearPair FMU (load torque T_L a parameter) and the GearPairL
 * FMU (T_L an input, e.g. from a Brake FMU). Each model's model.c holds its variable table and includes
 * this file first; GearPairL's config.h defines GP_LOAD_INPUT (nothing here depends on it).
 *
 * GearPair: one-stage spur gear pair with lateral bearing motion, torsion of pinion, gear and motor
 * rotor, time-varying mesh stiffness from a table, mesh damping, sliding friction and contact loss.
 *
 * Seed paper eqs. (16)-(24) as docs/architecture.md, "GearPair" states them. The lumped-parameter form (lateral x/y of
 * both gears on their bearings, torsion, mesh spring-damper along the line of action) is the one of
 * Chaari, Fakhfakh & Haddar, "Analytical modelling of spur gear tooth crack and influence on gearmesh
 * stiffness", Eur. J. Mech. A/Solids 28 (2009) 461-468, and of Mohammed, Rantatalo & Aidanpaa,
 * "Dynamic modelling of a one-stage spur gear system and vibration-based tooth crack detection
 * analysis", MSSP 54-55 (2015) 293-305; the sliding friction terms follow Vaishya & Singh, "Sliding
 * friction-induced non-linearity and parametric effects in gear dynamics", JSV 248 (2001) 671-694,
 * and He, Gunda & Singh, JSV 301 (2007) 927-949 (friction along the off-line-of-action direction x,
 * direction reversing at the pitch point, moment arms along the line of action).
 *
 * Coordinates. y is the line of action, positive in the direction in which the pinion (driving)
 * pushes the gear; x is perpendicular to it, positive in the direction of the tangential velocity of
 * both tooth surfaces at the contact point. theta_p, theta_g and theta_m are positive in the running
 * sense of each body (theta_g turns the other way physically, so that theta_g = theta_p Z_p/Z_g).
 *
 *   delta  = y_p - y_g + r_bp theta_p - r_bg theta_g           mesh deflection along the line of action
 *   d_e    = delta (delta > 0, drive flanks in contact), delta + b (delta < -b, back flanks),
 *            0 (-b <= delta <= 0: the teeth have separated: contact loss, N = 0)
 *   N      = K(theta_p) d_e + C(theta_p) d(delta)/dt, clamped to N >= 0 on the drive flanks and
 *            N <= 0 on the back flanks (a contact pushes, it never pulls)         (seed eq. (20))
 *   C      = 2 zeta sqrt(K m_p m_g / (m_p + m_g))                                 (seed eq. (21))
 *   F_i    = mu N_i sgn(s_i),  N_i = N k_i / sum k_i  (friction of tooth pair i, drive flanks only)
 *   F_f    = sum F_i,  M_p = sum F_i (r_bp tan(alpha) + s_i),  M_g = sum F_i (r_bg tan(alpha) - s_i)
 *                                                                       (seed eqs. (23)-(24))
 *   m_p x_p'' = -k_px x_p - c_px x_p' - F_f          m_g x_g'' = -k_gx x_g - c_gx x_g' + F_f
 *   m_p y_p'' = -k_py y_p - c_py y_p' - N            m_g y_g'' = -k_gy y_g - c_gy y_g' + N
 *                                                                       (seed eqs. (16)-(19))
 *   T_s = K_t (theta_m - theta_p) + C_t (w_m - w_p)  (flexible shaft between motor rotor and pinion)
 *   J_m w_m' = T_e - T_s - B_v w_m                                      (seed eq. (22))
 *   I_p w_p' = T_s - r_bp N - M_p - B_p w_p
 *   I_g w_g' = r_bg N + M_g - T_L - B_g w_g
 *
 * Choices where the seed paper is silent or ambiguous (stated in docs/architecture.md, "GearPair" and the README):
 * - "viscous losses B_v" is read as the viscous friction of the motor rotor (bearings, windage) of
 *   the same Simscape 5 hp preset that gives J_m; B_p and B_g (default 0) add viscous losses on the
 *   pinion and gear shafts.
 * - Friction acts only while the drive flanks are in contact; on back-flank contact (a backlash
 *   crossing, which the reference operating points never reach) the same line of action and
 *   stiffness table are used, without friction.
 * - The sign of s_i is interpolated with the table: the table is pre-reduced per row to
 *   a = sum k_i sgn(s_i) / sum k_i and b = sum k_i sgn(s_i) s_i / sum k_i, and a, b are interpolated
 *   linearly like K, so that the sign reversal at the pitch point is spread over one table cell.
 *
 * Energy (exact identity of the equations above, integrated by the same RK4 as the states):
 *   E_Te + W_param = (E_kin + E_pot - E_stored0) + E_bearing + E_mesh_damp + E_shaft_damp + E_visc
 *                    + E_fric + E_load
 * with W_param = integral of 1/2 (dK/dt) d_e^2 dt, the work that the time-varying stiffness does on the
 * system (dK/dt = dK/dtheta_p w_p, the slope of the interpolated table), E_pot including the mesh
 * energy 1/2 K d_e^2, and E_mesh_damp = integral of (N - K d_e) d(delta)/dt dt (mesh damping and the
 * no-tension clamp). E_balance is the residual of this identity (0 up to the integration error).
 *
 * Time integration: the shared layer's classical RK4 at the internal step (fmu/common/fmu_layer.c), with T_e
 * held over the communication step.
 *
 * Transmission-error faults (docs/faults.md). With a profile deviation e_i(theta_p) per pair slot (a v2 table:
 * a spall, a pitch error) or a runout (the parameters pinion_runout, gear_runout and their phases), each pair
 * carries its own contact, as the initial separations of Velex & Maatar, "A mathematical model for analyzing
 * the influence of shape deviations and mounting errors on gear dynamic behaviour", JSV 191 (1996) 629-660:
 *   e_r    = e_p sin(theta_p + phi_p) + e_g sin(theta_g + phi_g)   runout (eccentricity e_p, e_g of pinion and
 *            gear projected on the line of action; it shifts every pair alike)
 *   d_i    = delta - e_i(theta_p) - e_r,   F_el = sum k_i max(d_i, 0)   (drive flanks; back flanks as above)
 *   N      = F_el + C (d(delta)/dt - de_r/dt), C from K_c = sum of k_i of the pairs in contact, N >= 0
 *   N_i    = N k_i d_i / F_el  (friction of pair i, mu N_i sgn(s_i), moment arms as above)
 *   W_param = integral of sum_i [1/2 (dk_i/dt) d_i^2 - k_i d_i (de_i/dt + de_r/dt)] dt,  E_pot's mesh part
 *            1/2 sum k_i max(d_i, 0)^2, so that the energy identity above holds unchanged.
 * The damping acts on the rate of the deflection without the flank deviations' rate: a spall's edge is a
 * step of e_i that the table spreads over one cell, and its rate would be a force spike that grows with the
 * number of grid points. Without deviations and runout the FMU takes the path above, bit for bit as before.
 */
#ifndef CEMG_GEAR_PAIR_H
#define CEMG_GEAR_PAIR_H

#define _POSIX_C_SOURCE 200809L /* newlocale/uselocale: parse tables in the C locale */
#include <locale.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_layer.h"

#define PI 3.14159265358979323846

enum { S_XP, S_YP, S_XG, S_YG, S_THM, S_THP, S_THG, S_VXP, S_VYP, S_VXG, S_VYG, S_WM, S_WP, S_WG,
       S_ETE, S_ELOAD, S_EBEAR, S_EMESH, S_ESHAFT, S_EVISC, S_EFRIC, S_WPARAM };

const char *const MODEL_STATE_NAMES[MODEL_N_STATES] = {
    "x_p", "y_p", "x_g", "y_g", "theta_m", "theta_p", "theta_g", "der(x_p)", "der(y_p)", "der(x_g)", "der(y_g)",
    "w_m", "w_p", "w_g", "E_Te", "E_load", "E_bearing", "E_mesh_damp", "E_shaft_damp", "E_visc", "E_fric",
    "W_param"};

/* ------------------------------------------------------------------ the stiffness table */

/* The reader of the Modelica package (modelica/CEMG/Resources/C-Sources/cemg_stiffness_table.c, copied into
 * the FMU's sources/ by fmu/builder.py), its core only: CemgTable holds, per row of the uniform
 * pinion-angle grid, the total mesh stiffness K and the friction shares a = sum k_i sgn(s_i)/sum k_i,
 * b = sum k_i sgn(s_i) s_i/sum k_i, n + 1 entries each (entry n repeats entry 0, so that the lookup needs no
 * index wrap); cemg_table_interp is the allocation-free lookup of the step loop. */
#define CEMG_TABLE_CORE_ONLY
#include "cemg_stiffness_table.c"

void model_free_resources(ModelInstance *m) {
    cemg_table_release((CemgTable *)m->resource, m->cb.freeMemory);
    m->resource = NULL;
}

/* Reads and checks the stiffness_table parameter (stiffness/table_file.py documents the format): one or
 * more candidates separated by ';', the first that exists wins; each candidate is an absolute path, or a file
 * name inside the FMU's resources/, or a path relative to the working directory (tried in that order). The
 * caller has switched to the C locale. */
static fmi2Status load_table(ModelInstance *m) {
    const ModelData *d = &m->data;
    const char *spec = m->strings[STR_STIFFNESS_TABLE] ? m->strings[STR_STIFFNESS_TABLE] : "";
    const CemgTableEnv env = {{m->resourceDir, ""}, m->cb.allocateMemory, m->cb.freeMemory, "FMU",
                              " in the FMU's resources/"};
    char err[900];
    CemgTable *T = cemg_table_read(&env, spec, d->Z_p, d->Z_g, d->module, d->alpha_deg, d->face_width, err,
                                   sizeof err);
    if (!T) {
        layer_log(m, fmi2Error, "logStatusError", "%s", err);
        return fmi2Error;
    }
    m->resource = T;
    layer_log(m, fmi2OK, "logEvents", "stiffness_table: read '%s' (%d points, %d pairs, crack level %g %%, mean "
              "mesh stiffness %.6g N/m)", T->path, T->n, T->n_pairs, T->crack_level, T->k_mean);
    return fmi2OK;
}

/* ------------------------------------------------------------------ defaults */

/* Default gear pair of the mesh stiffness literature (docs/architecture.md, "GearPair"; Tian 2004, Wu, Zuo & Parey 2008,
 * Chen & Shao 2011): Z_p = 19, Z_g = 48, module 3.2 mm, 20 deg, face width 16 mm. Parameter sources are
 * given at each value. */
void model_set_defaults(ModelInstance *m) {
    ModelData *d = &m->data;
    d->Z_p = 19;
    d->Z_g = 48;
    d->module = 3.2e-3;
    d->alpha_deg = 20.0;
    d->face_width = 0.016;
    /* Masses and polar inertias of pinion and gear (with their shaft stubs), the values tabulated for
     * this pair in the Tian / Wu, Zuo & Parey line of work (Wu, Zuo & Parey, "Simulation of spur gear
     * dynamics and estimation of fault growth", JSV 317 (2008) 608-624, Table 1) and reused by
     * Mohammed, Rantatalo & Aidanpaa 2013/2015. Consistency check: I = m r^2/2 with r near the pitch
     * radius (0.96 kg x 30.4 mm: 4.4e-4; 2.88 kg x 76.8 mm: 8.5e-3 kg.m^2). A plain steel disc of
     * pitch diameter and face width alone would weigh 0.36 kg and 2.3 kg: the values include hub and
     * shaft. */
    d->m_p = 0.96;
    d->m_g = 2.88;
    d->I_p = 4.3659e-4;
    d->I_g = 8.3602e-3;
    /* Motor rotor inertia of the Simscape 5 hp 400 V 50 Hz preset (docs/architecture.md, "InductionMotor") */
    d->J_m = 0.0131;
    /* Bearing radial stiffness and damping of the same parameter set (Wu, Zuo & Parey 2008) */
    d->k_px = d->k_py = d->k_gx = d->k_gy = 6.56e8;
    d->c_px = d->c_py = d->c_gx = d->c_gy = 1.8e3;
    /* Flexible motor-pinion coupling: Mohammed, Rantatalo & Aidanpaa 2015 (as reused by Meng, Shi &
     * Wang, Mech. Mach. Theory 148 (2020) 103786); first torsional mode near 400 Hz */
    d->K_t = 1.0e4;
    d->C_t = 10.0;
    /* Viscous friction of the motor rotor: friction factor F of the same Simscape preset */
    d->B_v = 0.002985;
    d->B_p = 0.0;
    d->B_g = 0.0;
    /* Mesh damping ratio 0.07 (Wu, Zuo & Parey 2008; Mohammed et al. 2015: 0.07 is the usual value);
     * friction coefficient 0.06 (lubricated steel spur gears; Vaishya & Singh 2001 and He, Gunda &
     * Singh 2007 use 0.04-0.1); backlash 0.1 mm (never closed at the reference operating points) */
    d->zeta = 0.07;
    d->mu = 0.06;
    d->backlash = 1.0e-4;
    /* Operating point: "25 lb" load = 25 lbf.in brake torque on the gear shaft (docs/architecture.md, "GearPair") and the
     * steady speed of the default machine at that load (equivalent circuit, slip 0.235 %) */
    d->T_L = 2.825;
    d->w_m0 = 156.71;
    d->theta_p0 = 0.0;
    d->start_static = 1;
    d->x_p0 = d->y_p0 = d->x_g0 = d->y_g0 = 0.0;
    d->n_substeps = 1;
    d->split_at_kinks = 1;
    d->T_e = 0.0;
    /* no runout (docs/faults.md) */
    d->pinion_runout = d->gear_runout = 0.0;
    d->pinion_runout_phase = d->gear_runout_phase = 0.0;
    memset(d->x, 0, sizeof d->x);
    layer_set_string(m, STR_STIFFNESS_TABLE, "tvms_crack00.txt;square_crack00.txt");
}

/* ------------------------------------------------------------------ right-hand side */

typedef struct {
    double K, delta, d_e, N, F_f, M_p, M_g, T_s;
    double Kd2;   /* 2 x the mesh's potential energy: K d_e^2, or sum k_i max(d_i, 0)^2 with deviations */
    double dW;    /* the power of the time-varying mesh (stiffness and deviations), the rate of W_param */
} MeshState;

static int has_deviations(const ModelData *d, const CemgTable *T) {
    return T->has_dev || d->pinion_runout != 0.0 || d->gear_runout != 0.0;
}

/* Runout (eccentricity) of pinion and gear projected on the line of action, and its rate (Velex & Maatar 1996;
 * the phases fix where the eccentricity points at theta = 0). */
static void runout(const ModelData *d, const double *x, double *e_r, double *de_r) {
    const double ap = x[S_THP] + d->pinion_runout_phase, ag = x[S_THG] + d->gear_runout_phase;
    *e_r = d->pinion_runout * sin(ap) + d->gear_runout * sin(ag);
    *de_r = d->pinion_runout * x[S_WP] * cos(ap) + d->gear_runout * x[S_WG] * cos(ag);
}

/* The drive-flank mesh force with per-pair contact (the header comment, "Transmission-error faults"): the
 * elastic force F_el, the stiffness in contact K_c, the friction shares fa = sum w_i sgn(s_i), fb = sum w_i
 * sgn(s_i) s_i with w_i = k_i d_i / F_el, sum k_i d_i^2 and the power of the time-varying mesh. The pair
 * arrays of the table are used at the pinion angle theta with the runout e_r (rate de_r), speed w_p. */
static void pair_contacts(const CemgTable *T, double theta, double w_p, double delta, double e_r, double de_r,
                          double *F_el, double *K_c, double *fa, double *fb, double *Kd2, double *dW) {
    double k[CEMG_MAX_PAIRS], dk[CEMG_MAX_PAIRS], e[CEMG_MAX_PAIRS], de[CEMG_MAX_PAIRS], sg[CEMG_MAX_PAIRS],
        ss[CEMG_MAX_PAIRS];
    const int np = T->n_pairs;
    if (T->pk) {
        cemg_table_pairs(T, theta, k, dk, e, de, sg, ss);
    } else { /* runout only: the table's total stiffness as one pair */
        double K, dK, a, b;
        cemg_table_interp(T, theta, &K, &dK, &a, &b);
        k[0] = K; dk[0] = dK; e[0] = 0.0; de[0] = 0.0; sg[0] = a; ss[0] = b;
    }
    const int n = T->pk ? np : 1;
    double F = 0.0, Kc = 0.0, A = 0.0, B = 0.0, E2 = 0.0, W = 0.0;
    for (int i = 0; i < n; i++) {
        const double di = delta - e[i] - e_r;
        if (!(k[i] > 0.0) || !(di > 0.0)) continue;
        const double f = k[i] * di;
        F += f;
        Kc += k[i];
        A += f * sg[i];
        B += f * ss[i];
        E2 += f * di;
        W += 0.5 * dk[i] * w_p * di * di - f * (de[i] * w_p + de_r);
    }
    *F_el = F; *K_c = Kc; *Kd2 = E2; *dW = W;
    *fa = F > 0.0 ? A / F : 0.0;
    *fb = F > 0.0 ? B / F : 0.0;
}

/* f(x) with the input T_e; dx may be NULL (outputs only). */
static void rhs(const ModelData *d, const CemgTable *T, const double *x, double *dx, MeshState *ms) {
    double K, dK, fa, fb;
    cemg_table_interp(T, x[S_THP], &K, &dK, &fa, &fb);
    const double vxp = x[S_VXP], vyp = x[S_VYP], vxg = x[S_VXG], vyg = x[S_VYG];
    const double wm = x[S_WM], wp = x[S_WP], wg = x[S_WG];
    /* mesh deflection along the line of action and its rate (seed eq. (20)) */
    const double delta = x[S_YP] - x[S_YG] + d->r_bp * x[S_THP] - d->r_bg * x[S_THG];
    const double ddelta = vyp - vyg + d->r_bp * wp - d->r_bg * wg;
    /* mesh damping C(t) = 2 zeta sqrt(K m_p m_g/(m_p + m_g)) (seed eq. (21)) */
    const int dev = has_deviations(d, T);
    const double C = 2.0 * d->zeta * sqrt(K * d->m_e);
    double d_e = 0.0, N = 0.0, F_f = 0.0, M_p = 0.0, M_g = 0.0, Kd2 = 0.0, dW = 0.0, F_el = 0.0;
    const int per_pair = dev && delta >= -d->backlash;
    if (per_pair) {                  /* per-pair contact with deviations (drive flanks) */
        double e_r, de_r, K_c;
        runout(d, x, &e_r, &de_r);
        pair_contacts(T, x[S_THP], wp, delta, e_r, de_r, &F_el, &K_c, &fa, &fb, &Kd2, &dW);
        if (K_c > 0.0) {
            N = F_el + 2.0 * d->zeta * sqrt(K_c * d->m_e) * (ddelta - de_r);
            if (N < 0.0) N = 0.0;
            const double muN = d->mu * N;
            F_f = muN * fa;
            M_p = muN * (d->r_bp * d->tan_alpha * fa + fb);
            M_g = muN * (d->r_bg * d->tan_alpha * fa - fb);
        }
    } else if (delta > 0.0) {         /* drive flanks in contact */
        d_e = delta;
        N = K * d_e + C * ddelta;
        if (N < 0.0) N = 0.0;        /* a contact only pushes */
        /* sliding friction, shared in proportion to the pair stiffness, sign reversing at the pitch
         * point (seed eqs. (23)-(24)); moment arms r_b tan(alpha) +/- s_i along the line of action */
        const double muN = d->mu * N;
        F_f = muN * fa;
        M_p = muN * (d->r_bp * d->tan_alpha * fa + fb);
        M_g = muN * (d->r_bg * d->tan_alpha * fa - fb);
    } else if (delta < -d->backlash) { /* back flanks in contact */
        d_e = delta + d->backlash;
        N = K * d_e + C * ddelta;
        if (N > 0.0) N = 0.0;
    }                                /* else: contact loss, N = 0 */
    if (!per_pair) {
        F_el = K * d_e;
        Kd2 = K * d_e * d_e;
        dW = 0.5 * dK * wp * d_e * d_e;
    }
    const double T_s = d->K_t * (x[S_THM] - x[S_THP]) + d->C_t * (wm - wp);
    ms->K = K; ms->delta = delta; ms->d_e = d_e; ms->N = N;
    ms->F_f = F_f; ms->M_p = M_p; ms->M_g = M_g; ms->T_s = T_s; ms->Kd2 = Kd2; ms->dW = dW;
    if (!dx) return;
    dx[S_XP] = vxp; dx[S_YP] = vyp; dx[S_XG] = vxg; dx[S_YG] = vyg;
    dx[S_THM] = wm; dx[S_THP] = wp; dx[S_THG] = wg;
    /* lateral motion on the bearings (seed eqs. (16)-(19)) */
    dx[S_VXP] = (-d->k_px * x[S_XP] - d->c_px * vxp - F_f) / d->m_p;
    dx[S_VYP] = (-d->k_py * x[S_YP] - d->c_py * vyp - N) / d->m_p;
    dx[S_VXG] = (-d->k_gx * x[S_XG] - d->c_gx * vxg + F_f) / d->m_g;
    dx[S_VYG] = (-d->k_gy * x[S_YG] - d->c_gy * vyg + N) / d->m_g;
    /* torsion of motor rotor, pinion and gear (seed eq. (22) and the torsional parts of (16)-(19)) */
    dx[S_WM] = (d->T_e - T_s - d->B_v * wm) / d->J_m;
    dx[S_WP] = (T_s - d->r_bp * N - M_p - d->B_p * wp) / d->I_p;
    dx[S_WG] = (d->r_bg * N + M_g - d->T_L - d->B_g * wg) / d->I_g;
    /* energy flows (W) */
    dx[S_ETE] = d->T_e * wm;
    dx[S_ELOAD] = d->T_L * wg;
    dx[S_EBEAR] = d->c_px * vxp * vxp + d->c_py * vyp * vyp + d->c_gx * vxg * vxg + d->c_gy * vyg * vyg;
    dx[S_EMESH] = (N - F_el) * ddelta;
    dx[S_ESHAFT] = d->C_t * (wm - wp) * (wm - wp);
    dx[S_EVISC] = d->B_v * wm * wm + d->B_p * wp * wp + d->B_g * wg * wg;
    dx[S_EFRIC] = F_f * (vxp - vxg) + M_p * wp - M_g * wg;
    dx[S_WPARAM] = dW;
}

static double stored_energy(const ModelData *d, const double *x, const MeshState *ms, double *E_kin) {
    const double ek = 0.5 * (d->m_p * (x[S_VXP] * x[S_VXP] + x[S_VYP] * x[S_VYP]) +
                             d->m_g * (x[S_VXG] * x[S_VXG] + x[S_VYG] * x[S_VYG]) +
                             d->J_m * x[S_WM] * x[S_WM] + d->I_p * x[S_WP] * x[S_WP] + d->I_g * x[S_WG] * x[S_WG]);
    const double tw = x[S_THM] - x[S_THP];
    const double ep = 0.5 * (d->k_px * x[S_XP] * x[S_XP] + d->k_py * x[S_YP] * x[S_YP] +
                             d->k_gx * x[S_XG] * x[S_XG] + d->k_gy * x[S_YG] * x[S_YG] + d->K_t * tw * tw +
                             ms->Kd2);
    *E_kin = ek;
    return ep;
}

static void update_outputs(ModelData *d, const CemgTable *T) {
    double dx[GP_N_STATES];
    MeshState ms;
    const double *x = d->x;
    rhs(d, T, x, dx, &ms);
    d->x_p = x[S_XP]; d->y_p = x[S_YP]; d->x_g = x[S_XG]; d->y_g = x[S_YG];
    d->theta_m = x[S_THM]; d->theta_p = x[S_THP]; d->theta_g = x[S_THG];
    d->w_m = x[S_WM]; d->w_p = x[S_WP]; d->w_g = x[S_WG];
    d->a_yp = dx[S_VYP];
    d->N_mesh = ms.N; d->K_mesh = ms.K; d->delta = ms.delta; d->F_fric = ms.F_f; d->T_shaft = ms.T_s;
    d->E_Te = x[S_ETE]; d->E_load = x[S_ELOAD]; d->E_bearing = x[S_EBEAR]; d->E_mesh_damp = x[S_EMESH];
    d->E_shaft_damp = x[S_ESHAFT]; d->E_visc = x[S_EVISC]; d->E_fric = x[S_EFRIC]; d->W_param = x[S_WPARAM];
    d->E_pot = stored_energy(d, x, &ms, &d->E_kin);
    d->E_balance = d->E_Te + d->W_param - (d->E_kin + d->E_pot - d->E_stored0) - d->E_bearing - d->E_mesh_damp -
                   d->E_shaft_damp - d->E_visc - d->E_fric - d->E_load;
}

/* ------------------------------------------------------------------ initialisation */

/* The static mesh deflection delta that carries the mesh force N > 0 with per-pair contact: the root of
 * sum k_i max(delta - o_i, 0) = N (o_i = e_i + e_r; piecewise linear and increasing in delta), the pairs taken
 * in the order of their offsets; and the friction shares of the loaded pairs. */
static double static_deflection(const ModelData *d, const CemgTable *T, const double *x, double N, double *fa,
                                double *fb) {
    double k[CEMG_MAX_PAIRS], dk[CEMG_MAX_PAIRS], e[CEMG_MAX_PAIRS], de[CEMG_MAX_PAIRS], sg[CEMG_MAX_PAIRS],
        ss[CEMG_MAX_PAIRS], e_r, de_r;
    int n = T->n_pairs;
    if (T->pk) {
        cemg_table_pairs(T, x[S_THP], k, dk, e, de, sg, ss);
    } else {
        n = 1;
        cemg_table_interp(T, x[S_THP], &k[0], &dk[0], &sg[0], &ss[0]);
        e[0] = 0.0;
    }
    runout(d, x, &e_r, &de_r);
    double delta = HUGE_VAL, sk = 0.0, ske = 0.0;
    for (int m = 0; m < n; m++) { /* add the pairs one by one, lowest offset first */
        int best = -1;
        for (int i = 0; i < n; i++)
            if (k[i] > 0.0 && (best < 0 || e[i] < e[best])) best = i;
        if (best < 0) break;
        sk += k[best];
        ske += k[best] * (e[best] + e_r);
        const double trial = (N + ske) / sk;
        k[best] = -k[best]; /* taken */
        int next = -1;
        for (int i = 0; i < n; i++)
            if (k[i] > 0.0 && (next < 0 || e[i] < e[next])) next = i;
        delta = trial;
        if (next < 0 || trial <= e[next] + e_r) break;
    }
    double A = 0.0, B = 0.0, F = 0.0;
    for (int i = 0; i < n; i++) {
        const double ki = fabs(k[i]), di = delta - e[i] - e_r;
        if (ki > 0.0 && di > 0.0) {
            F += ki * di;
            A += ki * di * sg[i];
            B += ki * di * ss[i];
        }
    }
    *fa = F > 0.0 ? A / F : 0.0;
    *fb = F > 0.0 ? B / F : 0.0;
    return delta;
}

/* Initial state: both gears turning at w_m0 with consistent angles (theta_g = theta_p Z_p/Z_g up to the
 * mesh deflection); with start_static, every elastic element carries the static load of T_L (and of
 * the viscous and friction torques at w_m0), so only the electrical start transient remains. */
static fmi2Status initial_state(ModelInstance *m, const CemgTable *T) {
    ModelData *d = &m->data;
    double *x = d->x;
    memset(x, 0, sizeof d->x);
    const double wp = d->w_m0, wg = d->w_m0 * d->r_bp / d->r_bg;
    double K, dK, fa, fb;
    cemg_table_interp(T, d->theta_p0, &K, &dK, &fa, &fb);
    double N = 0.0, delta = 0.0, F_f = 0.0, M_p = 0.0;
    if (d->start_static) {
        /* gear: r_bg N + M_g(N) = T_L + B_g w_g; pinion shaft torque T_s = r_bp N + M_p(N) + B_p w_p */
        const double Tg = d->T_L + d->B_g * wg;
        const int dev = has_deviations(d, T);
        if (dev) { /* the runout needs the angles: theta_g from the undeformed mesh is close enough for e_r */
            x[S_THP] = d->theta_p0;
            x[S_THG] = d->theta_p0 * d->r_bp / d->r_bg;
        }
        if (Tg >= 0.0) {
            const double arm = d->r_bg + d->mu * (d->r_bg * d->tan_alpha * fa - fb);
            if (!(arm > 0.0)) {
                layer_log(m, fmi2Error, "logStatusError", "start_static: friction mu = %g reverses the static mesh "
                          "moment at theta_p0 = %g rad; no static equilibrium", d->mu, d->theta_p0);
                return fmi2Error;
            }
            N = Tg / arm;
            if (dev) /* the friction shares of the pairs that carry: a fixed point, mu small (3 rounds) */
                for (int it = 0; it < 3; it++) {
                    delta = static_deflection(d, T, x, N, &fa, &fb);
                    const double arm_i = d->r_bg + d->mu * (d->r_bg * d->tan_alpha * fa - fb);
                    if (arm_i > 0.0) N = Tg / arm_i;
                }
            F_f = d->mu * N * fa;
            M_p = d->mu * N * (d->r_bp * d->tan_alpha * fa + fb);
        } else {
            N = Tg / d->r_bg; /* back flanks carry a negative load, no friction there */
        }
        if (N != 0.0 && !(K > 0.0)) {
            layer_log(m, fmi2Error, "logStatusError", "start_static: the mesh stiffness is zero at theta_p0 = %g rad; "
                      "no static deflection exists (set start_static = false or another theta_p0)", d->theta_p0);
            return fmi2Error;
        }
        if (dev && N > 0.0) delta = static_deflection(d, T, x, N, &fa, &fb);
        else delta = N > 0.0 ? N / K : (N < 0.0 ? N / K - d->backlash : 0.0);
        x[S_YP] = -N / d->k_py;
        x[S_YG] = N / d->k_gy;
        x[S_XP] = -F_f / d->k_px;
        x[S_XG] = F_f / d->k_gx;
        const double T_s = d->r_bp * N + M_p + d->B_p * wp;
        x[S_THP] = d->theta_p0;
        x[S_THG] = (d->r_bp * d->theta_p0 + x[S_YP] - x[S_YG] - delta) / d->r_bg;
        x[S_THM] = d->theta_p0 + T_s / d->K_t;
    } else {
        x[S_THP] = d->theta_p0;
        x[S_THG] = d->theta_p0 * d->r_bp / d->r_bg;
        x[S_THM] = d->theta_p0;
    }
    x[S_XP] += d->x_p0;
    x[S_YP] += d->y_p0;
    x[S_XG] += d->x_g0;
    x[S_YG] += d->y_g0;
    x[S_WM] = wp;
    x[S_WP] = wp;
    x[S_WG] = wg;
    return fmi2OK;
}

fmi2Status model_initialize(ModelInstance *m) {
    ModelData *d = &m->data;
    model_free_resources(m);
    const double alpha = d->alpha_deg * PI / 180.0;
    /* base radii r_b = m Z cos(alpha)/2 */
    d->r_bp = 0.5 * d->module * d->Z_p * cos(alpha);
    d->r_bg = 0.5 * d->module * d->Z_g * cos(alpha);
    d->tan_alpha = tan(alpha);
    d->m_e = d->m_p * d->m_g / (d->m_p + d->m_g);
    /* strtod follows the host's LC_NUMERIC (a comma-decimal GUI host would misread every table):
     * read the table in the C locale and give the host its locale back */
    locale_t c_locale = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    locale_t host_locale = c_locale ? uselocale(c_locale) : (locale_t)0;
    fmi2Status s = load_table(m);
    if (c_locale) {
        uselocale(host_locale);
        freelocale(c_locale);
    }
    if (s != fmi2OK) return s;
    const CemgTable *T = (const CemgTable *)m->resource;
    d->k_mesh_mean = T->k_mean;
    d->crack_level = T->crack_level;
    s = initial_state(m, T);
    if (s != fmi2OK) return s;
    if (layer_check_finite(m, d->x, GP_N_STATES, MODEL_STATE_NAMES, m->time) != fmi2OK) return fmi2Error;
    d->E_stored0 = 0.0;
    update_outputs(d, T);
    d->E_stored0 = d->E_kin + d->E_pot;
    update_outputs(d, T);
    return fmi2OK;
}

/* ------------------------------------------------------------------ step */

/* The layer's RK4 (fmu/common) integrates these, with the input T_e held over the communication step. */
void model_derivatives(const ModelInstance *m, double t, const double *x, double *dx) {
    MeshState ms;
    (void)t;
    rhs(&m->data, (const CemgTable *)m->resource, x, dx, &ms);
}

void model_update_outputs(ModelInstance *m, double t) {
    (void)t;
    update_outputs(&m->data, (const CemgTable *)m->resource);
}

/* A step that holds a kink of the interpolated table (a contact transition or a pitch-point crossing,
 * kink_angles_rad) has an error that depends on where the kink falls in it; that position repeats at
 * |1/h - N f_mesh| and puts a numerical line into every spectrum (docs/kinks.md). The step is therefore ended
 * on the first kink ahead: its length is the time to reach it at the current pinion speed, theta_p(t + tau)
 * = theta_p + w_p tau (the speed changes little within one step, so the step ends within a few 1e-8 rad of the
 * kink; a kink closer than 1e-6 of the step's rotation counts as reached). Several kinks in one step give
 * several cuts (the layer asks again from the end of each cut); either direction of rotation. */
/* The mesh force before the no-tension clamp (N = max(G, 0) on the drive flanks, min(G, 0) on the back flanks), as
 * rhs computes it on the path of a faulted table: G = F_el + C_c (d(delta)/dt - de_r/dt) with per-pair contact, or
 * K d_e + C d(delta)/dt. Returns 0 where no pair is in contact (N = 0 without the clamp). */
static int unclamped_force(const ModelData *d, const CemgTable *T, const double *x, double *G) {
    const double delta = x[S_YP] - x[S_YG] + d->r_bp * x[S_THP] - d->r_bg * x[S_THG];
    const double ddelta = x[S_VYP] - x[S_VYG] + d->r_bp * x[S_WP] - d->r_bg * x[S_WG];
    if (has_deviations(d, T) && delta >= -d->backlash) {
        double e_r, de_r, F_el, K_c, fa, fb, Kd2, dW;
        runout(d, x, &e_r, &de_r);
        pair_contacts(T, x[S_THP], x[S_WP], delta, e_r, de_r, &F_el, &K_c, &fa, &fb, &Kd2, &dW);
        if (!(K_c > 0.0)) return 0;
        *G = F_el + 2.0 * d->zeta * sqrt(K_c * d->m_e) * (ddelta - de_r);
        return 1;
    }
    if (delta <= 0.0 && delta >= -d->backlash) return 0;
    double K, dK, fa, fb;
    cemg_table_interp(T, x[S_THP], &K, &dK, &fa, &fb);
    *G = K * (delta > 0.0 ? delta : delta + d->backlash) + 2.0 * d->zeta * sqrt(K * d->m_e) * ddelta;
    return 1;
}

/* Time (s) to the first contact event ahead within h (HUGE_VAL: none), where a fault makes the loss of contact part
 * of the steady motion: a table with deviations or with an interval of zero stiffness (a missing tooth), or a
 * runout. The healthy pair separates only in the start transient, before any settling time; it is integrated as
 * before, bit for bit (a cut decided on a state makes the trajectory depend on round-off at the decision, so
 * a second master's run, e.g. libcosim's, would no longer agree to round-off). A gap g that closes or opens (the drive
 * flanks' delta, the back flanks' delta + backlash, or with deviations each pair's d_i = delta - e_i - e_r), its
 * crossing predicted from g + g' tau = 0; and the mesh force before its no-tension clamp (unclamped_force), whose
 * crossing of 0 ends a rebound while the gaps are still closed. A contact loss, the clamp and the re-contact
 * impact are kinks or jumps of the right-hand side in time, at no fixed angle; the next prediction, from the end
 * of a step, is made again (a secant iteration), and step_to_next_kink brackets the event (EVENT_NEAR). */
static double time_to_contact_event(const ModelData *d, const CemgTable *T, const double *x, double h) {
    const double delta = x[S_YP] - x[S_YG] + d->r_bp * x[S_THP] - d->r_bg * x[S_THG];
    const double ddelta = x[S_VYP] - x[S_VYG] + d->r_bp * x[S_WP] - d->r_bg * x[S_WG];
    double best = HUGE_VAL;
    if (!has_deviations(d, T) && !T->has_gap) return HUGE_VAL;
#define GP_CROSSING(g, dg)                                                   \
    do {                                                                     \
        const double g_ = (g), dg_ = (dg);                                   \
        if (g_ * dg_ < 0.0) {                                                \
            const double tau_ = -g_ / dg_;                                   \
            if (tau_ < best) best = tau_;                                    \
        }                                                                    \
    } while (0)
    GP_CROSSING(delta + d->backlash, ddelta);
    if (has_deviations(d, T)) {
        double e_r, de_r;
        runout(d, x, &e_r, &de_r);
        if (T->pk) {
            double k[CEMG_MAX_PAIRS], dk[CEMG_MAX_PAIRS], e[CEMG_MAX_PAIRS], de[CEMG_MAX_PAIRS],
                sg[CEMG_MAX_PAIRS], ss[CEMG_MAX_PAIRS];
            cemg_table_pairs(T, x[S_THP], k, dk, e, de, sg, ss);
            for (int i = 0; i < T->n_pairs; i++)
                if (k[i] > 0.0) GP_CROSSING(delta - e[i] - e_r, ddelta - de[i] * x[S_WP] - de_r);
        } else {
            GP_CROSSING(delta - e_r, ddelta - de_r);
        }
    } else {
        GP_CROSSING(delta, ddelta);
    }
    /* the no-tension clamp of the mesh force: in a rebound the damping pulls G below 0 before the gaps open; its
     * rate from a difference along the flow, x + eps f(x) (a predictor only: the next call predicts again) */
    double G0, G1;
    if (unclamped_force(d, T, x, &G0)) {
        double f[GP_N_STATES], xe[GP_N_STATES];
        MeshState ms;
        const double eps = 1e-4 * h;
        rhs(d, T, x, f, &ms);
        for (int j = 0; j < GP_N_STATES; j++) xe[j] = x[j] + eps * f[j];
        if (unclamped_force(d, T, xe, &G1)) GP_CROSSING(G0, (G1 - G0) / eps);
    }
#undef GP_CROSSING
    return best < h ? best : HUGE_VAL;
}

/* How a step meets a predicted contact event (fractions of the rest of the internal step h). A re-contact is a jump
 * of the right-hand side, not a kink: the mesh damping C_c d(delta)/dt switches on with the pair's stiffness at the
 * instant its gap closes. An RK4 step that merely ends on a jump still evaluates one of its stages (k1 at its start
 * or k4 at its end) on the wrong side of it, whichever side round-off puts the landing on, and so makes an error of
 * the jump times its whole length, first order in the step; its length repeats with |1/h - N f_mesh|, and so does
 * that error (docs/faults.md, "Kinks and contact events"). The FMU therefore approaches a predicted event in steps
 * of half the predicted time, each ending short of it (the secant prediction is renewed from each end), until it is
 * nearer than EVENT_NEAR h, and then crosses it in one short step that ends EVENT_STRADDLE h past the prediction
 * (so past the event itself, whatever side the prediction missed on): the jump sits inside a step of at most
 * (EVENT_NEAR + EVENT_STRADDLE) h, and its error shrinks by that factor. The standard way of integrating a
 * discontinuous right-hand side is to locate the switching point and restart there (Hairer, Norsett & Wanner,
 * Solving ODEs I, section II.6 on discontinuities); a state-based right-hand side cannot be told
 * which side to use, so the jump is bracketed by a short step instead. About 10 extra steps per event. */
#define EVENT_NEAR 1e-3
#define EVENT_STRADDLE 1e-6

static double step_to_next_kink(const ModelInstance *m, double t, const double *x, double h) {
    const CemgTable *T = (const CemgTable *)m->resource;
    (void)t;
    if (!m->data.split_at_kinks || !T) return h;
    double hs = h;
    const double w = x[S_WP], rotation = fabs(w) * h;
    if (T->n_kinks > 0 && rotation > 0.0) {
        const double ahead = cemg_table_kink_ahead(T, x[S_THP], w > 0.0, 1e-6 * rotation);
        if (ahead < rotation) hs = h * (ahead / rotation);
    }
    double tau = time_to_contact_event(&m->data, T, x, h);
    if (tau < h) tau = tau > EVENT_NEAR * h ? 0.5 * tau : tau + EVENT_STRADDLE * h;
    return tau < hs ? tau : hs;
}

const ModelStepLimit MODEL_STEP_LIMIT = step_to_next_kink;

#endif
