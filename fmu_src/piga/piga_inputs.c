/* PIGA's inputs: the base-motion samples a master gives (which of its values and derivatives
 * wins), the hold of a communication step and what its change means for the solver, and the
 * inputs at the solver's own times where the master gives them (intermediate update). */
#include <math.h>
#include <string.h>

#include "piga_glue.h"

/* The base-motion inputs, axis by axis. */
static const int A_VR[3] = {VR_a_x0, VR_a_y0, VR_a_z0};
static const int OMEGA_VR[3] = {VR_omega_x0, VR_omega_y0, VR_omega_z0};
static const int DOMEGA_VR[3] = {VR_domega_x0, VR_domega_y0, VR_domega_z0};

/* The core's input_derivative_range (instance.h): the slope of omega_i is an angular
 * acceleration, which domega_i declares the range of. */
const VariableInfo *model_input_derivative_range(unsigned vr, int order)
{
    for (int i = 0; i < 3; i++)
        if (order == 1 && vr == (unsigned)OMEGA_VR[i])
            return &MODEL_VARIABLES[DOMEGA_VR[i]];
    return NULL;
}

/* The master's input derivative of order k of vr for this step, or NAN if it gave none. */
static double piga_input_derivative(const Instance *inst, int vr, int k)
{
    return inst->input_derivative_set[vr] & (1u << (k - 1)) ? inst->input_derivative[vr][k - 1]
                                                            : NAN;
}

/* The base-motion samples at t (docs/dynamics.md, "Inputs"). The slope of omega_i is
 *  1. domega_i, once the master has set it (it is connected), unless estimate_domega;
 *  2. else the order-1 derivative of omega_i the master set for this step;
 *  3. else, with estimate_domega, the derivative of the parabola through the last three
 *     omega_i samples;
 *  4. else 0 (the zero-order hold).
 * The curvature is the order-2 derivative of omega_i, else the order-1 derivative of domega_i,
 * where the master set one; the specific force ramps with its order-1 derivative.
 * The inputs are in the case frame; the hold is in the gimbals' base frame 0, into which
 * every sample is rotated here (the misalignment). Where the master gives the curvature of
 * some axes only, a misaligned instrument mixes the axes, and the hold finds all three. */
void piga_motion_samples(const Instance *inst, double t, MotionSample *x)
{
    const double *r = inst->real;
    const PigaParameters *p = &inst->model.params;
    const int estimate = p->estimate_domega;
    double estimated[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < 3; i++)
        x->omega[i] = r[OMEGA_VR[i]];
    piga_case_to_base(p, x->omega, x->omega);
    if (estimate) {  /* from the base-frame samples the hold keeps, back to the case's axes */
        base_rate_hold_estimate_domega(&inst->model.motion, inst->model.ode.started, t,
                                       x->omega, estimated);
        piga_base_to_case(p, estimated, estimated);
    }
    for (int i = 0; i < 3; i++) {
        const double a_rate = piga_input_derivative(inst, A_VR[i], 1);
        const double slope = piga_input_derivative(inst, OMEGA_VR[i], 1);
        const double curvature = piga_input_derivative(inst, OMEGA_VR[i], 2);
        x->a[i] = r[A_VR[i]];
        x->a_rate[i] = isnan(a_rate) ? 0.0 : a_rate;
        x->domega[i] = inst->input_set[DOMEGA_VR[i]] && !estimate ? r[DOMEGA_VR[i]]
                     : !isnan(slope) ? slope
                     : estimate ? estimated[i] : 0.0;
        x->curvature[i] = !isnan(curvature) ? curvature
                        : piga_input_derivative(inst, DOMEGA_VR[i], 1);
    }
    piga_case_to_base(p, x->a, x->a);
    piga_case_to_base(p, x->a_rate, x->a_rate);
    piga_case_to_base(p, x->domega, x->domega);
    piga_case_to_base(p, x->curvature, x->curvature);  /* (a NaN, not given, spreads) */
}

/* The hold of the step [t, t_end] (base_rate_hold.c) from the samples at t; at the first step
 * also the integrated state z of the start state, whose rates are relative to the base rate
 * at the start. The right-hand side depends on the base rate, not on its derivative: where
 * the rate carries on (blended, or an exact corner) with the same specific force and no new
 * noise sample, it is continuous at t. */
OdeInputs piga_load_inputs(Instance *inst, double t, double t_end, int first)
{
    ModelData *m = &inst->model;
    BaseMotion *u = &m->motion;
    /* Constant inputs, as the hold held them in the step before, and none set to other
     * values since (the core's inputs_as_loaded): the samples would be those of the step
     * before, which the hold found unchanged, and base_rate_hold_continue changes nothing
     * that test reads. Not with estimate_domega, whose samples depend on the time. */
    const int constant = !first && m->params.pickoff_noise <= 0.0;
    if (constant && inst->inputs_as_loaded && !m->params.estimate_domega) {
        base_rate_hold_continue(u, t, t_end);
        return ODE_INPUTS_SAME;
    }
    MotionSample x;
    piga_motion_samples(inst, t, &x);
    if (constant && base_rate_hold_unchanged(u, &x)) {
        base_rate_hold_continue(u, t, t_end);  /* the same constant inputs: the fast path */
        inst->inputs_as_loaded = 1;
        return ODE_INPUTS_SAME;
    }
    inst->inputs_as_loaded = 0;
    inst->res.before = *u;
    const HoldChange hold = base_rate_hold_next(u, !first, t, t_end, &x);
    int changed = hold.changed;
    if (m->params.pickoff_noise > 0.0) {  /* a new sample held over this step */
        u->pickoff_noise = m->params.pickoff_noise * noise_normal(&m->noise);
        changed = 1;
    }
    if (first) {
        inst->res.rates.valid = 0;  /* (the parameters may be new) */
        piga_momenta(&m->params, m->x, x.omega, piga_spin_momentum(&m->params, u, 0.0),
                     m->ode.z);
        return ODE_INPUTS_SAME;  /* (ignored: nothing to compare with yet) */
    }
    if (!changed)
        return ODE_INPUTS_SAME;
    return hold.smooth && !hold.a_changed && m->params.pickoff_noise <= 0.0
         ? ODE_INPUTS_CONTINUOUS : ODE_INPUTS_JUMP;
}

/* The right-hand side with the step before's hold and with this step's, and the error
 * weights at this step's base rate at t: for the layer's test of the jump's size. */
int piga_input_jump(Instance *inst, double t, double *f_before, double *f_now, double *ewt)
{
    ModelData *m = &inst->model;
    double omega[3];
    piga_base_rate(&m->motion, t, omega, NULL);
    if (piga_derivatives(&m->params, &inst->res.before, t - inst->res.before.t_k, m->ode.z,
                         f_before) != 0
        || piga_derivatives(&m->params, &m->motion, t - m->motion.t_k, m->ode.z, f_now) != 0
        || piga_error_weights(&m->params, m->ode.z, omega,
                              piga_spin_momentum(&m->params, &m->motion, t - m->motion.t_k),
                              inst->rtol, ewt) != 0)
        return -1;
    return 0;
}

/* --- intermediate update: the master's inputs at the solver's own times ------------------ */

/* The base motion the model sees at tau inside a step: the step's hold, or, in a step with
 * intermediate update, the inputs the master gives at t = origin + tau (the hold's where it
 * leaves one out) as a hold of length 0 there, exact at the only time it is used at. The
 * master is asked once per time: Newton iterations and the Jacobian's columns share one
 * answer. The hold's t_k is absolute: tau - (t_k - origin) is s without the rounding of
 * origin + tau (2.4e-7 s at 1.7e9 s). */
const BaseMotion *piga_motion_live(Instance *inst, double tau, double *s)
{
    ModelResources *r = &inst->res;
    const BaseMotion *u = &inst->model.motion;
    const double origin = ode_origin(inst), s_hold = tau - (u->t_k - origin);
    *s = 0.0;
    if (tau == r->sample_time)
        return &r->sample;
    /* (origin + tau may round an ulp out of the step, where the master is not asked) */
    const double t = fmin(fmax(origin + tau, inst->step_start), inst->step_end);
    r->sample_inputs = instance_intermediate_inputs(inst, t);
    double omega[3], domega[3], a[3];
    piga_base_rate_since(u, s_hold, omega, domega);
    piga_specific_force_since(u, s_hold, a);
    const double *v = inst->real;
    const uint8_t *given = inst->intermediate_set;
    const PigaParameters *p = &inst->model.params;
    BaseMotion *x = &r->sample;
    memset(x, 0, sizeof *x);
    /* the master's inputs are in the case frame: the hold's where it gives none, there too */
    piga_base_to_case(p, omega, omega);
    piga_base_to_case(p, domega, domega);
    piga_base_to_case(p, a, a);
    for (int i = 0; i < 3; i++) {
        x->omega_k[i] = given[OMEGA_VR[i]] ? v[OMEGA_VR[i]] : omega[i];
        x->domega[i] = given[DOMEGA_VR[i]] ? v[DOMEGA_VR[i]] : domega[i];
        x->a[i] = given[A_VR[i]] ? v[A_VR[i]] : a[i];
    }
    piga_case_to_base(p, x->omega_k, x->omega_k);
    piga_case_to_base(p, x->domega, x->domega);
    piga_case_to_base(p, x->a, x->a);
    x->t_k = t;
    x->pickoff_noise = u->pickoff_noise;
    r->sample_time = tau;
    return x;
}

/* The master gives this step's inputs at the solver's times if it sets any input when asked
 * at the step's start t (a master that answers with nothing gets the hold). They carry on
 * where they equal what it gave at t at the end of the step before. */
int piga_live_inputs(Instance *inst, double t, int *carries_on)
{
    if (!instance_offers_intermediate_update(inst))
        return 0;  /* FMI 2.0, or a master without the callback: the hold, at no cost */
    ModelResources *r = &inst->res;
    const BaseMotion before = r->sample;
    const double tau = t - ode_origin(inst);
    const int known = r->sample_time == tau;  /* what the master gave at t in the step before */
    r->sample_time = NAN;
    double s;
    const BaseMotion *x = piga_motion_at(inst, tau, &s);
    if (r->sample_inputs == 0)
        return 0;
    *carries_on = known && memcmp(before.omega_k, x->omega_k, sizeof x->omega_k) == 0
               && memcmp(before.a, x->a, sizeof x->a) == 0;
    return 1;
}
