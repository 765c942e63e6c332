/* CVODE glue: one BDF integrator with a dense direct linear solver per FMU instance, created
 * once and re-initialised cheaply where the state or the inputs jump. */
#ifndef PIGA_SOLVER_H
#define PIGA_SOLVER_H

#include <stddef.h>

/* Right-hand side: returns 0 on success, > 0 for a recoverable failure (CVODE retries with a
 * smaller step), < 0 to abort. */
typedef int (*SolverRhs)(double t, const double *x, double *xdot, void *user);
/* Receives CVODE's own messages: warnings (is_warning = 1) and the reasons of failures. */
typedef void (*SolverMessage)(void *user, int is_warning, const char *function,
                              const char *message);

typedef struct Solver Solver;

/* Returns NULL on allocation failure. nominal[i] scales the absolute tolerance of state i. */
Solver *solver_create(int n, SolverRhs rhs, SolverMessage message, void *user);
void solver_free(Solver *s);

/* Tolerances: rtol relative, rtol * nominal[i] absolute. Returns 0 or a CVODE flag. */
int solver_set_tolerances(Solver *s, double rtol, const double *nominal);

/* Restart the integration from x0 at t0 (after a jump of state or inputs). */
int solver_reinit(Solver *s, double t0, const double *x0);

/* Integrate to t_out (CVODE may step beyond it and interpolates). *t_reached must hold the
 * step's start on entry. On success (return 0) x holds the state at t_out = *t_reached; on
 * failure (a CVODE flag < 0) x and *t_reached hold the last usable state and its time, or
 * are unchanged. A non-finite result is a failure. */
int solver_advance(Solver *s, double t_out, double *x, double *t_reached);

/* Human-readable name of a CVODE return flag. */
const char *solver_flag_name(int flag);

/* Work counters since creation (for benchmarks and tests). */
typedef struct { long steps, rhs_evals, jac_evals, reinits; } SolverStats;
void solver_stats(const Solver *s, SolverStats *stats);

#endif
