/*
 * Per-pair accessors of a CEMG mesh stiffness table for the Modelica package: what CEMG.GearPair needs for the
 * per-pair contact with profile deviations (docs/faults.md, "The equations"), over the one reader that the
 * GearPair FMU also compiles (cemg_stiffness_table.c, included below; this file is not part of any FMU).
 *
 * - cemg_stiffness_pairs_open: reads and checks the table file as cemg_stiffness_table_open does, but keeps a v2
 *   table with profile deviations e_i (that function, a whole-mesh lookup, refuses it);
 * - cemg_stiffness_pairs_lookup: per pair slot i the linear periodic interpolation of k_i (N/m), dk_i/dtheta,
 *   e_i (m), de_i/dtheta and the friction shares sgn(s_i), sgn(s_i) s_i (m) at the pinion angle, in arrays of a
 *   fixed length n (the slots beyond the table's n_pairs, and every slot of a table without deviations, read 0);
 * - cemg_stiffness_pairs_has_deviations: 1 for a table with some e_i != 0 (the GearPair then takes the per-pair
 *   contact), else 0.
 *
 * The interpolation is the FMU's own cemg_table_pairs (cemg_stiffness_table.c); this file only sizes its output
 * to the Modelica arrays. tests/modelica/test_modelica_pairs.py checks the accessors against the file.
 *
 * Ways to use it: included by the Modelica functions' Include annotations (ModelicaUtilities.h, errors raised
 * with ModelicaFormatError); or compiled with -DCEMG_STANDALONE, a plain C library (the tests load it with ctypes).
 */
#ifndef CEMG_STIFFNESS_PAIRS_C
#define CEMG_STIFFNESS_PAIRS_C

#include "cemg_stiffness_table.c"

#if defined(CEMG_STANDALONE)
#define CEMG_PAIRS_API
#else
#define CEMG_PAIRS_API static
#endif

/* Per pair slot i < n at theta (rad): k_i, dk_i/dtheta, e_i, de_i/dtheta, sgn(s_i), sgn(s_i) s_i; 0 for the slots
 * beyond the table's pairs and for a table that keeps no pair columns (a v1 table, or v2 without deviations). */
CEMG_PAIRS_API void cemg_pairs_lookup(const CemgTable *T, double theta, int n, double *k, double *dk, double *e,
                                      double *de, double *sg, double *ss) {
    for (int i = 0; i < n; i++) k[i] = dk[i] = e[i] = de[i] = sg[i] = ss[i] = 0.0;
    if (!T->pk || !T->has_dev) return;
    double pk[CEMG_MAX_PAIRS], pdk[CEMG_MAX_PAIRS], pe[CEMG_MAX_PAIRS], pde[CEMG_MAX_PAIRS], psg[CEMG_MAX_PAIRS],
        pss[CEMG_MAX_PAIRS];
    cemg_table_pairs(T, theta, pk, pdk, pe, pde, psg, pss); /* the FMU's own interpolation */
    const int np = T->n_pairs < n ? T->n_pairs : n;
    for (int i = 0; i < np; i++) {
        k[i] = pk[i];
        dk[i] = pdk[i];
        e[i] = pe[i];
        de[i] = pde[i];
        sg[i] = psg[i];
        ss[i] = pss[i];
    }
}

CEMG_PAIRS_API int cemg_pairs_has_deviations(const CemgTable *T) { return T->has_dev ? 1 : 0; }
#if defined(CEMG_STANDALONE)
CEMG_PAIRS_API int cemg_pairs_count(const CemgTable *T) { return T->n_pairs; }
#endif

#ifndef CEMG_STANDALONE
/* ---- the Modelica external functions (CEMG.MeshStiffness.ExternalTable's constructor, externalPairs,
 * externalHasDeviations) ---- */

static void *cemg_stiffness_pairs_open(const char *fileName, int Z_p, int Z_g, double module, double pressure_angle,
                                       double face_width) {
    char err[5000];
    CemgTable *T = cemg_table_load(fileName, Z_p, Z_g, module, pressure_angle, face_width, err, sizeof err);
    if (!T) ModelicaFormatError("CEMG.GearPair: %s", err);
    return T;
}

static void cemg_stiffness_pairs_lookup(void *table, double theta, int n, double *k, double *dk, double *e,
                                        double *de, double *sg, double *ss) {
    cemg_pairs_lookup((const CemgTable *)table, theta, n, k, dk, e, de, sg, ss);
}

static int cemg_stiffness_pairs_has_deviations(void *table) {
    return cemg_pairs_has_deviations((const CemgTable *)table);
}
#endif /* !CEMG_STANDALONE */

#endif /* CEMG_STIFFNESS_PAIRS_C */
