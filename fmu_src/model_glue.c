/* The PIGA model behind the FMI layer: parameters and inputs from the variable table into
 * the model, model state into the outputs, the base motion of a communication step, the
 * encoder, and the right-hand side CVODE integrates. */
#include <math.h>
#include <string.h>

#include "instance.h"
#include "servo.h"

/* Absolute tolerance of state i is rtol * STATE_NOMINAL[i]. */
static const double STATE_NOMINAL[PIGA_NX] = {1.0, 1.0, 1e-3, 1e-2, 1e-4, 1e-3};

void instance_load_parameters(Instance *inst)
{
    const double *r = inst->real;
    PigaParameters *p = &inst->params;
    p->m = r[VR_m]; p->l = r[VR_l]; p->H = r[VR_H];
    p->J_X1 = r[VR_J_X1]; p->J_Y1 = r[VR_J_Y1]; p->J_Z1 = r[VR_J_Z1];
    p->J_X1Y1 = r[VR_J_X1Y1]; p->J_X1Z1 = r[VR_J_X1Z1]; p->J_Y1Z1 = r[VR_J_Y1Z1];
    p->I_X2 = r[VR_I_X2]; p->I_Y2 = r[VR_I_Y2]; p->I_Z2 = r[VR_I_Z2];
    p->J_X2Y2 = r[VR_J_X2Y2]; p->J_X2Z2 = r[VR_J_X2Z2]; p->J_Y2Z2 = r[VR_J_Y2Z2];
    p->M_X1R = r[VR_M_X1R]; p->M_Y2R = r[VR_M_Y2R];
    p->servo_on = inst->boolean[VR_servo_on] != fmi2False;
    p->servo_kp = r[VR_servo_kp]; p->servo_ki = r[VR_servo_ki]; p->servo_kd = r[VR_servo_kd];
    p->servo_tau = r[VR_servo_tau]; p->c_Y2 = r[VR_c_Y2];
    p->counts_per_rev = inst->integer[VR_counts_per_rev];
    p->pickoff_noise = r[VR_pickoff_noise];
    p->encoder_noise = r[VR_encoder_noise];
    p->noise_seed = inst->integer[VR_noise_seed];
}

void instance_start_state(Instance *inst)
{
    inst->x[X_ALPHA] = inst->real[VR_alpha_start];
    inst->x[X_ALPHA_DOT] = inst->real[VR_alpha_dot_start];
    inst->x[X_BETA] = inst->real[VR_beta_start];
    inst->x[X_BETA_DOT] = inst->real[VR_beta_dot_start];
    inst->x[X_SERVO_INT] = 0.0;
    inst->x[X_SERVO_FILT] = inst->real[VR_beta_start];  /* derivative path starts at rest */
}

void instance_encoder_reading(Instance *inst, int first, int draw)
{
    const PigaParameters *p = &inst->params;
    const double noise = draw && p->encoder_noise > 0.0
                       ? p->encoder_noise * noise_normal(&inst->noise) : 0.0;
    const int32_t now = piga_encoder_reading(p, inst->x[X_ALPHA], noise);
    const int32_t before = first ? now : inst->integer[VR_pulses];
    const uint32_t diff = (uint32_t)now - (uint32_t)before;  /* exact across the 2^32 wrap */
    int32_t counts;
    memcpy(&counts, &diff, sizeof counts);
    inst->integer[VR_pulses] = now;
    inst->real[VR_dV_ind] = p->counts_per_rev > 0  /* checked at initialization */
        ? counts * (6.283185307179586 / p->counts_per_rev) * p->H / (p->m * p->l) : 0.0;
}

void instance_update_outputs(Instance *inst)
{
    const double *x = inst->x;
    const double scale = inst->params.H / (inst->params.m * inst->params.l);
    inst->real[VR_alpha] = x[X_ALPHA];
    inst->real[VR_alpha_dot] = x[X_ALPHA_DOT];
    inst->real[VR_beta] = x[X_BETA];
    inst->real[VR_beta_dot] = x[X_BETA_DOT];
    const double pickoff = x[X_BETA] + inst->motion.pickoff_noise;
    inst->real[VR_M_D] = servo_torque(&inst->params, x, pickoff);
    inst->real[VR_beta_pickoff] = pickoff;
    inst->real[VR_V_ind] = scale * x[X_ALPHA];
    inst->real[VR_a_ind] = scale * x[X_ALPHA_DOT];
    /* The base motion at the output time: the end of the step just taken (so a_comp does not
     * feed inputs set for the next step through), or the inputs themselves before any step. */
    static const int omega_vr[3] = {VR_omega_x0, VR_omega_y0, VR_omega_z0};
    static const int domega_vr[3] = {VR_domega_x0, VR_domega_y0, VR_domega_z0};
    static const int a_vr[3] = {VR_a_x0, VR_a_y0, VR_a_z0};
    const BaseMotion *u = &inst->motion;
    double omega[3], domega[3], a[3];
    for (int i = 0; i < 3; i++) {
        if (inst->motion_started) {
            omega[i] = u->omega_k[i] + u->domega[i] * (inst->time - u->t_k);
            domega[i] = u->domega[i];
            a[i] = u->a[i];
        } else {
            omega[i] = inst->real[omega_vr[i]];
            domega[i] = inst->real[domega_vr[i]];
            a[i] = inst->real[a_vr[i]];
        }
    }
    inst->real[VR_a_comp] = piga_compensated_specific_force(&inst->params, x, omega, domega, a);
}

int instance_rhs(double t, const double *x, double *xdot, void *user)
{
    Instance *inst = user;
    if (piga_derivatives(&inst->params, &inst->motion, t, x, xdot) != 0)
        return -1;
    for (int i = 0; i < PIGA_NX; i++)
        if (!isfinite(xdot[i]))
            return 1;  /* recoverable: CVODE retries with a smaller step, then gives up */
    return 0;
}

int instance_set_tolerances(Instance *inst)
{
    return solver_set_tolerances(inst->solver, inst->rtol, STATE_NOMINAL);
}

/* CVODE explains its failures before fmi2DoStep returns fmi2Discard. */
void instance_solver_message(void *user, int is_warning, const char *function,
                             const char *message)
{
    if (is_warning)
        log_warning((Instance *)user, "CVODE %s: %s", function, message);
    else
        log_discard((Instance *)user, "CVODE %s: %s", function, message);
}

/* Inputs of the step starting at t, and whether the solver must restart there. The base rate
 * of a step starts from the omega_* inputs; where that differs from the rate the previous
 * step ended with, the base has made a rate jump, i.e. an angular-acceleration impulse, and
 * the gimbal rates jump with it. With this, the first-order hold of a sampled rate stays
 * consistent with its derivative over many steps, not only within one. Continuous inputs
 * (constant, or a rate ramp with constant domega_*) need no restart. Returns 0, or -1 if the
 * jump cannot be computed. */
int instance_load_motion(Instance *inst, double t)
{
    const double *r = inst->real;
    BaseMotion *u = &inst->motion;
    const double omega_new[3] = {r[VR_omega_x0], r[VR_omega_y0], r[VR_omega_z0]};
    if (inst->motion_started) {
        double jump[3];
        int jumped = 0;
        for (int i = 0; i < 3; i++) {
            const double omega_end = u->omega_k[i] + u->domega[i] * (t - u->t_k);
            jump[i] = omega_new[i] - omega_end;
            /* a master sampling omega(t) = w0 + dw t differs from the hold's extrapolation by
             * rounding only: no jump, and no solver restart for it */
            if (fabs(jump[i]) <= 1e-14 * fmax(1.0, fabs(omega_end)))
                jump[i] = 0.0;
            jumped |= jump[i] != 0.0;
        }
        if (jumped) {
            if (piga_rate_jump(&inst->params, inst->x, jump) != 0)
                return -1;
            inst->solver_restart = 1;
        }
    }
    const double a_new[3] = {r[VR_a_x0], r[VR_a_y0], r[VR_a_z0]};
    const double domega_new[3] = {r[VR_domega_x0], r[VR_domega_y0], r[VR_domega_z0]};
    /* A changed specific force or angular acceleration makes the right-hand side jump: CVODE,
     * which may have stepped past t with the old inputs, restarts from the state at t. */
    for (int i = 0; i < 3; i++)
        if (a_new[i] != u->a[i] || domega_new[i] != u->domega[i])
            inst->solver_restart = 1;
    for (int i = 0; i < 3; i++) {
        u->a[i] = a_new[i];
        u->omega_k[i] = omega_new[i];
        u->domega[i] = domega_new[i];
    }
    if (inst->params.pickoff_noise > 0.0) {  /* a new sample held over this step */
        u->pickoff_noise = inst->params.pickoff_noise * noise_normal(&inst->noise);
        inst->solver_restart = 1;
    }
    u->t_k = t;
    inst->motion_started = 1;
    return 0;
}

