/* The master's compiled stepping loop (cemg.cosim.stepper builds it once per machine into the user cache).
 *
 * It makes, from C, exactly the calls the master's Python reference loop (_run_steps in cosim_master.py)
 * makes through ctypes, in the same order and with the same arguments, so the two give bit-identical
 * results (docs/compiled_loop.md):
 *
 *   communication point t_n = t0 + (double)n * h   (the Python loop's t0 + n*h: one product, one sum;
 *                                                   built with -ffp-contract=off so no FMA fuses them)
 *   Gauss-Seidel: per unit in order: its profile inputs at t_n, fmi2DoStep(t_n, h), fmi2GetReal of its
 *                 outputs into the row, then fmi2SetReal of every link it feeds
 *   Jacobi:       per unit: profile inputs, fmi2DoStep; then every fmi2GetReal; then every link
 *
 * A link carries the outputs of one unit, contiguous in the row, to the inputs of one other unit, through
 * an affine map per value (target = factor*source + offset, e.g. a unit conversion; NULL factor: the
 * values go as they are, straight from the row).
 *
 * All offsets and strides are in bytes, as in the Python plan. Nothing here allocates.
 */
#include <stddef.h>

#include "fmi2FunctionTypes.h"

#if defined(_WIN32)
#define CEMG_EXPORT __declspec(dllexport) /* a DLL exports only what it is told to */
#else
#define CEMG_EXPORT __attribute__((visibility("default")))
#endif

typedef struct {
    fmi2Component component;
    fmi2DoStepTYPE *doStep;
    fmi2GetRealTYPE *getReal;
    fmi2SetRealTYPE *setReal;
    const fmi2ValueReference *out_vr; /* outputs, written to row + out_at */
    size_t n_out, out_at;
    const fmi2ValueReference *in_vr;  /* profile inputs, read from the step's input row + in_at */
    size_t n_in, in_at;
    size_t first_link, n_links;       /* the links this unit's outputs feed: links[first_link ...] */
} cemg_unit;

typedef struct {
    size_t target;                    /* index of the unit whose inputs the link sets */
    const fmi2ValueReference *vr;
    size_t n, from;                   /* n values at row + from */
    const double *factor, *offset;    /* per value; factor NULL: identity */
    double *scratch;                  /* n doubles for the mapped values */
} cemg_link;

enum { CEMG_DO_STEP = 0, CEMG_GET_REAL = 1, CEMG_SET_REAL = 2, CEMG_SET_INPUT = 3 };

typedef struct {
    int status;      /* the FMI status (> fmi2Warning) */
    int function;    /* CEMG_DO_STEP ... */
    size_t unit;     /* the unit that returned it (the target unit for fmi2SetReal) */
    long long step;  /* n */
} cemg_failure;

static int set_link(const cemg_unit *units, const cemg_link *k, const char *row) {
    const double *x = (const double *)(row + k->from);
    if (k->factor) {
        for (size_t i = 0; i < k->n; i++) k->scratch[i] = k->factor[i] * x[i] + k->offset[i];
        x = k->scratch;
    }
    const cemg_unit *u = &units[k->target];
    return u->setReal(u->component, k->vr, k->n, x);
}

#define FAIL(s_, fn_, unit_)                                                                              \
    do {                                                                                                  \
        fail->status = (s_); fail->function = (fn_); fail->unit = (unit_); fail->step = n;                \
        return 1;                                                                                         \
    } while (0)

/* Steps n in [n_from, n_to); the outputs of step n go to the row at addr + (n - n_from)*stride, the
 * profile inputs of step n come from inputs + (n - n_from)*input_stride. Returns 0, or 1 with *fail set
 * (the row of the failed step holds what was written before the failure, as in the Python loop). */
CEMG_EXPORT int cemg_run_steps(const cemg_unit *units, size_t n_units, const cemg_link *links, int jacobi, double t0,
                   double h, long long n_from, long long n_to, char *addr, ptrdiff_t stride, const char *inputs,
                   ptrdiff_t input_stride, cemg_failure *fail) {
    char *row = addr;
    const char *in_row = inputs;
    for (long long n = n_from; n < n_to; n++) {
        const double t = t0 + (double)n * h;
        int s;
        for (size_t i = 0; i < n_units; i++) {
            const cemg_unit *u = &units[i];
            if (u->n_in && (s = u->setReal(u->component, u->in_vr, u->n_in, (const double *)(in_row + u->in_at))) > fmi2Warning)
                FAIL(s, CEMG_SET_INPUT, i);
            if ((s = u->doStep(u->component, t, h, fmi2True)) > fmi2Warning) FAIL(s, CEMG_DO_STEP, i);
            if (jacobi) continue;
            if (u->n_out && (s = u->getReal(u->component, u->out_vr, u->n_out, (double *)(row + u->out_at))) > fmi2Warning)
                FAIL(s, CEMG_GET_REAL, i);
            for (size_t j = u->first_link; j < u->first_link + u->n_links; j++)
                if ((s = set_link(units, &links[j], row)) > fmi2Warning) FAIL(s, CEMG_SET_REAL, links[j].target);
        }
        if (jacobi) { /* every FMU stepped on the values of the previous communication point */
            for (size_t i = 0; i < n_units; i++) {
                const cemg_unit *u = &units[i];
                if (u->n_out && (s = u->getReal(u->component, u->out_vr, u->n_out, (double *)(row + u->out_at))) > fmi2Warning)
                    FAIL(s, CEMG_GET_REAL, i);
            }
            for (size_t i = 0; i < n_units; i++)
                for (size_t j = units[i].first_link; j < units[i].first_link + units[i].n_links; j++)
                    if ((s = set_link(units, &links[j], row)) > fmi2Warning) FAIL(s, CEMG_SET_REAL, links[j].target);
        }
        row += stride;
        in_row += input_stride;
    }
    return 0;
}
