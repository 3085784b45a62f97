/* EndFmu: an FMI 2.0 co-simulation FMU in C for tests of the end of a run. y (Real output) = the time reached;
   the run is healthy until `fail_at` [s] (a step ending after it returns fmi2Error). `end_mode` (Integer
   parameter) picks what the end does: 0 returns, 1 dereferences NULL in fmi2Terminate (SIGSEGV), 2 sleeps forever
   in fmi2Terminate, 3 SIGSEGV in fmi2FreeInstance, 4 sleeps forever in fmi2FreeInstance, 5 sleeps forever in the
   fmi2DoStep that would pass fail_at (instead of returning fmi2Error).
   Value references: y 0, fail_at 1 (Real); end_mode 0 (Integer). */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"  /* the FMI 2.0 standard headers vendored in fmu_src/native/common */

typedef struct { double time, fail_at; int end_mode; } Instance;

#define EXPORT __attribute__((visibility("default")))

static void misbehave(int mode) {
    volatile int *nowhere = NULL;
    if (mode == 1 || mode == 3) *nowhere = 1;
    if (mode == 2 || mode == 4) for (;;) sleep(1000);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) { return fmi2OK; }
EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Instance *in = calloc(1, sizeof(Instance));
    if (in) in->fail_at = 1e300;
    return in;
}
EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *in = c;
    if (in->end_mode == 3 || in->end_mode == 4) misbehave(in->end_mode);
    free(c);
}
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd,
                                      fmi2Real t1) { ((Instance *)c)->time = t0; return fmi2OK; }
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *in = c;
    if (in->end_mode == 1 || in->end_mode == 2) misbehave(in->end_mode);
    return fmi2OK;
}
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *in = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = in->time; else if (vr[i] == 1) v[i] = in->fail_at; else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] == 1) ((Instance *)c)->fail_at = v[i]; else return fmi2Error; }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] == 0) v[i] = ((Instance *)c)->end_mode; else return fmi2Error; }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] == 0) ((Instance *)c)->end_mode = v[i]; else return fmi2Error; }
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
    if (t + h > in->fail_at + 1e-12) {
        if (in->end_mode == 5) for (;;) sleep(1000);
        return fmi2Error;
    }
    in->time = t + h;
    return fmi2OK;
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { return fmi2Discard; }
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { return fmi2Discard; }
