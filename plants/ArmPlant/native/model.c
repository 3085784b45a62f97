/* ArmPlant's native twin: the equations of plants/ArmPlant/arm_dynamics.py, one function each, in the same order
   of floating-point operations (compile with -ffp-contract=off, no fast-math), and the variables of
   arm_plant.py; a product with a zero coefficient is skipped only where it cannot change a bit (exact_shortcuts.h).
   Tests hold the two FMUs to identical outputs, bit for bit. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exact_shortcuts.h"
#include "model.h"

#define RK4_PHASE_PER_SUBSTEP 0.05 /* largest |lambda|*h of an RK4 substep [rad] */
#define MAX_SUBSTEPS 10000         /* most RK4 substeps per integrated piece of a step (arm_dynamics.py) */

/* ---- equations (arm_dynamics.py) ---- */

/* largest modulus of the open-loop eigenvalues [rad/s] (PlantParams.fastest_rate) */
static double fastest_rate(const ModelData *m) {
    double rate = sqrt(fabs(m->mgl) / m->J), friction = m->b_visc / m->J;
    if (friction > rate) rate = friction;
    if (m->sea_wn > 0.0) {
        double z = m->sea_zeta, sea = m->sea_wn * (z > 1.0 ? z + sqrt(z * z - 1.0) : 1.0);
        if (sea > rate) rate = sea;
    }
    return rate;
}

static double max_substep(const ModelData *m) {
    double rate = fastest_rate(m);
    return rate > 0.0 ? RK4_PHASE_PER_SUBSTEP / rate : INFINITY;
}

/* the parameters' products of rk4_step (wn2 = sea_wn*sea_wn, c = 2*sea_zeta*sea_wn), the same expressions,
   evaluated once per integrated piece instead of once per derivative */
typedef struct {
    double J, mgl, b_visc, wn2, c;
} Coefficients;

static Coefficients coefficients(const ModelData *m) {
    return (Coefficients){m->J, m->mgl, m->b_visc, m->sea_wn * m->sea_wn, 2.0 * m->sea_zeta * m->sea_wn};
}

/* qdd = ((torque_sum - mgl*sin(q)) - b_visc*qd) / J [rad/s2], torque_sum = torque + tau_dist [N.m]. A term whose
   coefficient is 0 (mgl = 0: no gravity; b_visc = 0) is skipped where subtracting it cannot change a bit
   (adds_only_a_zero): then sin is not called. */
static inline double arm_acceleration(const Coefficients *k, double torque_sum, double q, double qd) {
    double r = adds_only_a_zero(torque_sum, k->mgl, q) ? torque_sum : torque_sum - k->mgl * sin(q);
    if (!adds_only_a_zero(r, k->b_visc, qd)) r = r - k->b_visc * qd;
    return r / k->J;
}

/* tau_act'' = wn^2 (u_d - tau_act) - 2 zeta wn tau_act' [N.m/s2] of the series-elastic actuator (sea_wn > 0) */
static inline double actuator_acceleration(const Coefficients *k, double u_d, double ta, double tr) {
    return k->wn2 * (u_d - ta) - k->c * tr;
}

/* dx = f(x) for fmi2GetDerivatives (model exchange), from the same two equations as the RK4 steps below: with the
   actuator (sea_wn > 0) the arm's torque is tau_act = x[2]; without it u_d, and the actuator states have
   derivative 0 */
static void derivatives(const ModelData *m, const double x[4], double u_d, double tau_dist, double dx[4]) {
    Coefficients k = coefficients(m);
    dx[0] = x[1];
    if (m->sea_wn > 0.0) {
        dx[1] = arm_acceleration(&k, x[2] + tau_dist, x[0], x[1]);
        dx[2] = x[3], dx[3] = actuator_acceleration(&k, u_d, x[2], x[3]);
    } else {
        dx[1] = arm_acceleration(&k, 0.0 + (u_d + tau_dist), x[0], x[1]);
        dx[2] = 0.0, dx[3] = 0.0;
    }
}

/* One classical RK4 step of h [s] with constant inputs, with the actuator (4 states): rk4_step unrolled as the
   Python writes it, stage by stage on scalars, x + h/6 * (((k1 + 2 k2) + 2 k3) + k4) elementwise */
static void sea_rk4_step(const Coefficients *k, double x[4], double u_d, double tau_dist, double h) {
    const double h2 = 0.5 * h;
    const double q = x[0], qd = x[1], ta = x[2], tr = x[3];
    double k1q = qd, k1v = arm_acceleration(k, ta + tau_dist, q, qd);
    double k1t = tr, k1r = actuator_acceleration(k, u_d, ta, tr);
    double q2 = q + h2 * k1q, v2 = qd + h2 * k1v, t2 = ta + h2 * k1t, r2 = tr + h2 * k1r;
    double k2q = v2, k2v = arm_acceleration(k, t2 + tau_dist, q2, v2);
    double k2t = r2, k2r = actuator_acceleration(k, u_d, t2, r2);
    double q3 = q + h2 * k2q, v3 = qd + h2 * k2v, t3 = ta + h2 * k2t, r3 = tr + h2 * k2r;
    double k3q = v3, k3v = arm_acceleration(k, t3 + tau_dist, q3, v3);
    double k3t = r3, k3r = actuator_acceleration(k, u_d, t3, r3);
    double q4 = q + h * k3q, v4 = qd + h * k3v, t4 = ta + h * k3t, r4 = tr + h * k3r;
    double k4q = v4, k4v = arm_acceleration(k, t4 + tau_dist, q4, v4);
    double k4t = r4, k4r = actuator_acceleration(k, u_d, t4, r4);
    double h6 = h / 6.0;
    x[0] = q + h6 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q), x[1] = qd + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    x[2] = ta + h6 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t), x[3] = tr + h6 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
}

/* the same for the ideal actuator: q and qd only (the actuator states do not act on them, and integrate sets
   them after the substeps) */
static void ideal_rk4_step(const Coefficients *k, double x[2], double torque_sum, double h) {
    const double h2 = 0.5 * h, q = x[0], qd = x[1];
    double k1q = qd, k1v = arm_acceleration(k, torque_sum, q, qd);
    double q2 = q + h2 * k1q, v2 = qd + h2 * k1v;
    double k2q = v2, k2v = arm_acceleration(k, torque_sum, q2, v2);
    double q3 = q + h2 * k2q, v3 = qd + h2 * k2v;
    double k3q = v3, k3v = arm_acceleration(k, torque_sum, q3, v3);
    double q4 = q + h * k3q, v4 = qd + h * k3v;
    double k4q = v4, k4v = arm_acceleration(k, torque_sum, q4, v4);
    double h6 = h / 6.0;
    x[0] = q + h6 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q), x[1] = qd + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

/* a parameter may have changed: check it again before the next step, and recompute what is derived from it */
static void parameters_changed(ModelData *m) { m->parameters_checked = 0, m->substeps_valid = 0; }

/* the parameter(s) behind fastest_rate, with their values, for messages (PlantParams.stiffest) */
static const char *stiffest(const ModelData *m, char *text, size_t size) {
    char a[32], b[32];
    double gravity = sqrt(fabs(m->mgl) / m->J), friction = m->b_visc / m->J, best = gravity;
    format_real(m->J, b, sizeof(b));
    snprintf(text, size, "mgl = %s N.m with J = %s kg.m2", format_real(m->mgl, a, sizeof(a)), b);
    if (friction > best)
        best = friction, snprintf(text, size, "b_visc = %s N.m.s/rad with J = %s kg.m2",
                                  format_real(m->b_visc, a, sizeof(a)), b);
    if (m->sea_wn > 0.0 && fastest_rate(m) > best)
        snprintf(text, size, "sea_wn = %s rad/s (sea_zeta = %s)", format_real(m->sea_wn, a, sizeof(a)),
                 format_real(m->sea_zeta, b, sizeof(b)));
    return text;
}

/* x after `duration` [s] with constant inputs, in equal RK4 substeps no longer than max_substep (integrate):
   0, or 1 with msg when that needs more than MAX_SUBSTEPS (PlantParams.substeps). max_substep is computed once
   per parameter set (as PlantParams.max_substep), the substep count and length once per duration (a fixed
   communication step gives the same duration every step): the same expressions. */
static int integrate(ModelData *m, double x[4], double u_d, double tau_dist, double duration, char *msg) {
    if (duration <= 0.0) return 0;
    if (!m->substeps_valid) m->max_substep = max_substep(m), m->substeps_for = NAN, m->substeps_valid = 1;
    if (!(duration == m->substeps_for)) {
        double pieces = duration / m->max_substep;
        if (pieces > MAX_SUBSTEPS) {
            char who[160], text[32];
            snprintf(msg, MESSAGE_SIZE, "%s makes the plant's fastest mode %.3g rad/s, which needs %.3g RK4 "
                     "substeps in a %s s step; at most %d are allowed: lower that value or the communication step",
                     stiffest(m, who, sizeof(who)), fastest_rate(m), ceil(pieces),
                     format_real(duration, text, sizeof(text)), MAX_SUBSTEPS);
            return 1;
        }
        double n = ceil(pieces - 1e-9);
        if (n < 1.0) n = 1.0;
        m->substeps_for = duration, m->substeps = n, m->substep = duration / n;
    }
    double n = m->substeps, h = m->substep;
    Coefficients k = coefficients(m);
    if (m->sea_wn > 0.0) {
        for (double i = 0.0; i < n; i += 1.0) sea_rk4_step(&k, x, u_d, tau_dist, h);
    } else { /* sea_wn = 0 (the checked parameters are >= 0) */
        double torque_sum = 0.0 + (u_d + tau_dist);
        for (double i = 0.0; i < n; i += 1.0) ideal_rk4_step(&k, x, torque_sum, h);
        x[2] = u_d, x[3] = 0.0; /* ideal actuator: the applied torque is the delayed command */
    }
    return 0;
}

/* ---- delay line u_d(t) = tau_cmd(t - delay) of (switch time, value) entries (DelayLine) ---- */

static int delay_reset(ModelData *m, double delay) {
    m->line_delay = delay;
    m->head = 0, m->count = 0;
    if (!m->entries) {
        m->entries = malloc(16 * sizeof(DelayEntry));
        if (!m->entries) return 1;
        m->capacity = 16;
    }
    m->entries[0] = (DelayEntry){-INFINITY, 0.0};
    m->count = 1;
    return 0;
}

/* the command becomes value at t: u_d becomes value at t + delay (no entry when value is the last entry's: u_d
   does not switch, and the integration is not split there; DelayLine.push) */
static int delay_push(ModelData *m, double t, double value) {
    if (m->entries[m->head + m->count - 1].value == value) return 0;
    if (m->head + m->count == m->capacity) {
        if (m->head > 0) { /* move the live entries to the front */
            memmove(m->entries, m->entries + m->head, m->count * sizeof(DelayEntry));
            m->head = 0;
        } else {
            DelayEntry *grown = realloc(m->entries, 2 * m->capacity * sizeof(DelayEntry));
            if (!grown) return 1;
            m->entries = grown, m->capacity *= 2;
        }
    }
    m->entries[m->head + m->count++] = (DelayEntry){t + m->line_delay, value};
    return 0;
}

/* integrate over [t0, t1] piece by piece where u_d switches; switches within 1e-9*(t1 - t0) of an end snap to it;
   0, or 1 with msg (integrate) */
static int integrate_delayed(ModelData *m, double t0, double t1, char *msg) {
    double eps = 1e-9 * (t1 - t0);
    while (m->count > 1 && m->entries[m->head + 1].t <= t0 + eps) m->head++, m->count--;
    double start = t0, value = m->entries[m->head].value;
    for (size_t i = 1; i < m->count; i++) {
        const DelayEntry *e = &m->entries[m->head + i];
        if (e->t >= t1 - eps) break;
        if (integrate(m, m->x, value, m->tau_dist, e->t - start, msg)) return 1;
        start = e->t, value = e->value;
    }
    return integrate(m, m->x, value, m->tau_dist, t1 - start, msg);
}

/* ---- encoder (Encoder.angle) and outputs (ArmPlant._publish) ---- */

static double encoder_angle(ModelData *m, double q) {
    if (m->enc_res > 0.0) q = m->enc_res * floor(q / m->enc_res + 0.5);
    if (m->noise_std > 0.0) q += python_random_gauss(&m->rng, 0.0, m->noise_std);
    return q;
}

static void publish(ModelData *m, int first, double step_size) {
    m->q = m->x[0], m->qd = m->x[1], m->tau_act = m->x[2];
    if (m->enc_res == 0.0 && m->noise_std == 0.0) {
        m->q_meas = m->q, m->qd_meas = m->qd;
        return;
    }
    double previous = m->q_meas;
    m->q_meas = encoder_angle(m, m->q);
    m->qd_meas = first ? m->qd0 : (m->q_meas - previous) / step_size;
}

/* ---- checks (PlantParams.problems, non_finite_input) ---- */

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
    const char *names[] = {"J", "mgl", "b_visc", "sea_wn", "sea_zeta", "sea_delay", "q0", "qd0", "enc_res",
                           "noise_std", "sample_period"};
    const double values[] = {m->J, m->mgl, m->b_visc, m->sea_wn, m->sea_zeta, m->sea_delay, m->q0, m->qd0,
                             m->enc_res, m->noise_std, m->sample_period};
    char text[32];
    msg[0] = '\0';
    for (int i = 0; i < 11; i++)
        if (!isfinite(values[i]))
            add_problem(msg, "parameter %s = %s is not finite; it must be a finite number", names[i],
                        format_real(values[i], text, sizeof(text)));
    if (msg[0]) return 1;
    if (m->J <= 0.0)
        add_problem(msg, "parameter J = %s is not allowed; the inertia must be > 0", format_real(m->J, text, 32));
    for (int i = 0; i < 10; i++)
        if ((i == 2 || i == 3 || i == 5 || i == 8 || i == 9) && values[i] < 0.0)
            add_problem(msg, "parameter %s = %s is negative; it must be >= 0", names[i],
                        format_real(values[i], text, sizeof(text)));
    if (m->sea_wn > 0.0 && m->sea_zeta <= 0.0)
        add_problem(msg, "parameter sea_zeta = %s is not allowed with sea_wn > 0; it must be > 0",
                    format_real(m->sea_zeta, text, sizeof(text)));
    return msg[0] != '\0';
}

static int non_finite_input(const ModelData *m, char *msg) {
    if (isfinite(m->tau_cmd) && isfinite(m->tau_dist)) return 0; /* every step: without building the tables */
    const char *names[] = {"tau_cmd", "tau_dist"};
    const double values[] = {m->tau_cmd, m->tau_dist};
    char text[32];
    for (int i = 0; i < 2; i++)
        if (!isfinite(values[i])) {
            snprintf(msg, MESSAGE_SIZE, "input %s = %s is not finite; inputs must be finite numbers", names[i],
                     format_real(values[i], text, sizeof(text)));
            return 1;
        }
    return 0;
}

/* ---- FMI life cycle ---- */

void model_set_start_values(ModelData *m) {
    DelayEntry *entries = m->entries;
    size_t capacity = m->capacity;
    memset(m, 0, sizeof(*m));
    m->entries = entries, m->capacity = capacity;
    m->tau_cmd = START_tau_cmd, m->tau_dist = START_tau_dist;
    m->J = START_J, m->mgl = START_mgl, m->b_visc = START_b_visc, m->sea_wn = START_sea_wn;
    m->sea_zeta = START_sea_zeta, m->sea_delay = START_sea_delay, m->q0 = START_q0, m->qd0 = START_qd0;
    m->enc_res = START_enc_res, m->noise_std = START_noise_std, m->seed = START_seed;
    m->sample_period = START_sample_period;
    m->x[0] = m->q0, m->x[1] = m->qd0;
    /* model_exit_initialization seeds the generator for the run: here only when publish draws (noise_std > 0) */
    if (m->noise_std > 0.0) python_random_seed(&m->rng, m->seed);
    publish(m, 1, 0.0);
}

fmi2Status model_exit_initialization(ModelData *m, char *msg) {
    m->x[0] = m->q0, m->x[1] = m->qd0, m->x[2] = 0.0, m->x[3] = 0.0; /* actuator unloaded, no earlier commands */
    if (delay_reset(m, m->sea_delay)) {
        snprintf(msg, MESSAGE_SIZE, "out of memory for the delay line");
        return fmi2Error;
    }
    python_random_seed(&m->rng, m->seed);
    publish(m, 1, 0.0);
    return fmi2OK;
}

fmi2Status model_do_step(ModelData *m, double t, double h, char *msg) {
    char text[32];
    if (non_finite_input(m, msg)) {
        size_t used = strlen(msg);
        snprintf(msg + used, MESSAGE_SIZE - used, "; step at t = %s s refused", format_real(t, text, sizeof(text)));
        return fmi2Discard;
    }
    int refused;
    if (m->sea_delay == 0.0) { /* no delay: the held command acts over the whole step, [t, t + h] */
        refused = integrate(m, m->x, m->tau_cmd, m->tau_dist, (t + h) - t, msg);
    } else {
        if (delay_push(m, t, m->tau_cmd)) {
            snprintf(msg, MESSAGE_SIZE, "out of memory for the delay line");
            return fmi2Error;
        }
        refused = integrate_delayed(m, t, t + h, msg);
    }
    if (refused) return fmi2Error; /* the Python twin raises PlantParameterError (pythonfmu: fmi2Fatal) */
    publish(m, 0, h);
    return fmi2OK;
}

void model_release(ModelData *m) {
    free(m->entries);
    m->entries = NULL, m->capacity = 0, m->head = 0, m->count = 0;
}

/* ---- get / set ---- */

fmi2Status model_get_real(const ModelData *m, fmi2ValueReference vr, double *value) {
    switch (vr) {
    case VR_tau_cmd: *value = m->tau_cmd; break;
    case VR_tau_dist: *value = m->tau_dist; break;
    case VR_q: *value = m->q; break;
    case VR_qd: *value = m->qd; break;
    case VR_q_meas: *value = m->q_meas; break;
    case VR_qd_meas: *value = m->qd_meas; break;
    case VR_tau_act: *value = m->tau_act; break;
    case VR_J: *value = m->J; break;
    case VR_mgl: *value = m->mgl; break;
    case VR_b_visc: *value = m->b_visc; break;
    case VR_sea_wn: *value = m->sea_wn; break;
    case VR_sea_zeta: *value = m->sea_zeta; break;
    case VR_sea_delay: *value = m->sea_delay; break;
    case VR_q0: *value = m->q0; break;
    case VR_qd0: *value = m->qd0; break;
    case VR_enc_res: *value = m->enc_res; break;
    case VR_noise_std: *value = m->noise_std; break;
    case VR_sample_period: *value = m->sample_period; break;
#ifdef MODEL_EXCHANGE
    case VR_sea_torque: *value = m->x[2]; break;
    case VR_sea_torque_rate: *value = m->x[3]; break;
    case VR_der_q: case VR_der_qd: case VR_der_sea_torque: case VR_der_sea_torque_rate: {
        double dx[4];
        model_me_derivatives(m, dx);
        *value = dx[vr == VR_der_q ? 0 : vr == VR_der_qd ? 1 : vr == VR_der_sea_torque ? 2 : 3];
        break;
    }
#endif
    default: return fmi2Error;
    }
    return fmi2OK;
}

/* a parameter (every Real but the inputs) */
static fmi2Status set_parameter(ModelData *m, fmi2ValueReference vr, double value) {
    switch (vr) {
    case VR_J: m->J = value; break;
    case VR_mgl: m->mgl = value; break;
    case VR_b_visc: m->b_visc = value; break;
    case VR_sea_wn: m->sea_wn = value; break;
    case VR_sea_zeta: m->sea_zeta = value; break;
    case VR_sea_delay: m->sea_delay = value; break;
    case VR_q0: m->q0 = value; break;
    case VR_qd0: m->qd0 = value; break;
    case VR_enc_res: m->enc_res = value; break;
    case VR_noise_std: m->noise_std = value; break;
    case VR_sample_period: m->sample_period = value; break;
    default: return fmi2Error;
    }
    parameters_changed(m);
    return fmi2OK;
}

fmi2Status model_set_real(ModelData *m, fmi2ValueReference vr, double value) {
    switch (vr) {
    case VR_tau_cmd:
        m->tau_cmd = value;
#ifdef MODEL_EXCHANGE
        if (m->me_running) return model_me_command_set(m);
#endif
        break;
    case VR_tau_dist: m->tau_dist = value; break;
    default: return set_parameter(m, vr, value);
    }
    return fmi2OK;
}

fmi2Status model_get_integer(const ModelData *m, fmi2ValueReference vr, int *value) {
    if (vr != VR_seed) return fmi2Error;
    *value = m->seed;
    return fmi2OK;
}

fmi2Status model_set_integer(ModelData *m, fmi2ValueReference vr, int value) {
    if (vr != VR_seed) return fmi2Error;
    m->seed = value;
    parameters_changed(m);
    return fmi2OK;
}

/* ---- state: the struct (its delay-line pointer cleared) followed by the live delay entries ---- */

size_t model_state_size(const ModelData *m) { return sizeof(*m) + m->count * sizeof(DelayEntry); }

void model_write_state(const ModelData *m, char *bytes) {
    ModelData flat = *m;
    flat.entries = NULL, flat.head = 0, flat.capacity = m->count;
    memcpy(bytes, &flat, sizeof(flat));
    if (m->count) memcpy(bytes + sizeof(flat), m->entries + m->head, m->count * sizeof(DelayEntry));
}

int model_read_state(ModelData *m, const char *bytes, size_t size) {
    ModelData flat;
    if (size < sizeof(flat)) return 1;
    memcpy(&flat, bytes, sizeof(flat));
    if (flat.entries != NULL || flat.head != 0 || flat.capacity != flat.count ||
        size != sizeof(flat) + flat.count * sizeof(DelayEntry))
        return 1;
    size_t capacity = flat.count > 16 ? flat.count : 16;
    DelayEntry *entries = malloc(capacity * sizeof(DelayEntry));
    if (!entries) return 1;
    if (flat.count) memcpy(entries, bytes + sizeof(flat), flat.count * sizeof(DelayEntry));
    free(m->entries);
    *m = flat;
    m->entries = entries, m->capacity = capacity;
    parameters_changed(m); /* bytes from elsewhere: check their parameters at the next step */
    return 0;
}

#ifdef MODEL_EXCHANGE
/* ---- model exchange: the same equations, the discrete parts as time events ----
   States x = (q, qd, sea_torque, sea_torque_rate); u_d is tau_cmd itself without delay, else the value of the delay
   line's head entry, which changes only at events. A set of tau_cmd at a new time t that changes the command
   makes one entry (t + sea_delay, tau_cmd), a set at the same time replaces that entry's value (the CS plant makes
   one per doStep that changes the command).
   At an event at t the entries with e.t <= t + 1e-9*Ts take effect, and the encoder (when enc_res > 0 or
   noise_std > 0) samples at start + k*Ts, Ts = sample_period. */

static int encoder_on(const ModelData *m) { return m->enc_res > 0.0 || m->noise_std > 0.0; }

static double event_tolerance(const ModelData *m) { return 1e-9 * (m->sample_period > 0.0 ? m->sample_period : 1e-3); }

/* u_d [N.m]: the torque command acting on the actuator now */
static double applied_command(const ModelData *m) {
    return m->line_delay == 0.0 || !m->entries ? m->tau_cmd : m->entries[m->head].value;
}

/* the outputs of the current state and inputs (the encoder readings change only at its samples) */
static void me_publish(ModelData *m) {
    m->q = m->x[0], m->qd = m->x[1];
    m->tau_act = m->sea_wn > 0.0 ? m->x[2] : applied_command(m);
    if (!encoder_on(m)) m->q_meas = m->q, m->qd_meas = m->qd;
}

fmi2Status model_me_exit_initialization(ModelData *m, char *msg) {
    char text[32];
    if (encoder_on(m) && !(m->sample_period > 0.0)) {
        snprintf(msg, MESSAGE_SIZE, "parameter sample_period = %s is not allowed with enc_res > 0 or noise_std > 0 "
                 "in model exchange; the encoder sample period must be > 0",
                 format_real(m->sample_period, text, sizeof(text)));
        return fmi2Error;
    }
    m->start_time = m->time, m->samples = 0.0, m->pending_push = 0, m->last_push_time = -INFINITY;
    if (m->line_delay > 0.0) { /* the command at the start, as the CS plant's first doStep pushes it */
        size_t count = m->count;
        if (delay_push(m, m->time, m->tau_cmd)) {
            snprintf(msg, MESSAGE_SIZE, "out of memory for the delay line");
            return fmi2Error;
        }
        if (m->count > count) m->last_push_time = m->time;
    }
    m->me_running = 1;
    me_publish(m);
    return fmi2OK;
}

fmi2Status model_me_command_set(ModelData *m) {
    if (m->line_delay > 0.0) {
        if (m->time == m->last_push_time && m->count > 1) { /* set again at the time of its entry: replace it */
            DelayEntry *last = &m->entries[m->head + m->count - 1];
            last->value = m->tau_cmd;
            if (last[-1].value == last->value) m->count--, m->last_push_time = -INFINITY; /* set back: no switch */
        } else {
            size_t count = m->count;
            if (delay_push(m, m->time, m->tau_cmd)) return fmi2Fatal;
            if (m->count > count) {
                m->last_push_time = m->time;
                m->pending_push = 1; /* a new time event the importer has not been told of: a step event */
            }
        }
    }
    me_publish(m);
    return fmi2OK;
}

int model_me_non_finite_input(const ModelData *m, char *msg) { return non_finite_input(m, msg); }

void model_me_derivatives(const ModelData *m, double dx[N_STATES]) {
    if (m->me_running) {
        derivatives(m, m->x, applied_command(m), m->tau_dist, dx);
    } else { /* initialization mode: the initial state; a delayed command does not act yet (it was 0 before) */
        double x[N_STATES];
        model_me_get_states(m, x);
        derivatives(m, x, m->sea_delay == 0.0 ? m->tau_cmd : 0.0, m->tau_dist, dx);
    }
}

void model_me_get_states(const ModelData *m, double x[N_STATES]) {
    if (m->me_running) {
        memcpy(x, m->x, sizeof(m->x));
    } else { /* before exitInitializationMode: the initial state of the current parameters */
        x[0] = m->q0, x[1] = m->qd0, x[2] = 0.0, x[3] = 0.0;
    }
}

void model_me_set_states(ModelData *m, const double x[N_STATES]) {
    memcpy(m->x, x, sizeof(m->x));
    me_publish(m);
}

void model_me_nominals(double nominals[N_STATES]) {
    /* q ~ 1 rad, qd ~ 1 rad/s, actuator torque ~ 10 N.m, its rate ~ 10 N.m at 100 rad/s of torque-loop bandwidth */
    nominals[0] = 1.0, nominals[1] = 1.0, nominals[2] = 10.0, nominals[3] = 1e3;
}

int model_me_event(ModelData *m, double *next_time) {
    double t = m->time, eps = event_tolerance(m);
    int defined = 0;
    m->pending_push = 0;
    if (m->line_delay > 0.0) {
        while (m->count > 1 && m->entries[m->head + 1].t <= t + eps) m->head++, m->count--;
        if (m->count > 1) *next_time = m->entries[m->head + 1].t, defined = 1;
    }
    if (encoder_on(m)) {
        /* due: the samples whose time start + k*Ts is at most t + eps (k*Ts as the next-event times are written) */
        double Ts = m->sample_period, due = floor((t + eps - m->start_time) / Ts);
        if (!(due > m->samples)) due = m->samples;
        while (due > m->samples && m->start_time + due * Ts > t + eps) due -= 1.0;
        while (m->start_time + (due + 1.0) * Ts <= t + eps) due += 1.0;
        if (due > m->samples) { /* one reading per event, also when an importer skipped a sample time */
            double previous = m->q_meas;
            m->q_meas = encoder_angle(m, m->x[0]);
            m->qd_meas = (m->q_meas - previous) / (due - m->samples == 1.0 ? Ts : (due - m->samples) * Ts);
            m->samples = due;
        }
        double sample = m->start_time + (m->samples + 1.0) * Ts;
        if (!defined || sample < *next_time) *next_time = sample;
        defined = 1;
    }
    me_publish(m);
    return defined;
}

/* index of a known of the Jacobian (the states, then the inputs tau_cmd, tau_dist), or -1 */
int model_me_known_index(fmi2ValueReference vr) {
    switch (vr) {
    case VR_q: return 0;
    case VR_qd: return 1;
    case VR_sea_torque: return 2;
    case VR_sea_torque_rate: return 3;
    case VR_tau_cmd: return 4;
    case VR_tau_dist: return 5;
    default: return -1;
    }
}

/* row[j] = d unknown / d known j (the knowns of model_me_known_index) in closed form; 1 when vr is no unknown */
int model_me_jacobian_row(const ModelData *m, fmi2ValueReference vr, double row[N_KNOWNS]) {
    int sea = m->sea_wn > 0.0, direct = m->sea_delay == 0.0; /* without delay u_d is tau_cmd itself */
    double wn2 = m->sea_wn * m->sea_wn, c = 2.0 * m->sea_zeta * m->sea_wn;
    for (int j = 0; j < N_KNOWNS; j++) row[j] = 0.0;
    switch (vr) {
    case VR_der_q: row[1] = 1.0; break;
    case VR_der_qd:
        row[0] = -m->mgl * cos(m->x[0]) / m->J, row[1] = -m->b_visc / m->J, row[5] = 1.0 / m->J;
        if (sea) row[2] = 1.0 / m->J;
        else if (direct) row[4] = 1.0 / m->J;
        break;
    case VR_der_sea_torque: row[3] = sea ? 1.0 : 0.0; break;
    case VR_der_sea_torque_rate:
        if (sea) row[2] = -wn2, row[3] = -c, row[4] = direct ? wn2 : 0.0;
        break;
    case VR_q: row[0] = 1.0; break;
    case VR_qd: row[1] = 1.0; break;
    case VR_q_meas: row[0] = encoder_on(m) ? 0.0 : 1.0; break; /* a sampled encoder holds its reading */
    case VR_qd_meas: row[1] = encoder_on(m) ? 0.0 : 1.0; break;
    case VR_tau_act:
        if (sea) row[2] = 1.0;
        else if (direct) row[4] = 1.0;
        break;
    default: return 1;
    }
    return 0;
}
#endif /* MODEL_EXCHANGE */
