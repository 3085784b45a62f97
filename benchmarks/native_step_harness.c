/* The closed loop PHDController_native -> ArmPlant_native stepped from C, as a sweep steps it: one instance each,
   fmi2Reset between runs; per macro step: set the controller's q, qd, its doStep, get tau, set the plant's tau_cmd,
   its doStep, get its outputs. benchmarks/bench_native_step.py compiles and runs it (and checks that the value
   references below are the model descriptions').

   usage: native_step_harness PLANT.so PLANT_GUID CTRL.so CTRL_GUID RUNS STEPS_PER_RUN SCENARIO
   prints the CPU time per macro step [ns] and an FNV-1a hash of the bits of every output of every step */
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2ResetTYPE *reset;
    fmi2TerminateTYPE *terminate;
} Api;

enum { PLANT_TAU_CMD = 0, PLANT_Q = 2, PLANT_QD = 3, PLANT_Q_MEAS = 4, PLANT_QD_MEAS = 5, PLANT_TAU_ACT = 6,
       PLANT_J = 7, PLANT_SEED = 17, CTRL_Q_DES = 0, CTRL_Q = 2, CTRL_QD = 3, CTRL_TAU = 4, CTRL_LAW = 5,
       CTRL_K = 6 };

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env, (void)category;
    fprintf(stderr, "[%s %d] %s\n", name, (int)status, message);
}

static void *need(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) fprintf(stderr, "%s not exported\n", name), exit(2);
    return f;
}

static Api load(const char *path) {
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) fprintf(stderr, "%s\n", dlerror()), exit(2);
    return (Api){need(library, "fmi2Instantiate"), need(library, "fmi2SetupExperiment"),
                 need(library, "fmi2EnterInitializationMode"), need(library, "fmi2ExitInitializationMode"),
                 need(library, "fmi2SetReal"), need(library, "fmi2SetInteger"), need(library, "fmi2GetReal"),
                 need(library, "fmi2DoStep"), need(library, "fmi2Reset"), need(library, "fmi2Terminate")};
}

static uint64_t hash = 1469598103934665603ULL;
static void mix(const double *values, int n) {
    const unsigned char *bytes = (const unsigned char *)values;
    for (int i = 0; i < 8 * n; i++) hash = (hash ^ bytes[i]) * 1099511628211ULL;
}

#define OK(call) if ((call) > fmi2Warning) { fprintf(stderr, "failed: %s\n", #call); return 1; }

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: native_step_harness PLANT.so PLANT_GUID CTRL.so CTRL_GUID RUNS STEPS SCENARIO\n");
        return 2;
    }
    Api p = load(argv[1]), c = load(argv[3]);
    int runs = atoi(argv[5]), steps = atoi(argv[6]), scenario = atoi(argv[7]);
    /* plant J, mgl, b_visc, sea_wn, sea_zeta, sea_delay, q0, qd0, enc_res, noise_std (value references 7..16) */
    static const double plants[][10] = {
        {0.0, 0.0, 0.0, 188.5, 0.7, 0.001, 0.0, 0.0, 4.79e-5, 2e-5},   /* 0 bench_sweep.py's loop */
        {0.0, 2.5, 0.3, 188.5, 0.7, 0.00137, 0.1, -0.2, 4.79e-5, 2e-5}, /* 1 gravity, friction, delay off grid */
        {0.0, 1.0, 0.1, 0.0, 0.7, 0.00137, 0.3, 0.0, 0.0, 1e-4},        /* 2 ideal actuator, delay, noise */
        {0.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.0, 0.0},             /* 3 ideal actuator, no delay, no encoder */
        {0.0, 0.5, 0.05, 300.0, 1.5, 0.0, 0.2, 0.0, 0.0, 0.0},          /* 4 overdamped actuator (16 substeps) */
    };
    if (scenario < 0 || scenario > 4) return fprintf(stderr, "SCENARIO is 0..4\n"), 2;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component plant = p.instantiate("plant", fmi2CoSimulation, argv[2], "file:///", &callbacks, 0, 0);
    fmi2Component ctrl = c.instantiate("ctrl", fmi2CoSimulation, argv[4], "file:///", &callbacks, 0, 0);
    if (!plant || !ctrl) return fprintf(stderr, "fmi2Instantiate failed\n"), 1;
    const double h = 0.001;
    struct timespec t0, t1;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t0);
    for (int r = 0; r < runs; r++) {
        if (r) { OK(p.reset(plant)) OK(c.reset(ctrl)) }
        OK(p.setup(plant, 0, 0, 0.0, 0, 0)) OK(c.setup(ctrl, 0, 0, 0.0, 0, 0))
        OK(p.enter(plant)) OK(c.enter(ctrl))
        double values[10];
        for (int i = 0; i < 10; i++) values[i] = plants[scenario][i];
        values[0] = 0.1 + 1.9 * (r % 50) / 49.0; /* J over the runs, as a sweep over inertias */
        fmi2ValueReference plant_vrs[10], seed_vr = PLANT_SEED, law_vr = CTRL_LAW;
        for (int i = 0; i < 10; i++) plant_vrs[i] = PLANT_J + (fmi2ValueReference)i;
        fmi2Integer seed = 1 + r % 7, law = r % 2 ? 2 : 1;
        OK(p.set_real(plant, plant_vrs, 10, values)) OK(p.set_integer(plant, &seed_vr, 1, &seed))
        /* controller k, beta, delta, nu, b, wc (value references 6..11), q_des */
        fmi2ValueReference ctrl_vrs[] = {CTRL_K, CTRL_K + 1, CTRL_K + 2, CTRL_K + 3, CTRL_K + 4, CTRL_K + 5,
                                         CTRL_Q_DES};
        double gains[] = {r % 2 ? 30.0 : 81.81, 0.88, 0.05, 0.05, 1.83, scenario == 3 ? 0.0 : 120.0, 0.5};
        OK(c.set_real(ctrl, ctrl_vrs, 7, gains)) OK(c.set_integer(ctrl, &law_vr, 1, &law))
        OK(p.exit_init(plant)) OK(c.exit_init(ctrl))
        fmi2ValueReference tau_cmd = PLANT_TAU_CMD, tau = CTRL_TAU, measured[] = {CTRL_Q, CTRL_QD};
        fmi2ValueReference outputs[] = {PLANT_Q_MEAS, PLANT_QD_MEAS, PLANT_Q, PLANT_QD, PLANT_TAU_ACT};
        double y[6]; /* q_meas, qd_meas, q, qd, tau_act, tau */
        OK(p.get_real(plant, outputs, 5, y))
        for (int k = 0; k < steps; k++) {
            double t = k * h;
            OK(c.set_real(ctrl, measured, 2, y)) OK(c.do_step(ctrl, t, h, 1)) OK(c.get_real(ctrl, &tau, 1, y + 5))
            OK(p.set_real(plant, &tau_cmd, 1, y + 5)) OK(p.do_step(plant, t, h, 1))
            OK(p.get_real(plant, outputs, 5, y))
            mix(y, 6);
        }
        p.terminate(plant), c.terminate(ctrl);
    }
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / ((double)runs * steps);
    printf("%.1f %016llx\n", ns, (unsigned long long)hash);
    return 0;
}
