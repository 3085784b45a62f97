/* FMI 2.0 co-simulation entry points shared by the project's native FMUs. The model's own equations and
   variables are in its model.c / config.h (see model.h); everything here is plumbing: instances, modes, logging,
   get/set by value reference, and FMU states as byte copies of the model's state. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEPPING, MODE_TERMINATED } Mode;

typedef struct {
    char *name;
    fmi2CallbackFunctions cb;
    int logging;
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
    if (type != fmi2CoSimulation || !guid || strcmp(guid, MODEL_GUID) != 0) {
        cb->logger(cb->componentEnvironment, instance_name, fmi2Error, "logStatusError",
                   type != fmi2CoSimulation ? MODEL_IDENTIFIER ": only co-simulation is supported"
                                            : MODEL_IDENTIFIER ": the GUID is not the one of this FMU's model "
                                              "description");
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
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((Instance *)c)->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *in = c;
    char msg[MESSAGE_SIZE] = "";
    if (model_check_parameters(&in->m, msg)) return refuse(in, fmi2Error, "%s", msg);
    if (model_exit_initialization(&in->m, msg) != fmi2OK) return refuse(in, fmi2Error, "%s", msg);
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
    for (size_t i = 0; i < n; i++)
        if (model_set_real(&in->m, vr[i], value[i]) != fmi2OK)
            return refuse(in, fmi2Error, "valueReference %u is not a Real input or parameter", vr[i]);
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
    if (mode > MODE_TERMINATED || model_read_state(&in->m, bytes + sizeof(Mode), size - sizeof(Mode)))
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
    (void)vUnknown, (void)nUnknown, (void)vKnown, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return refuse(c, fmi2Error, "directional derivatives are not provided");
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
    char msg[MESSAGE_SIZE] = "";
    if (in->mode != MODE_STEPPING)
        return refuse(in, fmi2Error, "fmi2DoStep is allowed only after initialization");
    if (model_check_parameters(&in->m, msg)) return refuse(in, fmi2Error, "%s", msg);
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
