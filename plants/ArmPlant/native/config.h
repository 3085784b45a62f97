/* ArmPlant's native twin: its variables (value references and start values are generated into
   model_variables.h from the Python slave's declaration table, plants/ArmPlant/arm_plant.py) and its state. */
#ifndef ARM_PLANT_CONFIG_H
#define ARM_PLANT_CONFIG_H

#include <stddef.h>

#include "model_variables.h"
#include "python_random.h"

typedef struct {
    double t;     /* when u_d switches [s] */
    double value; /* u_d from then on [N.m] */
} DelayEntry;

typedef struct ModelData {
    double tau_cmd, tau_dist;                         /* inputs [N.m] */
    double q, qd, q_meas, qd_meas, tau_act;           /* outputs */
    double J, mgl, b_visc, sea_wn, sea_zeta, sea_delay, q0, qd0, enc_res, noise_std;
    int seed;
    double x[4];                                      /* q [rad], qd [rad/s], tau_act [N.m], tau_act' [N.m/s] */
    double line_delay;                                /* sea_delay the delay line was made with [s] */
    PythonRandom rng;                                 /* encoder noise generator */
    DelayEntry *entries;                              /* delay line: entries[head .. head + count - 1] */
    size_t head, count, capacity;
} ModelData;

#endif
