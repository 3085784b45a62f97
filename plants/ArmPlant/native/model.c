/* ArmPlant's native twin: the equations of plants/ArmPlant/arm_dynamics.py, one function each, in the same order
   of floating-point operations (compile with -ffp-contract=off, no fast-math), and the variables of
   arm_plant.py. Tests hold the two FMUs to identical outputs, bit for bit. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define RK4_PHASE_PER_SUBSTEP 0.05 /* largest |lambda|*h of an RK4 substep [rad] */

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

/* One classical RK4 step of h [s] with constant inputs (rk4_step): arm J*qdd = torque + tau_dist - mgl*sin(q)
   - b_visc*qd, actuator tau_act'' = wn^2 (u_d - tau_act) - 2 zeta wn tau_act' (or tau_act = u_d when wn = 0) */
static void rk4_step(const ModelData *m, double x[4], double u_d, double tau_dist, double h) {
    double q = x[0], qd = x[1], ta = x[2], tr = x[3];
    double wn2 = m->sea_wn * m->sea_wn, c = 2.0 * m->sea_zeta * m->sea_wn, J = m->J, mgl = m->mgl, b = m->b_visc;
    int sea = m->sea_wn > 0.0;
    double h2 = 0.5 * h, drive = sea ? tau_dist : u_d + tau_dist;
    double k1q = qd, k1v = ((sea ? ta : 0.0) + drive - mgl * sin(q) - b * qd) / J;
    double k1t = sea ? tr : 0.0, k1r = sea ? wn2 * (u_d - ta) - c * tr : 0.0;
    double q2 = q + h2 * k1q, v2 = qd + h2 * k1v, t2 = ta + h2 * k1t, r2 = tr + h2 * k1r;
    double k2q = v2, k2v = ((sea ? t2 : 0.0) + drive - mgl * sin(q2) - b * v2) / J;
    double k2t = sea ? r2 : 0.0, k2r = sea ? wn2 * (u_d - t2) - c * r2 : 0.0;
    double q3 = q + h2 * k2q, v3 = qd + h2 * k2v, t3 = ta + h2 * k2t, r3 = tr + h2 * k2r;
    double k3q = v3, k3v = ((sea ? t3 : 0.0) + drive - mgl * sin(q3) - b * v3) / J;
    double k3t = sea ? r3 : 0.0, k3r = sea ? wn2 * (u_d - t3) - c * r3 : 0.0;
    double q4 = q + h * k3q, v4 = qd + h * k3v, t4 = ta + h * k3t, r4 = tr + h * k3r;
    double k4q = v4, k4v = ((sea ? t4 : 0.0) + drive - mgl * sin(q4) - b * v4) / J;
    double k4t = sea ? r4 : 0.0, k4r = sea ? wn2 * (u_d - t4) - c * r4 : 0.0;
    double h6 = h / 6.0;
    x[0] = q + h6 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    x[1] = qd + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    x[2] = ta + h6 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
    x[3] = tr + h6 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
}

/* x after `duration` [s] with constant inputs, in equal RK4 substeps no longer than max_substep (integrate) */
static void integrate(const ModelData *m, double x[4], double u_d, double tau_dist, double duration) {
    if (duration <= 0.0) return;
    double n = ceil(duration / max_substep(m) - 1e-9);
    if (n < 1.0) n = 1.0;
    double h = duration / n;
    for (double i = 0.0; i < n; i += 1.0) rk4_step(m, x, u_d, tau_dist, h);
    if (m->sea_wn == 0.0) x[2] = u_d, x[3] = 0.0; /* ideal actuator: the applied torque is the delayed command */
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

static int delay_push(ModelData *m, double t, double value) {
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

/* integrate over [t0, t1] piece by piece where u_d switches; switches within 1e-9*(t1 - t0) of an end snap to it */
static void integrate_delayed(ModelData *m, double t0, double t1) {
    double eps = 1e-9 * (t1 - t0);
    while (m->count > 1 && m->entries[m->head + 1].t <= t0 + eps) m->head++, m->count--;
    double start = t0, value = m->entries[m->head].value;
    for (size_t i = 1; i < m->count; i++) {
        const DelayEntry *e = &m->entries[m->head + i];
        if (e->t >= t1 - eps) break;
        integrate(m, m->x, value, m->tau_dist, e->t - start);
        start = e->t, value = e->value;
    }
    integrate(m, m->x, value, m->tau_dist, t1 - start);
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
                           "noise_std"};
    const double values[] = {m->J, m->mgl, m->b_visc, m->sea_wn, m->sea_zeta, m->sea_delay, m->q0, m->qd0,
                             m->enc_res, m->noise_std};
    char text[32];
    msg[0] = '\0';
    for (int i = 0; i < 10; i++)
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
    m->x[0] = m->q0, m->x[1] = m->qd0;
    python_random_seed(&m->rng, m->seed);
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
    if (m->sea_delay == 0.0) { /* no delay: the held command acts over the whole step */
        integrate(m, m->x, m->tau_cmd, m->tau_dist, h);
    } else {
        if (delay_push(m, t, m->tau_cmd)) {
            snprintf(msg, MESSAGE_SIZE, "out of memory for the delay line");
            return fmi2Error;
        }
        integrate_delayed(m, t, t + h);
    }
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
    default: return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status model_set_real(ModelData *m, fmi2ValueReference vr, double value) {
    switch (vr) {
    case VR_tau_cmd: m->tau_cmd = value; break;
    case VR_tau_dist: m->tau_dist = value; break;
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
    default: return fmi2Error;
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
    return 0;
}
