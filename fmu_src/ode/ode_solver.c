#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "dq_jacobian.h"
#include "exprb43.h"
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
    int held;                   /* the held regime: ERK means exprb43 (ode_solver_set_held) */
    int integrated;             /* the last ode_solver_advance stepped (any integrator) */
    /* the held regime's exponential integrator (exprb43.h), in place of ERKStep from a
     * restart in the held regime on (ode_solver_reinit) */
    int exp;
    double exp_rtol;            /* sets the Jacobian's increments */
    OdeAutonomous autonomous;   /* what the caller knows (ode_solver_set_structure) */
    OdeConstantColumns constant_columns;
    double exp_t, exp_h, exp_last;  /* the current time, the next and the last step size */
    /* the controller's proposal after the first step of this advance (0 before it), which
     * its last step hands on as the next advance's first step */
    double exp_first_h;
    double exp_y[SMALL_VECTOR_N];  /* the current state */
    double exp_t0, exp_y0[SMALL_VECTOR_N], exp_f0[SMALL_VECTOR_N];  /* the last step's start */
    double exp_f1[SMALL_VECTOR_N];  /* f at its end, for the interpolant: */
    int exp_f1_valid;
    long exp_steps, exp_rhs, exp_jacs;
    /* the counts of every integrator before the last restart, and ERKStep's and exprb43's
     * own counters then (CVODE's restart at every CVodeReInit, theirs do not) */
    OdeSolverStats before_reinit;
    long erk_steps0, erk_rhs0, exp_steps0, exp_rhs0, exp_jacs0;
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
    return s->method != ODE_ERK ? "CVODE" : s->held ? "exprb43" : "ARKODE ERKStep";
}

int ode_solver_reinit(OdeSolver *s, double t0, const double *x0, double h_first)
{
    memcpy(small_vector_data(s->y), x0, (size_t)s->n * sizeof(double));
    s->g_valid = 0;
    s->pending = 0;
    ode_solver_stats(s, &s->before_reinit);
    if (ERKStepGetNumSteps(s->erk, &s->erk_steps0) != ARK_SUCCESS
        || ERKStepGetNumRhsEvals(s->erk, &s->erk_rhs0) != ARK_SUCCESS)
        s->erk_steps0 = s->erk_rhs0 = 0;
    s->exp_steps0 = s->exp_steps;
    s->exp_rhs0 = s->exp_rhs;
    s->exp_jacs0 = s->exp_jacs;
    s->reinits++;
    s->exp = s->held && s->method == ODE_ERK;
    if (s->exp) {  /* a one-step method: the state and the first step to try are all it keeps */
        memcpy(s->exp_y, x0, sizeof s->exp_y);
        s->exp_t = s->exp_t0 = t0;  /* no step yet: no interpolant */
        s->exp_h = h_first > 0.0 ? h_first : 0.0;
        s->exp_last = 0.0;
        s->exp_f1_valid = 0;
        return CV_SUCCESS;
    }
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

void ode_solver_set_held(OdeSolver *s, int held, double rtol)
{
    s->held = held != 0;
    s->exp_rtol = rtol;
}

void ode_solver_set_structure(OdeSolver *s, OdeAutonomous autonomous,
                              OdeConstantColumns constant_columns)
{
    s->autonomous = autonomous;
    s->constant_columns = constant_columns;
}

/* The root functions at (t, y) into g; 0, or -1 if they cannot be evaluated. */
static int eval_roots(OdeSolver *s, double t, const double *y, double *g)
{
    if (!s->roots)
        return 0;  /* nothing watched: n_roots is 0, no crossing to see */
    return s->roots(t, y, g, s->user) == 0 ? 0 : -1;
}

/* exprb43's step and interpolant out of line: inlined, they made get_dky and
 * ode_solver_advance too large to inline or to keep in registers on every other regime's
 * path (constant inputs: 20 Ir per doStep) */
#if defined(__GNUC__) || defined(__clang__)
#define OUT_OF_LINE __attribute__((noinline))
#else
#define OUT_OF_LINE
#endif

OUT_OF_LINE static int exp_dky(OdeSolver *s, double t, double *out);

static int get_dky(OdeSolver *s, double t, N_Vector out)
{
    if (s->exp)
        return exp_dky(s, t, small_vector_data(out));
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
    return small_all_finite(v, SMALL_VECTOR_N);
}

static int current_time(const OdeSolver *s, sunrealtype *tn)
{
    if (s->exp) {
        *tn = s->exp_t;
        return CV_SUCCESS;
    }
    return s->method == ODE_ERK ? ERKStepGetCurrentTime(s->erk, tn)
                                : CVodeGetCurrentTime(s->cvode, tn);
}

/* --- the held regime's exprb43 (exprb43.h) ----------------------------------------------- */

/* the I controller (safety 0.9, exponent 1/5: fewer steps tried than with 1/4 in the
 * standalone measurement, docs/performance.md) */
#define EXP_SAFETY 0.9
#define EXP_EXPONENT 0.2
#define EXP_MAX_FAILS 10  /* error test failures in one step */
/* Per communication step: a step costs about 4 ERKStep steps (the phi functions), so about the
 * work of ERKStep's MAX_INTERNAL_STEPS */
#define EXP_MAX_STEPS 25000

static int exp_rhs(double t, const double *y, double *f, void *data)
{
    OdeSolver *s = data;
    s->exp_rhs++;
    return call_rhs(s, t, y, f);
}

static double exp_factor(double err)
{
    return err > 0.0 ? fmin(5.0, fmax(0.2, EXP_SAFETY * pow(err, -EXP_EXPONENT))) : 5.0;
}

/* One accepted step towards t_out, ending there if the next step reaches it: CV_SUCCESS,
 * CV_TSTOP_RETURN at t_out, or a flag < 0 (nothing changed). The state goes to s->y too. */
OUT_OF_LINE static int exp_step(OdeSolver *s, double t_out)
{
    const double t = s->exp_t, remaining = t_out - t;
    double *y = s->exp_y, ewt[SMALL_VECTOR_N], f0[SMALL_VECTOR_N];
    ExprbMatrix J;
    if (!(remaining > 0.0))
        return CV_TOO_CLOSE;
    if (s->weights(y, ewt, s->user) != 0)
        return CV_ILL_INPUT;
    if (exp_rhs(t, y, f0, s) != 0 || !all_finite(f0))
        return CV_RHSFUNC_FAIL;
    /* forward differences, every step: the held input moves the Jacobian (central ones took
     * as many steps for 10 more evaluations). A failed evaluation here ends the advance,
     * recoverable or not: the differences do not depend on the step size. */
    const unsigned known = s->constant_columns ? s->constant_columns(s->user, &J[0][0]) : 0u;
    for (int j = 0; j < SMALL_VECTOR_N; j++) {
        if (known >> j & 1u)  /* (the caller's: no evaluation) */
            continue;
        double yp[SMALL_VECTOR_N], fp[SMALL_VECTOR_N];
        memcpy(yp, y, sizeof yp);
        const double inc = 1.5e-8 * fmax(fabs(y[j]), 1.0 / (s->exp_rtol * ewt[j]));
        yp[j] += inc;
        if (!(inc > 0.0) || exp_rhs(t, yp, fp, s) != 0)
            return CV_RHSFUNC_FAIL;
        for (int i = 0; i < SMALL_VECTOR_N; i++)
            J[i][j] = (fp[i] - f0[i]) / inc;
    }
    /* f_t by one more forward difference (the inputs' ramps inside a step), where f may
     * move with t (under a steady hold the difference is zeros) */
    double ft[SMALL_VECTOR_N] = {0};
    if (!(s->autonomous && s->autonomous(s->user))) {
        double f_later[SMALL_VECTOR_N];
        /* (inside the step: intermediate inputs end at t_out, a hold is extrapolated past
         * it; the increment as represented at t) */
        const double t_later = t + fmin(1.5e-8 * fmax(fabs(t), remaining), 0.5 * remaining);
        const double dt = t_later - t;
        if (!(dt > 0.0) || exp_rhs(t_later, y, f_later, s) != 0)
            return CV_RHSFUNC_FAIL;
        for (int i = 0; i < SMALL_VECTOR_N; i++)
            ft[i] = (f_later[i] - f0[i]) / dt;
    }
    s->exp_jacs++;
    double h = s->exp_h > 0.0 ? s->exp_h : remaining;
    for (int fails = 0;; fails++) {
        const int last = h >= remaining * (1.0 - 1e-10);
        const double hh = last ? remaining : h;
        double y_new[SMALL_VECTOR_N], err = HUGE_VAL;
        const int flag = exprb43_try(exp_rhs, s, t, hh, y, f0, J, ft, ewt, y_new, &err);
        if (flag < 0)
            return CV_RHSFUNC_FAIL;
        const int usable = flag == 0 && isfinite(err) && all_finite(y_new);
        if (usable && err <= 1.0) {
            const double fac = exp_factor(err);
            s->exp_t0 = t;
            memcpy(s->exp_y0, y, sizeof s->exp_y0);
            memcpy(s->exp_f0, f0, sizeof s->exp_f0);
            s->exp_f1_valid = 0;
            memcpy(y, y_new, sizeof y_new);
            memcpy(small_vector_data(s->y), y_new, sizeof y_new);
            s->exp_t = last ? t_out : t + hh;
            s->exp_last = hh;
            s->exp_h = hh * fac;
            /* Held inputs jump at every communication point, and the transient they excite
             * sets the first step after each; the later steps, in its decay, take far
             * smaller errors, and the proposal at the end, grown by them, fails at the next
             * jump (2.67 steps tried per 1 ms of the held sine instead of 2.34,
             * docs/performance.md). So an advance's first step proposes the next one's first
             * step. (Per advance, not per restart: the steps stay a function of the state,
             * the time and the next step size, which the FMU state keeps.) */
            if (s->exp_first_h == 0.0)
                s->exp_first_h = hh * fac;
            if (last)
                s->exp_h = s->exp_first_h;
            s->exp_steps++;
            return last ? CV_TSTOP_RETURN : CV_SUCCESS;
        }
        if (fails + 1 >= EXP_MAX_FAILS)
            return CV_ERR_FAILURE;
        /* From the second failure on the estimate has not shrunk as the method's order says,
         * so at least 0.3 a time, as ARKODE does: a step far longer than the fast modes'
         * time constants holds the whole transient a jump excites, and its nonlinear
         * remainder, which then barely shrinks with h (err about h^0.6 on the synchronous
         * centrifuge's held 20 ms steps, from 20 down to 3.5 ms) */
        double cut = usable ? fmin(0.9, exp_factor(err)) : 0.25;
        if (fails >= 1)
            cut = fmin(cut, 0.3);
        h = hh * cut;
        if (!(t + h > t))
            return CV_ERR_FAILURE;
    }
}

/* The state at t in the last step, by the cubic Hermite interpolant of its ends (f at its
 * end computed once, only where a loss is located: rare). */
OUT_OF_LINE static int exp_dky(OdeSolver *s, double t, double *out)
{
    if (t == s->exp_t) {
        memcpy(out, s->exp_y, sizeof s->exp_y);
        return CV_SUCCESS;
    }
    const double h = s->exp_t - s->exp_t0;
    if (!(h > 0.0) || !(t >= s->exp_t0 && t <= s->exp_t))
        return CV_ILL_INPUT;
    if (!s->exp_f1_valid) {
        if (exp_rhs(s->exp_t, s->exp_y, s->exp_f1, s) != 0)
            return CV_RHSFUNC_FAIL;
        s->exp_f1_valid = 1;
    }
    const double u = (t - s->exp_t0) / h, v = 1.0 - u;
    const double c_y0 = (1.0 + 2.0 * u) * v * v, c_f0 = h * u * v * v;
    const double c_y1 = u * u * (3.0 - 2.0 * u), c_f1 = -h * u * u * v;
    for (int i = 0; i < SMALL_VECTOR_N; i++)
        out[i] = c_y0 * s->exp_y0[i] + c_f0 * s->exp_f0[i] + c_y1 * s->exp_y[i]
               + c_f1 * s->exp_f1[i];
    return CV_SUCCESS;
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
    if (s->exp) {
        s->stop_time_set = 1;  /* (CVODE may still hold one from before) */
        s->exp_first_h = 0.0;
    } else if (stop_at_t_out) {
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
    if (current_time(s, &tn) != CV_SUCCESS)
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
        if (steps >= (s->exp ? EXP_MAX_STEPS : MAX_INTERNAL_STEPS)) {
            flag = CV_TOO_MUCH_WORK;
            break;
        }
        s->integrated = 1;
        if (s->exp) {
            flag = exp_step(s, t_out);
            t = s->exp_t;
        } else {
            flag = erk ? ERKStepEvolve(s->erk, t_out, s->y, &t, ARK_ONE_STEP)
                       : CVode(s->cvode, t_out, s->y, &t, CV_ONE_STEP);
        }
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
        if (current_time(s, &t_cur) == CV_SUCCESS && t_cur >= *t_reached
            && get_dky(s, t_cur, s->y) == CV_SUCCESS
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
    if (s->exp)
        return s->exp_last;
    sunrealtype h = 0.0;
    const int flag = s->method == ODE_ERK ? ERKStepGetLastStep(s->erk, &h)
                                             : CVodeGetLastStep(s->cvode, &h);
    return flag == CV_SUCCESS ? fabs(h) : 0.0;
}

double ode_solver_next_step_size(const OdeSolver *s)
{
    if (s->exp)
        return s->exp_h;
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
    if (current_time(s, &tn) != CV_SUCCESS)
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
    stats->reinits = s->reinits;
    if (s->exp) {  /* the last restart's share of its counters */
        stats->steps += s->exp_steps - s->exp_steps0;
        stats->rhs_evals += s->exp_rhs - s->exp_rhs0;
        stats->jac_evals += s->exp_jacs - s->exp_jacs0;
        return;
    }
    if (s->method == ODE_ERK) {  /* (ERKStepReset keeps ERKStep's counters) */
        if (ERKStepGetNumSteps(s->erk, &steps) == ARK_SUCCESS)
            stats->steps += steps - s->erk_steps0;
        if (ERKStepGetNumRhsEvals(s->erk, &rhs) == ARK_SUCCESS)
            stats->rhs_evals += rhs - s->erk_rhs0;
        return;
    }
    if (CVodeGetNumSteps(s->cvode, &steps) == CV_SUCCESS) stats->steps += steps;
    if (CVodeGetNumRhsEvals(s->cvode, &rhs) == CV_SUCCESS) stats->rhs_evals += rhs;
    if (CVodeGetNumJacEvals(s->cvode, &jac) == CV_SUCCESS) stats->jac_evals += jac;
}
