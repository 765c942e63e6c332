/* The exponential Rosenbrock method exprb43 (Hochbruck, Ostermann and Schweitzer 2009: three
 * stages, order 4, an embedded order-3 solution for the error estimate) for the held regime
 * (ode_solver.c): it takes the Jacobian's linear part exactly, so the fast closed-loop modes
 * that a held input excites at every communication step cost it no steps. Everything is on
 * stack arrays of the model's state length; nothing allocates. */
#ifndef ODE_EXPRB43_H
#define ODE_EXPRB43_H

#include "small_vector.h"

#define EXPRB_N SMALL_VECTOR_N

typedef double ExprbMatrix[EXPRB_N][EXPRB_N];

/* phi_k(A) into P[k] for k = 1..4 and phi_k(A/2) into Ph[k] for k = 1, 2 (phi_0 = exp,
 * phi_(k+1)(z) = (phi_k(z) - 1/k!) / z), what exprb43 uses; the other entries are work space. Returns 0,
 * or -1 if A is not finite. */
int exprb43_phi(ExprbMatrix A, ExprbMatrix P[5], ExprbMatrix Ph[5]);

/* Right-hand side f(t, y): 0, > 0 recoverable (a smaller step may do), < 0 fatal. */
typedef int (*ExprbRhs)(double t, const double *y, double *f, void *user);

/* One step of size h from (t, y) with f0 = f(t, y), J its Jacobian and ft its derivative in
 * t: the new state into
 * y_new and the weighted RMS norm of the error estimate (weights ewt) into *err. Returns 0,
 * the right-hand side's non-zero return, or 1 (a smaller step may do) if h J is not
 * finite. */
int exprb43_try(ExprbRhs rhs, void *user, double t, double h, const double *y,
                const double *f0, ExprbMatrix J, const double *ft, const double *ewt,
                double *y_new, double *err);

#endif
