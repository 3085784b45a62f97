/* FMI 3.0 co-simulation entry points shared by the project's native FMUs, over the same model API (model.h) as the
   FMI 2.0 plumbing (fmi2_functions.c): one model.c per model, plumbing per version.

   Plain build: fmi3DoStep(t, h) is model_do_step(t, h), as fmi2DoStep; no Event Mode.
   Clocked build (model_variables.h defines MODEL_CLOCKED, VR_sample, VR_sample_period, VR_sample_shift): the
   model is a clocked partition of the periodic input clock `sample` (interval = parameter sample_period [s],
   shift = parameter sample_shift [s]). Event Mode is required; at an activation (fmi3SetClock(sample) in Event
   Mode, then fmi3UpdateDiscreteStates) the model takes model_do_step(t, sample_period): the torque from the inputs
   at t and the clocked states one period on, exactly what the FMI 2.0 twin does at a doStep of that size. Between
   activations the outputs hold and fmi3DoStep only advances time. The clocked inputs may be set only in
   Initialization Mode or in Event Mode while `sample` is active.
   Model exchange (config.h defines MODEL_EXCHANGE: the plant): fmi3InstantiateModelExchange gives an instance of the
   same model.c as FMI 2.0 model exchange (model.h's model_me_* functions): the importer integrates the states,
   the discrete parts are time events announced by fmi3UpdateDiscreteStates' nextEventTime, a step event by
   fmi3CompletedIntegratorStep. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "fmi3Functions.h"

/* MODE_STEP: co-simulation's Step Mode; MODE_CONTINUOUS: model exchange's Continuous-Time Mode */
typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_EVENT, MODE_STEP, MODE_TERMINATED, MODE_CONTINUOUS } Mode;
static const char *MODE_NAMES[] = {"Instantiated", "Initialization Mode", "Event Mode", "Step Mode", "Terminated",
                                   "Continuous-Time Mode"};

typedef struct {
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    int logging;
    int event_mode_used;
    int model_exchange;  /* made by fmi3InstantiateModelExchange */
    Mode mode;
    double time;         /* [s] the instance's current time */
    int clock_active;    /* `sample` was set in this Event Mode */
    int clock_updated;   /* the activation of this Event Mode was computed */
    double period, shift; /* [s] the clock's interval and shift (parameters sample_period, sample_shift) */
    ModelData m;
} Instance;

typedef struct {
    size_t size;
    char bytes[];
} State;

/* what the instance's FMU state holds beside the model's bytes */
typedef struct {
    Mode mode;
    double time, period, shift;
    int clock_active, clock_updated;
    int model_exchange;
} Header;

static void log_message(Instance *in, fmi3Status status, const char *text) {
    static const char *categories[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                       "logStatusFatal"};
    char escaped[2 * MESSAGE_SIZE + 256], *out = escaped;
    /* hosts treat the message as a printf format (some never format it): write it with no conversion in it */
    for (const char *c = text; *c && out < escaped + sizeof(escaped) - 2; c++) {
        *out++ = *c;
        if (*c == '%') *out++ = '%';
    }
    *out = '\0';
    if (in->log) in->log(in->environment, status, categories[status], escaped);
}

static fmi3Status refuse(Instance *in, fmi3Status status, const char *fmt, ...) {
    char text[2 * MESSAGE_SIZE];
    int used = snprintf(text, sizeof(text), "%s: ", in->name);
    va_list args;
    va_start(args, fmt);
    vsnprintf(text + used, sizeof(text) - used, fmt, args);
    va_end(args);
    log_message(in, status, text);
    return status;
}

/* the refusal of a call in a state the standard does not allow it in */
#define REQUIRE(in, condition, function, allowed)                                                              \
    do {                                                                                                       \
        if (!(condition))                                                                                      \
            return refuse(in, fmi3Error, "%s is not allowed in %s (only in %s)", function,                    \
                          MODE_NAMES[(in)->mode], allowed);                                                    \
    } while (0)

#ifdef MODEL_EXCHANGE
static fmi3Status me_checked(Instance *in); /* parameters and inputs checked (model exchange) */
#endif

const char *format_real(double value, char *buffer, size_t size) {
    if (isnan(value)) return strncpy(buffer, "nan", size);
    if (isinf(value)) return strncpy(buffer, value > 0 ? "inf" : "-inf", size);
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(buffer, size, "%.*g", digits, value);
        if (strtod(buffer, NULL) == value) break;
    }
    if (!strpbrk(buffer, ".e")) strncat(buffer, ".0", size - strlen(buffer) - 1);
    return buffer;
}

#ifdef MODEL_CLOCKED
static int is_clocked_input(fmi3ValueReference vr) {
    return vr == VR_q_des || vr == VR_qd_des || vr == VR_q || vr == VR_qd;
}

static double sample_period(const Instance *in) { return in->period; }
static double sample_shift(const Instance *in) { return in->shift; }
#endif

/* the clock's start values (the plain build has no clock) */
static void set_clock_start_values(Instance *in) {
#ifdef MODEL_CLOCKED
    in->period = START_sample_period, in->shift = START_sample_shift;
#else
    in->period = in->shift = 0.0;
#endif
}

/* ---- inquire version, logging, instances ---- */

FMI3_Export const char *fmi3GetVersion(void) { return fmi3Version; }

FMI3_Export fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t n,
                                           const fmi3String categories[]) {
    (void)n, (void)categories;
    ((Instance *)c)->logging = loggingOn;
    return fmi3OK;
}

/* a new instance in Instantiated (NULL when out of memory) */
static Instance *new_instance(fmi3String name, fmi3Boolean loggingOn, fmi3InstanceEnvironment environment,
                              fmi3LogMessageCallback log) {
    const char *instance_name = name ? name : "";
    Instance *in = calloc(1, sizeof(Instance));
    if (!in || !(in->name = malloc(strlen(instance_name) + 1))) {
        free(in);
        return NULL;
    }
    strcpy(in->name, instance_name);
    in->environment = environment;
    in->log = log;
    in->logging = loggingOn;
    in->mode = MODE_INSTANTIATED;
    model_set_start_values(&in->m);
    set_clock_start_values(in);
    return in;
}

FMI3_Export fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources,
                                                      fmi3Boolean visible, fmi3Boolean loggingOn,
                                                      fmi3InstanceEnvironment environment,
                                                      fmi3LogMessageCallback log) {
    (void)resources, (void)visible;
#ifdef MODEL_EXCHANGE
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        if (log) log(environment, fmi3Error, "logStatusError",
                     MODEL_IDENTIFIER ": the instantiationToken is not the one of this FMU's model description");
        return NULL;
    }
    Instance *in = new_instance(name, loggingOn, environment, log);
    if (in) in->model_exchange = 1;
    return in;
#else
    (void)name, (void)token, (void)loggingOn;
    if (log) log(environment, fmi3Error, "logStatusError", MODEL_IDENTIFIER ": only co-simulation is supported");
    return NULL;
#endif
}

FMI3_Export fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources,
                                                           fmi3Boolean visible, fmi3Boolean loggingOn,
                                                           fmi3InstanceEnvironment environment,
                                                           fmi3LogMessageCallback log, fmi3ClockUpdateCallback u,
                                                           fmi3LockPreemptionCallback lock,
                                                           fmi3UnlockPreemptionCallback unlock) {
    (void)name, (void)token, (void)resources, (void)visible, (void)loggingOn, (void)u, (void)lock, (void)unlock;
    if (log) log(environment, fmi3Error, "logStatusError", MODEL_IDENTIFIER ": only co-simulation is supported");
    return NULL;
}

FMI3_Export fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                                     fmi3Boolean visible, fmi3Boolean loggingOn,
                                                     fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                                     const fmi3ValueReference required[], size_t nRequired,
                                                     fmi3InstanceEnvironment environment,
                                                     fmi3LogMessageCallback log,
                                                     fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resources, (void)visible, (void)earlyReturnAllowed, (void)required, (void)intermediateUpdate;
    const char *refusal = NULL;
    if (!token || strcmp(token, MODEL_GUID) != 0)
        refusal = MODEL_IDENTIFIER ": the instantiationToken is not the one of this FMU's model description";
    else if (nRequired)
        refusal = MODEL_IDENTIFIER ": intermediate variables are not provided (no intermediateUpdate)";
#ifdef MODEL_CLOCKED
    else if (!eventModeUsed)
        refusal = MODEL_IDENTIFIER ": eventModeUsed = false is not allowed: the controller runs at the ticks of its "
                                   "input clock `sample`, in Event Mode (use the plain FMI 3.0 controller without it)";
#else
    else if (eventModeUsed)
        refusal = MODEL_IDENTIFIER ": eventModeUsed = true is not allowed (hasEventMode = false)";
#endif
    if (refusal) {
        if (log) log(environment, fmi3Error, "logStatusError", refusal);
        return NULL;
    }
    Instance *in = new_instance(name, loggingOn, environment, log);
    if (in) in->event_mode_used = eventModeUsed;
    return in;
}

FMI3_Export void fmi3FreeInstance(fmi3Instance c) {
    Instance *in = c;
    if (!in) return;
    model_release(&in->m);
    free(in->name);
    free(in);
}

/* ---- modes ---- */

FMI3_Export fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                                   fmi3Float64 tolerance, fmi3Float64 startTime,
                                                   fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    Instance *in = c;
    REQUIRE(in, in->mode == MODE_INSTANTIATED, "fmi3EnterInitializationMode", "Instantiated");
    in->time = startTime;
#ifdef MODEL_EXCHANGE
    in->m.time = startTime; /* model exchange: the model's own clock (fmi3SetTime) */
#endif
    in->mode = MODE_INITIALIZATION;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Instance *in = c;
    char msg[MESSAGE_SIZE];
    msg[0] = '\0';
    REQUIRE(in, in->mode == MODE_INITIALIZATION, "fmi3ExitInitializationMode", "Initialization Mode");
    if (model_parameters_refused(&in->m, msg)) return refuse(in, fmi3Error, "%s", msg);
#ifdef MODEL_CLOCKED
    char text[32];
    if (!(isfinite(sample_period(in)) && sample_period(in) > 0.0))
        return refuse(in, fmi3Error, "parameter sample_period = %s is not allowed; it must be a finite number > 0",
                      format_real(sample_period(in), text, sizeof(text)));
    if (!(isfinite(sample_shift(in)) && sample_shift(in) >= 0.0))
        return refuse(in, fmi3Error, "parameter sample_shift = %s is not allowed; it must be a finite number >= 0",
                      format_real(sample_shift(in), text, sizeof(text)));
#endif
    if ((fmi3Status)model_exit_initialization(&in->m, msg) != fmi3OK) return refuse(in, fmi3Error, "%s", msg);
#ifdef MODEL_EXCHANGE
    if (in->model_exchange) {
        if ((fmi3Status)model_me_exit_initialization(&in->m, msg) != fmi3OK) return refuse(in, fmi3Error, "%s", msg);
        in->mode = MODE_EVENT; /* FMI 3.0: model exchange leaves Initialization Mode into Event Mode */
        return fmi3OK;
    }
#endif
    in->mode = in->event_mode_used ? MODE_EVENT : MODE_STEP;
    in->clock_active = in->clock_updated = 0;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    Instance *in = c;
    if (in->model_exchange) {
        REQUIRE(in, in->mode == MODE_CONTINUOUS, "fmi3EnterEventMode", "Continuous-Time Mode");
        in->mode = MODE_EVENT;
        return fmi3OK;
    }
    if (!in->event_mode_used)
        return refuse(in, fmi3Error, "fmi3EnterEventMode is not allowed: the instance was made with eventModeUsed "
                                     "= false");
    REQUIRE(in, in->mode == MODE_STEP, "fmi3EnterEventMode", "Step Mode");
    in->mode = MODE_EVENT;
    in->clock_active = in->clock_updated = 0;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    Instance *in = c;
    if (in->model_exchange)
        return refuse(in, fmi3Error, "fmi3EnterStepMode is a co-simulation function; this instance is model exchange");
    REQUIRE(in, in->mode == MODE_EVENT, "fmi3EnterStepMode", "Event Mode");
    in->mode = MODE_STEP;
    in->clock_active = in->clock_updated = 0; /* the clock deactivates on leaving Event Mode */
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    return refuse(c, fmi3Error, "fmi3EnterConfigurationMode: the FMU has no structural parameters");
}

FMI3_Export fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    return refuse(c, fmi3Error, "fmi3ExitConfigurationMode: the FMU has no structural parameters");
}

FMI3_Export fmi3Status fmi3Terminate(fmi3Instance c) {
    Instance *in = c;
    REQUIRE(in, in->mode == MODE_STEP || in->mode == MODE_EVENT || in->mode == MODE_CONTINUOUS, "fmi3Terminate",
            "Step Mode, Event Mode or Continuous-Time Mode");
    in->mode = MODE_TERMINATED;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3Reset(fmi3Instance c) {
    Instance *in = c;
    model_release(&in->m);
    memset(&in->m, 0, sizeof(in->m));
    model_set_start_values(&in->m);
    set_clock_start_values(in);
    in->mode = MODE_INSTANTIATED;
    in->time = 0.0;
    in->clock_active = in->clock_updated = 0;
    return fmi3OK;
}

/* ---- get and set: Float64 and Int32 through the model, every other type refused by name ---- */

FMI3_Export fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 value[],
                                      size_t nValues) {
    Instance *in = c;
    if (nValues != n) return refuse(in, fmi3Error, "fmi3GetFloat64: %zu values for %zu scalar variables", nValues, n);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_time) {
#ifdef MODEL_EXCHANGE
            value[i] = in->model_exchange ? in->m.time : in->time;
#else
            value[i] = in->time;
#endif
            continue;
        }
#ifdef MODEL_CLOCKED
        if (vr[i] == VR_sample_period || vr[i] == VR_sample_shift) {
            value[i] = vr[i] == VR_sample_period ? in->period : in->shift;
            continue;
        }
#endif
        if ((fmi3Status)model_get_real(&in->m, vr[i], &value[i]) != fmi3OK)
            return refuse(in, fmi3Error, "valueReference %u is not a Float64 variable", vr[i]);
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                      const fmi3Float64 value[], size_t nValues) {
    Instance *in = c;
    if (nValues != n) return refuse(in, fmi3Error, "fmi3SetFloat64: %zu values for %zu scalar variables", nValues, n);
    for (size_t i = 0; i < n; i++) {
#ifdef MODEL_CLOCKED
        if (is_clocked_input(vr[i]) && in->mode != MODE_INSTANTIATED && in->mode != MODE_INITIALIZATION &&
            !(in->mode == MODE_EVENT && in->clock_active && !in->clock_updated))
            return refuse(in, fmi3Error, "valueReference %u is an input clocked by `sample`: it can be set only in "
                                         "Initialization Mode or in Event Mode after fmi3SetClock(sample) and "
                                         "before fmi3UpdateDiscreteStates (now: %s)", vr[i], MODE_NAMES[in->mode]);
        if ((vr[i] == VR_sample_period || vr[i] == VR_sample_shift) && in->mode != MODE_INSTANTIATED &&
            in->mode != MODE_INITIALIZATION)
            return refuse(in, fmi3Error, "valueReference %u (the clock's %s) is fixed: it can be set only before "
                                         "fmi3ExitInitializationMode", vr[i],
                          vr[i] == VR_sample_period ? "interval" : "shift");
        if (vr[i] == VR_sample_period || vr[i] == VR_sample_shift) {
            *(vr[i] == VR_sample_period ? &in->period : &in->shift) = value[i];
            continue;
        }
#endif
        fmi3Status status = (fmi3Status)model_set_real(&in->m, vr[i], value[i]);
        if (status == fmi3Fatal) return refuse(in, fmi3Fatal, "out of memory for the delay line");
        if (status != fmi3OK)
            return refuse(in, fmi3Error, "valueReference %u is not a Float64 input or parameter", vr[i]);
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Int32 value[],
                                    size_t nValues) {
    Instance *in = c;
    if (nValues != n) return refuse(in, fmi3Error, "fmi3GetInt32: %zu values for %zu scalar variables", nValues, n);
    for (size_t i = 0; i < n; i++) {
        int v;
        if ((fmi3Status)model_get_integer(&in->m, vr[i], &v) != fmi3OK)
            return refuse(in, fmi3Error, "valueReference %u is not an Int32 variable", vr[i]);
        value[i] = v;
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 value[], size_t nValues) {
    Instance *in = c;
    if (nValues != n) return refuse(in, fmi3Error, "fmi3SetInt32: %zu values for %zu scalar variables", nValues, n);
    for (size_t i = 0; i < n; i++)
        if ((fmi3Status)model_set_integer(&in->m, vr[i], value[i]) != fmi3OK)
            return refuse(in, fmi3Error, "valueReference %u is not an Int32 parameter", vr[i]);
    return fmi3OK;
}

#pragma GCC diagnostic ignored "-Wunused-parameter"
/* the types the FMU has no variable of: a call with variables is refused naming the first one */
#define NO_VARIABLES_OF(Type, type, ...)                                                                     \
    FMI3_Export fmi3Status fmi3##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t n, __VA_ARGS__) { \
        return n ? refuse(c, fmi3Error, "valueReference %u is not a " type " variable (the FMU has Float64 "  \
                                        "and Int32 variables only)", vr[0])                                   \
                 : fmi3OK;                                                                                    \
    }
NO_VARIABLES_OF(GetFloat32, "Float32", fmi3Float32 v[], size_t nv)
NO_VARIABLES_OF(SetFloat32, "Float32", const fmi3Float32 v[], size_t nv)
NO_VARIABLES_OF(GetInt8, "Int8", fmi3Int8 v[], size_t nv)
NO_VARIABLES_OF(SetInt8, "Int8", const fmi3Int8 v[], size_t nv)
NO_VARIABLES_OF(GetUInt8, "UInt8", fmi3UInt8 v[], size_t nv)
NO_VARIABLES_OF(SetUInt8, "UInt8", const fmi3UInt8 v[], size_t nv)
NO_VARIABLES_OF(GetInt16, "Int16", fmi3Int16 v[], size_t nv)
NO_VARIABLES_OF(SetInt16, "Int16", const fmi3Int16 v[], size_t nv)
NO_VARIABLES_OF(GetUInt16, "UInt16", fmi3UInt16 v[], size_t nv)
NO_VARIABLES_OF(SetUInt16, "UInt16", const fmi3UInt16 v[], size_t nv)
NO_VARIABLES_OF(GetUInt32, "UInt32", fmi3UInt32 v[], size_t nv)
NO_VARIABLES_OF(SetUInt32, "UInt32", const fmi3UInt32 v[], size_t nv)
NO_VARIABLES_OF(GetInt64, "Int64", fmi3Int64 v[], size_t nv)
NO_VARIABLES_OF(SetInt64, "Int64", const fmi3Int64 v[], size_t nv)
NO_VARIABLES_OF(GetUInt64, "UInt64", fmi3UInt64 v[], size_t nv)
NO_VARIABLES_OF(SetUInt64, "UInt64", const fmi3UInt64 v[], size_t nv)
NO_VARIABLES_OF(GetBoolean, "Boolean", fmi3Boolean v[], size_t nv)
NO_VARIABLES_OF(SetBoolean, "Boolean", const fmi3Boolean v[], size_t nv)
NO_VARIABLES_OF(GetString, "String", fmi3String v[], size_t nv)
NO_VARIABLES_OF(SetString, "String", const fmi3String v[], size_t nv)
NO_VARIABLES_OF(GetBinary, "Binary", size_t sizes[], fmi3Binary v[], size_t nv)
NO_VARIABLES_OF(SetBinary, "Binary", const size_t sizes[], const fmi3Binary v[], size_t nv)

/* ---- clocks ---- */

#ifdef MODEL_CLOCKED
#define CLOCK_ONLY(in, vr, function)                                                                           \
    do {                                                                                                       \
        if ((vr) != VR_sample)                                                                                 \
            return refuse(in, fmi3Error, "%s: valueReference %u is not a clock (the clock is `sample`, "       \
                                         "valueReference %u)", function, vr, VR_sample);                       \
    } while (0)
#endif

FMI3_Export fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Clock value[]) {
    (void)value;
#ifdef MODEL_CLOCKED
    for (size_t i = 0; i < n; i++) CLOCK_ONLY((Instance *)c, vr[i], "fmi3GetClock");
    return n ? refuse(c, fmi3Error, "fmi3GetClock is for output clocks; `sample` (valueReference %u) is an input "
                                    "clock: the importer activates it with fmi3SetClock", VR_sample)
             : fmi3OK;
#else
    return n ? refuse(c, fmi3Error, "fmi3GetClock: valueReference %u is not a clock (the FMU has none)", vr[0])
             : fmi3OK;
#endif
}

FMI3_Export fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Clock value[]) {
    Instance *in = c;
#ifdef MODEL_CLOCKED
    for (size_t i = 0; i < n; i++) {
        CLOCK_ONLY(in, vr[i], "fmi3SetClock");
        REQUIRE(in, in->mode == MODE_EVENT, "fmi3SetClock", "Event Mode");
        if (in->clock_updated)
            return refuse(in, fmi3Error, "fmi3SetClock: `sample` was already activated and computed in this Event "
                                         "Mode; it ticks again in a later Event Mode");
        in->clock_active = value[i] ? 1 : 0;
    }
    return fmi3OK;
#else
    (void)value;
    return n ? refuse(in, fmi3Error, "fmi3SetClock: valueReference %u is not a clock (the FMU has none)", vr[0])
             : fmi3OK;
#endif
}

FMI3_Export fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                              fmi3Float64 interval[], fmi3IntervalQualifier qualifier[]) {
    Instance *in = c;
#ifdef MODEL_CLOCKED
    for (size_t i = 0; i < n; i++) {
        CLOCK_ONLY(in, vr[i], "fmi3GetIntervalDecimal");
        REQUIRE(in, in->mode != MODE_INSTANTIATED && in->mode != MODE_TERMINATED, "fmi3GetIntervalDecimal",
                "Initialization Mode, Event Mode or Step Mode");
        interval[i] = sample_period(in);
        /* a fixed interval: known from Initialization Mode on, the same ever after */
        qualifier[i] = in->mode == MODE_INITIALIZATION ? fmi3IntervalChanged : fmi3IntervalUnchanged;
    }
    return fmi3OK;
#else
    (void)interval, (void)qualifier;
    return n ? refuse(in, fmi3Error, "fmi3GetIntervalDecimal: valueReference %u is not a clock (the FMU has none)",
                      vr[0])
             : fmi3OK;
#endif
}

FMI3_Export fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                           fmi3Float64 shift[]) {
    Instance *in = c;
#ifdef MODEL_CLOCKED
    for (size_t i = 0; i < n; i++) {
        CLOCK_ONLY(in, vr[i], "fmi3GetShiftDecimal");
        REQUIRE(in, in->mode != MODE_INSTANTIATED && in->mode != MODE_TERMINATED, "fmi3GetShiftDecimal",
                "Initialization Mode, Event Mode or Step Mode");
        shift[i] = sample_shift(in);
    }
    return fmi3OK;
#else
    (void)shift;
    return n ? refuse(in, fmi3Error, "fmi3GetShiftDecimal: valueReference %u is not a clock (the FMU has none)",
                      vr[0])
             : fmi3OK;
#endif
}

FMI3_Export fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                              const fmi3Float64 interval[]) {
    (void)interval;
    return n ? refuse(c, fmi3Error, "fmi3SetIntervalDecimal: valueReference %u: the FMU sets its clock's interval "
                                    "itself (intervalVariability = fixed; change the parameter sample_period)",
                      vr[0])
             : fmi3OK;
}

FMI3_Export fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                           const fmi3Float64 shift[]) {
    (void)shift;
    return n ? refuse(c, fmi3Error, "fmi3SetShiftDecimal: valueReference %u: the shift is the parameter "
                                    "sample_shift (set it before fmi3ExitInitializationMode)", vr[0])
             : fmi3OK;
}

FMI3_Export fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                               fmi3UInt64 counter[], fmi3UInt64 resolution[],
                                               fmi3IntervalQualifier qualifier[]) {
    (void)counter, (void)resolution, (void)qualifier;
    return n ? refuse(c, fmi3Error, "fmi3GetIntervalFraction: valueReference %u: supportsFraction = false, use "
                                    "fmi3GetIntervalDecimal", vr[0])
             : fmi3OK;
}

FMI3_Export fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                            fmi3UInt64 counter[], fmi3UInt64 resolution[]) {
    (void)counter, (void)resolution;
    return n ? refuse(c, fmi3Error, "fmi3GetShiftFraction: valueReference %u: supportsFraction = false, use "
                                    "fmi3GetShiftDecimal", vr[0])
             : fmi3OK;
}

FMI3_Export fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                               const fmi3UInt64 counter[], const fmi3UInt64 resolution[]) {
    (void)counter, (void)resolution;
    return n ? refuse(c, fmi3Error, "fmi3SetIntervalFraction: valueReference %u: supportsFraction = false", vr[0])
             : fmi3OK;
}

FMI3_Export fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                            const fmi3UInt64 counter[], const fmi3UInt64 resolution[]) {
    (void)counter, (void)resolution;
    return n ? refuse(c, fmi3Error, "fmi3SetShiftFraction: valueReference %u: supportsFraction = false", vr[0])
             : fmi3OK;
}

/* ---- discrete states (Event Mode) ---- */

FMI3_Export fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    Instance *in = c;
    REQUIRE(in, in->mode == MODE_EVENT, "fmi3EvaluateDiscreteStates", "Event Mode");
    return fmi3OK; /* the outputs are computed in fmi3UpdateDiscreteStates, from the states before it */
}

FMI3_Export fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                                fmi3Boolean *terminateSimulation,
                                                fmi3Boolean *nominalsOfContinuousStatesChanged,
                                                fmi3Boolean *valuesOfContinuousStatesChanged,
                                                fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    Instance *in = c;
    REQUIRE(in, in->mode == MODE_EVENT, "fmi3UpdateDiscreteStates", "Event Mode");
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False; /* the clock is an input clock: the importer schedules its ticks */
    *nextEventTime = 0.0;
#ifdef MODEL_EXCHANGE
    if (in->model_exchange) { /* the delay line's switches and the encoder's samples (one pass converges) */
        fmi3Status status = me_checked(in);
        if (status != fmi3OK) {
            *terminateSimulation = status == fmi3Discard;
            return status;
        }
        double next = 0.0;
        *nextEventTimeDefined = model_me_event(&in->m, &next) ? fmi3True : fmi3False;
        *nextEventTime = *nextEventTimeDefined ? next : 0.0;
        return fmi3OK;
    }
#endif
#ifdef MODEL_CLOCKED
    if (in->clock_active && !in->clock_updated) {
        char msg[MESSAGE_SIZE];
        msg[0] = '\0';
        if (model_parameters_refused(&in->m, msg)) return refuse(in, fmi3Error, "%s", msg);
        fmi3Status status = (fmi3Status)model_do_step(&in->m, in->time, sample_period(in), msg);
        in->clock_updated = 1;
        if (status != fmi3OK) {
            if (status == fmi3Discard) *terminateSimulation = fmi3True;
            return refuse(in, status, "%s", msg);
        }
    }
#endif
    return fmi3OK;
}

/* ---- co-simulation ---- */

FMI3_Export fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h,
                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                                  fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                                  fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *in = c;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = t;
    if (in->model_exchange)
        return refuse(in, fmi3Error, "fmi3DoStep is a co-simulation function; this instance is model exchange");
    REQUIRE(in, in->mode == MODE_STEP, "fmi3DoStep", "Step Mode");
    char msg[MESSAGE_SIZE];
    msg[0] = '\0';
    if (model_parameters_refused(&in->m, msg)) return refuse(in, fmi3Error, "%s", msg);
#ifndef MODEL_CLOCKED
    fmi3Status status = (fmi3Status)model_do_step(&in->m, t, h, msg);
    if (status != fmi3OK) {
        if (status == fmi3Discard) *terminateSimulation = fmi3True;
        return refuse(in, status, "%s", msg);
    }
#endif
    /* clocked: the outputs hold between the ticks of `sample`; the step only advances time */
    in->time = t + h;
    *lastSuccessfulTime = t + h;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                                const fmi3Int32 order[], fmi3Float64 value[], size_t nValues) {
    (void)vr, (void)order, (void)value, (void)nValues;
    return n ? refuse(c, fmi3Error, "output derivatives are not provided (maxOutputDerivativeOrder = 0)") : fmi3OK;
}

/* ---- FMU state: the model's state as bytes, plus the instance's mode, time and clock ---- */

static State *new_state(Instance *in) {
    size_t size = model_state_size(&in->m);
    State *s = malloc(sizeof(State) + sizeof(Header) + size);
    if (!s) return NULL;
    Header header = {in->mode, in->time, in->period, in->shift, in->clock_active, in->clock_updated,
                     in->model_exchange};
    s->size = sizeof(Header) + size;
    memcpy(s->bytes, &header, sizeof(Header));
    model_write_state(&in->m, s->bytes + sizeof(Header));
    return s;
}

static fmi3Status restore_state(Instance *in, const char *bytes, size_t size) {
    Header header;
    if (size < sizeof(Header)) return refuse(in, fmi3Error, "the FMU state is too short (%zu bytes)", size);
    memcpy(&header, bytes, sizeof(Header));
    if (header.model_exchange != in->model_exchange)
        return refuse(in, fmi3Error, "the FMU state is one of the other interface (co-simulation / model exchange)");
    if (header.mode > MODE_CONTINUOUS || model_read_state(&in->m, bytes + sizeof(Header), size - sizeof(Header)))
        return refuse(in, fmi3Error, "the FMU state (%zu bytes) is not one of this model", size);
    in->mode = header.mode;
    in->time = header.time;
    in->period = header.period;
    in->shift = header.shift;
    in->clock_active = header.clock_active;
    in->clock_updated = header.clock_updated;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    Instance *in = c;
    State *s = new_state(in);
    if (!s) return refuse(in, fmi3Error, "out of memory for an FMU state");
    free(*state);
    *state = s;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    if (!state) return refuse(c, fmi3Error, "fmi3SetFMUState got no state");
    return restore_state(c, ((State *)state)->bytes, ((State *)state)->size);
}

FMI3_Export fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    (void)c;
    if (state) {
        free(*state);
        *state = NULL;
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) {
    (void)c;
    *size = sizeof(size_t) + ((State *)state)->size;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[], size_t size) {
    State *s = state;
    if (size < sizeof(size_t) + s->size)
        return refuse(c, fmi3Error, "the buffer for the serialized state is too small (%zu bytes)", size);
    memcpy(bytes, &s->size, sizeof(size_t));
    memcpy(bytes + sizeof(size_t), s->bytes, s->size);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                               fmi3FMUState *state) {
    Instance *in = c;
    size_t stored;
    if (size < sizeof(size_t) || (memcpy(&stored, bytes, sizeof(size_t)), stored != size - sizeof(size_t)))
        return refuse(in, fmi3Error, "the serialized FMU state (%zu bytes) is not one of this model", size);
    /* check it by restoring it into a scratch copy of this instance */
    Instance scratch = *in;
    memset(&scratch.m, 0, sizeof(scratch.m));
    if (restore_state(&scratch, (const char *)bytes + sizeof(size_t), stored) != fmi3OK) return fmi3Error;
    model_release(&scratch.m);
    State *s = malloc(sizeof(State) + stored);
    if (!s) return refuse(in, fmi3Error, "out of memory for an FMU state");
    s->size = stored;
    memcpy(s->bytes, bytes + sizeof(size_t), stored);
    free(*state);
    *state = s;
    return fmi3OK;
}

/* ---- what the FMU does not provide: refused by name ---- */

FMI3_Export fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n) {
    (void)vr, (void)n;
    return refuse(c, fmi3Error, "variable dependencies are in the model description only "
                                "(providesPerElementDependencies = false)");
}

FMI3_Export fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent, size_t e1[],
                                                   fmi3ValueReference independents[], size_t e2[],
                                                   fmi3DependencyKind kinds[], size_t n) {
    (void)dependent, (void)e1, (void)independents, (void)e2, (void)kinds, (void)n;
    return refuse(c, fmi3Error, "variable dependencies are in the model description only "
                                "(providesPerElementDependencies = false)");
}

FMI3_Export fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                                    const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[],
                                                    size_t ns, fmi3Float64 r[], size_t nr) {
#ifdef MODEL_EXCHANGE
    Instance *in = c;
    if (!in->model_exchange)
        return refuse(in, fmi3Error, "directional derivatives are provided in model exchange only");
    if (ns != nk || nr != nu)
        return refuse(in, fmi3Error, "fmi3GetDirectionalDerivative: %zu seeds for %zu knowns, %zu sensitivities for "
                                     "%zu unknowns (the variables are scalars: they must be equal)", ns, nk, nr, nu);
    for (size_t j = 0; j < nk; j++)
        if (model_me_known_index(k[j]) < 0)
            return refuse(in, fmi3Error, "valueReference %u is no known of the Jacobian (a state or an input)", k[j]);
    for (size_t i = 0; i < nu; i++) {
        double row[N_KNOWNS], sum = 0.0;
        if (model_me_jacobian_row(&in->m, u[i], row))
            return refuse(in, fmi3Error, "valueReference %u is no unknown of the Jacobian (a derivative or an "
                                         "output)", u[i]);
        for (size_t j = 0; j < nk; j++) sum += row[model_me_known_index(k[j])] * s[j];
        r[i] = sum;
    }
    return fmi3OK;
#else
    (void)u, (void)nu, (void)k, (void)nk, (void)s, (void)ns, (void)r, (void)nr;
    return refuse(c, fmi3Error, "directional derivatives are not provided");
#endif
}

FMI3_Export fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                                const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[],
                                                size_t ns, fmi3Float64 r[], size_t nr) {
    (void)u, (void)nu, (void)k, (void)nk, (void)s, (void)ns, (void)r, (void)nr;
    return refuse(c, fmi3Error, "adjoint derivatives are not provided");
}

#ifdef MODEL_EXCHANGE
/* ---- model exchange (the model's model_me_* functions, as FMI 2.0 model exchange) ---- */

#define IN(mode) (1u << (mode))
#define AFTER_INIT (IN(MODE_EVENT) | IN(MODE_CONTINUOUS) | IN(MODE_TERMINATED))

/* fmi3OK when the instance is model exchange in one of the modes of `allowed` (a bit per Mode), else refused */
static fmi3Status me_allowed(Instance *in, unsigned allowed, const char *function) {
    if (!in->model_exchange)
        return refuse(in, fmi3Error, "%s is a model-exchange function; this instance is co-simulation", function);
    if (!(allowed & (1u << in->mode)))
        return refuse(in, fmi3Error, "%s is not allowed in %s", function, MODE_NAMES[in->mode]);
    return fmi3OK;
}

static fmi3Status me_checked(Instance *in) { /* parameters (tunable ones may change) and inputs */
    char msg[MESSAGE_SIZE], text[32];
    msg[0] = '\0';
    if (model_parameters_refused(&in->m, msg)) return refuse(in, fmi3Error, "%s", msg);
    if (model_me_non_finite_input(&in->m, msg)) {
        size_t used = strlen(msg);
        snprintf(msg + used, MESSAGE_SIZE - used, "; t = %s s refused", format_real(in->m.time, text, sizeof(text)));
        return refuse(in, fmi3Discard, "%s", msg);
    }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_EVENT), "fmi3EnterContinuousTimeMode");
    if (status == fmi3OK) in->mode = MODE_CONTINUOUS;
    return status;
}

FMI3_Export fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_CONTINUOUS), "fmi3CompletedIntegratorStep");
    if (status != fmi3OK) return status;
    /* a tau_cmd set since the last event made a delay-line entry whose time the importer does not know yet */
    *enterEventMode = in->m.pending_push ? fmi3True : fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_CONTINUOUS), "fmi3SetTime");
    if (status != fmi3OK) return status;
    if (!isfinite(time)) return refuse(in, fmi3Error, "fmi3SetTime got time = %g; it must be finite", time);
    in->m.time = in->time = time;
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_CONTINUOUS), "fmi3SetContinuousStates");
    if (status != fmi3OK) return status;
    if (nx != N_STATES)
        return refuse(in, fmi3Error, "fmi3SetContinuousStates got %zu states; the model has %d", nx, N_STATES);
    model_me_set_states(&in->m, x);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_INITIALIZATION) | AFTER_INIT, "fmi3GetContinuousStates");
    if (status != fmi3OK) return status;
    if (nx != N_STATES)
        return refuse(in, fmi3Error, "fmi3GetContinuousStates asked for %zu states; the model has %d", nx, N_STATES);
    model_me_get_states(&in->m, x);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_INITIALIZATION) | AFTER_INIT, "fmi3GetContinuousStateDerivatives");
    if (status != fmi3OK) return status;
    if (nx != N_STATES)
        return refuse(in, fmi3Error, "fmi3GetContinuousStateDerivatives asked for %zu derivatives; the model has %d",
                      nx, N_STATES);
    if ((status = me_checked(in)) != fmi3OK) return status;
    model_me_derivatives(&in->m, dx);
    for (size_t i = 0; i < nx; i++)
        if (!isfinite(dx[i])) {
            char text[32];
            return refuse(in, fmi3Error, "derivative %zu is %g at t = %s s", i, dx[i],
                          format_real(in->m.time, text, sizeof(text)));
        }
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    (void)z;
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_INITIALIZATION) | AFTER_INIT, "fmi3GetEventIndicators");
    if (status != fmi3OK) return status;
    if (nz != N_EVENT_INDICATORS)
        return refuse(in, fmi3Error, "fmi3GetEventIndicators asked for %zu indicators; the model has %d", nz,
                      N_EVENT_INDICATORS);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t nx) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_INSTANTIATED) | IN(MODE_INITIALIZATION) | AFTER_INIT,
                                   "fmi3GetNominalsOfContinuousStates");
    if (status != fmi3OK) return status;
    if (nx != N_STATES)
        return refuse(in, fmi3Error, "fmi3GetNominalsOfContinuousStates asked for %zu nominals; the model has %d", nx,
                      N_STATES);
    model_me_nominals(nominals);
    return fmi3OK;
}

FMI3_Export fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_INSTANTIATED) | IN(MODE_INITIALIZATION) | AFTER_INIT,
                                   "fmi3GetNumberOfContinuousStates");
    if (status == fmi3OK) *n = N_STATES;
    return status;
}

FMI3_Export fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    Instance *in = c;
    fmi3Status status = me_allowed(in, IN(MODE_INSTANTIATED) | IN(MODE_INITIALIZATION) | AFTER_INIT,
                                   "fmi3GetNumberOfEventIndicators");
    if (status == fmi3OK) *n = N_EVENT_INDICATORS;
    return status;
}
#else
/* model exchange and scheduled execution functions: this FMU is co-simulation only */
#define NOT_MODEL_EXCHANGE(Function, ...)                                                                     \
    FMI3_Export fmi3Status fmi3##Function(fmi3Instance c, __VA_ARGS__) {                                     \
        return refuse(c, fmi3Error, "fmi3" #Function " is a model-exchange function; this FMU is "           \
                                    "co-simulation only");                                                   \
    }
NOT_MODEL_EXCHANGE(SetTime, fmi3Float64 time)
NOT_MODEL_EXCHANGE(SetContinuousStates, const fmi3Float64 x[], size_t n)
NOT_MODEL_EXCHANGE(GetContinuousStateDerivatives, fmi3Float64 dx[], size_t n)
NOT_MODEL_EXCHANGE(GetEventIndicators, fmi3Float64 z[], size_t n)
NOT_MODEL_EXCHANGE(GetContinuousStates, fmi3Float64 x[], size_t n)
NOT_MODEL_EXCHANGE(GetNominalsOfContinuousStates, fmi3Float64 x[], size_t n)
NOT_MODEL_EXCHANGE(GetNumberOfEventIndicators, size_t *n)
NOT_MODEL_EXCHANGE(GetNumberOfContinuousStates, size_t *n)
NOT_MODEL_EXCHANGE(CompletedIntegratorStep, fmi3Boolean noSet, fmi3Boolean *enter, fmi3Boolean *terminate)

FMI3_Export fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    return refuse(c, fmi3Error, "fmi3EnterContinuousTimeMode is a model-exchange function; this FMU is "
                                "co-simulation only");
}
#endif

FMI3_Export fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clock, fmi3Float64 t) {
    (void)clock, (void)t;
    return refuse(c, fmi3Error, "fmi3ActivateModelPartition is a scheduled-execution function; this FMU is "
                                "co-simulation only");
}
