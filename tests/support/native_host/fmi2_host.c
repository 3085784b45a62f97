/* A tiny FMI 2.0 co-simulation host for tests, compiled for linux64 (gcc) and win64 (mingw, run under wine) from
 * this one file, so the two platforms' binaries of an FMU are driven by the same code.
 *
 * usage: fmi2_host LIBRARY GUID SCRIPT OUTPUT
 * SCRIPT is raw little-endian float64s: nparams, then (kind 0 real / 1 integer, value reference, value) per
 * parameter; nin, input value references; nout, output value references; step size h [s]; nsteps; then nsteps
 * rows of nin inputs. Parameters are set before initialization; each step sets the row's inputs, calls
 * fmi2DoStep(t, h) and appends the nout outputs (float64) to OUTPUT. Exit 0 ok, 1 an FMI call failed, 2 bad use. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *library, const char *name) { return (void *)GetProcAddress((HMODULE)library, name); }
#else
#include <dlfcn.h>
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *library, const char *name) { return dlsym(library, name); }
#endif

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)category;
    fprintf(stderr, "[%s status %d] %s\n", instance, (int)status, message);
}

static FILE *script;
static double next_value(void) {
    double value;
    if (fread(&value, sizeof value, 1, script) != 1) { fprintf(stderr, "script ends early\n"); exit(2); }
    return value;
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)symbol(library, #name); \
    if (!name) { fprintf(stderr, "%s not exported\n", #name); return 2; }
#define CHECK(call) if ((call) > fmi2Warning) { fprintf(stderr, "%s failed at t = %g\n", #call, t); return 1; }

int main(int argc, char **argv) {
    if (argc != 5) { fprintf(stderr, "usage: fmi2_host LIBRARY GUID SCRIPT OUTPUT\n"); return 2; }
    void *library = open_library(argv[1]);
    if (!library) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2SetInteger) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    script = fopen(argv[3], "rb");
    FILE *output = fopen(argv[4], "wb");
    if (!script || !output) { fprintf(stderr, "cannot open the script or the output\n"); return 2; }
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, argv[2], "file:///", &callbacks, fmi2False,
                                      fmi2True);
    double t = 0.0;
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 1; }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))
    CHECK(fmi2EnterInitializationMode(c))
    int nparams = (int)next_value();
    for (int i = 0; i < nparams; i++) {
        int kind = (int)next_value();
        fmi2ValueReference vr = (fmi2ValueReference)next_value();
        double value = next_value();
        fmi2Integer integer = (fmi2Integer)value;
        CHECK(kind == 0 ? fmi2SetReal(c, &vr, 1, &value) : fmi2SetInteger(c, &vr, 1, &integer))
    }
    CHECK(fmi2ExitInitializationMode(c))
    size_t nin = (size_t)next_value(), nout;
    fmi2ValueReference in[64], out[64];
    double inputs[64], outputs[64];
    if (nin > 64) return 2;
    for (size_t i = 0; i < nin; i++) in[i] = (fmi2ValueReference)next_value();
    nout = (size_t)next_value();
    if (nout > 64) return 2;
    for (size_t i = 0; i < nout; i++) out[i] = (fmi2ValueReference)next_value();
    double h = next_value();
    long nsteps = (long)next_value();
    for (long k = 0; k < nsteps; k++) {
        for (size_t i = 0; i < nin; i++) inputs[i] = next_value();
        t = k * h;
        CHECK(fmi2SetReal(c, in, nin, inputs))
        CHECK(fmi2DoStep(c, t, h, fmi2True))
        CHECK(fmi2GetReal(c, out, nout, outputs))
        fwrite(outputs, sizeof(double), nout, output);
    }
    CHECK(fmi2Terminate(c))
    fmi2FreeInstance(c);
    fclose(output);
    return 0;
}
