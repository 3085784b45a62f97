/* StatusFmu: a minimal FMI 2.0 co-simulation FMU in C for tests of how hosts handle fmi2Error and fmi2Fatal
   (pythonfmu cannot return fmi2Error). y = u; from step `fail_at` on, fmi2DoStep logs a message and returns
   `status_at_fail` (3 = fmi2Error, 4 = fmi2Fatal). An instance named "refuse" is not created (fmi2Instantiate
   logs why and returns NULL). Value references: u 0, y 1, fail_at 2, status_at_fail 3. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"  /* the FMI 2.0 standard headers vendored in fmu_src/native/common */

typedef struct {
    double u, y;
    int fail_at, status_at_fail, count;
    char name[128];
    const fmi2CallbackFunctions *cb;
} Instance;

#define EXPORT __attribute__((visibility("default")))

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    if (name && strcmp(name, "refuse") == 0) {
        /* hosts may show the message as written (arguments are not trusted): it is formatted here, with no '%' */
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", "StatusFmu: instance name refuse refused");
        return NULL;
    }
    Instance *in = calloc(1, sizeof(Instance));
    if (!in) return NULL;
    strncpy(in->name, name ? name : "", sizeof(in->name) - 1);
    in->cb = cb;
    in->fail_at = 3;
    in->status_at_fail = fmi2Error;
    return in;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd,
                                      fmi2Real t1) { return fmi2OK; }
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { ((Instance *)c)->y = ((Instance *)c)->u; return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = in->u; else if (vr[i] == 1) v[i] = in->y; else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) in->u = v[i]; else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2) v[i] = in->fail_at; else if (vr[i] == 3) v[i] = in->status_at_fail; else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2) in->fail_at = v[i]; else if (vr[i] == 3) in->status_at_fail = v[i]; else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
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
    if (in->count >= in->fail_at) {
        char text[300];  /* formatted here: a host may show the format as written (FMU arguments are not trusted) */
        snprintf(text, sizeof(text), "StatusFmu %s: deliberate status %d at step %d", in->name, in->status_at_fail,
                 in->count);
        for (char *p = text; *p; p++) if (*p == '%') *p = '?';
        in->cb->logger(in->cb->componentEnvironment, in->name, (fmi2Status)in->status_at_fail, "logStatusError",
                       text);
        return (fmi2Status)in->status_at_fail;
    }
    in->y = in->u;
    in->count++;
    return fmi2OK;
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Error; }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) { return fmi2Error; }
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Error; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { return fmi2Error; }
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Error; }
