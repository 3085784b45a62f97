/* FMI 2.0 entry points shared by the project's native FMUs: co-simulation, and model exchange for a model whose
   config.h defines MODEL_EXCHANGE. The model's own equations and variables are in its model.c / config.h (see
   model.h); everything here is plumbing: instances, modes, logging, get/set by value reference, and FMU states as
   byte copies of the model's state. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

/* MODE_STEPPING: co-simulation after initialization; MODE_EVENT and MODE_CONTINUOUS: model exchange's event and
   continuous-time modes */
typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEPPING, MODE_TERMINATED, MODE_EVENT,
               MODE_CONTINUOUS } Mode;

typedef struct {
    char *name;
    fmi2CallbackFunctions cb;
    int logging;
    fmi2Type type; /* fmi2CoSimulation or fmi2ModelExchange */
    Mode mode;
    int terminate_requested; /* set with a Discard: the FMU asks the host to end the run (fmi2Terminated) */
    ModelData m;
} Instance;

typedef struct {
    size_t size;
    char bytes[];
} State;

static void log_message(Instance *in, fmi2Status status, const char *text) {
    static const char *categories[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                       "logStatusFatal", "logAll"};
    char escaped[2 * MESSAGE_SIZE + 256], *out = escaped;
    /* hosts treat the message as a printf format (some never format it): write it with no conversion in it */
    for (const char *c = text; *c && out < escaped + sizeof(escaped) - 2; c++) {
        *out++ = *c;
        if (*c == '%') *out++ = '%';
    }
    *out = '\0';
    if (in->cb.logger) in->cb.logger(in->cb.componentEnvironment, in->name, status, categories[status], escaped);
}

static fmi2Status refuse(Instance *in, fmi2Status status, const char *fmt, ...) {
    char text[2 * MESSAGE_SIZE];
    int used = snprintf(text, sizeof(text), "%s: ", in->name);
    va_list args;
    va_start(args, fmt);
    vsnprintf(text + used, sizeof(text) - used, fmt, args);
    va_end(args);
    log_message(in, status, text);
    return status;
}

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

FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                                           const fmi2String categories[]) {
    (void)n, (void)categories;
    ((Instance *)c)->logging = loggingOn;
    return fmi2OK;
}

FMI2_Export fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                          const fmi2CallbackFunctions *cb, fmi2Boolean visible,
                                          fmi2Boolean loggingOn) {
    (void)resources, (void)visible;
    if (!cb || !cb->logger) return NULL;
    const char *instance_name = name ? name : "";
#ifdef MODEL_EXCHANGE
    int supported = type == fmi2CoSimulation || type == fmi2ModelExchange;
    const char *unsupported = MODEL_IDENTIFIER ": the fmi2Type is neither co-simulation nor model exchange";
#else
    int supported = type == fmi2CoSimulation;
    const char *unsupported = MODEL_IDENTIFIER ": only co-simulation is supported";
#endif
    if (!supported || !guid || strcmp(guid, MODEL_GUID) != 0) {
        cb->logger(cb->componentEnvironment, instance_name, fmi2Error, "logStatusError",
                   !supported ? unsupported
                              : MODEL_IDENTIFIER ": the GUID is not the one of this FMU's model description");
        return NULL;
    }
    Instance *in = calloc(1, sizeof(Instance));
    if (!in || !(in->name = malloc(strlen(instance_name) + 1))) {
        free(in);
        return NULL;
    }
    strcpy(in->name, instance_name);
    in->cb = *cb;
    in->logging = loggingOn;
    in->type = type;
    in->mode = MODE_INSTANTIATED;
    model_set_start_values(&in->m);
    return in;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    Instance *in = c;
    if (!in) return;
    model_release(&in->m);
    free(in->name);
    free(in);
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)c, (void)toleranceDefined, (void)tolerance, (void)startTime, (void)stopTimeDefined, (void)stopTime;
#ifdef MODEL_EXCHANGE
    ((Instance *)c)->m.time = startTime;
#endif
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((Instance *)c)->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *in = c;
    char msg[MESSAGE_SIZE];
    msg[0] = '\0';
    if (model_parameters_refused(&in->m, msg)) return refuse(in, fmi2Error, "%s", msg);
    if (model_exit_initialization(&in->m, msg) != fmi2OK) return refuse(in, fmi2Error, "%s", msg);
#ifdef MODEL_EXCHANGE
    if (in->type == fmi2ModelExchange) {
        if (model_me_exit_initialization(&in->m, msg) != fmi2OK) return refuse(in, fmi2Error, "%s", msg);
        in->mode = MODE_EVENT; /* FMI 2.0: model exchange leaves initialization in event mode */
        in->terminate_requested = 0;
        return fmi2OK;
    }
#endif
    in->mode = MODE_STEPPING;
    in->terminate_requested = 0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) {
    ((Instance *)c)->mode = MODE_TERMINATED;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = c;
    model_release(&in->m);
    memset(&in->m, 0, sizeof(in->m));
    model_set_start_values(&in->m);
    in->mode = MODE_INSTANTIATED;
    in->terminate_requested = 0;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++)
        if (model_get_real(&in->m, vr[i], &value[i]) != fmi2OK)
            return refuse(in, fmi2Error, "valueReference %u is not a Real variable", vr[i]);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Real value[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++) {
        fmi2Status status = model_set_real(&in->m, vr[i], value[i]);
        if (status == fmi2Fatal) return refuse(in, fmi2Fatal, "out of memory for the delay line");
        if (status != fmi2OK)
            return refuse(in, fmi2Error, "valueReference %u is not a Real input or parameter", vr[i]);
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Integer value[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++)
        if (model_get_integer(&in->m, vr[i], &value[i]) != fmi2OK)
            return refuse(in, fmi2Error, "valueReference %u is not an Integer variable", vr[i]);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer value[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++)
        if (model_set_integer(&in->m, vr[i], value[i]) != fmi2OK)
            return refuse(in, fmi2Error, "valueReference %u is not an Integer parameter", vr[i]);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Boolean value[]) {
    (void)value;
    return n ? refuse(c, fmi2Error, "valueReference %u is not a Boolean variable", vr[0]) : fmi2OK;
}

FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Boolean value[]) {
    (void)value;
    return n ? refuse(c, fmi2Error, "valueReference %u is not a Boolean variable", vr[0]) : fmi2OK;
}

FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     fmi2String value[]) {
    (void)value;
    return n ? refuse(c, fmi2Error, "valueReference %u is not a String variable", vr[0]) : fmi2OK;
}

FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                     const fmi2String value[]) {
    (void)value;
    return n ? refuse(c, fmi2Error, "valueReference %u is not a String variable", vr[0]) : fmi2OK;
}

/* ---- FMU state: the model's state as bytes, plus the instance's mode ---- */

static State *new_state(Instance *in) {
    size_t size = model_state_size(&in->m);
    State *s = malloc(sizeof(State) + sizeof(Mode) + size);
    if (!s) return NULL;
    s->size = sizeof(Mode) + size;
    memcpy(s->bytes, &in->mode, sizeof(Mode));
    model_write_state(&in->m, s->bytes + sizeof(Mode));
    return s;
}

static fmi2Status restore_state(Instance *in, const char *bytes, size_t size) {
    Mode mode;
    if (size < sizeof(Mode)) return refuse(in, fmi2Error, "the FMU state is too short (%zu bytes)", size);
    memcpy(&mode, bytes, sizeof(Mode));
    int foreign = in->type == fmi2CoSimulation ? mode > MODE_TERMINATED : mode == MODE_STEPPING || mode > MODE_CONTINUOUS;
    if (foreign) return refuse(in, fmi2Error, "the FMU state is one of the other interface (co-simulation / model exchange)");
    if (model_read_state(&in->m, bytes + sizeof(Mode), size - sizeof(Mode)))
        return refuse(in, fmi2Error, "the FMU state (%zu bytes) is not one of this model", size);
    in->mode = mode;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *in = c;
    State *s = new_state(in);
    if (!s) return refuse(in, fmi2Error, "out of memory for an FMU state");
    free(*state);
    *state = s;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    if (!state) return refuse(c, fmi2Error, "fmi2SetFMUstate got no state");
    return restore_state(c, ((State *)state)->bytes, ((State *)state)->size);
}

FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    if (state) {
        free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)c;
    *size = sizeof(size_t) + ((State *)state)->size;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    State *s = state;
    if (size < sizeof(size_t) + s->size)
        return refuse(c, fmi2Error, "the buffer for the serialized state is too small (%zu bytes)", size);
    memcpy(bytes, &s->size, sizeof(size_t));
    memcpy(bytes + sizeof(size_t), s->bytes, s->size);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                               fmi2FMUstate *state) {
    Instance *in = c;
    size_t stored;
    if (size < sizeof(size_t) || (memcpy(&stored, bytes, sizeof(size_t)), stored != size - sizeof(size_t)))
        return refuse(in, fmi2Error, "the serialized FMU state (%zu bytes) is not one of this model", size);
    /* check it by restoring it into a scratch copy of this instance */
    Instance scratch = *in;
    memset(&scratch.m, 0, sizeof(scratch.m));
    if (restore_state(&scratch, bytes + sizeof(size_t), stored) != fmi2OK) return fmi2Error;
    model_release(&scratch.m);
    State *s = malloc(sizeof(State) + stored);
    if (!s) return refuse(in, fmi2Error, "out of memory for an FMU state");
    s->size = stored;
    memcpy(s->bytes, bytes + sizeof(size_t), stored);
    free(*state);
    *state = s;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                                    size_t nUnknown, const fmi2ValueReference vKnown[],
                                                    size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
#ifdef MODEL_EXCHANGE
    Instance *in = c;
    if (in->type != fmi2ModelExchange)
        return refuse(in, fmi2Error, "directional derivatives are provided in model exchange only");
    for (size_t j = 0; j < nKnown; j++)
        if (model_me_known_index(vKnown[j]) < 0)
            return refuse(in, fmi2Error, "valueReference %u is no known of the Jacobian (a state or an input)",
                          vKnown[j]);
    for (size_t i = 0; i < nUnknown; i++) {
        double row[N_KNOWNS], sum = 0.0;
        if (model_me_jacobian_row(&in->m, vUnknown[i], row))
            return refuse(in, fmi2Error, "valueReference %u is no unknown of the Jacobian (a derivative or an "
                          "output)", vUnknown[i]);
        for (size_t j = 0; j < nKnown; j++) sum += row[model_me_known_index(vKnown[j])] * dvKnown[j];
        dvUnknown[i] = sum;
    }
    return fmi2OK;
#else
    (void)vUnknown, (void)nUnknown, (void)vKnown, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return refuse(c, fmi2Error, "directional derivatives are not provided");
#endif
}

/* ---- co-simulation ---- */

FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                   const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)order, (void)value;
    return n ? refuse(c, fmi2Error, "input derivatives are not used (canInterpolateInputs = false)")
             : fmi2OK;
}

FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                    const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)order, (void)value;
    return n ? refuse(c, fmi2Error, "output derivatives are not provided") : fmi2OK;
}

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *in = c;
    char msg[MESSAGE_SIZE]; /* no initializer: `= ""` zero-fills all 1 KiB on every step; the terminator is enough */
    msg[0] = '\0';
    if (in->type != fmi2CoSimulation)
        return refuse(in, fmi2Error, "fmi2DoStep is a co-simulation function; this instance is model exchange");
    if (in->mode != MODE_STEPPING)
        return refuse(in, fmi2Error, "fmi2DoStep is allowed only after initialization");
    if (model_parameters_refused(&in->m, msg)) return refuse(in, fmi2Error, "%s", msg);
    fmi2Status status = model_do_step(&in->m, t, h, msg);
    if (status == fmi2OK) return fmi2OK;
    if (status == fmi2Discard) in->terminate_requested = 1;
    return refuse(in, status, "%s", msg);
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s, (void)value;
    return refuse(c, fmi2Discard, "fmi2GetStatus is not provided (doStep never returns fmi2Pending)");
}

FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)s, (void)value;
    return refuse(c, fmi2Discard, "fmi2GetRealStatus is not provided");
}

FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s, (void)value;
    return refuse(c, fmi2Discard, "fmi2GetIntegerStatus is not provided");
}

FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *in = c;
    if (s != fmi2Terminated) return refuse(in, fmi2Discard, "only fmi2Terminated is provided");
    *value = in->terminate_requested ? fmi2True : fmi2False;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s, (void)value;
    return refuse(c, fmi2Discard, "fmi2GetStringStatus is not provided");
}

#ifdef MODEL_EXCHANGE
/* ---- model exchange ---- */

/* fmi2OK when the instance is model exchange in one of the modes of `allowed` (a bit per Mode), else refused */
static fmi2Status me_allowed(Instance *in, unsigned allowed, const char *function) {
    if (in->type != fmi2ModelExchange)
        return refuse(in, fmi2Error, "%s is a model-exchange function; this instance is co-simulation", function);
    if (!(allowed & (1u << in->mode))) {
        static const char *names[] = {"instantiated", "initialization", "stepping", "terminated", "event",
                                      "continuous-time"};
        return refuse(in, fmi2Error, "%s is not allowed in %s mode", function, names[in->mode]);
    }
    return fmi2OK;
}

#define IN(mode) (1u << (mode))
#define AFTER_INIT (IN(MODE_EVENT) | IN(MODE_CONTINUOUS) | IN(MODE_TERMINATED))

static fmi2Status me_checked(Instance *in) { /* parameters (tunable ones may change) and inputs */
    char msg[MESSAGE_SIZE], text[32];
    msg[0] = '\0';
    if (model_parameters_refused(&in->m, msg)) return refuse(in, fmi2Error, "%s", msg);
    if (model_me_non_finite_input(&in->m, msg)) {
        size_t used = strlen(msg);
        snprintf(msg + used, MESSAGE_SIZE - used, "; t = %s s refused", format_real(in->m.time, text, sizeof(text)));
        in->terminate_requested = 1;
        return refuse(in, fmi2Discard, "%s", msg);
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterEventMode(fmi2Component c) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_CONTINUOUS) | IN(MODE_EVENT), "fmi2EnterEventMode");
    if (status == fmi2OK) in->mode = MODE_EVENT;
    return status;
}

FMI2_Export fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_EVENT), "fmi2NewDiscreteStates");
    if (status != fmi2OK) return status;
    if ((status = me_checked(in)) != fmi2OK) {
        info->terminateSimulation = status == fmi2Discard;
        return status;
    }
    double next = 0.0;
    info->nextEventTimeDefined = model_me_event(&in->m, &next) ? fmi2True : fmi2False;
    info->nextEventTime = info->nextEventTimeDefined ? next : 0.0;
    info->newDiscreteStatesNeeded = fmi2False; /* one pass handles every event of this model */
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False; /* no event resets a state */
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_EVENT), "fmi2EnterContinuousTimeMode");
    if (status == fmi2OK) in->mode = MODE_CONTINUOUS;
    return status;
}

FMI2_Export fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                   fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_CONTINUOUS), "fmi2CompletedIntegratorStep");
    if (status != fmi2OK) return status;
    /* a tau_cmd set since the last event made a delay-line entry whose time the importer does not know yet */
    *enterEventMode = in->m.pending_push ? fmi2True : fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_INSTANTIATED) | IN(MODE_INITIALIZATION) | IN(MODE_EVENT) |
                                   IN(MODE_CONTINUOUS), "fmi2SetTime");
    if (status != fmi2OK) return status;
    if (!isfinite(time)) return refuse(in, fmi2Error, "fmi2SetTime got time = %g; it must be finite", time);
    in->m.time = time;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_CONTINUOUS), "fmi2SetContinuousStates");
    if (status != fmi2OK) return status;
    if (nx != N_STATES) return refuse(in, fmi2Error, "fmi2SetContinuousStates got %zu states; the model has %d", nx,
                                      N_STATES);
    model_me_set_states(&in->m, x);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_INITIALIZATION) | AFTER_INIT, "fmi2GetContinuousStates");
    if (status != fmi2OK) return status;
    if (nx != N_STATES) return refuse(in, fmi2Error, "fmi2GetContinuousStates asked for %zu states; the model has "
                                      "%d", nx, N_STATES);
    model_me_get_states(&in->m, x);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_INITIALIZATION) | AFTER_INIT, "fmi2GetDerivatives");
    if (status != fmi2OK) return status;
    if (nx != N_STATES) return refuse(in, fmi2Error, "fmi2GetDerivatives asked for %zu derivatives; the model has "
                                      "%d", nx, N_STATES);
    if ((status = me_checked(in)) != fmi2OK) return status;
    model_me_derivatives(&in->m, derivatives);
    for (size_t i = 0; i < nx; i++)
        if (!isfinite(derivatives[i])) {
            char text[32];
            return refuse(in, fmi2Error, "derivative %zu is %g at t = %s s", i, derivatives[i],
                          format_real(in->m.time, text, sizeof(text)));
        }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_INITIALIZATION) | AFTER_INIT, "fmi2GetEventIndicators");
    if (status != fmi2OK) return status;
    if (ni != N_EVENT_INDICATORS)
        return refuse(in, fmi2Error, "fmi2GetEventIndicators asked for %zu indicators; the model has %d", ni,
                      N_EVENT_INDICATORS);
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    Instance *in = c;
    fmi2Status status = me_allowed(in, IN(MODE_INSTANTIATED) | IN(MODE_INITIALIZATION) | AFTER_INIT,
                                   "fmi2GetNominalsOfContinuousStates");
    if (status != fmi2OK) return status;
    if (nx != N_STATES) return refuse(in, fmi2Error, "fmi2GetNominalsOfContinuousStates asked for %zu nominals; the "
                                      "model has %d", nx, N_STATES);
    model_me_nominals(x_nominal);
    return fmi2OK;
}
#endif
