#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "dq_jacobian.h"
#include "ode_solver.h"
#include "small_dense.h"
#include "small_vector.h"

/* Per communication step; a step that needs more has met a problem the user must see. */
#define MAX_INTERNAL_STEPS 100000  /* bounds one communication step to about 0.2 s (BDF) */

/* ARKODE's explicit Runge-Kutta table for the free gimbals (non-stiff): Fehlberg 13-7-8 was
 * the fastest at equal accuracy in the issue-16 prototype. */
#define ERK_TABLE ARKODE_FEHLBERG_13_7_8

struct OdeSolver {
    int n;
    OdeMethod method;        /* which integrator is in use */
    SUNContext ctx;
    void *cvode;
    void *erk;                  /* ARKODE ERKStep memory */
    N_Vector y, abstol;
    N_Vector ewt;          /* Jacobian work: the error weights */
    SUNMatrix jac;
    SUNLinearSolver linsol;
    OdeRhs rhs;
    OdeWeights weights;
    OdeRoots roots;
    int n_roots;
    double g_last[ODE_MAX_ROOTS];  /* the root functions at the last internal step's end */
    double t_g_last;
    int g_valid;
    int pending;                      /* a located crossing beyond the last t_out, at: */
    double t_pending;
    int found[ODE_MAX_ROOTS];      /* of the last ODE_ROOT return (or the pending one) */
    OdeMessage message;
    void *user;
    long reinits;
    int error_reported;         /* CVODE reported an error inside the current CVode call */
    int stop_time_set;          /* a stop time may still be set in CVODE */
    int warming_up;             /* the right-hand side is y' = 0 (warm_up) */
    int held;                   /* ERK's controller is the held regime's (ode_solver_set_held) */
    int integrated;             /* the last ode_solver_advance called CVode or ERKStepEvolve */
    OdeSolverStats before_reinit;  /* CVODE's counters restart at every CVodeReInit */
};

static int call_rhs(OdeSolver *s, double t, const double *y, double *ydot)
{
    if (s->warming_up) {
        memset(ydot, 0, (size_t)s->n * sizeof ydot[0]);
        return 0;
    }
    return s->rhs(t, y, ydot, s->user);
}

static int cvode_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    return call_rhs(data, t, small_vector_data(y), small_vector_data(ydot));
}

/* Registered only for its side effect: with a step post-processing function ARKODE 6.4
 * recomputes f after every step, instead of wrongly reusing the last stage of tables whose
 * last node is c = 1 but which are not first-same-as-last (Fehlberg 13-7-8; fixed in 6.7). */
static int erk_postprocess(sunrealtype t, N_Vector y, void *data)
{
    (void)t;
    (void)y;
    (void)data;
    return 0;
}

static int dq_rhs(double t, const double *y, double *ydot, void *user)
{
    return call_rhs(user, t, y, ydot);
}

/* The difference quotient of CVODE's own (dq_jacobian.h), on storage allocated once, so a
 * communication step allocates nothing. */
static int cvode_jacobian(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data,
                          N_Vector tmp1, N_Vector tmp2, N_Vector tmp3)
{
    OdeSolver *s = data;
    (void)tmp2;
    (void)tmp3;
    return dq_jacobian_dense(s->cvode, t, y, fy, J, s->ewt, tmp1, dq_rhs, s);
}

static int cvode_weights(N_Vector y, N_Vector ewt, void *data)
{
    OdeSolver *s = data;
    return s->weights(small_vector_data(y), small_vector_data(ewt), s->user) == 0 ? 0 : -1;
}

static void cvode_error(int code, const char *module, const char *function, char *msg,
                        void *data)
{
    OdeSolver *s = data;
    (void)module;
    if (code != CV_WARNING)
        s->error_reported = 1;
    if (s->message)
        s->message(s->user, code == CV_WARNING, function, msg);
}

/* CVODE's first step after CVodeInit allocates (cvLsInitialize clones the Jacobian matrix
 * for its saved copy); later re-initialisations reuse that. One step of y' = 0 here does it
 * at instantiation, so that no communication step allocates. */
static int warm_up(OdeSolver *s)
{
    s->warming_up = 1;
    sunrealtype t = 0.0;
    const int flag = CVode(s->cvode, 1.0, s->y, &t, CV_ONE_STEP);
    N_VConst(0.0, s->y);
    const int erk_flag = ERKStepEvolve(s->erk, 1.0, s->y, &t, ARK_ONE_STEP);  /* the same */
    s->warming_up = 0;
    N_VConst(0.0, s->y);
    return flag < 0 || erk_flag < 0 || CVodeReInit(s->cvode, 0.0, s->y) != CV_SUCCESS
           || ERKStepReset(s->erk, 0.0, s->y) != ARK_SUCCESS ? -1 : 0;
}

OdeSolver *ode_solver_create(int n, OdeRhs rhs, OdeMessage message, void *user)
{
    OdeSolver *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->n = n;
    s->rhs = rhs;
    s->message = message;
    s->user = user;
    if (SUNContext_Create(NULL, &s->ctx) != 0) {
        free(s);
        return NULL;
    }
    s->cvode = CVodeCreate(CV_BDF, s->ctx);
    /* The vector and the dense solver of the model's state length (small_vector.h,
     * small_dense.h): with 6 states SUNDIALS' serial vector and dense solver spent most of a
     * BDF step in dispatch and loop set-up. The integrators' vectors are clones of y. */
    s->y = n == SMALL_VECTOR_N ? small_vector_new(s->ctx) : NULL;
    s->abstol = s->y ? N_VClone(s->y) : NULL;
    s->ewt = s->y ? N_VClone(s->y) : NULL;
    s->jac = SUNDenseMatrix(n, n, s->ctx);
    s->linsol = s->y && s->jac ? small_dense_solver(s->y, s->jac, s->ctx) : NULL;
    if (!s->cvode || !s->y || !s->abstol || !s->ewt || !s->jac || !s->linsol) {
        ode_solver_free(s);
        return NULL;
    }
    N_VConst(1e-12, s->abstol);
    s->erk = ERKStepCreate(cvode_rhs, 0.0, s->y, s->ctx);
    if (!s->erk || ERKStepSetUserData(s->erk, s) != ARK_SUCCESS
        || ERKStepSetErrHandlerFn(s->erk, cvode_error, s) != ARK_SUCCESS
        || ERKStepSetTableNum(s->erk, ERK_TABLE) != ARK_SUCCESS
        /* its steps end at the communication points: the interpolant serves only to locate a
         * loss inside a step, where a cubic does, without the quintic's extra evaluations */
        || ERKStepSetInterpolantDegree(s->erk, 3) != ARK_SUCCESS
        || ERKStepSetPostprocessStepFn(s->erk, erk_postprocess) != ARK_SUCCESS
        || ERKStepSetMaxNumSteps(s->erk, MAX_INTERNAL_STEPS) != ARK_SUCCESS
        || ERKStepSStolerances(s->erk, 1e-8, 1e-12) != ARK_SUCCESS) {
        ode_solver_free(s);
        return NULL;
    }
    if (CVodeSetErrHandlerFn(s->cvode, cvode_error, s) != CV_SUCCESS
        || CVodeInit(s->cvode, cvode_rhs, 0.0, s->y) != CV_SUCCESS
        || CVodeSetUserData(s->cvode, s) != CV_SUCCESS
        || CVodeSVtolerances(s->cvode, 1e-8, s->abstol) != CV_SUCCESS
        || CVodeSetLinearSolver(s->cvode, s->linsol, s->jac) != CV_SUCCESS
        || CVodeSetJacFn(s->cvode, cvode_jacobian) != CV_SUCCESS
        || CVodeSetMaxNumSteps(s->cvode, MAX_INTERNAL_STEPS) != CV_SUCCESS
        || warm_up(s) != 0) {
        ode_solver_free(s);
        return NULL;
    }
    return s;
}

void ode_solver_free(OdeSolver *s)
{
    if (!s)
        return;
    if (s->cvode)
        CVodeFree(&s->cvode);
    if (s->erk)
        ERKStepFree(&s->erk);
    if (s->linsol)
        SUNLinSolFree(s->linsol);
    if (s->jac)
        SUNMatDestroy(s->jac);
    if (s->y)
        N_VDestroy(s->y);
    if (s->abstol)
        N_VDestroy(s->abstol);
    if (s->ewt)
        N_VDestroy(s->ewt);
    if (s->ctx)
        SUNContext_Free(&s->ctx);
    free(s);
}

/* Root functions are checked once per internal step, on the state the step ends with, not
 * by CVODE's root finding: in CV_NORMAL mode that interpolates the state at every return and
 * evaluates them there (30 % of a doStep with constant inputs, where most communication
 * steps take no internal step). A crossing is then located on the step's interpolant. */
int ode_solver_set_roots(OdeSolver *s, int n_roots, OdeRoots roots)
{
    if (n_roots < 1 || n_roots > ODE_MAX_ROOTS)
        return CV_ILL_INPUT;
    s->roots = roots;
    s->n_roots = n_roots;
    s->g_valid = 0;
    return CV_SUCCESS;
}

int ode_solver_roots_found(OdeSolver *s, int *found)
{
    memcpy(found, s->found, (size_t)s->n_roots * sizeof found[0]);
    return CV_SUCCESS;
}

int ode_solver_set_weights(OdeSolver *s, OdeWeights weights)
{
    s->weights = weights;
    const int flag = CVodeWFtolerances(s->cvode, cvode_weights);
    return flag != CV_SUCCESS ? flag : ERKStepWFtolerances(s->erk, cvode_weights);
}

void ode_solver_select(OdeSolver *s, OdeMethod method)
{
    s->method = method;
}

OdeMethod ode_solver_method(const OdeSolver *s)
{
    return s->method;
}

const char *ode_solver_method_name(const OdeSolver *s)
{
    return s->method == ODE_ERK ? "ARKODE ERKStep" : "CVODE";
}

int ode_solver_reinit(OdeSolver *s, double t0, const double *x0, double h_first)
{
    memcpy(small_vector_data(s->y), x0, (size_t)s->n * sizeof(double));
    s->g_valid = 0;
    s->pending = 0;
    ode_solver_stats(s, &s->before_reinit);
    s->reinits++;
    if (s->method != ODE_ERK)
        return CVodeReInit(s->cvode, t0, s->y);
    /* A one-step method loses no history: its restart costs one evaluation of f, and the
     * last step size is a good first guess (a new estimate would cost more evaluations).
     * 0 asks for ARKODE's own estimate. */
    const int flag = ERKStepSetInitStep(s->erk, h_first > 0.0 ? h_first : 0.0);
    if (flag != ARK_SUCCESS)
        return flag;
    s->stop_time_set = 0;  /* ERKStepReset clears it */
    return ERKStepReset(s->erk, t0, s->y);
}

int ode_solver_set_held(OdeSolver *s, int held)
{
    held = held != 0;
    if (held == s->held)
        return 0;
    /* (PI with its default parameters is ERKStep's own choice: k1 0.8, k2 0.31, embedding
     * order; safety and bias stay ERKStep's) */
    const int flag = ERKStepSetAdaptivityMethod(s->erk, held ? ARK_ADAPT_I : ARK_ADAPT_PI, 1, 0,
                                                NULL);
    if (flag != ARK_SUCCESS)
        return flag;
    s->held = held;
    return 0;
}

/* The root functions at (t, y) into g; 0, or -1 if they cannot be evaluated. */
static int eval_roots(OdeSolver *s, double t, const double *y, double *g)
{
    if (!s->roots)
        return 0;  /* nothing watched: n_roots is 0, no crossing to see */
    return s->roots(t, y, g, s->user) == 0 ? 0 : -1;
}

static int get_dky(OdeSolver *s, double t, N_Vector out)
{
    return s->method == ODE_ERK ? ERKStepGetDky(s->erk, t, 0, out)
                                   : CVodeGetDky(s->cvode, t, 0, out);
}

/* The first time in (t_lo, t_hi] where a root function that was positive at t_lo is not
 * any more, by bisection on the step's interpolant (rare: only where a step crossed). Sets
 * s->found, leaves the state there in s->y. Returns 0, or a flag. */
static int locate_root(OdeSolver *s, double t_lo, const double *g_lo, double t_hi,
                       const double *g_hi)
{
    double g[ODE_MAX_ROOTS];
    int crossed[ODE_MAX_ROOTS];
    for (int i = 0; i < s->n_roots; i++)
        crossed[i] = g_lo[i] > 0.0 && !(g_hi[i] > 0.0);
    const double tol = 100.0 * DBL_EPSILON * (fabs(t_hi) + fabs(t_hi - t_lo));
    while (t_hi - t_lo > tol) {
        const double t_mid = 0.5 * (t_lo + t_hi);
        if (t_mid <= t_lo || t_mid >= t_hi)
            break;
        int flag = get_dky(s, t_mid, s->y);
        if (flag != CV_SUCCESS)
            return flag;
        if (eval_roots(s, t_mid, small_vector_data(s->y), g) != 0)
            return CV_RTFUNC_FAIL;
        int any = 0;
        for (int i = 0; i < s->n_roots; i++)
            any |= crossed[i] && !(g[i] > 0.0);
        if (any) {
            t_hi = t_mid;
            for (int i = 0; i < s->n_roots; i++)
                crossed[i] = crossed[i] && !(g[i] > 0.0);
        } else {
            t_lo = t_mid;
        }
    }
    const int flag = get_dky(s, t_hi, s->y);
    for (int i = 0; i < s->n_roots; i++)
        s->found[i] = crossed[i];
    s->t_g_last = t_hi;
    return flag;
}

/* Whether the state's SMALL_VECTOR_N entries (the solver's length: ode_solver_create) are
 * finite; checked after every internal step, so a loop of constant length. */
static int all_finite(const double *v)
{
    /* finite * 0 is a zero, inf and NaN give NaN: one test for all */
    double zeros = 0.0;
    SMALL_UNROLL
    for (int i = 0; i < SMALL_VECTOR_N; i++)
        zeros += v[i] * 0.0;
    return zeros == 0.0;
}

int ode_solver_advance(OdeSolver *s, double t_out, int stop_at_t_out, double *x,
                      double *t_reached)
{
    /* Without a stop time CVODE takes the steps its error control allows, possibly past t_out,
     * and interpolates the state at t_out: forcing a step end at every communication point
     * made it take 16 times more steps (docs/performance.md). Where the inputs keep changing,
     * the caller asks for the stop, so that the next step's inputs take over exactly where
     * CVODE's history ends, with no restart. */
    const int erk = s->method == ODE_ERK;
    if (stop_at_t_out) {
        const int flag = erk ? ERKStepSetStopTime(s->erk, t_out)
                             : CVodeSetStopTime(s->cvode, t_out);
        if (flag != CV_SUCCESS)
            return flag;
        s->stop_time_set = 1;
    } else if (s->stop_time_set) {
        /* SUNDIALS 6.4 has no CVodeClearStopTime: move the old stop time out of reach */
        const int flag = erk ? ERKStepSetStopTime(s->erk, DBL_MAX)
                             : CVodeSetStopTime(s->cvode, DBL_MAX);
        if (flag != CV_SUCCESS)
            return flag;
        s->stop_time_set = 0;
    }
    sunrealtype t = 0.0;
    s->error_reported = 0;
    s->integrated = 0;
    /* CV_NORMAL's loop, step by step: internal steps until one ends at or past t_out (or at
     * the stop time), the root functions checked at each step's end, then the state at t_out
     * from the last step's interpolant. */
    int flag = CV_SUCCESS, root = 0;
    sunrealtype tn = 0.0;
    if ((erk ? ERKStepGetCurrentTime(s->erk, &tn) : CVodeGetCurrentTime(s->cvode, &tn))
        != CV_SUCCESS)
        return CV_MEM_NULL;
    if (!s->g_valid) {  /* after a restart: the functions at its start, where x is */
        if (eval_roots(s, tn, x, s->g_last) != 0)
            return CV_RTFUNC_FAIL;
        s->t_g_last = tn;
        s->g_valid = 1;
    }
    if (s->pending && s->t_pending <= t_out) {  /* found inside the last step, reached now */
        s->pending = 0;
        if (get_dky(s, s->t_pending, s->y) != CV_SUCCESS)
            return CV_ILL_INPUT;
        t = s->t_pending;
        root = 1;
    }
    for (long steps = 0; !root && tn < t_out; steps++) {
        if (steps >= MAX_INTERNAL_STEPS) {
            flag = CV_TOO_MUCH_WORK;
            break;
        }
        s->integrated = 1;
        flag = erk ? ERKStepEvolve(s->erk, t_out, s->y, &t, ARK_ONE_STEP)
                   : CVode(s->cvode, t_out, s->y, &t, CV_ONE_STEP);
        if (flag < 0 || (flag >= 0 && s->error_reported))
            break;
        tn = t;
        double g[ODE_MAX_ROOTS];
        if (!all_finite(small_vector_data(s->y))) {
            flag = CV_ILL_INPUT;
            break;
        }
        if (eval_roots(s, tn, small_vector_data(s->y), g) != 0) {
            flag = CV_RTFUNC_FAIL;
            break;
        }
        int crossed = 0;
        for (int i = 0; i < s->n_roots; i++)
            crossed |= s->g_last[i] > 0.0 && !(g[i] > 0.0);
        if (crossed) {
            const int located = locate_root(s, s->t_g_last, s->g_last, tn, g);
            if (located != CV_SUCCESS) {
                flag = located;
                break;
            }
            if (s->t_g_last <= t_out) {  /* the loss lies inside this communication step */
                t = s->t_g_last;
                root = 1;
                break;
            }
            /* beyond t_out: this communication step still ends fine, a later one meets it */
            s->pending = 1;
            s->t_pending = s->t_g_last;
            memcpy(s->g_last, g, sizeof g);
            s->t_g_last = tn;
            break;
        }
        memcpy(s->g_last, g, sizeof g);
        s->t_g_last = tn;
        if (flag == CV_TSTOP_RETURN || flag == ARK_TSTOP_RETURN)
            break;
    }
    if (flag >= 0 && !root) {
        /* a step that ended at the stop time left the state there in y already (the ERK
         * stops at every communication point: one interpolation less per doStep) */
        const int at_stop = tn == t_out && (flag == CV_TSTOP_RETURN || flag == ARK_TSTOP_RETURN);
        flag = at_stop || get_dky(s, t_out, s->y) == CV_SUCCESS ? CV_SUCCESS : CV_ILL_INPUT;
        t = t_out;
    }

    /* CVode ignores a failure of its own interpolation at t_out (CVodeGetDky after a step of
     * h = 0) and reports success with y not computed: what it reported as an error is one */
    if (flag >= 0 && s->error_reported)
        flag = CV_ILL_INPUT;
    const double *y = small_vector_data(s->y);
    if (flag < 0) {
        /* Report the last successful internal step if it is usable: finite, and not before
         * the step's start (*t_reached on entry); else leave x and *t_reached as they are. */
        sunrealtype t_cur = 0.0;
        if ((erk ? ERKStepGetCurrentTime(s->erk, &t_cur) : CVodeGetCurrentTime(s->cvode, &t_cur))
                == CV_SUCCESS
            && t_cur >= *t_reached
            && (erk ? ERKStepGetDky(s->erk, t_cur, 0, s->y) : CVodeGetDky(s->cvode, t_cur, 0, s->y))
                == CV_SUCCESS
            && all_finite(y)) {
            memcpy(x, y, (size_t)s->n * sizeof(double));
            *t_reached = t_cur;
        }
        return flag;
    }
    if (!all_finite(y))  /* CVODE claimed success with a state it could not compute */
        return CV_ILL_INPUT;
    memcpy(x, y, (size_t)s->n * sizeof(double));
    *t_reached = t;
    return root ? ODE_ROOT : 0;
}

double ode_solver_last_step(const OdeSolver *s)
{
    sunrealtype h = 0.0;
    const int flag = s->method == ODE_ERK ? ERKStepGetLastStep(s->erk, &h)
                                             : CVodeGetLastStep(s->cvode, &h);
    return flag == CV_SUCCESS ? fabs(h) : 0.0;
}

double ode_solver_next_step_size(const OdeSolver *s)
{
    sunrealtype h = 0.0;
    const int flag = s->method == ODE_ERK ? ERKStepGetCurrentStep(s->erk, &h)
                                             : CVodeGetCurrentStep(s->cvode, &h);
    return flag == CV_SUCCESS ? fabs(h) : 0.0;
}

int ode_solver_integrated(const OdeSolver *s)
{
    return s->integrated;
}

int ode_solver_stepped_past(const OdeSolver *s, double t)
{
    sunrealtype tn = 0.0;
    const int flag = s->method == ODE_ERK ? ERKStepGetCurrentTime(s->erk, &tn)
                                             : CVodeGetCurrentTime(s->cvode, &tn);
    if (flag != CV_SUCCESS)
        return 1;
    /* a step ended at a stop time lands there up to CVODE's roundoff */
    return tn - t > 100.0 * DBL_EPSILON * fmax(fabs(t), ode_solver_next_step_size(s));
}

const char *ode_solver_flag_name(int flag)
{
    /* Not CVodeGetReturnFlagName: it allocates the string it returns. */
    static const struct { int flag; const char *name; } known[] = {
        {CV_TOO_MUCH_WORK, "CV_TOO_MUCH_WORK"}, {CV_TOO_MUCH_ACC, "CV_TOO_MUCH_ACC"},
        {CV_ERR_FAILURE, "CV_ERR_FAILURE"}, {CV_CONV_FAILURE, "CV_CONV_FAILURE"},
        {CV_LINIT_FAIL, "CV_LINIT_FAIL"}, {CV_LSETUP_FAIL, "CV_LSETUP_FAIL"},
        {CV_LSOLVE_FAIL, "CV_LSOLVE_FAIL"}, {CV_RHSFUNC_FAIL, "CV_RHSFUNC_FAIL"},
        {CV_FIRST_RHSFUNC_ERR, "CV_FIRST_RHSFUNC_ERR"},
        {CV_REPTD_RHSFUNC_ERR, "CV_REPTD_RHSFUNC_ERR"},
        {CV_UNREC_RHSFUNC_ERR, "CV_UNREC_RHSFUNC_ERR"}, {CV_MEM_FAIL, "CV_MEM_FAIL"},
        {CV_MEM_NULL, "CV_MEM_NULL"}, {CV_ILL_INPUT, "CV_ILL_INPUT"},
        {CV_NO_MALLOC, "CV_NO_MALLOC"}, {CV_TOO_CLOSE, "CV_TOO_CLOSE"},
        {CV_RTFUNC_FAIL, "CV_RTFUNC_FAIL"},
    };
    for (size_t i = 0; i < sizeof known / sizeof known[0]; i++)
        if (known[i].flag == flag)
            return known[i].name;
    return "unknown CVODE flag";
}

void ode_solver_stats(const OdeSolver *s, OdeSolverStats *stats)
{
    long steps = 0, rhs = 0, jac = 0;
    *stats = s->before_reinit;
    if (s->method == ODE_ERK) {
        /* ERKStepReset keeps ERKStep's counters: only the last reset's share is new */
        long erk_steps = 0, erk_rhs = 0;
        if (ERKStepGetNumSteps(s->erk, &erk_steps) == ARK_SUCCESS) steps = erk_steps;
        if (ERKStepGetNumRhsEvals(s->erk, &erk_rhs) == ARK_SUCCESS) rhs = erk_rhs;
        stats->steps = steps;
        stats->rhs_evals = rhs;
        stats->jac_evals = 0;
        stats->reinits = s->reinits;
        return;
    }
    if (CVodeGetNumSteps(s->cvode, &steps) == CV_SUCCESS) stats->steps += steps;
    if (CVodeGetNumRhsEvals(s->cvode, &rhs) == CV_SUCCESS) stats->rhs_evals += rhs;
    if (CVodeGetNumJacEvals(s->cvode, &jac) == CV_SUCCESS) stats->jac_evals += jac;
    stats->reinits = s->reinits;
}
