/* PIGA's ODE for the ODE layer (ode_step.h): the right-hand side in momentum form, its error
 * weights, the integrator of its regime, the conditions under which its result means
 * nothing, and its outputs from the integrated state. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "piga_glue.h"
#include "servo.h"

/* |beta| beyond which the servo has lost the gimbal (about 29 deg; a real instrument's stops
 * are far closer to the null). */
#define SERVO_LOST_BETA 0.5
/* A gimbal rate relative to the case beyond which the gimbals whirl (160 rev/s: 50 times the
 * declared base rate range, 10 times the fastest free-gimbal rate seen inside the declared
 * input ranges; beyond it runs no longer agree across tolerances). Servo on, alpha_dot is the
 * measurement (H alpha_dot balances m l a) and is not bounded; beta_dot is. */
#define WHIRL_RATE 1e3

/* What the root functions watch: each is positive while all is well. */
enum { ROOT_SERVO_LOST, ROOT_ALPHA_WHIRL, ROOT_BETA_WHIRL, N_ROOTS };

static int piga_ode_rhs(Instance *inst, double tau, const double *z, double *zdot)
{
    double s;
    const BaseMotion *u = piga_motion_at(inst, tau, &s);
    return piga_derivatives(&inst->model.params, u, s, z, zdot) != 0 ? -1 : 0;
}

/* piga_derivatives takes its time s only through the hold's rate and force and the rotor's
 * hunting (the layer asks only without intermediate inputs) */
static int piga_ode_autonomous(Instance *inst)
{
    return inst->model.params.H_hunting == 0.0 && base_rate_hold_is_steady(&inst->model.motion);
}

/* The compensator's states enter dz/dt only through the motor torque, subtracted from
 * Q_alpha in dp_alpha/dt, and through the filter's own rate, both affine in them
 * (servo_state_gradients): their two columns, exactly */
static unsigned piga_ode_constant_columns(Instance *inst, double *jac)
{
    const PigaParameters *p = &inst->model.params;
    for (int i = 0; i < PIGA_NX; i++)
        jac[i * PIGA_NX + X_SERVO_INT] = jac[i * PIGA_NX + X_SERVO_FILT] = 0.0;
    if (p->servo_on) {
        double torque_by_int, torque_by_filt, filter_by_filt;
        servo_state_gradients(p, &torque_by_int, &torque_by_filt, &filter_by_filt);
        jac[Z_P_ALPHA * PIGA_NX + X_SERVO_INT] = -torque_by_int;
        jac[Z_P_ALPHA * PIGA_NX + X_SERVO_FILT] = -torque_by_filt;
        jac[X_SERVO_FILT * PIGA_NX + X_SERVO_FILT] = filter_by_filt;
    }
    return 1u << X_SERVO_INT | 1u << X_SERVO_FILT;
}

/* piga_rates, remembered: a step's end, where the loss margins are checked, is the next
 * step's start, where the solver asks for the error weights, and with constant inputs both
 * take the rates at the same base rate (a tenth of a BDF step's instructions). Keyed on all
 * it depends on but the parameters, which a new run or a restore changes (they forget it). */
static int piga_rates_at(Instance *inst, const double *z, const double omega[3], double H,
                         double *x)
{
    PigaRatesMemo *r = &inst->res.rates;
    if (r->valid && memcmp(r->z, z, sizeof r->z) == 0
        && memcmp(r->omega, omega, sizeof r->omega) == 0 && memcmp(&r->H, &H, sizeof H) == 0) {
        memcpy(x, r->x, sizeof r->x);
        return 0;
    }
    r->valid = 0;
    if (piga_rates(&inst->model.params, z, omega, H, x) != 0)
        return -1;
    memcpy(r->z, z, sizeof r->z);
    memcpy(r->omega, omega, sizeof r->omega);
    r->H = H;
    memcpy(r->x, x, sizeof r->x);
    r->valid = 1;
    return 0;
}

static int piga_ode_weights(Instance *inst, const double *z, double *ewt)
{
    /* (at the hold's start: the weights need the rates roughly only) */
    const ModelData *m = &inst->model;
    double x[PIGA_NX];
    if (piga_rates_at(inst, z, m->motion.omega_k, piga_spin_momentum(&m->params, &m->motion, 0.0),
                      x) != 0)
        return -1;
    return piga_error_weights_of(&m->params, z, x, inst->rtol, ewt);
}

/* The integrator of the run (docs/performance.md): the servo loop is stiff (closed-loop poles
 * down to -6.8e3 1/s), BDF's field, and with it the automatic choice follows the inputs; the
 * free gimbals are not, and a high-order explicit Runge-Kutta method takes far fewer, cheaper
 * steps, and loses no history at input jumps. */
static OdeMethod piga_ode_method(const Instance *inst)
{
    const PigaParameters *p = &inst->model.params;
    if (p->solver == ODE_BDF || p->solver == ODE_ERK)
        return (OdeMethod)p->solver;
    return p->servo_on ? ODE_AUTO : ODE_ERK;
}

/* The conditions under which a step's result means nothing, as functions of the model state
 * x (rates relative to the base), each positive while all is well. */
static void piga_margins_of(const PigaParameters *p, const double *x, double *g)
{
    g[ROOT_SERVO_LOST] = p->servo_on ? SERVO_LOST_BETA - fabs(x[X_BETA]) : 1.0;
    g[ROOT_ALPHA_WHIRL] = p->servo_on ? 1.0 : WHIRL_RATE - fabs(x[X_ALPHA_DOT]);
    g[ROOT_BETA_WHIRL] = WHIRL_RATE - fabs(x[X_BETA_DOT]);
}

/* ... of the integrated state z at the solvers' time tau: root functions, so that the solver
 * stops where they begin inside a step. */
static int piga_ode_margins(Instance *inst, double tau, const double *z, double *g)
{
    double omega[3], x[PIGA_NX], s;
    const BaseMotion *u = piga_motion_at(inst, tau, &s);
    piga_base_rate_since(u, s, omega, NULL);
    if (piga_rates_at(inst, z, omega, piga_spin_momentum(&inst->model.params, u, s), x) != 0)
        return -1;
    piga_margins_of(&inst->model.params, x, g);
    return 0;
}

/* Whether the state at the instance's time is lost (the servo has lost the inner gimbal, or
 * the gimbals whirl), and why; `found` names the roots the solver stopped at (NULL: check
 * the state itself). */
static int piga_ode_lost(Instance *inst, const int *found, char *why, size_t size)
{
    const double *x = inst->model.x;  /* the state at the instance's time (its outputs') */
    double g[N_ROOTS];
    piga_margins_of(&inst->model.params, x, g);
    const int servo_lost = found ? found[ROOT_SERVO_LOST] != 0 : g[ROOT_SERVO_LOST] < 0.0;
    const int alpha_whirl = found ? found[ROOT_ALPHA_WHIRL] != 0 : g[ROOT_ALPHA_WHIRL] < 0.0;
    const int beta_whirl = found ? found[ROOT_BETA_WHIRL] != 0 : g[ROOT_BETA_WHIRL] < 0.0;
    if (servo_lost)
        snprintf(why, size, "the servo lost the inner gimbal at t = %.17g: |beta| reached %g "
                 "rad (limit %g rad; check the servo gains, docs/servo.md)", inst->time,
                 fabs(x[X_BETA]), SERVO_LOST_BETA);
    else if (beta_whirl && inst->model.params.servo_on)
        snprintf(why, size, "the servo lost the inner gimbal at t = %.17g: |beta_dot| reached "
                 "%g rad/s (limit %g rad/s; check the servo gains, docs/servo.md)",
                 inst->time, fabs(x[X_BETA_DOT]), WHIRL_RATE);
    else if (alpha_whirl || beta_whirl)
        snprintf(why, size, "the gimbals whirl at t = %.17g: |%s| reached %g rad/s (limit %g "
                 "rad/s); results beyond it mean nothing", inst->time,
                 alpha_whirl ? "alpha_dot" : "beta_dot",
                 fabs(x[alpha_whirl ? X_ALPHA_DOT : X_BETA_DOT]), WHIRL_RATE);
    else
        return 0;
    return 1;
}

/* The model state x at the instance's time from the integrated state z, a_comp for it (the
 * base motion at the end of the step just taken), the encoder and the outputs. */
static const char *piga_ode_outputs(Instance *inst)
{
    double omega[3], domega[3], a[3], a_comp, s;
    const BaseMotion *u = piga_motion_at(inst, inst->time - ode_origin(inst), &s);
    piga_base_rate_since(u, s, omega, domega);
    piga_specific_force_since(u, s, a);
    if (piga_observe(&inst->model.params, inst->model.ode.z, omega, domega, a,
                     piga_spin_momentum(&inst->model.params, u, s), inst->model.x, &a_comp) != 0)
        return "singular mass matrix";
    piga_read_encoder(inst, 0, 1);
    piga_update_outputs(inst, &a_comp);
    return NULL;
}

const OdeModel model_ode = {
    .rhs = piga_ode_rhs,
    .error_weights = piga_ode_weights,
    .method = piga_ode_method,
    .load_inputs = piga_load_inputs,
    .autonomous = piga_ode_autonomous,
    .constant_columns = piga_ode_constant_columns,
    .input_jump = piga_input_jump,
    .live_inputs = piga_live_inputs,
    .n_roots = N_ROOTS,
    .loss_margins = piga_ode_margins,
    .lost = piga_ode_lost,
    .outputs = piga_ode_outputs,
    .restored = piga_restored,
    .state_invalid = piga_state_invalid,
};
