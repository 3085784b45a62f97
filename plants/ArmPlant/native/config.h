/* ArmPlant's native twin: its variables (value references and start values are generated into
   model_variables.h from the Python slave's declaration table, plants/ArmPlant/arm_plant.py) and its state. */
#ifndef ARM_PLANT_CONFIG_H
#define ARM_PLANT_CONFIG_H

#include <stddef.h>

#include "model_variables.h"
#include "python_random.h"

#ifdef VR_der_q                /* the variables of the ModelExchange interface (plants/ArmPlant/model_exchange.py),
                                  in the FMI 2.0 twin's description and the FMI 3.0 twin's (cosim/fmus/native_fmi3.py) */
#define MODEL_EXCHANGE 1       /* this model also has the ModelExchange interface (model.h; fmi2_functions.c and
                                  fmi3_functions.c) */
#endif
#define N_STATES 4             /* q, qd, sea_torque, sea_torque_rate */
#define N_EVENT_INDICATORS 0   /* the discrete parts are time events */
#define N_KNOWNS 6             /* knowns of the Jacobian: the 4 states, tau_cmd, tau_dist */

typedef struct {
    double t;     /* when u_d switches [s] */
    double value; /* u_d from then on [N.m] */
} DelayEntry;

typedef struct ModelData {
    double tau_cmd, tau_dist;                         /* inputs [N.m] */
    double q, qd, q_meas, qd_meas, tau_act;           /* outputs */
    double J, mgl, b_visc, sea_wn, sea_zeta, sea_delay, q0, qd0, enc_res, noise_std;
    int seed;
    double sample_period;                             /* encoder sample period in ME [s] */
    double x[4];                                      /* q [rad], qd [rad/s], tau_act [N.m], tau_act' [N.m/s] */
    double line_delay;                                /* sea_delay the delay line was made with [s] */
    PythonRandom rng;                                 /* encoder noise generator */
    int parameters_checked;                           /* they passed model_check_parameters since they last changed */
    int substeps_valid;                               /* max_substep is that of the current parameters */
    double max_substep;                               /* longest RK4 substep [s] */
    double substeps_for, substeps, substep;           /* the last integrated duration [s], its substep count and
                                                         length [s] */
    DelayEntry *entries;                              /* delay line: entries[head .. head + count - 1] */
    size_t head, count, capacity;
    /* model exchange only */
    int me_running;                                   /* initialized as an ME instance: tau_cmd sets feed the line */
    double time, start_time;                          /* the FMU's time (fmi2SetTime) and its start time [s] */
    double last_push_time;                            /* when tau_cmd last made a delay-line entry [s] */
    double samples;                                   /* encoder samples taken after the start (k of k*Ts) */
    int pending_push;                                 /* an entry was made since the last event (step event) */
} ModelData;

#endif
