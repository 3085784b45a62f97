/* A tiny FMI 3.0 model-exchange host for tests (the FMI 3.0 port of tests/models/me_host/fmi2_me_host.c), compiled
 * for linux64 (gcc) and win64 (mingw, run under wine) from this one file: the shared fixed-step RK4 of the master's contract (n = ceil(d / rk4_step - 1e-9) equal substeps
 * between stop times; a time event within 1e-9*h of a communication point taken at it; inputs set at
 * communication points followed by an event there).
 *
 * usage: fmi3_me_host LIBRARY TOKEN SCRIPT OUTPUT RK4_STEP
 * SCRIPT as tests/support/native_host/fmi2_host.c's (parameters, input and output value references, h, nsteps,
 * rows of inputs). Communication points t_k+1 = t_k + h. Halfway the host gets the FMU state, serializes it,
 * deserializes it and sets it back. OUTPUT: the outputs at t = 0 and after each step (float64). Exit 0 ok, 1 an
 * FMI call failed, 2 bad use. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *library, const char *name) { return (void *)GetProcAddress((HMODULE)library, name); }
#else
#include <dlfcn.h>
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *library, const char *name) { return dlsym(library, name); }
#endif

#define NX 4

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env; (void)category;
    fprintf(stderr, "[status %d] %s\n", (int)status, message);
}

static FILE *script;
static double next_value(void) {
    double value;
    if (fread(&value, sizeof value, 1, script) != 1) { fprintf(stderr, "script ends early\n"); exit(2); }
    return value;
}

#define LOAD(name) name = (name##TYPE *)symbol(library, #name); \
    if (!name) { fprintf(stderr, "%s not exported\n", #name); return 2; }
#define CHECK(call) if ((call) > fmi3Warning) { fprintf(stderr, "%s failed at t = %g\n", #call, t); return 1; }

static fmi3SetTimeTYPE *fmi3SetTime;
static fmi3SetContinuousStatesTYPE *fmi3SetContinuousStates;
static fmi3GetContinuousStateDerivativesTYPE *fmi3GetContinuousStateDerivatives;
static fmi3EnterEventModeTYPE *fmi3EnterEventMode;
static fmi3UpdateDiscreteStatesTYPE *fmi3UpdateDiscreteStates;
static fmi3EnterContinuousTimeModeTYPE *fmi3EnterContinuousTimeMode;
static fmi3Instance c;
static double t;

/* dx = f(time, x) */
static int f(double time, const double x[NX], double dx[NX]) {
    CHECK(fmi3SetTime(c, time))
    CHECK(fmi3SetContinuousStates(c, x, NX))
    CHECK(fmi3GetContinuousStateDerivatives(c, dx, NX))
    return 0;
}

static int rk4(double t0, double x[NX], double span, double rk4_step) {
    double n = ceil(span / rk4_step - 1e-9), k1[NX], k2[NX], k3[NX], k4[NX], s[NX];
    if (n < 1.0) n = 1.0;
    double h = span / n, h2 = 0.5 * h, h6 = h / 6.0;
    for (double i = 0.0; i < n; i += 1.0) {
        double ti = t0 + i * h;
        if (f(ti, x, k1)) return 1;
        for (int j = 0; j < NX; j++) s[j] = x[j] + h2 * k1[j];
        if (f(ti + h2, s, k2)) return 1;
        for (int j = 0; j < NX; j++) s[j] = x[j] + h2 * k2[j];
        if (f(ti + h2, s, k3)) return 1;
        for (int j = 0; j < NX; j++) s[j] = x[j] + h * k3[j];
        if (f(ti + h, s, k4)) return 1;
        for (int j = 0; j < NX; j++) x[j] = x[j] + h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    return 0;
}

/* what fmi3UpdateDiscreteStates said last */
typedef struct {
    fmi3Boolean needed, terminate, nominals_changed, values_changed, nextEventTimeDefined;
    fmi3Float64 nextEventTime;
} EventInfo;

/* in Event Mode: one fmi3UpdateDiscreteStates pass (the plant converges in one), then Continuous-Time Mode */
static int event(EventInfo *info) {
    CHECK(fmi3UpdateDiscreteStates(c, &info->needed, &info->terminate, &info->nominals_changed,
                                   &info->values_changed, &info->nextEventTimeDefined, &info->nextEventTime))
    if (info->needed || info->values_changed || info->terminate) {
        fprintf(stderr, "the event at t = %g asked for another pass or to terminate\n", t);
        return 1;
    }
    CHECK(fmi3EnterContinuousTimeMode(c))
    return 0;
}

int main(int argc, char **argv) {
    if (argc != 6) { fprintf(stderr, "usage: fmi3_me_host LIBRARY TOKEN SCRIPT OUTPUT RK4_STEP\n"); return 2; }
    void *library = open_library(argv[1]);
    if (!library) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    fmi3InstantiateModelExchangeTYPE *fmi3InstantiateModelExchange;
    fmi3EnterInitializationModeTYPE *fmi3EnterInitializationMode;
    fmi3ExitInitializationModeTYPE *fmi3ExitInitializationMode; fmi3SetFloat64TYPE *fmi3SetFloat64;
    fmi3SetInt32TYPE *fmi3SetInt32; fmi3GetFloat64TYPE *fmi3GetFloat64; fmi3TerminateTYPE *fmi3Terminate;
    fmi3FreeInstanceTYPE *fmi3FreeInstance; fmi3GetContinuousStatesTYPE *fmi3GetContinuousStates;
    fmi3CompletedIntegratorStepTYPE *fmi3CompletedIntegratorStep; fmi3GetFMUStateTYPE *fmi3GetFMUState;
    fmi3SetFMUStateTYPE *fmi3SetFMUState; fmi3FreeFMUStateTYPE *fmi3FreeFMUState;
    fmi3SerializedFMUStateSizeTYPE *fmi3SerializedFMUStateSize; fmi3SerializeFMUStateTYPE *fmi3SerializeFMUState;
    fmi3DeserializeFMUStateTYPE *fmi3DeserializeFMUState;
    LOAD(fmi3InstantiateModelExchange) LOAD(fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationMode) LOAD(fmi3SetFloat64) LOAD(fmi3SetInt32) LOAD(fmi3GetFloat64) LOAD(fmi3Terminate)
    LOAD(fmi3FreeInstance) LOAD(fmi3SetTime) LOAD(fmi3SetContinuousStates) LOAD(fmi3GetContinuousStates)
    LOAD(fmi3GetContinuousStateDerivatives) LOAD(fmi3EnterEventMode) LOAD(fmi3UpdateDiscreteStates)
    LOAD(fmi3EnterContinuousTimeMode) LOAD(fmi3CompletedIntegratorStep) LOAD(fmi3GetFMUState)
    LOAD(fmi3SetFMUState) LOAD(fmi3FreeFMUState) LOAD(fmi3SerializedFMUStateSize) LOAD(fmi3SerializeFMUState)
    LOAD(fmi3DeserializeFMUState)
    script = fopen(argv[3], "rb");
    FILE *output = fopen(argv[4], "wb");
    double rk4_step = strtod(argv[5], NULL);
    if (!script || !output || !(rk4_step > 0.0)) { fprintf(stderr, "bad script, output or RK4_STEP\n"); return 2; }
    c = fmi3InstantiateModelExchange("me_host", argv[2], "", fmi3False, fmi3True, NULL, logger);
    if (!c) { fprintf(stderr, "fmi3InstantiateModelExchange failed\n"); return 1; }
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0))
    int nparams = (int)next_value();
    for (int i = 0; i < nparams; i++) {
        int kind = (int)next_value();
        fmi3ValueReference vr = (fmi3ValueReference)next_value();
        double value = next_value();
        fmi3Int32 integer = (fmi3Int32)value;
        CHECK(kind == 0 ? fmi3SetFloat64(c, &vr, 1, &value, 1) : fmi3SetInt32(c, &vr, 1, &integer, 1))
    }
    CHECK(fmi3ExitInitializationMode(c)) /* FMI 3.0 model exchange: into Event Mode */
    EventInfo info;
    if (event(&info)) return 1;
    size_t nin = (size_t)next_value(), nout;
    fmi3ValueReference in[64], out[64];
    double inputs[64], outputs[64], x[NX];
    if (nin > 64) return 2;
    for (size_t i = 0; i < nin; i++) in[i] = (fmi3ValueReference)next_value();
    nout = (size_t)next_value();
    if (nout > 64) return 2;
    for (size_t i = 0; i < nout; i++) out[i] = (fmi3ValueReference)next_value();
    double h = next_value();
    long nsteps = (long)next_value();
    CHECK(fmi3GetContinuousStates(c, x, NX))
    CHECK(fmi3GetFloat64(c, out, nout, outputs, nout))
    fwrite(outputs, sizeof(double), nout, output);
    for (long k = 0; k < nsteps; k++) {
        for (size_t i = 0; i < nin; i++) inputs[i] = next_value();
        CHECK(fmi3SetFloat64(c, in, nin, inputs, nin))
        CHECK(fmi3EnterEventMode(c)) /* the inputs' change is an event: the FMU reports its next time event */
        if (event(&info)) return 1;
        double t_end = t + h;
        for (;;) {
            int timed = info.nextEventTimeDefined;
            double stop = timed && info.nextEventTime < t_end - 1e-9 * h ? info.nextEventTime : t_end;
            if (rk4(t, x, stop - t, rk4_step)) return 1;
            fmi3Boolean enter = fmi3False, terminate = fmi3False;
            CHECK(fmi3SetTime(c, stop))
            CHECK(fmi3SetContinuousStates(c, x, NX))
            CHECK(fmi3CompletedIntegratorStep(c, fmi3True, &enter, &terminate))
            t = stop;
            if (enter || (timed && info.nextEventTime <= t + 1e-9 * h)) {
                CHECK(fmi3EnterEventMode(c))
                if (event(&info)) return 1;
            }
            if (stop == t_end) break;
        }
        if (k == nsteps / 2) { /* the FMU state through its serialized bytes and back */
            fmi3FMUState state = NULL, copy = NULL;
            size_t size = 0;
            CHECK(fmi3GetFMUState(c, &state))
            CHECK(fmi3SerializedFMUStateSize(c, state, &size))
            fmi3Byte *bytes = malloc(size);
            if (!bytes) return 1;
            CHECK(fmi3SerializeFMUState(c, state, bytes, size))
            CHECK(fmi3DeserializeFMUState(c, bytes, size, &copy))
            CHECK(fmi3SetFMUState(c, copy))
            CHECK(fmi3FreeFMUState(c, &state))
            CHECK(fmi3FreeFMUState(c, &copy))
            free(bytes);
            CHECK(fmi3GetContinuousStates(c, x, NX))
        }
        CHECK(fmi3GetFloat64(c, out, nout, outputs, nout))
        fwrite(outputs, sizeof(double), nout, output);
    }
    CHECK(fmi3Terminate(c))
    fmi3FreeInstance(c);
    fclose(output);
    fclose(script);
    return 0;
}
