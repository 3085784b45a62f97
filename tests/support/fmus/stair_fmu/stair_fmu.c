/* StairFmu: a Reference-FMUs-like FMI 2.0 co-simulation FMU in C for tests of terminate requests and discarded
   steps. counter (Integer output) counts the steps taken; y = u held over each step (no direct feedthrough).
   A step that reaches or would pass `stop_time` advances to stop_time (counted, y = u), then returns fmi2Discard with
   fmi2Terminated = true and fmi2LastSuccessfulTime = stop_time (the model's normal end, like the Reference-FMUs'
   Stair); the values at stop_time can still be read. From step
   `discard_from` on, a step longer than `max_step` returns fmi2Discard without asking to terminate (state
   unchanged: it can be retried in smaller steps). The state can be saved and restored.
   no_set_prior (Real output) is the noSetFMUStatePriorToCurrentPoint of the last fmi2DoStep call.
   Value references: u 0, y 1, stop_time 2, max_step 3, no_set_prior 4 (Real); counter 0, discard_from 1 (Integer). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"  /* the FMI 2.0 standard headers vendored in fmu_src/native/common */

typedef struct {
    double u, y, time, stop_time, max_step, no_set_prior;
    int counter, discard_from, terminated;
} State;

typedef struct {
    State s;
    char name[128];
    const fmi2CallbackFunctions *cb;
} Instance;

#define EXPORT __attribute__((visibility("default")))

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Instance *in = calloc(1, sizeof(Instance));
    if (!in) return NULL;
    strncpy(in->name, name ? name : "", sizeof(in->name) - 1);
    in->cb = cb;
    in->s.stop_time = 1e300;
    in->s.max_step = 1e300;
    in->s.discard_from = 1000000000;
    in->s.no_set_prior = -1;
    return in;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd,
                                      fmi2Real t1) { ((Instance *)c)->s.time = t0; return fmi2OK; }
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { ((Instance *)c)->s.y = ((Instance *)c)->s.u; return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    State *s = &((Instance *)c)->s;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case 0: v[i] = s->u; break;
            case 1: v[i] = s->y; break;
            case 2: v[i] = s->stop_time; break;
            case 3: v[i] = s->max_step; break;
            case 4: v[i] = s->no_set_prior; break;
            default: return fmi2Error;
        }
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    State *s = &((Instance *)c)->s;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
            case 0: s->u = v[i]; break;
            case 2: s->stop_time = v[i]; break;
            case 3: s->max_step = v[i]; break;
            default: return fmi2Error;
        }
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    State *s = &((Instance *)c)->s;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = s->counter; else if (vr[i] == 1) v[i] = s->discard_from; else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    State *s = &((Instance *)c)->s;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 1) s->discard_from = v[i]; else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    State *copy = *state ? *state : malloc(sizeof(State));
    if (!copy) return fmi2Error;
    *copy = ((Instance *)c)->s;
    *state = copy;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { ((Instance *)c)->s = *(State *)state; return fmi2OK; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { free(*state); *state = NULL; return fmi2OK; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
                                               const fmi2ValueReference b[], size_t nb, const fmi2Real dv[],
                                               fmi2Real df[]) { return fmi2Error; }
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior) {
    Instance *in = c;
    State *s = &in->s;
    s->no_set_prior = no_set_prior;
    if (s->counter >= s->discard_from && h > s->max_step) {
        char text[300];  /* formatted here: hosts may show a message's format as written */
        snprintf(text, sizeof(text), "StairFmu %s: step %g s is longer than max_step %g s", in->name, h, s->max_step);
        in->cb->logger(in->cb->componentEnvironment, in->name, fmi2Discard, "logStatusDiscard", text);
        return fmi2Discard;
    }
    if (t + h >= s->stop_time - 1e-9) { /* reaching stop_time is the end: this last step still counts */
        s->y = s->u;
        s->counter++;
        s->time = s->stop_time;
        s->terminated = 1;
        char text[300];  /* formatted here: hosts may show a message's format as written */
        snprintf(text, sizeof(text), "StairFmu %s: reached stop_time %g s", in->name, s->stop_time);
        in->cb->logger(in->cb->componentEnvironment, in->name, fmi2Discard, "logStatusDiscard", text);
        return fmi2Discard;
    }
    s->y = s->u;
    s->counter++;
    s->time = t + h;
    return fmi2OK;
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    if (k != 2) return fmi2Discard; /* fmi2LastSuccessfulTime */
    *v = ((Instance *)c)->s.time;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    if (k != 3) return fmi2Discard; /* fmi2Terminated */
    *v = ((Instance *)c)->s.terminated;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { return fmi2Discard; }
