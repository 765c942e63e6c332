/* What PIGA's glue files share: its variables (model_glue.c), its inputs (piga_inputs.c)
 * and its stepping (piga_stepping.c, the ODE layer's table). */
#ifndef PIGA_GLUE_H
#define PIGA_GLUE_H

#include "ode_step.h"

/* --- model_glue.c ------------------------------------------------------------------------- */

/* One encoder reading at a communication point: the count (with its noise, drawn only when
 * `draw`) and the velocity increment since the previous reading (none when `first`). */
void piga_read_encoder(Instance *inst, int first, int draw);
/* The outputs of the model state x; a_comp: the compensated specific force if already known
 * (else from the base motion at the instance's time). */
void piga_update_outputs(Instance *inst, const double *a_comp);
/* The ODE layer's restored and state_invalid (ode_step.h). */
int piga_restored(Instance *inst);
const char *piga_state_invalid(const ModelData *m, double t);

/* --- piga_inputs.c ------------------------------------------------------------------------ */

/* The base-motion samples the master gives for a step starting at t. */
void piga_motion_samples(const Instance *inst, double t, MotionSample *x);
/* The base motion the model sees inside a step at the solvers' time tau (t - the ODE
 * layer's origin): the step's hold, or the master's inputs there (intermediate update); *s
 * is the time since its t_k, exact in the solvers' frame. */
const BaseMotion *piga_motion_live(Instance *inst, double tau, double *s);
/* (inline: the hold's case, every evaluation's without intermediate update, is two loads and
 * a subtraction) */
static inline const BaseMotion *piga_motion_at(Instance *inst, double tau, double *s)
{
    if (ode_inputs_live(inst))
        return piga_motion_live(inst, tau, s);
    const BaseMotion *u = &inst->model.motion;
    *s = tau - (u->t_k - ode_origin(inst));
    return u;
}
/* The ODE layer's load_inputs, input_jump and live_inputs (ode_step.h). */
OdeInputs piga_load_inputs(Instance *inst, double t, double t_end, int first);
int piga_input_jump(Instance *inst, double t, double *f_before, double *f_now, double *ewt);
int piga_live_inputs(Instance *inst, double t, int *carries_on);

#endif
