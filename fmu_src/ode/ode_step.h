/* The ODE layer: the stepping policy any model that integrates an ODE needs, on the
 * integrators of ode_solver.c. A model describes its ODE in one table, model_ode (below); the
 * layer then writes the core's hooks model_do_step, model_create, model_free,
 * model_snapshot_taken, model_restored and model_state_invalid, and does
 *   - the integrator per regime: BDF or the explicit Runge-Kutta method as the model asks,
 *     or the automatic choice, which follows the inputs (BDF while they are smooth, ERK while
 *     they jump at every step: BDF would restart at order 1 each step);
 *   - the restarts: where the inputs jump beyond what the error control absorbs, where the
 *     solver has stepped past a change, after FMU states and tiny steps;
 *   - the solvers' time, measured from an origin (ode_origin), so that they never see a
 *     large absolute time, and steps below their resolution (one classical Runge-Kutta
 *     step);
 *   - the stop at a root of the model's loss margins inside a step, and the loss reported
 *     as Discard, the solver's failures as Discard or Error with its messages;
 *   - inputs from the master at the solver's own times (FMI 3.0 intermediate update), where
 *     the model asks for them.
 * The model writes its variable glue (model_reset, model_exit_initialization, optionally
 * model_refresh and model_output_derivative) and calls ode_reset and ode_initialize from it
 * (docs/adding-a-model.md). */
#ifndef ODE_STEP_H
#define ODE_STEP_H

#include <stddef.h>

#include "instance.h"

/* What the inputs of a step did at its start, as the model's load_inputs sees them. */
typedef enum {
    ODE_INPUTS_SAME,        /* the right-hand side carries on unchanged */
    ODE_INPUTS_CONTINUOUS,  /* changed, but the right-hand side is continuous at the start:
                             * only a solver that has stepped past it restarts */
    ODE_INPUTS_JUMP,        /* the right-hand side jumps at the start */
} OdeInputs;

/* A model's ODE. z is the integrated state (MODEL_ODE_STATES entries, OdeData.z); functions
 * return 0 on success unless said otherwise. Entries marked optional may be NULL. rhs and
 * loss_margins get the solvers' time tau = t - ode_origin(inst); the others the
 * instance's time t. */
typedef struct {
    /* dz/dt at tau. > 0: recoverable (the solver retries with a smaller step), < 0: abort.
     * The layer treats a non-finite dz/dt as recoverable. */
    int (*rhs)(Instance *inst, double t, const double *z, double *zdot);
    /* Optional: the solver's error weights 1 / (tolerated local error) at z. NULL: relative
     * and absolute tolerance inst->rtol on every entry. */
    int (*error_weights)(Instance *inst, const double *z, double *ewt);
    /* Optional: the integrator of the run, ODE_BDF, ODE_ERK or ODE_AUTO (follow the inputs;
     * starts with BDF). NULL: ODE_AUTO. */
    OdeMethod (*method)(const Instance *inst);
    /* Optional: take the inputs of the step [t, t_end] into the model's data (its hold) and
     * say what they did. first: the first step of the run, when the model also sets z from
     * its start state (its return is then ignored). NULL: the inputs never change dz/dt. */
    OdeInputs (*load_inputs)(Instance *inst, double t, double t_end, int first);
    /* Optional: whether rhs is the same function of z at every tau of the step just loaded
     * (1), so that an integrator that takes dz/dt's time derivative knows it is zero without
     * evaluating it. NULL: it may move with tau. */
    int (*autonomous)(Instance *inst);
    /* Optional: the columns of d(dz/dt)/dz that are the same at every z and tau (dz/dt
     * affine in those entries of z), into jac (row-major, MODEL_ODE_STATES square; only those
     * columns), for the held regime's integrator, which then takes them from here instead of
     * by differences; returns the bit mask of the columns set. NULL: none. */
    unsigned (*constant_columns)(Instance *inst, double *jac);
    /* Optional: after ODE_INPUTS_JUMP, dz/dt at (t, z) with the step before's inputs and with
     * this step's, and the error weights there, so that the layer restarts only where the
     * jump exceeds what the error control absorbs. NULL: every jump restarts (BDF). */
    int (*input_jump)(Instance *inst, double t, double *f_before, double *f_now,
                      double *ewt);
    /* Optional: whether the master gives this step's inputs at the solver's own times, asked
     * at the step's start t with OdeResources.live set (1: it does, *carries_on: they carry on
     * what it gave at t at the end of the step before, so that the solver need not restart).
     * NULL: never (the model's hold of each step). */
    int (*live_inputs)(Instance *inst, double t, int *carries_on);
    /* Optional, with n_roots > 0: n_roots margins g of z at tau, each positive while the
     * model's result means something; the solver stops where one stops being positive. */
    int n_roots;
    int (*loss_margins)(Instance *inst, double t, const double *z, double *g);
    /* Optional: whether the model's state at inst->time is lost; found: the margins the solver
     * stopped at (n_roots entries), NULL: judge the state itself. Returns 1 with what
     * happened in why (logged as Discard after the API function's name), else 0. NULL:
     * never lost. */
    int (*lost)(Instance *inst, const int *found, char *why, size_t size);
    /* The outputs from z at inst->time, at the end of a step. NULL on success, else what
     * failed (logged as an error, with the time). */
    const char *(*outputs)(Instance *inst);
    /* Optional: the model's part of model_restored (instance.h), before the layer restarts
     * from the state with its integrator. 0, or -1 after logging. NULL: nothing to do. */
    int (*restored)(Instance *inst);
    /* Optional: the model's part of model_state_invalid (instance.h), checked before the
     * layer's OdeData. NULL: the rest of ModelData is plausible. */
    const char *(*state_invalid)(const ModelData *m, double t);
} OdeModel;

/* Written by the model (its stepping). */
extern const OdeModel model_ode;

/* --- what the layer offers its models ----------------------------------------------------- */

/* In model_reset, after the parameters are loaded: nothing integrated yet, the run's
 * integrator, a restart first. */
void ode_reset(Instance *inst);
/* In model_exit_initialization, after the parameters are checked: the run's integrator and
 * its error weights, a start from the model's start state. OK, or Error after logging. */
Status ode_initialize(Instance *inst);
/* Whether z is finite (for the model's state_invalid, where its message covers z too). */
int ode_state_finite(const OdeData *d);
/* Whether this step's inputs come from the master at the solver's times (OdeResources.live);
 * inline: the right-hand side asks at every evaluation. */
static inline int ode_inputs_live(const Instance *inst)
{
    return inst->res.ode.live;
}
/* The origin of the solvers' time: rhs and loss_margins get tau = t - ode_origin(inst). A
 * time t_a of the model's own (absolute) is tau - (t_a - ode_origin) after it, exactly
 * where t_a is near the origin, which origin + tau would not be (its rounding at 1.7e9 s is
 * 1.2e-7 s). The start time (0 for a run from 0: tau = t), moved to a restart's time
 * where the solvers' time would grow large. */
static inline double ode_origin(const Instance *inst)
{
    return inst->model.ode.t_origin;
}

#endif
