/* PHDController's native twin: the equations of fmu_src/phd_law.py, one function each, in the same order of
   floating-point operations (compile with -ffp-contract=off, no fast-math), and the variables of
   fmu_src/phd_controller.py; a product with a zero coefficient is skipped only where it cannot change a bit
   (exact_shortcuts.h). Tests hold the two FMUs to identical outputs, bit for bit. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "exact_shortcuts.h"
#include "model.h"

enum { LAW_PHD = 1, LAW_PD = 2, LAW_HYSTERETIC = 3 };

/* ---- equations (phd_law.py) ---- */

/* eq. (20): k*dq + (k*beta*|dq| + nu) * dqd / (|dqd| + delta)  [N.m] */
static double phd_torque(double dq, double dqd, double k, double beta, double delta, double nu) {
    return k * dq + (k * beta * fabs(dq) + nu) * dqd / (fabs(dqd) + delta);
}

/* eq. (3): k*(dq + |dq|*sign(dqd)*beta)  [N.m], sign(0) = 0 */
static double hysteretic_torque(double dq, double dqd, double k, double beta) {
    double sign = dqd > 0.0 ? 1.0 : (dqd < 0.0 ? -1.0 : 0.0);
    return k * (dq + fabs(dq) * sign * beta);
}

/* eq. (23): k*dq + b*dqd  [N.m] */
static double pd_torque(double dq, double dqd, double k, double b) { return k * dq + b * dqd; }

static double feedback_torque(const ModelData *m, double dq, double dqd) {
    if (m->law == LAW_PHD) return phd_torque(dq, dqd, m->k, m->beta, m->delta, m->nu);
    if (m->law == LAW_PD) return pd_torque(dq, dqd, m->k, m->b);
    return hysteretic_torque(dq, dqd, m->k, m->beta);
}

/* feedback law + mgl_ff*sin(q), clipped to +-tau_max when tau_max > 0 (Python's min/max comparisons); without
   feed-forward (mgl_ff = 0) sin is not called where the sum cannot change a bit (adds_only_a_zero) */
static double controller_torque(const ModelData *m, double q_des, double qd_des, double q, double qd) {
    double tau = feedback_torque(m, q_des - q, qd_des - qd);
    if (!adds_only_a_zero(tau, m->mgl_ff, q)) tau = tau + m->mgl_ff * sin(q);
    if (m->tau_max > 0.0) {
        double low = tau > -m->tau_max ? tau : -m->tau_max; /* max(-tau_max, tau) */
        tau = low < m->tau_max ? low : m->tau_max;          /* min(tau_max, low) */
    }
    return tau;
}

/* Exact ZOH discretisation of y'' = wc^2 (u - y) - 2 zeta wc y' over h (FilterStep.exact) */
static void filter_coefficients(ModelData *m, double wc, double h) {
    const double zeta = 1.0 / sqrt(2.0);
    double sigma = zeta * wc, wd = wc * sqrt(1.0 - zeta * zeta);
    double decay = exp(-sigma * h), c = cos(wd * h), s = sin(wd * h);
    m->p11 = decay * (c + s * sigma / wd);
    m->p12 = decay * s / wd;
    m->p21 = -decay * s * wc * wc / wd;
    m->p22 = decay * (c - s * sigma / wd);
    m->filter_wc = wc;
    m->filter_h = h;
}

/* FilterStep.advance: the low-pass state one step later with the input u held */
static void filter_advance(ModelData *m, double u) {
    double e = m->qd_filtered - u, yd = m->qdd_filtered;
    m->qd_filtered = u + m->p11 * e + m->p12 * yd;
    m->qdd_filtered = m->p21 * e + m->p22 * yd;
}

static double law_output(const ModelData *m) {
    return controller_torque(m, m->q_des, m->qd_des, m->q, m->wc > 0.0 ? m->qd_filtered : m->qd);
}

/* ---- checks (ControllerParams.problems, non_finite_input) ---- */

static void add_problem(char *msg, const char *fmt, ...) {
    size_t used = strlen(msg);
    if (used) used += (size_t)snprintf(msg + used, MESSAGE_SIZE - used, "; ");
    if (used >= MESSAGE_SIZE) return;
    va_list args;
    va_start(args, fmt);
    vsnprintf(msg + used, MESSAGE_SIZE - used, fmt, args);
    va_end(args);
}

int model_check_parameters(const ModelData *m, char *msg) {
    const char *names[] = {"k", "beta", "delta", "nu", "b", "wc", "tau_max", "mgl_ff"};
    const double values[] = {m->k, m->beta, m->delta, m->nu, m->b, m->wc, m->tau_max, m->mgl_ff};
    char text[32];
    msg[0] = '\0';
    for (int i = 0; i < 8; i++)
        if (!isfinite(values[i]))
            add_problem(msg, "parameter %s = %s is not finite; it must be a finite number", names[i],
                        format_real(values[i], text, sizeof(text)));
    if (msg[0]) return 1;
    if (m->law < LAW_PHD || m->law > LAW_HYSTERETIC)
        add_problem(msg, "parameter law = %d is not allowed; it must be 1 (PHD), 2 (PD) or 3 (hysteretic)", m->law);
    for (int i = 0; i < 7; i++)
        if (i != 1 && values[i] < 0.0)
            add_problem(msg, "parameter %s = %s is negative; it must be >= 0", names[i],
                        format_real(values[i], text, sizeof(text)));
    if (!(0.0 <= m->beta && m->beta < 1.0))
        add_problem(msg, "parameter beta = %s is outside the allowed range 0 <= beta < 1",
                    format_real(m->beta, text, sizeof(text)));
    if (m->law == LAW_PHD && m->delta == 0.0)
        add_problem(msg, "parameter delta = 0.0 is not allowed with law = 1 (PHD, eq. 20 divides by |dqd| + delta);"
                         " it must be > 0");
    return msg[0] != '\0';
}

/* the first non-finite input as "input NAME = VALUE is not finite; ...", or 0 when all are finite */
static int non_finite_input(const ModelData *m, char *msg) {
    if (isfinite(m->q_des) && isfinite(m->qd_des) && isfinite(m->q) && isfinite(m->qd)) return 0; /* every step */
    const char *names[] = {"q_des", "qd_des", "q", "qd"};
    const double values[] = {m->q_des, m->qd_des, m->q, m->qd};
    char text[32];
    for (int i = 0; i < 4; i++)
        if (!isfinite(values[i])) {
            snprintf(msg, MESSAGE_SIZE, "input %s = %s is not finite; inputs must be finite numbers", names[i],
                     format_real(values[i], text, sizeof(text)));
            return 1;
        }
    return 0;
}

/* ---- FMI life cycle ---- */

void model_set_start_values(ModelData *m) {
    memset(m, 0, sizeof(*m));
    m->q_des = START_q_des, m->qd_des = START_qd_des, m->q = START_q, m->qd = START_qd;
    m->law = START_law, m->k = START_k, m->beta = START_beta, m->delta = START_delta, m->nu = START_nu;
    m->b = START_b, m->wc = START_wc, m->tau_max = START_tau_max, m->mgl_ff = START_mgl_ff;
}

fmi2Status model_exit_initialization(ModelData *m, char *msg) {
    if (non_finite_input(m, msg)) {
        strncat(msg, " at initialization", MESSAGE_SIZE - strlen(msg) - 1);
        return fmi2Error;
    }
    m->qd_filtered = m->qd, m->qdd_filtered = 0.0; /* the filter starts at rest on the measured velocity */
    m->tau = law_output(m);
    return fmi2OK;
}

fmi2Status model_do_step(ModelData *m, double t, double h, char *msg) {
    char text[32];
    if (non_finite_input(m, msg)) {
        size_t used = strlen(msg);
        snprintf(msg + used, MESSAGE_SIZE - used, "; step at t = %s s refused", format_real(t, text, sizeof(text)));
        return fmi2Discard;
    }
    m->tau = law_output(m);
    if (m->wc > 0.0) {
        /* hosts that take h as a difference of float times jitter it by a few ulps: keep the coefficients */
        if (m->wc != m->filter_wc || fabs(h - m->filter_h) > 1e-9 * h) filter_coefficients(m, m->wc, h);
        filter_advance(m, m->qd);
    }
    return fmi2OK;
}

void model_release(ModelData *m) { (void)m; }

/* ---- get / set ---- */

fmi2Status model_get_real(const ModelData *m, fmi2ValueReference vr, double *value) {
    switch (vr) {
    case VR_q_des: *value = m->q_des; break;
    case VR_qd_des: *value = m->qd_des; break;
    case VR_q: *value = m->q; break;
    case VR_qd: *value = m->qd; break;
    case VR_tau: *value = m->tau; break;
    case VR_k: *value = m->k; break;
    case VR_beta: *value = m->beta; break;
    case VR_delta: *value = m->delta; break;
    case VR_nu: *value = m->nu; break;
    case VR_b: *value = m->b; break;
    case VR_wc: *value = m->wc; break;
    case VR_tau_max: *value = m->tau_max; break;
    case VR_mgl_ff: *value = m->mgl_ff; break;
#ifdef VR_qd_filtered /* the clocked FMI 3.0 controller shows the low-pass state as clocked states */
    case VR_qd_filtered: *value = m->qd_filtered; break;
    case VR_qdd_filtered: *value = m->qdd_filtered; break;
#endif
    default: return fmi2Error;
    }
    return fmi2OK;
}

/* a parameter (every Real but the inputs) */
static fmi2Status set_parameter(ModelData *m, fmi2ValueReference vr, double value) {
    switch (vr) {
    case VR_k: m->k = value; break;
    case VR_beta: m->beta = value; break;
    case VR_delta: m->delta = value; break;
    case VR_nu: m->nu = value; break;
    case VR_b: m->b = value; break;
    case VR_wc: m->wc = value; break;
    case VR_tau_max: m->tau_max = value; break;
    case VR_mgl_ff: m->mgl_ff = value; break;
    default: return fmi2Error;
    }
    m->parameters_checked = 0; /* check the parameters again at the next step */
    return fmi2OK;
}

fmi2Status model_set_real(ModelData *m, fmi2ValueReference vr, double value) {
    switch (vr) {
    case VR_q_des: m->q_des = value; break;
    case VR_qd_des: m->qd_des = value; break;
    case VR_q: m->q = value; break;
    case VR_qd: m->qd = value; break;
    default: return set_parameter(m, vr, value);
    }
    return fmi2OK;
}

fmi2Status model_get_integer(const ModelData *m, fmi2ValueReference vr, int *value) {
    if (vr != VR_law) return fmi2Error;
    *value = m->law;
    return fmi2OK;
}

fmi2Status model_set_integer(ModelData *m, fmi2ValueReference vr, int value) {
    if (vr != VR_law) return fmi2Error;
    m->law = value;
    m->parameters_checked = 0;
    return fmi2OK;
}

/* ---- state: the struct holds no pointers, so its bytes are the whole state ---- */

size_t model_state_size(const ModelData *m) { return sizeof(*m); }
void model_write_state(const ModelData *m, char *bytes) { memcpy(bytes, m, sizeof(*m)); }
int model_read_state(ModelData *m, const char *bytes, size_t size) {
    if (size != sizeof(*m)) return 1;
    memcpy(m, bytes, sizeof(*m));
    m->parameters_checked = 0; /* bytes from elsewhere: check their parameters at the next step */
    return 0;
}
