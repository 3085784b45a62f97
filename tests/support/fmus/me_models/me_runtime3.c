/* FMI 3.0 Model Exchange runtime for the same small test models as me_runtime.c (FMI 2.0), written for this
   project's tests from the FMI 3.0 standard: one model file (<kind>.c, me_model.h) runs under either runtime, so the
   FMI 3.0 test FMU of a kind follows the closed form its FMI 2.0 twin follows. It exports the common and the Model
   Exchange functions of FMI 3.0 (no co-simulation, as several tools export by default). Value references: the Real
   variables 0..NVARS-1 (Float64), `time` NVARS, the event indicators NVARS+1.. (Float64 locals). The model's
   fmi2EventInfo answer is translated into fmi3UpdateDiscreteStates' outputs. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "me_model.h"

#define VR_TIME NVARS
#define VR_Z0 (NVARS + 1)

typedef struct {
    ModelData m;
    char name[128];
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
} Instance;

static fmi3Status log_error(Instance *in, const char *format, ...) {
    char text[512];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (in && in->log) in->log(in->environment, fmi3Error, "logStatusError", text);
    return fmi3Error;
}

/* Values of a read in the current mode: in Initialization Mode the states follow the parameters. */
static void refresh(ModelData *m) {
    if (m->mode == MODE_INIT) model_start(m);
    if (m->mode != MODE_INSTANTIATED) model_calc(m);
}

static void set_defaults(ModelData *m) {
    memset(m, 0, sizeof *m);
    for (int i = 0; i < NVARS; i++) m->r[i] = START[i];
    m->mode = MODE_INSTANTIATED;
}

static fmi3Status only_in(Instance *in, int allowed, const char *function) {
    return in->m.mode == allowed ? fmi3OK : log_error(in, "%s is not allowed in mode %d", function, in->m.mode);
}

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String categories[]) {
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources,
                                          fmi3Boolean visible, fmi3Boolean logging,
                                          fmi3InstanceEnvironment environment, fmi3LogMessageCallback log) {
    Instance tmp = {0};
    tmp.environment = environment, tmp.log = log;
    strncpy(tmp.name, name ? name : "", sizeof tmp.name - 1);
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        log_error(&tmp, "instantiationToken %s is not %s", token ? token : "(null)", MODEL_GUID);
        return NULL;
    }
    Instance *in = calloc(1, sizeof(Instance));
    if (!in) return NULL;
    *in = tmp;
    set_defaults(&in->m);
    return in;
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0,
                                       fmi3Boolean sd, fmi3Float64 t1) {
    Instance *in = c;
    if (only_in(in, MODE_INSTANTIATED, "fmi3EnterInitializationMode")) return fmi3Error;
    in->m.time = t0;
    in->m.mode = MODE_INIT;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Instance *in = c;
    if (only_in(in, MODE_INIT, "fmi3ExitInitializationMode")) return fmi3Error;
    model_start(&in->m);
    model_calc(&in->m);
    in->m.mode = MODE_EVENT; /* FMI 3.0 model exchange: Event Mode after initialization */
    return fmi3OK;
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    Instance *in = c;
    if (only_in(in, MODE_CONTINUOUS, "fmi3EnterEventMode")) return fmi3Error;
    in->m.mode = MODE_EVENT;
    return fmi3OK;
}
fmi3Status fmi3Terminate(fmi3Instance c) { ((Instance *)c)->m.mode = MODE_TERMINATED; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { set_defaults(&((Instance *)c)->m); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    Instance *in = c;
    if (nv != n) return log_error(in, "%zu values for %zu scalar variables", nv, n);
    refresh(&in->m);
    double z[NZ + 1];
    if (NZ) model_indicators(&in->m, z);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < NVARS) v[i] = in->m.r[vr[i]];
        else if (vr[i] == VR_TIME) v[i] = in->m.time;
        else if (vr[i] < VR_Z0 + NZ) v[i] = z[vr[i] - VR_Z0];
        else return log_error(in, "no Float64 variable has value reference %u", vr[i]);
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[],
                          size_t nv) {
    Instance *in = c;
    if (nv != n) return log_error(in, "%zu values for %zu scalar variables", nv, n);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= NVARS) return log_error(in, "no settable Float64 variable has value reference %u", vr[i]);
        char kind = VAR_KIND[vr[i]];
        int settable = kind == 'i' ? in->m.mode != MODE_TERMINATED
                     : kind == 'p' ? in->m.mode == MODE_INSTANTIATED || in->m.mode == MODE_INIT : 0;
        if (!settable) return log_error(in, "variable %u cannot be set in mode %d", vr[i], in->m.mode);
        in->m.r[vr[i]] = v[i];
    }
    return fmi3OK;
}

#define NO_SUCH(Name, T)                                                                                        \
    fmi3Status fmi3##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t n, T v[], size_t nv) {          \
        return n ? log_error(c, "%s has no variable of fmi3" #Name, MODEL_IDENTIFIER) : fmi3OK;                 \
    }
NO_SUCH(GetFloat32, fmi3Float32) NO_SUCH(SetFloat32, const fmi3Float32)
NO_SUCH(GetInt8, fmi3Int8) NO_SUCH(SetInt8, const fmi3Int8) NO_SUCH(GetUInt8, fmi3UInt8)
NO_SUCH(SetUInt8, const fmi3UInt8) NO_SUCH(GetInt16, fmi3Int16) NO_SUCH(SetInt16, const fmi3Int16)
NO_SUCH(GetUInt16, fmi3UInt16) NO_SUCH(SetUInt16, const fmi3UInt16) NO_SUCH(GetInt32, fmi3Int32)
NO_SUCH(SetInt32, const fmi3Int32) NO_SUCH(GetUInt32, fmi3UInt32) NO_SUCH(SetUInt32, const fmi3UInt32)
NO_SUCH(GetInt64, fmi3Int64) NO_SUCH(SetInt64, const fmi3Int64) NO_SUCH(GetUInt64, fmi3UInt64)
NO_SUCH(SetUInt64, const fmi3UInt64) NO_SUCH(GetBoolean, fmi3Boolean) NO_SUCH(SetBoolean, const fmi3Boolean)
NO_SUCH(GetString, fmi3String) NO_SUCH(SetString, const fmi3String)

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    ModelData *copy = *state ? *state : malloc(sizeof(ModelData));
    if (!copy) return fmi3Error;
    *copy = ((Instance *)c)->m;
    *state = copy;
    return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    ((Instance *)c)->m = *(ModelData *)state;
    return fmi3OK;
}
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    free(*state);
    *state = NULL;
    return fmi3OK;
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *n) {
    *n = sizeof(ModelData);
    return fmi3OK;
}
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t n) {
    if (n < sizeof(ModelData)) return fmi3Error;
    memcpy(b, s, sizeof(ModelData));
    return fmi3OK;
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t n, fmi3FMUState *s) {
    if (n != sizeof(ModelData)) return log_error(c, "serialized state has %zu bytes, not %zu", n, sizeof(ModelData));
    ModelData *copy = *s ? *s : malloc(sizeof(ModelData));
    if (!copy) return fmi3Error;
    memcpy(copy, b, sizeof(ModelData));
    *s = copy;
    return fmi3OK;
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                        const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns,
                                        fmi3Float64 r[], size_t nr) {
    return log_error(c, "%s provides no directional derivatives", MODEL_IDENTIFIER);
}

/* ---- Model Exchange ---- */
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needs_update, fmi3Boolean *terminate,
                                    fmi3Boolean *nominals_changed, fmi3Boolean *values_changed,
                                    fmi3Boolean *next_defined, fmi3Float64 *next_time) {
    Instance *in = c;
    if (only_in(in, MODE_EVENT, "fmi3UpdateDiscreteStates")) return fmi3Error;
    fmi2EventInfo info = {fmi2False, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
    model_calc(&in->m);
    model_event(&in->m, &info);
    model_calc(&in->m);
    *needs_update = info.newDiscreteStatesNeeded != fmi2False;
    *terminate = info.terminateSimulation != fmi2False;
    *nominals_changed = info.nominalsOfContinuousStatesChanged != fmi2False;
    *values_changed = info.valuesOfContinuousStatesChanged != fmi2False;
    *next_defined = info.nextEventTimeDefined != fmi2False;
    *next_time = info.nextEventTime;
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    Instance *in = c;
    if (only_in(in, MODE_EVENT, "fmi3EnterContinuousTimeMode")) return fmi3Error;
    in->m.mode = MODE_CONTINUOUS;
    return fmi3OK;
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean no_set_prior, fmi3Boolean *enter_event_mode,
                                       fmi3Boolean *terminate) {
    Instance *in = c;
    if (only_in(in, MODE_CONTINUOUS, "fmi3CompletedIntegratorStep")) return fmi3Error;
    model_calc(&in->m);
    *enter_event_mode = model_step_event(&in->m) ? fmi3True : fmi3False;
    *terminate = fmi3False;
    return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) {
    Instance *in = c;
    if (only_in(in, MODE_CONTINUOUS, "fmi3SetTime")) return fmi3Error;
    in->m.time = t;
    return fmi3OK;
}
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    Instance *in = c;
    if (only_in(in, MODE_CONTINUOUS, "fmi3SetContinuousStates")) return fmi3Error;
    if (nx != NX) return log_error(in, "%zu states given, the model has %d", nx, NX);
    for (size_t i = 0; i < nx; i++) in->m.r[STATE_VR[i]] = x[i];
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Instance *in = c;
    if (nx != NX) return log_error(in, "%zu derivatives asked, the model has %d states", nx, NX);
    refresh(&in->m);
    for (size_t i = 0; i < nx; i++) dx[i] = in->m.r[DER_VR[i]];
    return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    Instance *in = c;
    if (nz != NZ) return log_error(in, "%zu event indicators asked, the model has %d", nz, NZ);
    refresh(&in->m);
    if (nz) model_indicators(&in->m, z);
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    Instance *in = c;
    if (nx != NX) return log_error(in, "%zu states asked, the model has %d", nx, NX);
    refresh(&in->m);
    for (size_t i = 0; i < nx; i++) x[i] = in->m.r[STATE_VR[i]];
    return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t nx) {
    if (nx != NX) return log_error(c, "%zu nominals asked, the model has %d states", nx, NX);
    for (size_t i = 0; i < nx; i++) nominals[i] = NOMINAL[i];
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    *n = NZ;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    *n = NX;
    return fmi3OK;
}

/* ---- what a Model Exchange-only FMU without clocks or structural parameters refuses (every FMI 3.0 function is
   exported, as the standard asks) ---- */
fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean logging, fmi3Boolean event_mode_used,
                                         fmi3Boolean early_return_allowed, const fmi3ValueReference required[],
                                         size_t n_required, fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    if (log) log(environment, fmi3Error, "logStatusError", MODEL_IDENTIFIER " is a Model Exchange FMU only");
    return NULL;
}
fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources,
                                               fmi3Boolean visible, fmi3Boolean logging,
                                               fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
                                               fmi3ClockUpdateCallback update, fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock) {
    if (log) log(environment, fmi3Error, "logStatusError", MODEL_IDENTIFIER " is a Model Exchange FMU only");
    return NULL;
}
#define REFUSED(Name, ...)                                                                                      \
    fmi3Status fmi3##Name(fmi3Instance c, __VA_ARGS__) {                                                        \
        return log_error(c, "%s: fmi3" #Name " is not provided (Model Exchange only, no clocks)", MODEL_IDENTIFIER); \
    }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { return log_error(c, "no structural parameters"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { return log_error(c, "no structural parameters"); }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return log_error(c, "Model Exchange only: no Step Mode"); }
REFUSED(DoStep, fmi3Float64 t, fmi3Float64 h, fmi3Boolean no_set, fmi3Boolean *event, fmi3Boolean *terminate,
        fmi3Boolean *early, fmi3Float64 *last)
REFUSED(ActivateModelPartition, fmi3ValueReference clock, fmi3Float64 t)
REFUSED(GetAdjointDerivative, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], size_t nk,
        const fmi3Float64 s[], size_t ns, fmi3Float64 r[], size_t nr)
REFUSED(GetNumberOfVariableDependencies, fmi3ValueReference vr, size_t *n)
REFUSED(GetVariableDependencies, fmi3ValueReference dependent, size_t e1[], fmi3ValueReference independents[],
        size_t e2[], fmi3DependencyKind kinds[], size_t n)
REFUSED(GetOutputDerivatives, const fmi3ValueReference vr[], size_t n, const fmi3Int32 order[], fmi3Float64 v[],
        size_t nv)
REFUSED(GetBinary, const fmi3ValueReference vr[], size_t n, size_t sizes[], fmi3Binary v[], size_t nv)
REFUSED(SetBinary, const fmi3ValueReference vr[], size_t n, const size_t sizes[], const fmi3Binary v[], size_t nv)
REFUSED(GetClock, const fmi3ValueReference vr[], size_t n, fmi3Clock v[])
REFUSED(SetClock, const fmi3ValueReference vr[], size_t n, const fmi3Clock v[])
REFUSED(GetIntervalDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], fmi3IntervalQualifier q[])
REFUSED(GetIntervalFraction, const fmi3ValueReference vr[], size_t n, fmi3UInt64 counter[], fmi3UInt64 r[],
        fmi3IntervalQualifier q[])
REFUSED(GetShiftDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[])
REFUSED(GetShiftFraction, const fmi3ValueReference vr[], size_t n, fmi3UInt64 counter[], fmi3UInt64 r[])
REFUSED(SetIntervalDecimal, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[])
REFUSED(SetIntervalFraction, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 counter[], const fmi3UInt64 r[])
REFUSED(SetShiftDecimal, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[])
REFUSED(SetShiftFraction, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 counter[], const fmi3UInt64 r[])
