/* The ODE layer's integrators: per FMU instance one CVODE BDF integrator with a dense direct
 * linear solver and one ARKODE explicit Runge-Kutta integrator, created once and
 * re-initialised cheaply where the state or the inputs jump, and for the held regime the
 * exponential integrator exprb43 (ode_solver_set_held). ode_step.c decides which one runs
 * and when it restarts. */
#ifndef ODE_SOLVER_H
#define ODE_SOLVER_H

#include <stddef.h>

/* Right-hand side: returns 0 on success, > 0 for a recoverable failure (CVODE retries with a
 * smaller step), < 0 to abort. */
typedef int (*OdeRhs)(double t, const double *x, double *xdot, void *user);
/* Error weights: ewt[i] = 1 / (the tolerated local error of state i) at state y; returns 0,
 * or non-zero if they cannot be formed. */
typedef int (*OdeWeights)(const double *y, double *ewt, void *user);
/* Receives CVODE's own messages: warnings (is_warning = 1) and the reasons of failures. */
typedef void (*OdeMessage)(void *user, int is_warning, const char *function,
                           const char *message);

/* Root functions: g[i] crosses zero where something the caller must stop at happens inside
 * a step (a servo losing its gimbal); returns 0, or non-zero if they cannot be evaluated. */
typedef int (*OdeRoots)(double t, const double *y, double *g, void *user);

/* ode_solver_advance's return when it stopped at a root of the root functions */
#define ODE_ROOT 1
#define ODE_MAX_ROOTS 8

typedef struct OdeSolver OdeSolver;

/* The integrators an OdeSolver holds: CVODE's BDF (stiff problems, such as PIGA's servo loop)
 * and ARKODE's explicit Runge-Kutta (Fehlberg 13-7-8; non-stiff ones, and inputs that jump).
 * ODE_AUTO is no integrator but the choice that follows the inputs (ode_step.h). The values
 * are those of PIGA's parameter `solver` in its modelDescription.xml. */
typedef enum { ODE_AUTO = 0, ODE_BDF = 1, ODE_ERK = 2 } OdeMethod;

/* Which one the next restart and steps use (from a restart on: call ode_solver_reinit next). */
void ode_solver_select(OdeSolver *s, OdeMethod method);
OdeMethod ode_solver_method(const OdeSolver *s);
/* For messages: "CVODE", "ARKODE ERKStep" or "exprb43" (ERK in the held regime). */
const char *ode_solver_method_name(const OdeSolver *s);

/* Returns NULL on allocation failure. */
OdeSolver *ode_solver_create(int n, OdeRhs rhs, OdeMessage message, void *user);
void ode_solver_free(OdeSolver *s);

/* Error weights from a function instead of tolerances (CVODE's rtol is then unused). Returns
 * 0 or a CVODE flag. */
int ode_solver_set_weights(OdeSolver *s, OdeWeights weights);

/* Watch n_roots root functions from now on (once, after ode_solver_create: it allocates).
 * Returns 0 or a CVODE flag. */
int ode_solver_set_roots(OdeSolver *s, int n_roots, OdeRoots roots);
/* After ODE_ROOT: which root functions crossed zero (found[i] non-zero), n_roots entries. */
int ode_solver_roots_found(OdeSolver *s, int *found);

/* Restart the integration from x0 at t0 (after a jump of state or inputs); h_first > 0 is
 * the first step to try (ERK; the caller keeps it in the FMU state, so that restarts are
 * reproducible), 0 the solver's own estimate. */
int ode_solver_reinit(OdeSolver *s, double t0, const double *x0, double h_first);

/* The held regime (from the next restart on, with ODE_ERK selected): held = 1 for inputs that
 * jump at every communication step, which the exponential integrator exprb43 (exprb43.h)
 * takes in place of ERKStep: each held input excites the fast closed-loop modes, which it
 * integrates exactly through the Jacobian, where ERKStep resolves them in many steps
 * (docs/performance.md). Its steps end at every t_out. rtol scales its difference-quotient
 * Jacobian's increments (with the error weights). 0: ERKStep, as a fixed choice. */
void ode_solver_set_held(OdeSolver *s, int held, double rtol);
/* What the caller knows of the right-hand side, for exprb43's steps (asked at each):
 * autonomous: 1 where it does not move with t over the current advance (its time
 * derivative is then zero, the bits its forward difference would give, without the
 * evaluation); constant_columns: writes the Jacobian's columns that are constant into jac
 * (row-major, n x n) and returns their bit mask (bit j: column j), the others by
 * differences. Either may be NULL. */
typedef int (*OdeAutonomous)(void *user);
typedef unsigned (*OdeConstantColumns)(void *user, double *jac);
void ode_solver_set_structure(OdeSolver *s, OdeAutonomous autonomous,
                              OdeConstantColumns constant_columns);

/* The size of the last step taken (0 if none). */
double ode_solver_last_step(const OdeSolver *s);

/* Integrate to t_out. With stop_at_t_out CVODE's last step ends exactly at t_out; without,
 * CVODE may step beyond it and interpolates. *t_reached must hold the step's start on entry.
 * On success (return 0) x holds the state at t_out = *t_reached; at a root (ODE_ROOT) the
 * state at the root and its time; on failure (a CVODE flag < 0) x and *t_reached hold the
 * last usable state and its time, or are unchanged. A non-finite result is a failure. */
int ode_solver_advance(OdeSolver *s, double t_out, int stop_at_t_out, double *x,
                      double *t_reached);

/* Whether CVODE has integrated beyond t (so a change of the right-hand side from t on needs
 * a restart at t). */
int ode_solver_stepped_past(const OdeSolver *s, double t);

/* The step size CVODE will try next (0 if unknown). */
double ode_solver_next_step_size(const OdeSolver *s);

/* Whether the last ode_solver_advance called the integrator: where it did not, and nothing
 * restarted it since, the last and next step sizes are those it reported before. */
int ode_solver_integrated(const OdeSolver *s);

/* Human-readable name of a CVODE return flag. */
const char *ode_solver_flag_name(int flag);

/* Work counters since creation (for benchmarks and tests). */
typedef struct { long steps, rhs_evals, jac_evals, reinits; } OdeSolverStats;
void ode_solver_stats(const OdeSolver *s, OdeSolverStats *stats);

#endif
