/* PHDController's native twin: its variables (value references and start values are generated into
   model_variables.h from the Python slave's declaration table, fmu_src/phd_controller.py) and its state. */
#ifndef PHD_CONTROLLER_CONFIG_H
#define PHD_CONTROLLER_CONFIG_H

#include "model_variables.h"

typedef struct ModelData {
    double q_des, qd_des, q, qd;                  /* inputs [rad], [rad/s] */
    double tau;                                   /* output [N.m] */
    int law;                                      /* 1 = PHD eq. (20), 2 = PD eq. (23), 3 = hysteretic eq. (3) */
    double k, beta, delta, nu, b, wc, tau_max, mgl_ff;
    double qd_filtered, qdd_filtered;             /* velocity low-pass y [rad/s], y' [rad/s2] */
    double filter_wc, filter_h;                   /* (wc, h) the coefficients below were made for */
    double p11, p12, p21, p22;                    /* exact ZOH transition matrix of the low-pass */
    int parameters_checked;                       /* they passed model_check_parameters since they last changed */
} ModelData;

#endif
