#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "solver.h"

/* Per communication step; a step that needs more has met a problem the user must see. */
#define MAX_INTERNAL_STEPS 500000

struct Solver {
    int n;
    SUNContext ctx;
    void *cvode;
    N_Vector y, abstol;
    SUNMatrix jac;
    SUNLinearSolver linsol;
    SolverRhs rhs;
    SolverMessage message;
    void *user;
    long reinits;
    SolverStats before_reinit;  /* CVODE's counters restart at every CVodeReInit */
};

static int cvode_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    Solver *s = data;
    return s->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), s->user);
}

static void cvode_error(int code, const char *module, const char *function, char *msg,
                        void *data)
{
    Solver *s = data;
    (void)module;
    if (s->message)
        s->message(s->user, code == CV_WARNING, function, msg);
}

Solver *solver_create(int n, SolverRhs rhs, SolverMessage message, void *user)
{
    Solver *s = calloc(1, sizeof *s);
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
    s->y = N_VNew_Serial(n, s->ctx);
    s->abstol = N_VNew_Serial(n, s->ctx);
    if (!s->cvode || !s->y || !s->abstol) {
        solver_free(s);
        return NULL;
    }
    N_VConst(0.0, s->y);
    N_VConst(1e-12, s->abstol);
    s->jac = SUNDenseMatrix(n, n, s->ctx);
    s->linsol = s->jac ? SUNLinSol_Dense(s->y, s->jac, s->ctx) : NULL;
    if (!s->linsol || CVodeSetErrHandlerFn(s->cvode, cvode_error, s) != CV_SUCCESS
        || CVodeInit(s->cvode, cvode_rhs, 0.0, s->y) != CV_SUCCESS
        || CVodeSetUserData(s->cvode, s) != CV_SUCCESS
        || CVodeSVtolerances(s->cvode, 1e-8, s->abstol) != CV_SUCCESS
        || CVodeSetLinearSolver(s->cvode, s->linsol, s->jac) != CV_SUCCESS
        || CVodeSetMaxNumSteps(s->cvode, MAX_INTERNAL_STEPS) != CV_SUCCESS) {
        solver_free(s);
        return NULL;
    }
    return s;
}

void solver_free(Solver *s)
{
    if (!s)
        return;
    if (s->cvode)
        CVodeFree(&s->cvode);
    if (s->linsol)
        SUNLinSolFree(s->linsol);
    if (s->jac)
        SUNMatDestroy(s->jac);
    if (s->y)
        N_VDestroy(s->y);
    if (s->abstol)
        N_VDestroy(s->abstol);
    if (s->ctx)
        SUNContext_Free(&s->ctx);
    free(s);
}

int solver_set_tolerances(Solver *s, double rtol, const double *nominal)
{
    double *atol = N_VGetArrayPointer(s->abstol);
    for (int i = 0; i < s->n; i++)
        atol[i] = rtol * nominal[i];
    return CVodeSVtolerances(s->cvode, rtol, s->abstol);
}

int solver_reinit(Solver *s, double t0, const double *x0)
{
    memcpy(N_VGetArrayPointer(s->y), x0, (size_t)s->n * sizeof(double));
    solver_stats(s, &s->before_reinit);
    s->reinits++;
    return CVodeReInit(s->cvode, t0, s->y);
}

int solver_advance(Solver *s, double t_out, double *x, double *t_reached)
{
    sunrealtype t = 0.0;
    int flag = CVodeSetStopTime(s->cvode, t_out);
    if (flag == CV_SUCCESS)
        flag = CVode(s->cvode, t_out, s->y, &t, CV_NORMAL);
    if (flag < 0) {
        /* CVODE leaves y at the last successful internal step; report that point. */
        sunrealtype t_cur = 0.0;
        if (CVodeGetCurrentTime(s->cvode, &t_cur) == CV_SUCCESS
            && CVodeGetDky(s->cvode, t_cur, 0, s->y) == CV_SUCCESS)
            t = t_cur;
        else
            return flag;  /* *t_reached and x untouched: nothing reliable to report */
    } else {
        flag = 0;
    }
    memcpy(x, N_VGetArrayPointer(s->y), (size_t)s->n * sizeof(double));
    *t_reached = t;
    return flag;
}

const char *solver_flag_name(int flag)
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
    };
    for (size_t i = 0; i < sizeof known / sizeof known[0]; i++)
        if (known[i].flag == flag)
            return known[i].name;
    return "unknown CVODE flag";
}

void solver_stats(const Solver *s, SolverStats *stats)
{
    long steps = 0, rhs = 0, jac = 0;
    *stats = s->before_reinit;
    if (CVodeGetNumSteps(s->cvode, &steps) == CV_SUCCESS) stats->steps += steps;
    if (CVodeGetNumRhsEvals(s->cvode, &rhs) == CV_SUCCESS) stats->rhs_evals += rhs;
    if (CVodeGetNumJacEvals(s->cvode, &jac) == CV_SUCCESS) stats->jac_evals += jac;
    stats->reinits = s->reinits;
}
