/* An N_Vector of the model's state length (MODEL_ODE_STATES), fixed at compile time: the data
 * are stored in the vector itself and every operation is one loop of constant length, which
 * the compiler unrolls. With 6 states SUNDIALS' serial vector spent more instructions in its
 * dispatch to helper functions and its loops' set-up than in the arithmetic (38 % of a BDF
 * step). The operations compute what the serial vector computes, in the same order, so the
 * results are the same bits (where the serial vector's fused linear combination and ScaleAdd
 * differ from the plain sums, the cases are kept); the linear combination is the ODE layer's
 * element-wise one (ode_solver.c before), the same bits as the serial vector's fused one.
 *
 * It implements everything CVODE and ARKODE's ERKStep call, with a dense direct solver (the
 * required operations of SUNDIALS 6.4's tables, the fused ones and the vector-array scale and
 * constant). Operations only an iterative or MPI-parallel user would call are left NULL. */
#ifndef ODE_SMALL_VECTOR_H
#define ODE_SMALL_VECTOR_H

#include <sundials/sundials_nvector.h>

#include "model_config.h"

#ifndef MODEL_ODE_STATES
#error "small_vector.h needs MODEL_ODE_STATES (the model's model_config.h)"
#endif

#define SMALL_VECTOR_N MODEL_ODE_STATES

/* Before a loop over the state: unrolled completely where the compiler knows how (GCC, Clang;
 * gcc -O2 left the 6-element loops rolled, 3 of every 7 instructions loop control). */
#if defined(__GNUC__) || defined(__clang__)
#define SMALL_UNROLL _Pragma("GCC unroll 16")
#else
#define SMALL_UNROLL
#endif

/* Whether the n entries of v are all finite: finite * 0 is a zero, inf and NaN give NaN, so
 * one test for all (no branch per entry; the ODE layer checks every f and every step's state). */
static inline int small_all_finite(const double *v, int n)
{
    double zeros = 0.0;
    SMALL_UNROLL
    for (int i = 0; i < n; i++)
        zeros += v[i] * 0.0;
    return zeros == 0.0;
}

/* A new vector of SMALL_VECTOR_N elements, all 0; NULL on allocation failure. Destroy it with
 * N_VDestroy. */
N_Vector small_vector_new(SUNContext ctx);

/* Whether v is a small vector (one made by small_vector_new or cloned from one). */
int small_vector_is(N_Vector v);

/* The data of a small vector: SMALL_VECTOR_N elements (NULL for an empty clone). */
static inline sunrealtype *small_vector_data(N_Vector v)
{
    return *(sunrealtype **)v->content;  /* the content's first member (small_vector.c) */
}

#endif
