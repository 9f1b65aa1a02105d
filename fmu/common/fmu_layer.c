/*
 * Shared FMI 2.0 co-simulation layer (see fmu_layer.h). Every function checks the calling sequence
 * against the state machine of FMI 2.0.4 section 4.2.4 and its arguments, and answers fmi2Error with a
 * log message that names the function, the variable and the value; it never aborts the host process.
 */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_layer.h"

#define ALL_STATES (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | \
                    ST_TERMINATED | ST_ERROR)
#define GETTER_STATES (ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)

/* ------------------------------------------------------------------ logging and helpers */

void layer_log(ModelInstance *m, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!m || !m->cb.logger) return;
    /* Errors and warnings always reach the host; information only with debug logging on. */
    if (status == fmi2OK && !m->loggingOn) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* The logger takes the message as a printf format and reads "#r12#" as a variable reference
     * (FMI 2.0.4 section 2.1.5): '%' goes as "%%" and '#' as "##" so that the text shows verbatim. */
    char safe[2048];
    size_t j = 0;
    for (size_t i = 0; buf[i] && j + 2 < sizeof safe; i++) {
        if (buf[i] == '%' || buf[i] == '#') safe[j++] = buf[i];
        safe[j++] = buf[i];
    }
    safe[j] = '\0';
    m->cb.logger(m->cb.componentEnvironment, m->instanceName, status, category, safe);
}

static fmi2Status fail(ModelInstance *m, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    layer_log(m, fmi2Error, "logStatusError", "%s", buf);
    if (m->state != ST_FATAL) m->state = ST_ERROR;
    return fmi2Error;
}

static const char *state_name(LayerState s) {
    switch (s) {
        case ST_INSTANTIATED: return "Instantiated";
        case ST_INITIALIZATION_MODE: return "InitializationMode";
        case ST_STEP_COMPLETE: return "StepComplete";
        case ST_STEP_FAILED: return "StepFailed";
        case ST_TERMINATED: return "Terminated";
        case ST_ERROR: return "Error";
        default: return "Fatal";
    }
}

/* Returns 0 when `function` may be called in the current state, else logs and returns 1. */
static int not_allowed(ModelInstance *m, const char *function, unsigned allowed) {
    if (m->state & allowed) return 0;
    fail(m, "%s must not be called in state %s", function, state_name(m->state));
    return 1;
}

#define CHECK_INSTANCE(c, fn)                                   \
    ModelInstance *m = (ModelInstance *)(c);                    \
    if (!m) return fmi2Error;

static char *dup_string(ModelInstance *m, const char *s) {
    size_t n = strlen(s) + 1;
    char *d = (char *)m->cb.allocateMemory(n, 1);
    if (d) memcpy(d, s, n);
    return d;
}

fmi2Status layer_set_string(ModelInstance *m, size_t index, const char *value) {
#if N_STRINGS > 0
    if (index >= (size_t)N_STRINGS) return fail(m, "string index %zu out of range", index);
    if (m->strings[index]) m->cb.freeMemory(m->strings[index]);
    m->strings[index] = dup_string(m, value ? value : "");
    return m->strings[index] ? fmi2OK : fail(m, "out of memory");
#else
    (void)value;
    return fail(m, "string index %zu out of range: %s has no String variables", index, MODEL_NAME);
#endif
}

fmi2Status layer_check_finite(ModelInstance *m, const double *x, size_t n, const char *const *names, double t) {
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return fail(m, "state %s became non-finite (%g) at t = %.9g s", names[i], x[i], t);
    return fmi2OK;
}

/* The getters and setters run at every communication step, so the lookup is a binary search over the
 * model's table, which the project's models list in increasing value reference; a miss (an unknown value
 * reference, or a table out of order) falls back to the linear scan, so the answer never depends on the
 * order: a hit is always the entry with that value reference and type (unique per base type apart from aliases of one value, FMI 2.0.4 section 2.2.7). */
static const VarInfo *find_var(fmi2ValueReference vr, VarType type) {
    size_t lo = 0, hi = MODEL_N_VARIABLES;
    while (lo < hi) {  /* first entry with vr >= the one asked for, if the table is sorted */
        const size_t mid = lo + (hi - lo) / 2;
        if (MODEL_VARIABLES[mid].vr < vr) lo = mid + 1; else hi = mid;
    }
    for (size_t i = lo; i < MODEL_N_VARIABLES && MODEL_VARIABLES[i].vr == vr; i++)
        if (MODEL_VARIABLES[i].type == type) return &MODEL_VARIABLES[i];
    for (size_t i = 0; i < MODEL_N_VARIABLES; i++)
        if (MODEL_VARIABLES[i].vr == vr && MODEL_VARIABLES[i].type == type) return &MODEL_VARIABLES[i];
    return NULL;
}

static const char *type_name(VarType t) {
    return t == VT_REAL ? "Real" : t == VT_INTEGER ? "Integer" : t == VT_BOOLEAN ? "Boolean" : "String";
}

/* Looks a variable up for get/set; logs and returns NULL when vr is unknown for this type. */
static const VarInfo *lookup(ModelInstance *m, const char *fn, fmi2ValueReference vr, VarType type) {
    const VarInfo *v = find_var(vr, type);
    if (!v) {
        for (size_t i = 0; i < MODEL_N_VARIABLES; i++)
            if (MODEL_VARIABLES[i].vr == vr) {
                fail(m, "%s: value reference %u is %s '%s', not a %s variable", fn, (unsigned)vr,
                     type_name(MODEL_VARIABLES[i].type), MODEL_VARIABLES[i].name, type_name(type));
                return NULL;
            }
        fail(m, "%s: unknown value reference %u", fn, (unsigned)vr);
    }
    return v;
}

/* Causality and state rules of setting a variable (FMI 2.0.4 table of section 4.2.4). */
static int may_set(ModelInstance *m, const char *fn, const VarInfo *v) {
    if (v->causality == CAUS_OUTPUT) {
        fail(m, "%s: '%s' is an output; outputs cannot be set", fn, v->name);
        return 0;
    }
    if (v->causality == CAUS_CALCULATED_PARAMETER) {
        fail(m, "%s: '%s' is a calculated parameter (computed at initialisation); it cannot be set", fn, v->name);
        return 0;
    }
    if (v->causality == CAUS_PARAMETER && !(m->state & (ST_INSTANTIATED | ST_INITIALIZATION_MODE))) {
        fail(m, "%s: parameter '%s' is fixed; it can be set only before fmi2ExitInitializationMode "
                "(state is %s)", fn, v->name, state_name(m->state));
        return 0;
    }
    if (v->causality == CAUS_INPUT && !(m->state & (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE))) {
        fail(m, "%s: input '%s' cannot be set in state %s", fn, v->name, state_name(m->state));
        return 0;
    }
    return 1;
}

static int in_range(ModelInstance *m, const char *fn, const VarInfo *v, double x) {
    int lo_ok = (v->flags & RANGE_MIN_OPEN) ? x > v->min : x >= v->min;
    int hi_ok = (v->flags & RANGE_MAX_OPEN) ? x < v->max : x <= v->max;
    if (isfinite(x) && lo_ok && hi_ok) return 1;
    fail(m, "%s: %s = %g %s is out of range: allowed %s%g, %g%s", fn, v->name, x, v->unit,
         (v->flags & RANGE_MIN_OPEN) ? "(" : "[", v->min, v->max, (v->flags & RANGE_MAX_OPEN) ? ")" : "]");
    return 0;
}

#define FIELD(m, v, T) ((T *)((char *)&(m)->data + (v)->offset))

/* ------------------------------------------------------------------ common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* fmuResourceLocation is a URI (RFC 3986); only file: URIs of a local absolute path are supported
 * (file:///p, file://localhost/p, file:/p); anything else gives no resource directory. */
static char *uri_to_path(ModelInstance *m, const char *uri) {
    const char *p = uri;
    if (!uri) return NULL;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
        else if (*p != '/') return NULL; /* file://host/...: not on this machine */
    } else if (strncmp(p, "file:/", 6) == 0) {
        p += 5;
    } else {
        return NULL;
    }
    size_t n = strlen(p);
    char *out = (char *)m->cb.allocateMemory(n + 1, 1);
    if (!out) return NULL;
    size_t j = 0;
    for (size_t i = 0; i < n; i++) {
        if (p[i] == '%' && i + 2 < n + 1 && isxdigit((unsigned char)p[i + 1]) && isxdigit((unsigned char)p[i + 2])) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            out[j++] = (char)strtol(hex, NULL, 16);
            i += 2;
        } else {
            out[j++] = p[i];
        }
    }
    while (j > 1 && out[j - 1] == '/') j--;
    out[j] = '\0';
    return out;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    ModelInstance tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    tmp.instanceName = (char *)(instanceName ? instanceName : "?");
    tmp.state = ST_INSTANTIATED;
    if (!instanceName || !instanceName[0]) {
        layer_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        layer_log(&tmp, fmi2Error, "logStatusError",
                  "fmi2Instantiate: %s supports only fmi2CoSimulation (fmuType = %d)", MODEL_NAME, (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        layer_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: GUID '%s' does not match %s's '%s'",
                  fmuGUID ? fmuGUID : "(null)", MODEL_NAME, MODEL_GUID);
        return NULL;
    }
    ModelInstance *m = (ModelInstance *)functions->allocateMemory(1, sizeof(ModelInstance));
    if (!m) return NULL;
    *m = tmp;
    m->instanceName = dup_string(m, instanceName);
    if (!m->instanceName) {
        functions->freeMemory(m);
        layer_log(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: out of memory");
        return NULL;
    }
    m->resourceDir = uri_to_path(m, fmuResourceLocation);
    m->loggingOn = loggingOn;
    m->state = ST_INSTANTIATED;
    model_set_defaults(m);
    return m;
}

/* The model's resources go, and with them the initialisation they belong to. */
static void free_resources(ModelInstance *m) {
    model_free_resources(m);
    m->resource = NULL;
    m->initialized = 0;
}

void fmi2FreeInstance(fmi2Component c) {
    ModelInstance *m = (ModelInstance *)c;
    if (!m) return;
    free_resources(m);
#if N_STRINGS > 0
    for (size_t i = 0; i < (size_t)N_STRINGS; i++)
        if (m->strings[i]) m->cb.freeMemory(m->strings[i]);
#endif
    if (m->resourceDir) m->cb.freeMemory(m->resourceDir);
    fmi2CallbackFreeMemory freeMemory = m->cb.freeMemory;
    freeMemory(m->instanceName);
    freeMemory(m);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK_INSTANCE(c, "fmi2SetDebugLogging");
    if (not_allowed(m, "fmi2SetDebugLogging", ALL_STATES)) return fmi2Error;
    if (nCategories > 0 && !categories) return fail(m, "fmi2SetDebugLogging: categories is NULL");
    for (size_t i = 0; i < nCategories; i++) {
        const char *cat = categories[i];
        if (!cat || (strcmp(cat, "logEvents") && strcmp(cat, "logStatusError") && strcmp(cat, "logAll")))
            return fail(m, "fmi2SetDebugLogging: unknown log category '%s' (allowed: logEvents, "
                           "logStatusError, logAll)", cat ? cat : "(null)");
    }
    m->loggingOn = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK_INSTANCE(c, "fmi2SetupExperiment");
    (void)toleranceDefined; (void)tolerance;
    if (not_allowed(m, "fmi2SetupExperiment", ST_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime)) return fail(m, "fmi2SetupExperiment: startTime = %g is not finite", startTime);
    if (stopTimeDefined && !(stopTime >= startTime))
        return fail(m, "fmi2SetupExperiment: stopTime = %g s is before startTime = %g s", stopTime, startTime);
    m->startTime = m->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2EnterInitializationMode");
    if (not_allowed(m, "fmi2EnterInitializationMode", ST_INSTANTIATED)) return fmi2Error;
    m->state = ST_INITIALIZATION_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2ExitInitializationMode");
    if (not_allowed(m, "fmi2ExitInitializationMode", ST_INITIALIZATION_MODE)) return fmi2Error;
    fmi2Status s = model_initialize(m);
    if (s > fmi2Warning) {
        if (m->state != ST_FATAL) m->state = ST_ERROR;
        return s;
    }
    m->initialized = 1;
    m->state = ST_STEP_COMPLETE;
    return s;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2Terminate");
    if (not_allowed(m, "fmi2Terminate", ST_STEP_COMPLETE | ST_STEP_FAILED)) return fmi2Error;
    m->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2Reset");
    if (not_allowed(m, "fmi2Reset", ALL_STATES)) return fmi2Error;
    free_resources(m);
    memset(&m->data, 0, sizeof m->data);
    m->time = m->startTime = 0.0;
    m->state = ST_INSTANTIATED;
    model_set_defaults(m);
    return fmi2OK;
}

/* ------------------------------------------------------------------ get / set */

#define GET_SET_PROLOGUE(fn, allowed)                                                   \
    CHECK_INSTANCE(c, fn);                                                              \
    if (not_allowed(m, fn, allowed)) return fmi2Error;                                  \
    if (nvr > 0 && (!vr || !value)) return fail(m, "%s: vr or value is NULL", fn);

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    GET_SET_PROLOGUE("fmi2GetReal", GETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2GetReal", vr[i], VT_REAL);
        if (!v) return fmi2Error;
        value[i] = *FIELD(m, v, double);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    GET_SET_PROLOGUE("fmi2GetInteger", GETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2GetInteger", vr[i], VT_INTEGER);
        if (!v) return fmi2Error;
        value[i] = *FIELD(m, v, int);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    GET_SET_PROLOGUE("fmi2GetBoolean", GETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2GetBoolean", vr[i], VT_BOOLEAN);
        if (!v) return fmi2Error;
        value[i] = *FIELD(m, v, int) ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    GET_SET_PROLOGUE("fmi2GetString", GETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2GetString", vr[i], VT_STRING);
        if (!v) return fmi2Error;
        value[i] = m->strings[v->offset] ? m->strings[v->offset] : "";
    }
    return fmi2OK;
}

#define SETTER_STATES (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE)

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    GET_SET_PROLOGUE("fmi2SetReal", SETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2SetReal", vr[i], VT_REAL);
        if (!v || !may_set(m, "fmi2SetReal", v) || !in_range(m, "fmi2SetReal", v, value[i])) return fmi2Error;
        *FIELD(m, v, double) = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    GET_SET_PROLOGUE("fmi2SetInteger", SETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2SetInteger", vr[i], VT_INTEGER);
        if (!v || !may_set(m, "fmi2SetInteger", v) || !in_range(m, "fmi2SetInteger", v, (double)value[i]))
            return fmi2Error;
        *FIELD(m, v, int) = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    GET_SET_PROLOGUE("fmi2SetBoolean", SETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2SetBoolean", vr[i], VT_BOOLEAN);
        if (!v || !may_set(m, "fmi2SetBoolean", v)) return fmi2Error;
        *FIELD(m, v, int) = value[i] ? 1 : 0;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    GET_SET_PROLOGUE("fmi2SetString", SETTER_STATES);
    for (size_t i = 0; i < nvr; i++) {
        const VarInfo *v = lookup(m, "fmi2SetString", vr[i], VT_STRING);
        if (!v || !may_set(m, "fmi2SetString", v)) return fmi2Error;
        if (!value[i]) return fail(m, "fmi2SetString: value of '%s' is NULL", v->name);
        if (layer_set_string(m, v->offset, value[i]) != fmi2OK) return fmi2Error;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU state */

#define STATE_MAGIC 0x474D4543u       /* "CEMG": the first bytes of every state of this layer */

typedef struct {
    unsigned magic;                    /* STATE_MAGIC */
    char guid[sizeof MODEL_GUID];      /* the model the state belongs to */
    int kind;                          /* the instance kind it was taken from (fmi2CoSimulation) */
    LayerState state;
    int initialized;
    double time, startTime;
    ModelData data;
} SavedState;

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_INSTANCE(c, "fmi2GetFMUstate");
    if (not_allowed(m, "fmi2GetFMUstate", ALL_STATES)) return fmi2Error;
    if (!FMUstate) return fail(m, "fmi2GetFMUstate: FMUstate is NULL");
    SavedState *s = (SavedState *)*FMUstate;
    if (!s) {
        s = (SavedState *)m->cb.allocateMemory(1, sizeof(SavedState));
        if (!s) return fail(m, "fmi2GetFMUstate: out of memory");
        *FMUstate = s;
    }
    s->magic = STATE_MAGIC;
    memcpy(s->guid, MODEL_GUID, sizeof s->guid);
    s->kind = (int)fmi2CoSimulation;  /* fmi2Instantiate accepts no other kind */
    s->state = m->state;
    s->initialized = m->initialized;
    s->time = m->time;
    s->startTime = m->startTime;
    s->data = m->data;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK_INSTANCE(c, "fmi2SetFMUstate");
    if (not_allowed(m, "fmi2SetFMUstate", ALL_STATES)) return fmi2Error;
    if (!FMUstate) return fail(m, "fmi2SetFMUstate: FMUstate is NULL");
    const SavedState *s = (const SavedState *)FMUstate;
    /* A state of another model (another FMU's fmi2GetFMUstate) would put foreign bytes into ModelData
     * (FMI 2.0.4 2.1.8: a state may only be restored into an instance of the FMU that produced it). Every
     * state of this layer starts with the magic and the GUID, so they can be compared without reading
     * past the end of a foreign state. */
    if (s->magic != STATE_MAGIC || memcmp(s->guid, MODEL_GUID, sizeof s->guid) != 0 ||
        s->kind != (int)fmi2CoSimulation)
        return fail(m, "fmi2SetFMUstate: the state does not belong to this model and instance kind (%s %s, "
                       "co-simulation): it comes from another FMU", MODEL_NAME, MODEL_GUID);
    /* Resources (tables) are parameters loaded at initialisation and are not part of the state: a state
     * saved after initialisation is restored into an instance that has been initialised too (in any
     * state, Error included: FMI 2.0.4 2.1.3 restarts after fmi2Error this way); one saved before
     * initialisation drops them, fmi2ExitInitializationMode loads them again. */
    if (s->initialized && !m->initialized)
        return fail(m, "fmi2SetFMUstate: the state was saved after initialisation; restore it only into an "
                       "initialised instance (state is %s)", state_name(m->state));
    if (!s->initialized) free_resources(m);
    m->state = s->state;
    m->time = s->time;
    m->startTime = s->startTime;
    m->data = s->data;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_INSTANCE(c, "fmi2FreeFMUstate");
    if (!FMUstate || !*FMUstate) return fmi2OK;
    m->cb.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK_INSTANCE(c, "fmi2SerializedFMUstateSize");
    if (!FMUstate || !size) return fail(m, "fmi2SerializedFMUstateSize: NULL argument");
    *size = sizeof(SavedState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    CHECK_INSTANCE(c, "fmi2SerializeFMUstate");
    if (!FMUstate || !serializedState) return fail(m, "fmi2SerializeFMUstate: NULL argument");
    if (size != sizeof(SavedState))
        return fail(m, "fmi2SerializeFMUstate: size = %zu, expected %zu", size, sizeof(SavedState));
    memcpy(serializedState, FMUstate, sizeof(SavedState));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK_INSTANCE(c, "fmi2DeSerializeFMUstate");
    if (!serializedState || !FMUstate) return fail(m, "fmi2DeSerializeFMUstate: NULL argument");
    if (size != sizeof(SavedState))
        return fail(m, "fmi2DeSerializeFMUstate: size = %zu, expected %zu (state of another FMU build?)",
                    size, sizeof(SavedState));
    SavedState s;
    memcpy(&s, serializedState, sizeof s);
    if (s.magic != STATE_MAGIC || memcmp(s.guid, MODEL_GUID, sizeof s.guid) != 0 ||
        s.kind != (int)fmi2CoSimulation || s.data.n_substeps < 1 ||
        !(s.state & ALL_STATES) || (s.state & (s.state - 1)))
        return fail(m, "fmi2DeSerializeFMUstate: the bytes are not a serialized state of %s %s", MODEL_NAME,
                    MODEL_GUID);
    if (!*FMUstate) {
        *FMUstate = m->cb.allocateMemory(1, sizeof(SavedState));
        if (!*FMUstate) return fail(m, "fmi2DeSerializeFMUstate: out of memory");
    }
    memcpy(*FMUstate, &s, sizeof s);
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CHECK_INSTANCE(c, "fmi2GetDirectionalDerivative");
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fail(m, "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative = false)");
}

/* ------------------------------------------------------------------ fixed-step integrator */

/* One classical RK4 step (Hairer, Norsett & Wanner, Solving ODEs I, II.1, table 1.2) of x from t by h. */
static void rk4_step(const ModelInstance *m, double t, double h, double *x) {
    double k1[MODEL_N_STATES], k2[MODEL_N_STATES], k3[MODEL_N_STATES], k4[MODEL_N_STATES], xs[MODEL_N_STATES];
    model_derivatives(m, t, x, k1);
    for (int j = 0; j < MODEL_N_STATES; j++) xs[j] = x[j] + 0.5 * h * k1[j];
    model_derivatives(m, t + 0.5 * h, xs, k2);
    for (int j = 0; j < MODEL_N_STATES; j++) xs[j] = x[j] + 0.5 * h * k2[j];
    model_derivatives(m, t + 0.5 * h, xs, k3);
    for (int j = 0; j < MODEL_N_STATES; j++) xs[j] = x[j] + h * k3[j];
    model_derivatives(m, t + h, xs, k4);
    for (int j = 0; j < MODEL_N_STATES; j++) x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
}

/* A cut shorter than this fraction of the internal step is not taken: the rest of the step is (a
 * discontinuity that close to the end of a step is met by the next one). */
#define MIN_CUT_FRACTION 1e-9

fmi2Status layer_fixed_step(ModelInstance *m, double t, double h) {
    double *x = m->data.x;
    const int n = m->data.n_substeps;
    const double hi = h / n;
    double t_end = t;
    for (int k = 0; k < n; k++) {
        /* internal times t + k*hi: an integer count times the step, never an accumulated sum */
        const double ts = t + k * hi;
        double done = 0.0;
        while (done < hi) {
            double rest = hi - done, hs = rest;
            if (MODEL_STEP_LIMIT) {
                hs = MODEL_STEP_LIMIT(m, ts + done, x, rest);
                if (!(hs > MIN_CUT_FRACTION * hi) || hs > rest || rest - hs < MIN_CUT_FRACTION * hi) hs = rest;
            }
            rk4_step(m, ts + done, hs, x);
            done = (hs == rest) ? hi : done + hs;
        }
        t_end = ts + hi;
        if (layer_check_finite(m, x, MODEL_N_STATES, MODEL_STATE_NAMES, t_end) != fmi2OK) return fmi2Error;
    }
    model_update_outputs(m, t_end);
    return fmi2OK;
}

/* ------------------------------------------------------------------ the interface, for the build */

size_t layer_describe_model(const char **name, const char **guid, const char **description) {
    if (name) *name = MODEL_NAME;
    if (guid) *guid = MODEL_GUID;
    if (description) *description = MODEL_DESCRIPTION;
    return MODEL_N_VARIABLES;
}

static void *describe_calloc(size_t n, size_t size) { return calloc(n, size); }

int layer_describe_variable(size_t i, LayerVarDescription *out) {
    /* one instance with the start values, kept for the life of the process (a build tool's) */
    static ModelInstance *defaults = NULL;
    if (i >= MODEL_N_VARIABLES || !out) return 0;
    if (!defaults) {
        defaults = (ModelInstance *)calloc(1, sizeof(ModelInstance));
        if (!defaults) return 0;
        defaults->cb.allocateMemory = describe_calloc;
        defaults->cb.freeMemory = free;
        defaults->instanceName = (char *)"describe";
        defaults->state = ST_INSTANTIATED;
        model_set_defaults(defaults);
    }
    const VarInfo *v = &MODEL_VARIABLES[i];
    memset(out, 0, sizeof *out);
    out->vr = (unsigned)v->vr;
    out->name = v->name;
    out->unit = v->unit;
    out->description = v->description;
    out->type = (int)v->type;
    out->causality = (int)v->causality;
    out->min = v->min;
    out->max = v->max;
    out->flags = v->flags;
    switch (v->type) {
        case VT_REAL: out->start = *FIELD(defaults, v, double); break;
        case VT_INTEGER:
        case VT_BOOLEAN: out->start = (double)*FIELD(defaults, v, int); break;
        case VT_STRING: out->start_string = defaults->strings[v->offset] ? defaults->strings[v->offset] : ""; break;
    }
    return 1;
}

/* ------------------------------------------------------------------ co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2SetRealInputDerivatives");
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail(m, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs = false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2GetRealOutputDerivatives");
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail(m, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    CHECK_INSTANCE(c, "fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (not_allowed(m, "fmi2DoStep", ST_STEP_COMPLETE)) return fmi2Error;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    if (!(h > 0.0) || !isfinite(h))
        return fail(m, "fmi2DoStep: communicationStepSize = %g s must be finite and > 0", h);
    if (!isfinite(t) || fabs(t - m->time) > 1e-9 * fmax(fabs(t), h))
        return fail(m, "fmi2DoStep: currentCommunicationPoint = %.17g s does not match the FMU's time %.17g s",
                    t, m->time);
    fmi2Status s = layer_fixed_step(m, t, h);
    if (s > fmi2Warning) return s;
    m->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2CancelStep");
    return fail(m, "fmi2CancelStep: not supported (fmi2DoStep is synchronous)");
}

static fmi2Status status_query(ModelInstance *m, const char *fn) {
    /* fmi2DoStep never returns fmi2Pending, so there is no asynchronous status to report (FMI 2.0.4 4.2.3). */
    layer_log(m, fmi2Discard, "logStatusError", "%s: no asynchronous step status (fmi2DoStep is synchronous)", fn);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CHECK_INSTANCE(c, "fmi2GetStatus"); (void)s; (void)value;
    return status_query(m, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_INSTANCE(c, "fmi2GetRealStatus");
    if (s == fmi2LastSuccessfulTime && value) { *value = m->time; return fmi2OK; }
    return status_query(m, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CHECK_INSTANCE(c, "fmi2GetIntegerStatus"); (void)s; (void)value;
    return status_query(m, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK_INSTANCE(c, "fmi2GetBooleanStatus");
    if (s == fmi2Terminated && value) { *value = fmi2False; return fmi2OK; }
    return status_query(m, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CHECK_INSTANCE(c, "fmi2GetStringStatus"); (void)s; (void)value;
    return status_query(m, "fmi2GetStringStatus");
}
