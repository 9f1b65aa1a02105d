/*
 * CEMG mesh stiffness table reader: the one implementation, used by the Modelica package (external object
 * CEMG.MeshStiffness.ExternalTable) and by the GearPair FMU (fmu/GearPair/model.c includes this file;
 * fmu/builder.py copies it into the FMU's sources/).
 *
 * Reads a "CEMG mesh stiffness table v1" or "v2" file (format: stiffness/table_file.py): the header keys and checks
 * (format line, geometry Z_p, Z_g, module, pressure angle and face width against the model's parameters, crack
 * level, n_points, n_pairs, material, uniform angle grid, non-negative stiffness), the per-row reduction of the
 * tooth pairs to the friction shares
 *     a = sum k_i sgn(s_i) / sum k_i,   b = sum k_i sgn(s_i) s_i / sum k_i,
 * and the linear periodic interpolation of K, a, b in the pinion angle (dK/dtheta is the slope of the cell);
 * a v2 table's profile deviations e_i (one more column per pair, docs/faults.md): when any is not zero, the
 * table keeps every pair's k_i, e_i and friction shares sgn(s_i), sgn(s_i) s_i per row (cemg_table_pairs
 * interpolates them; the GearPair FMU then computes each pair's force k_i max(delta - e_i, 0));
 * the optional header key kink_angles_rad (the grid angles where the interpolant changes slope at a contact
 * transition or a pitch-point crossing) and the search for the next of them in the direction of rotation
 * (cemg_table_kink_ahead: the GearPair FMU ends an RK4 step there, docs/kinks.md) and the kink coordinate
 * (cemg_table_kink_position: whole numbers exactly at the kinks; Modelica's integer() of it makes every crossing
 * a state event, so that a variable-step solver also ends a step there).
 *
 * File name: one or more candidates separated by ';', the first that exists is used. Each candidate is an
 * absolute path, or a relative name looked for in the caller's directories (CemgTableEnv.dirs, in order):
 * - Modelica (cemg_table_load): the working directory, then the project's table folder fmu/GearPair/resources
 *   (found from the location of this source file, when the package is used from the project's checkout);
 * - the FMU: its resources/ folder, then the working directory.
 *
 * Numbers are read in the C locale (strtod follows the host's LC_NUMERIC, and a comma-decimal host would misread
 * every table): cemg_table_load switches to it with the POSIX per-thread locale where the headers provide it
 * (LC_NUMERIC_MASK) and the thread locale on Windows; the FMU switches itself (newlocale/uselocale) around
 * cemg_table_read, which expects the C locale.
 *
 * Three ways to use it, one translation unit each (every function static unless CEMG_STANDALONE):
 * - included by the Modelica functions' Include annotations (the default): ModelicaUtilities.h, errors raised
 *   with ModelicaFormatError;
 * - compiled with -DCEMG_STANDALONE: a plain C library (tests/modelica/test_modelica_table.py loads it with ctypes),
 *   errors returned as messages;
 * - included with CEMG_TABLE_CORE_ONLY defined (the FMU): only the reader core (CemgTable, CemgTableEnv,
 *   cemg_table_read, cemg_table_release, cemg_table_interp), memory through the caller's calloc-like and free
 *   functions, no Modelica functions.
 */
#ifndef CEMG_STIFFNESS_TABLE_C
#define CEMG_STIFFNESS_TABLE_C

#if !defined(_WIN32) && !defined(_POSIX_C_SOURCE) && !defined(_GNU_SOURCE)
#define _POSIX_C_SOURCE 200809L /* newlocale/uselocale (no effect if a header came before this file) */
#endif
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#if !defined(S_ISREG) && defined(S_IFMT)
#define S_ISREG(mode) (((mode) & S_IFMT) == S_IFREG) /* MSVC */
#endif

#if defined(CEMG_STANDALONE)
#define CEMG_API
#elif !defined(CEMG_TABLE_CORE_ONLY)
#include "ModelicaUtilities.h"
#define CEMG_API static
#endif

#if defined(_MSC_VER) && !defined(__cplusplus)
#define CEMG_INLINE __inline
#else
#define CEMG_INLINE inline
#endif

#define CEMG_PI 3.14159265358979323846
#define CEMG_FORMAT_LINE "# CEMG mesh stiffness table v1"
#define CEMG_FORMAT_LINE_V2 "# CEMG mesh stiffness table v2"
#define CEMG_N_KEYS 10
#define CEMG_MAX_PAIRS 16
#define CEMG_LINE_MAX 8192
#define CEMG_KINKS_KEY "kink_angles_rad"

typedef struct {
    int n;               /* number of grid points */
    int n_pairs;
    double inv_dth;      /* n / (2 pi) */
    double *K, *a, *b;   /* n + 1 entries each, entry n repeats entry 0 */
    double k_mean;       /* mean of K over the grid */
    int n_kinks;         /* number of kink angles (0: the header records none) */
    double *kinks;       /* kink angles, rad, strictly ascending in [0, 2 pi) */
    double crack_level;  /* crack_level_percent of the header */
    int has_dev;         /* a v2 table with a profile deviation e_i that is not zero somewhere */
    int has_gap;         /* K = 0 on some row: an interval in which no pair is in contact (a missing tooth) */
    /* with has_dev: per row j and pair i (index j * n_pairs + i, n + 1 rows, row n repeats row 0) the pair
     * stiffness k_i (N/m), its deviation e_i (m) and its friction shares sgn(s_i) and sgn(s_i) s_i (m) */
    double *pk, *pe, *psg, *pss;
    char path[4200];     /* the file that was read */
} CemgTable;

static const char *const CEMG_KEYS[CEMG_N_KEYS] = {"Z_p", "Z_g", "module_m", "pressure_angle_deg", "face_width_m",
                                                   "E_Pa", "nu", "crack_level_percent", "n_points", "n_pairs"};

/* What differs between the callers: where relative names are looked for, how memory is taken, how the
 * messages name the caller. */
typedef struct {
    /* directories for a relative candidate, in order: NULL = skipped, "" = the name as given (working
     * directory), else a directory (no trailing slash) */
    const char *dirs[2];
    void *(*alloc)(size_t nobj, size_t size); /* zero-filled, as calloc (and the FMI allocateMemory) */
    void (*dealloc)(void *p);
    const char *owner;      /* "... but the <owner> has Z_p = ...": "FMU", "model" */
    const char *where;      /* "give a table file name<where> or a path": " in the FMU's resources/", "" */
} CemgTableEnv;

static void cemg_table_release(CemgTable *T, void (*dealloc)(void *)) {
    if (!T) return;
    if (T->K) dealloc(T->K);
    if (T->a) dealloc(T->a);
    if (T->b) dealloc(T->b);
    if (T->kinks) dealloc(T->kinks);
    if (T->pk) dealloc(T->pk);
    if (T->pe) dealloc(T->pe);
    if (T->psg) dealloc(T->psg);
    if (T->pss) dealloc(T->pss);
    dealloc(T);
}

static void cemg_msg(char *err, size_t nerr, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, nerr, fmt, ap);
    va_end(ap);
}

static int cemg_parse_number(const char *s, double *v) {
    char *end;
    while (*s == ' ' || *s == '\t') s++;
    if (!*s) return 0;
    *v = strtod(s, &end);
    if (end == s) return 0;
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n') end++;
    return *end == '\0' && isfinite(*v);
}

/* The kink angles of a kink_angles_rad header value: count, allocate, check (strictly ascending, in
 * [0, 2 pi)). 0 with a message in err on a problem (nothing left allocated). */
static int cemg_parse_kinks(const CemgTableEnv *env, const char *s, double **out, int *count, char *err,
                            size_t nerr) {
    int n = 0;
    char *end;
    for (const char *p = s;;) {
        double v = strtod(p, &end);
        if (end == p) break;
        (void)v;
        n++;
        p = end;
    }
    *out = NULL;
    *count = 0;
    if (n == 0) return 1;
    double *k = (double *)env->alloc((size_t)n, sizeof(double));
    if (!k) {
        cemg_msg(err, nerr, "out of memory for %d kink angles", n);
        return 0;
    }
    const char *p = s;
    for (int i = 0; i < n; i++) {
        k[i] = strtod(p, &end);
        p = end;
        if (!isfinite(k[i]) || k[i] < 0.0 || k[i] >= 2.0 * CEMG_PI || (i > 0 && !(k[i] > k[i - 1]))) {
            cemg_msg(err, nerr, "%s: entry %d = %.17g rad must be finite, in [0, 2 pi) and above the one before it",
                     CEMG_KINKS_KEY, i + 1, k[i]);
            env->dealloc(k);
            return 0;
        }
    }
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') p++;
    if (*p) {
        /* the file's text is not quoted (here or below): a table path may name any file */
        cemg_msg(err, nerr, "%s: the text after entry %d is not a number", CEMG_KINKS_KEY, n);
        env->dealloc(k);
        return 0;
    }
    *out = k;
    *count = n;
    return 1;
}

static int cemg_is_blank(const char *s) {
    for (; *s; s++)
        if (*s != ' ' && *s != '\t' && *s != '\r' && *s != '\n') return 0;
    return 1;
}

/* 1: a regular file that opens; -1: something else is there (opening a FIFO for reading waits for a
 * writer forever, POSIX open(); a folder or a device is no table either); 0: nothing. */
static int cemg_file_exists(const char *path) {
    struct stat st;
    if (stat(path, &st) != 0) return 0;
    if (!S_ISREG(st.st_mode)) return -1;
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    fclose(f);
    return 1;
}

/* dst = a b c (each may be NULL), truncated to n - 1 characters. */
static void cemg_join(char *dst, size_t n, const char *a, const char *b, const char *c) {
    const char *parts[3] = {a, b, c};
    size_t used = 0;
    for (int k = 0; k < 3; k++) {
        if (!parts[k]) continue;
        size_t len = strlen(parts[k]);
        if (used + len > n - 1) len = n - 1 - used;
        memcpy(dst + used, parts[k], len);
        used += len;
    }
    dst[used] = '\0';
}

static int cemg_resolve(const CemgTableEnv *env, const char *spec, char *out, size_t nout, char *tried,
                        size_t ntried) {
    tried[0] = '\0';
    const char *p = spec;
    while (*p) {
        const char *q = strchr(p, ';');
        size_t len = q ? (size_t)(q - p) : strlen(p);
        while (len && (*p == ' ' || *p == '\t')) { p++; len--; }
        while (len && (p[len - 1] == ' ' || p[len - 1] == '\t')) len--;
        if (len > 0 && len < 2048) {
            char cand[2048], path[4200];
            memcpy(cand, p, len);
            cand[len] = '\0';
            const int n_try = cand[0] == '/' ? 1 : 2;
            for (int k = 0; k < n_try; k++) {
                const char *dir = env->dirs[k];
                if (cand[0] == '/' || (dir && !dir[0])) cemg_join(path, sizeof path, cand, NULL, NULL);
                else if (dir) cemg_join(path, sizeof path, dir, "/", cand);
                else continue;
                size_t used = strlen(tried);
                cemg_join(tried + used, ntried - used, used ? ", '" : "'", path, "'");
                const int found = cemg_file_exists(path);
                if (found > 0) {
                    cemg_join(out, nout, path, NULL, NULL);
                    return 1;
                }
                if (found < 0) {
                    used = strlen(tried);
                    cemg_join(tried + used, ntried - used, " (not a regular file)", NULL, NULL);
                }
            }
        }
        if (!q) break;
        p = q + 1;
    }
    return 0;
}

/* Reads and checks a v1 or v2 table; the caller has switched to the C locale. NULL with a message in err (the file
 * named, the problem stated) on any problem, nothing left allocated. */
static CemgTable *cemg_table_read(const CemgTableEnv *env, const char *spec, int Z_p, int Z_g, double module,
                                  double pressure_angle, double face_width, char *err, size_t nerr) {
    char path[4200], tried[4096];
    if (!spec || cemg_is_blank(spec)) {
        cemg_msg(err, nerr, "stiffness_table is empty: give a table file name%s or a path", env->where);
        return NULL;
    }
    if (!cemg_resolve(env, spec, path, sizeof path, tried, sizeof tried)) {
        cemg_msg(err, nerr, "stiffness_table = '%s': no such file (tried %s)", spec, tried);
        return NULL;
    }
    FILE *f = fopen(path, "r");
    if (!f) {
        cemg_msg(err, nerr, "stiffness_table: cannot open '%s'", path);
        return NULL;
    }
    /* heap line buffer (no static data: tables may be read concurrently) */
    char *buf = (char *)env->alloc(CEMG_LINE_MAX, 1);
    CemgTable *T = NULL;
    double *kinks = NULL;
    int n_kinks = 0;
    double hv[CEMG_N_KEYS];
    int have[CEMG_N_KEYS] = {0};
    long lineno = 0;
    int in_header = 1, n = 0, np = 0, row = 0, version = 1, per_pair = 2;
    /* the message may quote the line buffer: format it first, then free the buffer */
#define CEMG_FAIL(...)                                                                                          \
    do {                                                                                                        \
        cemg_msg(err, nerr, __VA_ARGS__);                                                                       \
        if (buf) env->dealloc(buf);                                                                             \
        if (kinks) env->dealloc(kinks);                                                                         \
        fclose(f);                                                                                              \
        cemg_table_release(T, env->dealloc);                                                                    \
        return NULL;                                                                                            \
    } while (0)
    if (!buf) CEMG_FAIL("stiffness_table '%s': out of memory", path);
    while (fgets(buf, CEMG_LINE_MAX, f)) {
        lineno++;
        size_t L = strlen(buf);
        if (L == CEMG_LINE_MAX - 1 && buf[L - 1] != '\n' && !feof(f))
            CEMG_FAIL("stiffness_table '%s' line %ld: line longer than %d characters (malformed table)", path, lineno,
                      CEMG_LINE_MAX - 2);
        while (L && (buf[L - 1] == '\n' || buf[L - 1] == '\r')) buf[--L] = '\0';
        if (lineno == 1) {
            if (strcmp(buf, CEMG_FORMAT_LINE_V2) == 0) {
                version = 2;
                per_pair = 3; /* k_i s_i for every pair, then e_i for every pair */
            } else if (strcmp(buf, CEMG_FORMAT_LINE) != 0)
                CEMG_FAIL("stiffness_table '%s' line 1 is not '%s' or '%s' (not a CEMG mesh stiffness table)", path,
                          CEMG_FORMAT_LINE, CEMG_FORMAT_LINE_V2);
            continue;
        }
        if (buf[0] == '#') {
            if (!in_header) continue; /* comments after the data are ignored */
            const char *body = buf + 1;
            while (*body == ' ') body++;
            if (strncmp(body, "columns:", 8) == 0) continue;
            const char *eq = strchr(body, '=');
            if (!eq) continue;
            char key[128];
            size_t kl = (size_t)(eq - body);
            while (kl && (body[kl - 1] == ' ' || body[kl - 1] == '\t')) kl--;
            if (kl >= sizeof key) continue;
            memcpy(key, body, kl);
            key[kl] = '\0';
            if (strcmp(key, CEMG_KINKS_KEY) == 0) {
                char kerr[300];
                if (kinks) env->dealloc(kinks);
                kinks = NULL;
                if (!cemg_parse_kinks(env, eq + 1, &kinks, &n_kinks, kerr, sizeof kerr))
                    CEMG_FAIL("stiffness_table '%s' line %ld: %s", path, lineno, kerr);
                continue;
            }
            for (int k = 0; k < CEMG_N_KEYS; k++)
                if (strcmp(key, CEMG_KEYS[k]) == 0) {
                    if (!cemg_parse_number(eq + 1, &hv[k]))
                        CEMG_FAIL("stiffness_table '%s' line %ld: header value of %s is not a number", path,
                                  lineno, key);
                    have[k] = 1;
                }
            continue;
        }
        if (cemg_is_blank(buf)) continue;
        if (in_header) {
            /* first data row: the header is complete, check it */
            in_header = 0;
            for (int k = 0; k < CEMG_N_KEYS; k++)
                if (!have[k]) CEMG_FAIL("stiffness_table '%s': header lacks the key '%s' (malformed table)", path, CEMG_KEYS[k]);
            const double zp = hv[0], zg = hv[1], mod = hv[2], alpha = hv[3], bw = hv[4], crack = hv[7];
            if (zp != (double)Z_p || zg != (double)Z_g)
                CEMG_FAIL("stiffness_table '%s' was computed for Z_p = %g, Z_g = %g teeth, but the %s has Z_p = %d, "
                          "Z_g = %d: geometry mismatch", path, zp, zg, env->owner, Z_p, Z_g);
            if (fabs(mod - module) > 1e-6 * module)
                CEMG_FAIL("stiffness_table '%s' was computed for module_m = %g m, but the %s has module = %g m: "
                          "geometry mismatch", path, mod, env->owner, module);
            if (fabs(alpha - pressure_angle) > 1e-6)
                CEMG_FAIL("stiffness_table '%s' was computed for pressure_angle_deg = %g deg, but the %s has "
                          "pressure_angle = %g deg: geometry mismatch", path, alpha, env->owner, pressure_angle);
            if (fabs(bw - face_width) > 1e-6 * face_width)
                CEMG_FAIL("stiffness_table '%s' was computed for face_width_m = %g m, but the %s has face_width = %g "
                          "m: geometry mismatch", path, bw, env->owner, face_width);
            if (!(crack >= 0.0 && crack <= 100.0))
                CEMG_FAIL("stiffness_table '%s': crack_level_percent = %g is out of range [0, 100]", path, crack);
            if (hv[8] != floor(hv[8]) || hv[8] < 4 || hv[8] > 1e7)
                CEMG_FAIL("stiffness_table '%s': n_points = %g must be a whole number in [4, 1e7]", path, hv[8]);
            if (hv[9] != floor(hv[9]) || hv[9] < 1 || hv[9] > CEMG_MAX_PAIRS)
                CEMG_FAIL("stiffness_table '%s': n_pairs = %g must be a whole number in [1, %d]", path, hv[9],
                          CEMG_MAX_PAIRS);
            if (!(hv[5] > 0) || !(hv[6] > -1.0 && hv[6] < 0.5))
                CEMG_FAIL("stiffness_table '%s': E_Pa = %g, nu = %g are not a valid elastic material", path, hv[5], hv[6]);
            n = (int)hv[8];
            np = (int)hv[9];
            T = (CemgTable *)env->alloc(1, sizeof(CemgTable));
            if (!T) CEMG_FAIL("stiffness_table '%s': out of memory", path);
            T->n = n;
            T->n_pairs = np;
            T->inv_dth = n / (2.0 * CEMG_PI);
            T->crack_level = crack;
            T->kinks = kinks; /* the table owns them now */
            T->n_kinks = n_kinks;
            kinks = NULL;
            cemg_join(T->path, sizeof T->path, path, NULL, NULL);
            T->K = (double *)env->alloc((size_t)n + 1, sizeof(double));
            T->a = (double *)env->alloc((size_t)n + 1, sizeof(double));
            T->b = (double *)env->alloc((size_t)n + 1, sizeof(double));
            if (!T->K || !T->a || !T->b) CEMG_FAIL("stiffness_table '%s': out of memory for %d points", path, n);
            if (version == 2) {
                const size_t cells = ((size_t)n + 1) * (size_t)np;
                T->pk = (double *)env->alloc(cells, sizeof(double));
                T->pe = (double *)env->alloc(cells, sizeof(double));
                T->psg = (double *)env->alloc(cells, sizeof(double));
                T->pss = (double *)env->alloc(cells, sizeof(double));
                if (!T->pk || !T->pe || !T->psg || !T->pss)
                    CEMG_FAIL("stiffness_table '%s': out of memory for %d points", path, n);
            }
        }
        /* a data row: theta k_mesh k_1 s_1 ... k_np s_np (v2: then e_1 ... e_np) */
        if (row >= n)
            CEMG_FAIL("stiffness_table '%s' line %ld: more data rows than n_points = %d (malformed table)", path, lineno, n);
        double v[2 + 3 * CEMG_MAX_PAIRS];
        int nv = 0;
        char *p = buf, *end;
        for (;;) {
            while (*p == ' ' || *p == '\t' || *p == ',') p++;
            if (!*p) break;
            if (nv == 2 + per_pair * np)
                CEMG_FAIL("stiffness_table '%s' line %ld: more than %d numbers (n_pairs = %d) (malformed table)", path,
                          lineno, 2 + per_pair * np, np);
            v[nv] = strtod(p, &end);
            if (end == p || !isfinite(v[nv]))
                CEMG_FAIL("stiffness_table '%s' line %ld: field %d is not a finite number (malformed table)", path,
                          lineno, nv + 1);
            nv++;
            p = end;
        }
        if (nv != 2 + per_pair * np)
            CEMG_FAIL("stiffness_table '%s' line %ld: %d numbers, expected %d (theta, k_mesh and k_i, s_i%s for %d "
                      "pairs) (malformed table)", path, lineno, nv, 2 + per_pair * np, version == 2 ? ", e_i" : "", np);
        const double th = 2.0 * CEMG_PI * row / n;
        if (fabs(v[0] - th) > 1e-9 * (1.0 + th))
            CEMG_FAIL("stiffness_table '%s' line %ld: theta_p = %.15g rad, expected the uniform grid value %.15g rad "
                      "(row %d of %d)", path, lineno, v[0], th, row, n);
        if (v[1] < 0.0) CEMG_FAIL("stiffness_table '%s' line %ld: k_mesh = %g N/m is negative", path, lineno, v[1]);
        double sk = 0.0, sa = 0.0, sb = 0.0;
        for (int i = 0; i < np; i++) {
            const double k = v[2 + 2 * i], s = v[3 + 2 * i];
            if (k < 0.0) CEMG_FAIL("stiffness_table '%s' line %ld: k_%d = %g N/m is negative", path, lineno, i + 1, k);
            const double sg = s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0);
            sk += k;
            sa += k * sg;
            sb += k * sg * s;
            if (version == 2) {
                const double e = v[2 + 2 * np + i];
                if (fabs(e) > 0.01)
                    CEMG_FAIL("stiffness_table '%s' line %ld: e_%d = %g m is not a profile deviation (|e_i| <= 0.01 m)",
                              path, lineno, i + 1, e);
                const size_t c = (size_t)row * (size_t)np + (size_t)i;
                T->pk[c] = k;
                T->pe[c] = e;
                T->psg[c] = sg;
                T->pss[c] = sg * s;
                if (e != 0.0) T->has_dev = 1;
            }
        }
        T->K[row] = v[1];
        T->a[row] = sk > 0.0 ? sa / sk : 0.0;
        T->b[row] = sk > 0.0 ? sb / sk : 0.0;
        row++;
    }
    if (ferror(f)) CEMG_FAIL("stiffness_table '%s': read error after line %ld", path, lineno);
    if (lineno == 0) CEMG_FAIL("stiffness_table '%s' is empty (malformed table)", path);
    if (in_header) CEMG_FAIL("stiffness_table '%s' has a header but no data rows (malformed table)", path);
    if (row != n)
        CEMG_FAIL("stiffness_table '%s': %d data rows, but the header says n_points = %d (malformed table)", path, row, n);
#undef CEMG_FAIL
    env->dealloc(buf);
    fclose(f);
    T->K[n] = T->K[0];
    T->a[n] = T->a[0];
    T->b[n] = T->b[0];
    if (T->pk)
        for (int i = 0; i < np; i++) {
            const size_t last = (size_t)n * (size_t)np + (size_t)i;
            T->pk[last] = T->pk[i];
            T->pe[last] = T->pe[i];
            T->psg[last] = T->psg[i];
            T->pss[last] = T->pss[i];
        }
    double s = 0.0;
    for (int j = 0; j < n; j++) {
        s += T->K[j];
        if (T->K[j] == 0.0) T->has_gap = 1;
    }
    T->k_mean = s / n;
    if (!(T->k_mean > 0.0)) {
        cemg_msg(err, nerr, "stiffness_table '%s': the mesh stiffness is zero everywhere", path);
        cemg_table_release(T, env->dealloc);
        return NULL;
    }
    return T;
}

/* Linear periodic interpolation at theta (rad): K, dK/dtheta and the friction shares. The grid is uniform, so
 * the cell is found by one multiplication (no search); no allocation (the FMU calls it in its step loop). */
static CEMG_INLINE void cemg_table_interp(const CemgTable *T, double theta, double *K, double *dK, double *a,
                                          double *b) {
    double u = theta * T->inv_dth;
    u -= T->n * floor(u / T->n);
    if (!(u >= 0.0 && u < T->n)) u = 0.0; /* NaN/inf angle (an RK4 stage): row 0, no out-of-range index */
    int j = (int)u;
    if (j >= T->n) j = T->n - 1; /* u == n after rounding */
    if (j < 0) j = 0;
    const double f = u - j;
    const double k0 = T->K[j], k1 = T->K[j + 1];
    *K = k0 + f * (k1 - k0);
    *dK = (k1 - k0) * T->inv_dth;
    *a = T->a[j] + f * (T->a[j + 1] - T->a[j]);
    *b = T->b[j] + f * (T->b[j + 1] - T->b[j]);
}

/* Per pair i < n_pairs at theta (rad), for a table with has_dev: the linear periodic interpolation of k_i (N/m),
 * its slope dk_i/dtheta, e_i (m), de_i/dtheta and the friction shares sgn(s_i), sgn(s_i) s_i (m), as
 * cemg_table_interp does for K. No allocation (the FMU's step loop). Compiled for every user: the FMU, the
 * standalone library and the Modelica package's per-pair accessors (cemg_stiffness_pairs.c). */
static CEMG_INLINE void cemg_table_pairs(const CemgTable *T, double theta, double *k, double *dk, double *e,
                                         double *de, double *sg, double *ss) {
    double u = theta * T->inv_dth;
    u -= T->n * floor(u / T->n);
    if (!(u >= 0.0 && u < T->n)) u = 0.0;
    int j = (int)u;
    if (j >= T->n) j = T->n - 1;
    if (j < 0) j = 0;
    const double f = u - j;
    const int np = T->n_pairs;
    const size_t r0 = (size_t)j * (size_t)np, r1 = r0 + (size_t)np;
    for (int i = 0; i < np; i++) {
        k[i] = T->pk[r0 + i] + f * (T->pk[r1 + i] - T->pk[r0 + i]);
        dk[i] = (T->pk[r1 + i] - T->pk[r0 + i]) * T->inv_dth;
        e[i] = T->pe[r0 + i] + f * (T->pe[r1 + i] - T->pe[r0 + i]);
        de[i] = (T->pe[r1 + i] - T->pe[r0 + i]) * T->inv_dth;
        sg[i] = T->psg[r0 + i] + f * (T->psg[r1 + i] - T->psg[r0 + i]);
        ss[i] = T->pss[r0 + i] + f * (T->pss[r1 + i] - T->pss[r0 + i]);
    }
}

#if defined(CEMG_TABLE_CORE_ONLY) || defined(CEMG_STANDALONE)
/* Rotation (rad, > guard) from the pinion angle theta (rad) to the first kink angle more than guard (rad)
 * away in the direction of rotation (forward != 0: increasing angle), over the periodic revolution;
 * HUGE_VAL when the table records no kinks. Binary search, no allocation (called in the FMU's step loop). */
static double cemg_table_kink_ahead(const CemgTable *T, double theta, int forward, double guard) {
    const int n = T->n_kinks;
    const double two_pi = 2.0 * CEMG_PI;
    if (n == 0 || !isfinite(theta)) return HUGE_VAL;
    double u = theta - two_pi * floor(theta / two_pi);
    if (!(u >= 0.0 && u < two_pi)) u = 0.0;
    /* first index with kinks[i] > u (forward) or with kinks[i] >= u (backward, the one before it is below u) */
    int lo = 0, hi = n;
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (forward ? T->kinks[mid] > u : T->kinks[mid] >= u) hi = mid;
        else lo = mid + 1;
    }
    for (int step = 0; step < n + 1; step++) {
        double dist;
        if (forward) {
            const int i = lo + step;
            dist = T->kinks[i % n] + two_pi * (double)(i / n) - u;
        } else {
            const int i = lo - 1 - step; /* may go below 0: wrap by whole revolutions */
            const int wraps = i < 0 ? (-i + n - 1) / n : 0;
            dist = u - (T->kinks[i + wraps * n] - two_pi * wraps);
        }
        if (dist > guard) return dist;
    }
    return HUGE_VAL;
}
#endif

/* Kink coordinate of the pinion angle theta (rad): r n_kinks + i + (u - kink_i)/(kink_i+1 - kink_i) for theta
 * = 2 pi r + u, kink_i <= u < kink_i+1 (periodically continued): continuous, increasing, a whole number exactly
 * at every kink; 0 when the table records no kinks. */
static double cemg_table_kink_position(const CemgTable *T, double theta) {
    const int n = T->n_kinks;
    const double two_pi = 2.0 * CEMG_PI;
    if (n == 0 || !isfinite(theta)) return 0.0;
    const double r = floor(theta / two_pi);
    double u = theta - two_pi * r;
    if (!(u >= 0.0 && u < two_pi)) u = 0.0;
    int lo = 0, hi = n; /* first index with kinks[i] > u */
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (T->kinks[mid] > u) hi = mid;
        else lo = mid + 1;
    }
    const int i = lo - 1; /* -1: u is below the first kink, the one before is the last kink - 2 pi */
    const double prev = i >= 0 ? T->kinks[i] : T->kinks[n - 1] - two_pi;
    const double next = i + 1 < n ? T->kinks[i + 1] : T->kinks[0] + two_pi;
    return r * n + i + (u - prev) / (next - prev);
}

#ifndef CEMG_TABLE_CORE_ONLY
/* ---- the library (Modelica and CEMG_STANDALONE): malloc'd tables, the Modelica file lookup ---- */

/* The project's table folder, from the location of this file (modelica/CEMG/Resources/C-Sources/). */
static void cemg_project_dir(char *out, size_t nout) {
    const char *here = __FILE__;
    const char *slash = strrchr(here, '/');
    out[0] = '\0';
    if (!slash || (size_t)(slash - here) + 40 >= nout) return;
    memcpy(out, here, (size_t)(slash - here));
    out[slash - here] = '\0';
    cemg_join(out + (slash - here), nout - (size_t)(slash - here), "/../../../../fmu/GearPair/resources", NULL, NULL);
}

CEMG_API void cemg_table_free(CemgTable *T) { cemg_table_release(T, free); }

/* Reads and checks a v1 table in the C locale; NULL with a message in err on any problem. */
CEMG_API CemgTable *cemg_table_load(const char *spec, int Z_p, int Z_g, double module, double pressure_angle,
                                    double face_width, char *err, size_t nerr) {
    char project[2400];
    cemg_project_dir(project, sizeof project);
    const CemgTableEnv env = {{"", project[0] ? project : NULL}, calloc, free, "model", ""};
    CemgTable *T;
#if defined(_WIN32)
    const int per_thread = _configthreadlocale(_ENABLE_PER_THREAD_LOCALE);
    const char *cur = setlocale(LC_NUMERIC, NULL);
    char saved[256];
    cemg_join(saved, sizeof saved, cur ? cur : "C", NULL, NULL);
    setlocale(LC_NUMERIC, "C");
    T = cemg_table_read(&env, spec, Z_p, Z_g, module, pressure_angle, face_width, err, nerr);
    setlocale(LC_NUMERIC, saved);
    _configthreadlocale(per_thread);
#elif defined(LC_NUMERIC_MASK)
    locale_t c_locale = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    locale_t host_locale = c_locale ? uselocale(c_locale) : (locale_t)0;
    T = cemg_table_read(&env, spec, Z_p, Z_g, module, pressure_angle, face_width, err, nerr);
    if (c_locale) {
        uselocale(host_locale);
        freelocale(c_locale);
    }
#else
    T = cemg_table_read(&env, spec, Z_p, Z_g, module, pressure_angle, face_width, err, nerr);
#endif
    return T;
}

CEMG_API void cemg_table_lookup(const CemgTable *T, double theta, double *K, double *dK, double *a, double *b) {
    cemg_table_interp(T, theta, K, dK, a, b);
}

CEMG_API double cemg_table_mean(const CemgTable *T) { return T->k_mean; }
CEMG_API double cemg_table_kink_coordinate(const CemgTable *T, double theta) { return cemg_table_kink_position(T, theta); }
#if defined(CEMG_STANDALONE)
CEMG_API int cemg_table_n_kinks(const CemgTable *T) { return T->n_kinks; }
CEMG_API double cemg_table_next_kink(const CemgTable *T, double theta, int forward, double guard) {
    return cemg_table_kink_ahead(T, theta, forward, guard);
}
#endif
CEMG_API double cemg_table_crack_level(const CemgTable *T) { return T->crack_level; }

#ifndef CEMG_STANDALONE
/* ---- the Modelica external functions (CEMG.MeshStiffness.ExternalTable and its functions) ---- */

static void *cemg_stiffness_table_open(const char *fileName, int Z_p, int Z_g, double module, double pressure_angle,
                                       double face_width) {
    char err[5000];
    CemgTable *T = cemg_table_load(fileName, Z_p, Z_g, module, pressure_angle, face_width, err, sizeof err);
    if (!T) ModelicaFormatError("CEMG.GearPair: %s", err);
    if (T->has_dev) {
        /* never a silent wrong number: this opener's whole-mesh lookup has no per-pair contact (docs/faults.md) */
        cemg_msg(err, sizeof err, "stiffness_table '%s' has profile deviations e_i (a v2 table of a spall or pitch "
                 "error): the whole-mesh lookup would drop them; open it with cemg_stiffness_pairs_open "
                 "(CEMG.GearPair does) or use the GearPair FMU", T->path);
        cemg_table_free(T);
        ModelicaFormatError("CEMG.GearPair: %s", err);
    }
    return T;
}

static void cemg_stiffness_table_close(void *table) { cemg_table_free((CemgTable *)table); }

static void cemg_stiffness_table_lookup(void *table, double theta, double *K, double *dK, double *a, double *b) {
    cemg_table_lookup((const CemgTable *)table, theta, K, dK, a, b);
}

static double cemg_stiffness_table_mean(void *table) { return cemg_table_mean((const CemgTable *)table); }

static double cemg_stiffness_table_kink_position(void *table, double theta) {
    return cemg_table_kink_coordinate((const CemgTable *)table, theta);
}

static double cemg_stiffness_table_crack_level(void *table) {
    return cemg_table_crack_level((const CemgTable *)table);
}
#endif /* !CEMG_STANDALONE */
#endif /* !CEMG_TABLE_CORE_ONLY */

#endif /* CEMG_STIFFNESS_TABLE_C */
