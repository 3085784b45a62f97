/* What each native model provides to the shared FMI 2.0 plumbing (fmi2_functions.c).

   A model folder holds config.h (its ModelData struct; it includes the generated model_variables.h with the
   value references VR_<name>, start values START_<name>, MODEL_IDENTIFIER and MODEL_GUID) and model.c (the
   equations, one short function each, and the get/set switches). Every function that can refuse writes one
   sentence into msg (size MESSAGE_SIZE) naming the variable, its value and what is allowed. */
#ifndef PHD_COSIM_MODEL_H
#define PHD_COSIM_MODEL_H

#include <stddef.h>
#include "fmi2Functions.h"
#include "config.h"

#define MESSAGE_SIZE 1024

/* Defaults of every variable (the declared start values), as after fmi2Instantiate. */
void model_set_start_values(ModelData *m);

/* 0 when the parameters are valid, else 1 and every reason in msg ("; "-separated, as the Python twin). */
int model_check_parameters(const ModelData *m, char *msg);

/* model_check_parameters, run only when a parameter may have changed since it last passed: ModelData's
   `parameters_checked` is set here, and cleared (0) by model_set_start_values (memset), model_read_state and every
   model_set_real / model_set_integer of a parameter. The stepping functions call this before every step. */
static inline int model_parameters_refused(ModelData *m, char *msg) {
    if (m->parameters_checked) return 0;
    if (model_check_parameters(m, msg)) return 1;
    m->parameters_checked = 1;
    return 0;
}

/* fmi2ExitInitializationMode after the parameters passed: returns fmi2OK or fmi2Error (msg says why). */
fmi2Status model_exit_initialization(ModelData *m, char *msg);

/* One communication step from t [s] over h [s]: fmi2OK, fmi2Discard with msg (bad input, step refused), or
   fmi2Error with msg (the step cannot be taken, e.g. it needs too many substeps). */
fmi2Status model_do_step(ModelData *m, double t, double h, char *msg);

/* Get/set one variable by value reference: fmi2OK, or fmi2Error when vr is not a variable of that type. */
fmi2Status model_get_real(const ModelData *m, fmi2ValueReference vr, double *value);
fmi2Status model_set_real(ModelData *m, fmi2ValueReference vr, double value);
fmi2Status model_get_integer(const ModelData *m, fmi2ValueReference vr, int *value);
fmi2Status model_set_integer(ModelData *m, fmi2ValueReference vr, int value);

/* Whole state as bytes (for fmi2GetFMUstate and serialization): size, write, and read back (0 = ok). */
size_t model_state_size(const ModelData *m);
void model_write_state(const ModelData *m, char *bytes);
int model_read_state(ModelData *m, const char *bytes, size_t size);

/* Release what the model allocated (called before the instance is freed or reset). */
void model_release(ModelData *m);

#ifdef MODEL_EXCHANGE
/* FMI 2.0 model exchange (a model whose config.h defines MODEL_EXCHANGE, N_STATES and N_EVENT_INDICATORS).
   After model_exit_initialization: more checks and the discrete parts' start (fmi2OK, or fmi2Error with msg). */
fmi2Status model_me_exit_initialization(ModelData *m, char *msg);
/* tau_cmd (or another input with discrete consequences) was set at the model's time: fmi2OK or fmi2Fatal (memory) */
fmi2Status model_me_command_set(ModelData *m);
/* 1 and msg when an input is not finite */
int model_me_non_finite_input(const ModelData *m, char *msg);
void model_me_derivatives(const ModelData *m, double dx[N_STATES]);
void model_me_get_states(const ModelData *m, double x[N_STATES]);
void model_me_set_states(ModelData *m, const double x[N_STATES]);
void model_me_nominals(double nominals[N_STATES]);
/* The event at the model's time (one pass converges): returns 1 with *next_time set when a time event is ahead */
int model_me_event(ModelData *m, double *next_time);
/* Directional derivatives: index of a known (-1: none) and the closed-form Jacobian row of an unknown (0 = ok) */
int model_me_known_index(fmi2ValueReference vr);
int model_me_jacobian_row(const ModelData *m, fmi2ValueReference vr, double row[N_KNOWNS]);
#endif

/* Shortest text that reads back as the same double (Python's repr for finite numbers; "nan", "inf", "-inf"). */
const char *format_real(double value, char *buffer, size_t size);

#endif
