/*
 * Shared FMI 2.0 co-simulation layer of the CEMG FMUs.
 *
 * In the spirit of modelica/Reference-FMUs: this layer implements every fmi2* function once (the
 * calling sequence as a state machine, argument checks, logging through the host's logger, get/set of
 * Real/Integer/Boolean/String through a table of variables, reset and FMU state, and the fixed-step
 * integrator); each model supplies only a `config.h` (identifier, GUID, description, number of states,
 * the POD struct `ModelData`) and a `model.c` (the variable table, start values, initialisation, the
 * derivatives of its states and its outputs), as the Reference-FMUs' models supply their equations to the
 * shared `doFixedStep`.
 *
 * One source of truth per interface: the variable table MODEL_VARIABLES (name, value reference, type,
 * causality, unit, allowed range, description) and model_set_defaults (start values) are all there is;
 * fmu/builder.py writes the FMU's modelDescription.xml from them, reading them from the built binary
 * through layer_describe_variable (docs/fmu_interface.md says why this differs from the hand-written XML
 * of the Reference-FMUs).
 *
 * Reference: FMI 2.0.4 standard, sections 2.1 (common API), 4 (co-simulation) and the state machine of
 * section 4.2.4 ("Calling sequence of co-simulation").
 */
#ifndef CEMG_FMU_LAYER_H
#define CEMG_FMU_LAYER_H

#include <stddef.h>
#include "fmi2Functions.h"
#include "config.h"   /* MODEL_NAME, MODEL_GUID, MODEL_DESCRIPTION, N_STRINGS, MODEL_N_STATES, ModelData
                         (must hold `int n_substeps` and the states `double x[MODEL_N_STATES]`) */

typedef enum { VT_REAL, VT_INTEGER, VT_BOOLEAN, VT_STRING } VarType;
/* FMI 2.0.4 section 2.2.7: a calculated parameter is computed at initialisation from the parameters. */
typedef enum { CAUS_PARAMETER, CAUS_CALCULATED_PARAMETER, CAUS_INPUT, CAUS_OUTPUT } Causality;

/* Allowed range flags: by default min <= v <= max; these make a bound strict. */
#define RANGE_MIN_OPEN 1u
#define RANGE_MAX_OPEN 2u

typedef struct {
    fmi2ValueReference vr;
    const char *name;
    const char *unit;       /* declared unit (messages and the generated model description) */
    VarType type;
    Causality causality;
    size_t offset;          /* byte offset into ModelData (Real/Integer/Boolean); index into strings (String) */
    double min, max;        /* allowed range, checked whenever the host sets the variable */
    unsigned flags;
    const char *description;
} VarInfo;

typedef enum {
    ST_INSTANTIATED = 1, ST_INITIALIZATION_MODE = 2, ST_STEP_COMPLETE = 4,
    ST_STEP_FAILED = 8, ST_TERMINATED = 16, ST_ERROR = 32, ST_FATAL = 64
} LayerState;

typedef struct ModelInstance {
    char *instanceName;
    char *resourceDir;                 /* file system path of the FMU's resources/ (no trailing slash) */
    fmi2CallbackFunctions cb;
    fmi2Boolean loggingOn;
    LayerState state;
    double time;                       /* s; set from the host's communication points, never accumulated */
    double startTime;
    ModelData data;                    /* parameters, inputs, states, outputs: plain data, copied by FMU state */
    char *strings[N_STRINGS > 0 ? N_STRINGS : 1];
    void *resource;                    /* model-owned read-only data loaded at initialisation (e.g. a table) */
    int initialized;                   /* model_initialize succeeded since fmi2Instantiate / fmi2Reset */
} ModelInstance;

/* Entries of a model's MODEL_VARIABLES table: value reference, name, (unit,) causality, ModelData field,
 * allowed range (also written as min/max into the model description; UNBOUNDED is left out), description.
 * VAR_STRING takes the index into m->strings instead of a field. Parameters and calculated parameters have
 * variability "fixed", inputs and outputs "continuous"; outputs and calculated parameters are "calculated"
 * (no start value), parameters and inputs "exact" with the start value that model_set_defaults gives. */
#define UNBOUNDED 1e300
#define VAR_REAL(vr, name, unit, caus, field, lo, hi, fl, desc) \
    {vr, name, unit, VT_REAL, caus, offsetof(ModelData, field), lo, hi, fl, desc}
#define VAR_INT(vr, name, caus, field, lo, hi, desc) \
    {vr, name, "", VT_INTEGER, caus, offsetof(ModelData, field), lo, hi, 0, desc}
#define VAR_BOOL(vr, name, caus, field, desc) {vr, name, "", VT_BOOLEAN, caus, offsetof(ModelData, field), 0, 1, 0, desc}
#define VAR_STRING(vr, name, caus, index, desc) {vr, name, "", VT_STRING, caus, index, 0, 0, 0, desc}
#define VAR_OUTPUT(vr, name, unit, field, desc) \
    VAR_REAL(vr, name, unit, CAUS_OUTPUT, field, -UNBOUNDED, UNBOUNDED, 0, desc)
#define VAR_CALCULATED(vr, name, unit, field, desc) \
    VAR_REAL(vr, name, unit, CAUS_CALCULATED_PARAMETER, field, -UNBOUNDED, UNBOUNDED, 0, desc)

/* ---- supplied by each model.c ---- */
extern const VarInfo MODEL_VARIABLES[];
extern const size_t MODEL_N_VARIABLES;
extern const char *const MODEL_STATE_NAMES[MODEL_N_STATES];  /* for the non-finite state message */
/* Start values of every variable (also called by fmi2Reset); strings through layer_set_string. */
void model_set_defaults(ModelInstance *m);
/* Called at fmi2ExitInitializationMode: cross-checks of parameters, resources, initial states, outputs. */
fmi2Status model_initialize(ModelInstance *m);
/* dx = f(t, x): the time derivatives of the states x (MODEL_N_STATES of each; t in s) with the inputs held
 * at their current values. Called by the layer's integrator only; no allocation, no file access. */
void model_derivatives(const ModelInstance *m, double t, const double *x, double *dx);
/* Sets every output from the states m->data.x at time t (s); called after the last internal step. */
void model_update_outputs(ModelInstance *m, double t);
/* Length (s) of the next internal step from the states x at time t, at most h: h, or less where the model
 * wants a step to end on a known discontinuity of its right-hand side (NULL hook: always h). */
typedef double (*ModelStepLimit)(const ModelInstance *m, double t, const double *x, double h);
extern const ModelStepLimit MODEL_STEP_LIMIT;
/* Frees m->resource (may be called with m->resource == NULL; the layer sets it to NULL afterwards). */
void model_free_resources(ModelInstance *m);

/* ---- services of the layer to the model ---- */
void layer_log(ModelInstance *m, fmi2Status status, const char *category, const char *fmt, ...);
fmi2Status layer_set_string(ModelInstance *m, size_t index, const char *value);
/* fmi2Error with a message naming the first non-finite entry of x (names[i]) at time t. */
fmi2Status layer_check_finite(ModelInstance *m, const double *x, size_t n, const char *const *names, double t);
/* Advances m->data.x from t by h (s) with the classical 4th-order Runge-Kutta method of model_derivatives
 * (Hairer, Norsett & Wanner, Solving ODEs I, section II.1): n_substeps equal internal steps, each one cut
 * where MODEL_STEP_LIMIT asks; fmi2Error (logged) when a state becomes non-finite. */
fmi2Status layer_fixed_step(ModelInstance *m, double t, double h);

/* ---- the interface, read from the built binary by fmu/builder.py to write modelDescription.xml ---- */
typedef struct {
    unsigned vr;
    const char *name, *unit, *description;
    int type, causality;          /* VarType, Causality */
    double min, max;              /* allowed range; +-UNBOUNDED: none */
    unsigned flags;
    double start;                 /* start value of a Real/Integer/Boolean parameter or input (model_set_defaults) */
    const char *start_string;     /* start value of a String parameter */
} LayerVarDescription;
/* Model name, GUID, description and number of variables. */
FMI2_Export size_t layer_describe_model(const char **name, const char **guid, const char **description);
/* Variable i (0 <= i < number of variables) with its start value; 0 if i is out of range, else 1. */
FMI2_Export int layer_describe_variable(size_t i, LayerVarDescription *out);

#endif
