/* The ODE layer's stepping policy (ode_step.h): which integrator runs, when it restarts, how a
 * communication step is taken and how its failures are reported. */
#include <math.h>
#include <string.h>

#include "ode_step.h"
#include "small_vector.h"

#define NZ MODEL_ODE_STATES  /* the length of z */

/* Communication steps in a row that contradict the integrator in use before the automatic
 * choice changes it: a single jump (a step input, a master's one-off correction) does not. */
#define REGIME_STEPS 2

/* The solvers integrate in the time since an origin (OdeData.t_origin), the start time, so
 * that a run starting at a large time (Unix time, 1.7e9 s, where a double resolves 2.4e-7 s)
 * integrates as one starting at 0. Where that time has grown beyond ORIGIN_SPAN, the next
 * step restarts with the origin moved to its start: the solvers' time at a step's start
 * stays below 2^16 s, resolved to 1.5e-11 s. */
#define ORIGIN_SPAN 65536.0

/* Steps shorter than this relative to max(1, |t - t_origin|) are below what the solvers
 * resolve: a restart there fails ("tout too close to t0") and the time arithmetic loses
 * digits. With the origin they are at most 1e-12 max(1, ORIGIN_SPAN) = 6.6e-8 s long. */
#define TINY_STEP 1e-12

/* What the model's loss message may hold (the logger's own buffer is 1024). */
#define WHY_SIZE 512

static int ode_rhs(double t, const double *z, double *zdot, void *user)
{
    const int flag = model_ode.rhs(user, t, z, zdot);
    if (flag != 0)
        return flag;
    /* 1, recoverable: CVODE retries with a smaller step */
    return small_all_finite(zdot, NZ) ? 0 : 1;
}

static int ode_weights(const double *z, double *ewt, void *user)
{
    Instance *inst = user;
    if (model_ode.error_weights)
        return model_ode.error_weights(inst, z, ewt);
    /* rtol relative plus rtol absolute, as for states of nominal size 1 */
    for (int i = 0; i < NZ; i++)
        ewt[i] = 1.0 / (inst->rtol * (fabs(z[i]) + 1.0));
    return 0;
}

static int ode_roots(double t, const double *z, double *g, void *user)
{
    return model_ode.loss_margins(user, t, z, g);
}

/* CVODE and ARKODE explain their failures before the step returns STATUS_DISCARD. */
static void ode_message(void *user, int is_warning, const char *function, const char *message)
{
    if (is_warning)
        log_warning((Instance *)user, "CVODE %s: %s", function, message);
    else
        log_discard((Instance *)user, "CVODE %s: %s", function, message);
}

/* What the model knows of its right-hand side, for the held regime's exprb43 */
static int ode_autonomous(void *user)
{
    Instance *inst = user;  /* (intermediate inputs move with the solver's time) */
    return !inst->res.ode.live && model_ode.autonomous(inst);
}

static unsigned ode_constant_columns(void *user, double *jac)
{
    return model_ode.constant_columns((Instance *)user, jac);
}

static OdeMethod ode_choice(const Instance *inst)
{
    return model_ode.method ? model_ode.method(inst) : ODE_AUTO;
}

/* The integrator a run starts with, before any input has been seen. */
static void ode_start_regime(Instance *inst)
{
    const OdeMethod choice = ode_choice(inst);
    inst->model.ode.method = choice == ODE_AUTO ? ODE_BDF : choice;
    inst->model.ode.regime_steps = 0;
}

/* The integrator of the FMU state's regime (OdeData.method) and its error weights; logs. */
static int ode_set_tolerances(Instance *inst)
{
    ode_solver_select(inst->res.ode.solver, (OdeMethod)inst->model.ode.method);
    const int flag = ode_solver_set_weights(inst->res.ode.solver, ode_weights);
    if (flag != 0)
        log_error(inst, "%s: %s refused the tolerances (%s)", inst->call,
                  ode_solver_method_name(inst->res.ode.solver), ode_solver_flag_name(flag));
    return flag;
}

/* The automatic choice follows how the inputs behave: BDF while they are smooth (its history
 * carries over the communication points), the explicit Runge-Kutta method while they jump at
 * every step (a master without derivatives: BDF would restart at order 1 each step, about 50
 * steps per 1 ms for PIGA, where a one-step method loses nothing). `jumpy`: this step's
 * inputs change the right-hand side beyond what BDF's error control absorbs. The change
 * happens at a restart (a jump restarts anyway; back to BDF costs one restart). */
static void ode_follow_regime(Instance *inst, int jumpy)
{
    OdeData *d = &inst->model.ode;
    if (ode_choice(inst) != ODE_AUTO)
        return;
    const int contradicts = d->method == ODE_BDF ? jumpy : !jumpy;
    d->regime_steps = contradicts ? d->regime_steps + 1 : 0;
    if (d->regime_steps < REGIME_STEPS)
        return;
    d->method = d->method == ODE_BDF ? ODE_ERK : ODE_BDF;
    d->regime_steps = 0;
    d->restart = 1;
    ode_solver_select(inst->res.ode.solver, (OdeMethod)d->method);
    ode_solver_set_held(inst->res.ode.solver, d->method == ODE_ERK, inst->rtol);
    log_event(inst, "%s: %s from t = %.17g on (the inputs %s)", inst->call,
              ode_solver_method_name(inst->res.ode.solver), inst->time,
              jumpy ? "jump at every step" : "are smooth again");
}

/* Whether the right-hand side's jump at t, over the step CVODE is about to try, exceeds its
 * local error tolerance: CVODE would then fail its error test, possibly many times, so a
 * restart (with its own initial step choice) is cheaper. */
static int ode_jump_needs_restart(Instance *inst, double t)
{
    double f_before[NZ], f_now[NZ], ewt[NZ];
    if (!model_ode.input_jump || model_ode.input_jump(inst, t, f_before, f_now, ewt) != 0)
        return 1;
    const double h = inst->model.ode.next_step;
    double sum = 0.0;
    for (int i = 0; i < NZ; i++) {
        const double e = (f_now[i] - f_before[i]) * h * ewt[i];
        sum += e * e;
    }
    return !(sum / NZ <= 1.0);
}

/* The model's inputs of the step [t, t_end], and whether the solver must stop or restart for
 * them; returns whether they are `jumpy` (ode_follow_regime).
 *
 * Any change of the inputs changes the right-hand side from t on. If the solver has stepped
 * past t with the old inputs, or the change is beyond what its error control absorbs, it
 * restarts at t. While the inputs keep changing, it stops at each step's end, so that the
 * next step's inputs take over where its history ends. Inputs under which the right-hand
 * side is continuous need neither. */
static int ode_load_inputs(Instance *inst, double t, double t_end)
{
    OdeData *d = &inst->model.ode;
    OdeSolver *solver = inst->res.ode.solver;
    const int first = !d->started;
    const OdeInputs inputs = model_ode.load_inputs
                           ? model_ode.load_inputs(inst, t, t_end, first) : ODE_INPUTS_SAME;
    if (first) {  /* z is the start state: nothing to compare with yet */
        d->restart = 1;
        d->started = 1;
        d->varying = 0;
        return 0;
    }
    if (inputs == ODE_INPUTS_SAME) {
        d->varying = 0;
        return 0;
    }
    /* (whether BDF would restart: for BDF, and for the automatic choice's regime) */
    const int bdf_view = ode_solver_method(solver) == ODE_BDF || ode_choice(inst) == ODE_AUTO;
    const int jumpy = bdf_view && inputs == ODE_INPUTS_JUMP && ode_jump_needs_restart(inst, t);
    if (ode_solver_method(solver) == ODE_ERK || jumpy
        || ode_solver_stepped_past(solver, t - d->t_origin))
        d->restart = 1;  /* (a one-step method restarts for nothing but one f) */
    d->varying = 1;
    return jumpy;
}

/* Where the master gives this step's inputs at the solver's times (model_ode.live_inputs),
 * they are the right-hand side's: the solver keeps its history where they carry on what the
 * master gave at this time at the end of the step before, and restarts where they jump (an
 * exact impulse, as with the hold), where it has stepped past t, or where `restart` (the
 * first step, a restored or tiny step). The solver then stops at the step's end: the master
 * is asked for times inside the step only. Returns whether they do. */
static int ode_begin_live(Instance *inst, int restart)
{
    if (!model_ode.live_inputs)
        return 0;
    OdeData *d = &inst->model.ode;
    const double t = inst->time;
    int carries_on = 0;
    inst->res.ode.live = 1;  /* while the model asks, and for the step if the master gives */
    if (!model_ode.live_inputs(inst, t, &carries_on)) {
        inst->res.ode.live = 0;
        return 0;
    }
    d->restart = restart || !carries_on
              || ode_solver_stepped_past(inst->res.ode.solver, t - d->t_origin);
    return 1;
}

/* Logs and returns STATUS_DISCARD if the model says its state at inst->time is lost. */
static Status ode_check_lost(Instance *inst, const int *found)
{
    char why[WHY_SIZE];
    if (model_ode.lost && model_ode.lost(inst, found, why, sizeof why)) {
        log_discard(inst, "%s: %s", inst->call, why);
        return STATUS_DISCARD;
    }
    return STATUS_OK;
}

/* The outputs at the end of a step that reached t_end (or stopped at inst->time); 0, or -1
 * after logging what failed. */
static int ode_step_outputs(Instance *inst)
{
    const char *failed = model_ode.outputs(inst);
    if (failed) {
        log_error(inst, "%s: %s at t = %.17g", inst->call, failed, inst->time);
        return -1;
    }
    return 0;
}

/* A step below the solvers' resolution: one classical Runge-Kutta step of z over
 * [t, t_end] with the inputs of the step before, which carry on (such a step is the end of
 * the previous one, as the last step of accumulated time is). Its local error,
 * (h lambda)^5 / 120 relative, is below 1e-18 for h lambda <= 7e-4: for PIGA lambda is up to
 * 1e4 1/s (the fastest closed-loop pole is 6.8e3), the largest tiny step 6.6e-8 s (TINY_STEP).
 * Returns 0, or -1 if the right-hand side fails. */
static int ode_rk4(Instance *inst, double t_end)
{
    OdeData *d = &inst->model.ode;
    const double t = inst->time - d->t_origin, h = t_end - inst->time;
    static const double C[4] = {0.0, 0.5, 0.5, 1.0}, W[4] = {1.0, 2.0, 2.0, 1.0};
    double k[NZ], y[NZ], sum[NZ] = {0};
    for (int s = 0; s < 4; s++) {
        for (int i = 0; i < NZ; i++)
            y[i] = d->z[i] + (s ? C[s] * h * k[i] : 0.0);
        if (ode_rhs(t + C[s] * h, y, k, inst) != 0)
            return -1;
        for (int i = 0; i < NZ; i++)
            sum[i] += W[s] * k[i];
    }
    for (int i = 0; i < NZ; i++)
        d->z[i] += h / 6.0 * sum[i];
    d->restart = 1;  /* z moved outside the solver */
    return 0;
}

static Status ode_tiny_step(Instance *inst, double t_end, double *reached)
{
    OdeData *d = &inst->model.ode;
    const int first = !d->started;
    if (first)  /* the inputs, and z, start from the samples at t */
        ode_load_inputs(inst, inst->time, t_end);
    if (ode_rk4(inst, t_end) != 0) {
        log_discard(inst, "%s: the right-hand side is not finite in the step of %g s at "
                    "t = %.17g", inst->call, t_end - inst->time, inst->time);
        return STATUS_DISCARD;
    }
    inst->time = *reached = t_end;
    if (ode_step_outputs(inst) != 0)
        return STATUS_ERROR;
    if (first)  /* inputs held over a step that short would spoil the next step's estimates */
        d->started = 0;
    return ode_check_lost(inst, NULL);
}

static Status ode_solver_step(Instance *inst, double t_end, double *reached)
{
    OdeData *d = &inst->model.ode;
    OdeSolver *solver = inst->res.ode.solver;
    const int restart = d->restart || !d->started;
    const int started = d->started;
    int restarted = 0;
    int jumpy = ode_load_inputs(inst, inst->time, t_end);
    if (ode_begin_live(inst, restart))  /* the master's inputs, not the model's hold */
        jumpy = started && d->restart && !restart;
    if (started)
        ode_follow_regime(inst, jumpy);
    if (d->restart) {
        /* the automatic choice's ERK is the regime of inputs that jump at every step, which
         * exprb43 integrates; a fixed choice, and the free gimbals' ERK, keep ERKStep.
         * exprb43's restarts start with the next step size it reported (its first step's
         * proposal, ode_solver.c), ERKStep's with the last step, as before. */
        const int held = ode_choice(inst) == ODE_AUTO && d->method == ODE_ERK;
        ode_solver_set_held(solver, held, inst->rtol);
        const int flag = ode_solver_reinit(solver, inst->time - d->t_origin, d->z,
                                           held ? d->next_step : d->last_step);
        if (flag != 0) {
            log_error(inst, "%s: %s could not restart (%s)", inst->call,
                      ode_solver_method_name(solver), ode_solver_flag_name(flag));
            return STATUS_ERROR;
        }
        log_event(inst, "%s: solver restarted at t = %.17g", inst->call, inst->time);
        d->restart = 0;
        restarted = 1;
    }
    /* ERK: every step ends at the communication point; its interpolant is far less accurate
     * than its steps (a one-step method pays nothing for the stop but the shorter step) */
    const int stop = d->varying || ode_solver_method(solver) == ODE_ERK || inst->res.ode.live;
    const double t_start = inst->time;
    double tau = t_start - d->t_origin;
    const int flag = ode_solver_advance(solver, t_end - d->t_origin, stop, d->z, &tau);
    /* outputs belong to the time reached (within the step: the origin's rounding) */
    *reached = flag != 0 ? fmin(fmax(d->t_origin + tau, t_start), t_end) : t_end;
    inst->time = *reached;
    if (restarted || ode_solver_integrated(solver)) {  /* (else what they were: no calls) */
        d->last_step = ode_solver_last_step(solver);
        d->next_step = ode_solver_next_step_size(solver);
    }
    if (ode_step_outputs(inst) != 0)
        return STATUS_ERROR;
    if (flag == ODE_ROOT) {  /* lost inside the step: stop where it happened */
        int found[ODE_MAX_ROOTS] = {0};
        ode_solver_roots_found(solver, found);
        d->restart = 1;
        if (ode_check_lost(inst, found) == STATUS_DISCARD)
            return STATUS_DISCARD;
        log_discard(inst, "%s: stopped at t = %.17g", inst->call, inst->time);
        return STATUS_DISCARD;
    }
    if (flag != 0) {
        log_discard(inst, "%s: %s stopped at t = %.17g before %.17g (%s)", inst->call,
                    ode_solver_method_name(solver), *reached, t_end,
                    ode_solver_flag_name(flag));
        d->restart = 1;
        return STATUS_DISCARD;
    }
    /* Lost at the start already (roots see only crossings): say so now rather than let the
     * solver grind through it. */
    return ode_check_lost(inst, NULL);
}

/* --- the core's hooks (instance.h) ------------------------------------------------------ */

int model_create(Instance *inst)
{
    OdeResources *r = &inst->res.ode;
    r->live = 0;
    r->solver = ode_solver_create(NZ, ode_rhs, ode_message, inst);
    if (r->solver)
        ode_solver_set_structure(r->solver, model_ode.autonomous ? ode_autonomous : NULL,
                                 model_ode.constant_columns ? ode_constant_columns : NULL);
    if (r->solver && model_ode.n_roots > 0 && model_ode.loss_margins
        && ode_solver_set_roots(r->solver, model_ode.n_roots, ode_roots) != 0) {
        ode_solver_free(r->solver);
        r->solver = NULL;
    }
    return r->solver ? 0 : -1;
}

void model_free(Instance *inst)
{
    ode_solver_free(inst->res.ode.solver);
    inst->res.ode.solver = NULL;
}

Status model_do_step(Instance *inst, double t_end, double *reached)
{
    OdeData *d = &inst->model.ode;
    inst->res.ode.live = 0;  /* tiny steps carry on the inputs of the step before */
    if (!(fabs(inst->time - d->t_origin) <= ORIGIN_SPAN)) {
        /* before the inputs and the test below: the model's times are in the new frame */
        d->t_origin = inst->time;
        d->restart = 1;
    }
    const double since = fabs(inst->time - d->t_origin);  /* at most ORIGIN_SPAN */
    const Status status = t_end - inst->time < TINY_STEP * (since > 1.0 ? since : 1.0)
                        ? ode_tiny_step(inst, t_end, reached)
                        : ode_solver_step(inst, t_end, reached);
    inst->res.ode.live = 0;  /* outside a step the model sees its hold */
    return status;
}

/* A snapshot restarts the solver in the original too, so a restored copy continues
 * bit-identically. */
void model_snapshot_taken(Instance *inst)
{
    inst->model.ode.restart = 1;
}

int model_restored(Instance *inst)
{
    inst->model.ode.restart = 1;
    if (model_ode.restored && model_ode.restored(inst) != 0)
        return -1;
    if (inst->state & (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED))
        return ode_set_tolerances(inst) != 0 ? -1 : 0;
    return 0;
}

const char *model_state_invalid(const ModelData *m, double t)
{
    const char *why = model_ode.state_invalid ? model_ode.state_invalid(m, t) : NULL;
    if (why)
        return why;
    const OdeData *d = &m->ode;
    if (!ode_state_finite(d))
        return "holds a model state that is not a finite number";
    if (((d->started | d->restart | d->varying) & ~1)
        || (d->method != ODE_BDF && d->method != ODE_ERK)
        || d->regime_steps < 0 || d->regime_steps >= REGIME_STEPS)
        return "holds invalid flags";
    if (!(d->last_step >= 0.0 && d->last_step < HUGE_VAL)
        || !(d->next_step >= 0.0 && d->next_step < HUGE_VAL))
        return "holds an invalid step size";
    if (!isfinite(d->t_origin))
        return "holds an invalid time origin";
    return NULL;
}

/* --- what the layer offers its models --------------------------------------------------- */

void ode_reset(Instance *inst)
{
    OdeData *d = &inst->model.ode;
    memset(d->z, 0, sizeof d->z);
    d->started = 0;
    d->restart = 1;
    d->varying = 0;
    d->last_step = 0.0;
    d->next_step = 0.0;
    d->t_origin = 0.0;
    ode_start_regime(inst);
}

Status ode_initialize(Instance *inst)
{
    OdeData *d = &inst->model.ode;
    ode_start_regime(inst);
    if (ode_set_tolerances(inst) != 0)
        return STATUS_ERROR;
    d->restart = 1;
    d->last_step = 0.0;
    d->next_step = 0.0;
    d->t_origin = inst->time;  /* the start time: a run at 0 integrates in t itself */
    d->started = 0;  /* the inputs at the start are part of the initial condition */
    return STATUS_OK;
}

int ode_state_finite(const OdeData *d)
{
    for (int i = 0; i < NZ; i++)
        if (!isfinite(d->z[i]))
            return 0;
    return 1;
}
