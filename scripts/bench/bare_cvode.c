/* Bare CVODE on the PIGA right-hand side, with no FMI layer: the benchmark's baseline.
 *
 * Compiled by scripts/bench.py together with fmu_src/model.c and fmu_src/servo.c (the same
 * piga_derivatives the FMU integrates) and linked against the same static SUNDIALS libraries.
 * The integrator is set up exactly as fmu_src/solver.c does it (BDF, dense direct solver,
 * difference-quotient Jacobian, atol = rtol * nominal, max 500000 steps per call), so the only
 * differences from the FMU are the ones chosen on the command line:
 *
 *   --mode normal     CVode(tout, CV_NORMAL) to every output time, no stop time: CVODE steps
 *                     at its own pace and interpolates the outputs
 *   --mode stoptime   CVodeSetStopTime(tout) before every output, as the FMU's doStep does
 *
 * Scenario: constant specific force a = (a_x0, 0, 0) and base rate omega (constant, domega
 * = 0), parameters at their modelDescription.xml start values (via the generated variable
 * table), zero initial state. Prints one JSON object on stdout: wall time, CVODE counters and
 * max RSS; optionally writes alpha on a coarser sample grid to a file (for accuracy checks).
 *
 *   bare_cvode [--tend 100] [--rtol 1e-8] [--out-step 1e-3] [--mode normal|stoptime]
 *              [--sample-step 1e-2] [--alpha-out FILE] [--ax 9.81] [--omega 2,2,2]
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "model.h"
#include "variables.h"

/* Same values as STATE_NOMINAL in fmu_src/fmi2_api.c and MAX_INTERNAL_STEPS in solver.c. */
static const double NOMINAL[PIGA_NX] = {1.0, 1.0, 1e-3, 1e-2, 1e-4, 1e-3};
#define MAX_INTERNAL_STEPS 500000

typedef struct {
    PigaParameters p;
    BaseMotion u;
} Problem;

/* The FMU's rhs (fmi2_api.c) without the Instance indirection: same calls, same checks. */
static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data)
{
    Problem *pb = data;
    double *xdot = N_VGetArrayPointer(ydot);
    if (piga_derivatives(&pb->p, &pb->u, t, N_VGetArrayPointer(y), xdot) != 0)
        return -1;
    for (int i = 0; i < PIGA_NX; i++)
        if (!isfinite(xdot[i]))
            return 1;
    return 0;
}

static double start(int vr) { return PIGA_VARIABLES[vr].start; }

static void default_parameters(PigaParameters *p)
{
    p->m = start(VR_m); p->l = start(VR_l); p->H = start(VR_H);
    p->J_X1 = start(VR_J_X1); p->J_Y1 = start(VR_J_Y1); p->J_Z1 = start(VR_J_Z1);
    p->J_X1Y1 = start(VR_J_X1Y1); p->J_X1Z1 = start(VR_J_X1Z1); p->J_Y1Z1 = start(VR_J_Y1Z1);
    p->I_X2 = start(VR_I_X2); p->I_Y2 = start(VR_I_Y2); p->I_Z2 = start(VR_I_Z2);
    p->J_X2Y2 = start(VR_J_X2Y2); p->J_X2Z2 = start(VR_J_X2Z2); p->J_Y2Z2 = start(VR_J_Y2Z2);
    p->M_X1R = start(VR_M_X1R); p->M_Y2R = start(VR_M_Y2R);
    p->servo_on = start(VR_servo_on) != 0.0;
    p->servo_kp = start(VR_servo_kp); p->servo_ki = start(VR_servo_ki);
    p->servo_kd = start(VR_servo_kd); p->servo_tau = start(VR_servo_tau);
    p->c_Y2 = start(VR_c_Y2);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void usage(const char *prog)
{
    fprintf(stderr, "usage: %s [--tend T] [--rtol R] [--out-step H] [--mode normal|stoptime] "
            "[--sample-step S] [--alpha-out FILE] [--ax A] [--omega WX,WY,WZ]\n", prog);
    exit(2);
}

int main(int argc, char **argv)
{
    double t_end = 100.0, rtol = 1e-8, out_step = 1e-3, sample_step = 1e-2, ax = 9.81;
    double omega[3] = {2.0, 2.0, 2.0};
    int stoptime = 0;
    const char *alpha_out = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v)
            usage(argv[0]);
        if (!strcmp(a, "--tend")) t_end = atof(v);
        else if (!strcmp(a, "--rtol")) rtol = atof(v);
        else if (!strcmp(a, "--out-step")) out_step = atof(v);
        else if (!strcmp(a, "--sample-step")) sample_step = atof(v);
        else if (!strcmp(a, "--alpha-out")) alpha_out = v;
        else if (!strcmp(a, "--ax")) ax = atof(v);
        else if (!strcmp(a, "--omega")) {
            if (sscanf(v, "%lf,%lf,%lf", &omega[0], &omega[1], &omega[2]) != 3) usage(argv[0]);
        } else if (!strcmp(a, "--mode")) {
            if (!strcmp(v, "stoptime")) stoptime = 1;
            else if (strcmp(v, "normal")) usage(argv[0]);
        } else
            usage(argv[0]);
        i++;
    }
    const long n_out = lround(t_end / out_step);
    const long every = lround(sample_step / out_step) > 0 ? lround(sample_step / out_step) : 1;
    double *samples = malloc((size_t)(n_out / every + 2) * sizeof(double));
    if (!samples)
        return 1;

    Problem pb;
    memset(&pb, 0, sizeof pb);
    default_parameters(&pb.p);
    pb.u.a[0] = ax;
    for (int i = 0; i < 3; i++)
        pb.u.omega_k[i] = omega[i];

    /* Set-up identical to solver_create + solver_set_tolerances + solver_reinit. */
    SUNContext ctx;
    if (SUNContext_Create(NULL, &ctx) != 0)
        return 1;
    void *cv = CVodeCreate(CV_BDF, ctx);
    N_Vector y = N_VNew_Serial(PIGA_NX, ctx), atol = N_VNew_Serial(PIGA_NX, ctx);
    SUNMatrix jac = SUNDenseMatrix(PIGA_NX, PIGA_NX, ctx);
    SUNLinearSolver ls = SUNLinSol_Dense(y, jac, ctx);
    double *x = N_VGetArrayPointer(y), *at = N_VGetArrayPointer(atol);
    for (int i = 0; i < PIGA_NX; i++) {
        x[i] = 0.0;  /* alpha, beta and rates at rest; servo filter state = beta_start = 0 */
        at[i] = rtol * NOMINAL[i];
    }
    const double t0_wall = now();
    if (CVodeInit(cv, rhs, 0.0, y) != CV_SUCCESS || CVodeSetUserData(cv, &pb) != CV_SUCCESS
        || CVodeSVtolerances(cv, rtol, atol) != CV_SUCCESS
        || CVodeSetLinearSolver(cv, ls, jac) != CV_SUCCESS
        || CVodeSetMaxNumSteps(cv, MAX_INTERNAL_STEPS) != CV_SUCCESS) {
        fprintf(stderr, "CVODE set-up failed\n");
        return 1;
    }
    long n_samples = 0;
    samples[n_samples++] = x[X_ALPHA];
    sunrealtype t = 0.0;
    for (long k = 1; k <= n_out; k++) {
        const double tout = (double)k * out_step;
        int flag = CV_SUCCESS;
        if (stoptime)
            flag = CVodeSetStopTime(cv, tout);
        if (flag == CV_SUCCESS)
            flag = CVode(cv, tout, y, &t, CV_NORMAL);
        if (flag < 0) {
            fprintf(stderr, "CVode failed at t = %.17g: %d\n", (double)t, flag);
            return 1;
        }
        if (k % every == 0)
            samples[n_samples++] = x[X_ALPHA];
    }
    const double wall = now() - t0_wall;

    long nst = 0, nfe = 0, nfels = 0, nje = 0, nsetups = 0, nni = 0, nncf = 0, netf = 0;
    sunrealtype hlast = 0.0;
    CVodeGetNumSteps(cv, &nst);
    CVodeGetNumRhsEvals(cv, &nfe);
    CVodeGetNumLinRhsEvals(cv, &nfels);
    CVodeGetNumJacEvals(cv, &nje);
    CVodeGetNumLinSolvSetups(cv, &nsetups);
    CVodeGetNumNonlinSolvIters(cv, &nni);
    CVodeGetNumNonlinSolvConvFails(cv, &nncf);
    CVodeGetNumErrTestFails(cv, &netf);
    CVodeGetLastStep(cv, &hlast);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);

    if (alpha_out) {
        FILE *f = fopen(alpha_out, "w");
        if (!f) {
            perror(alpha_out);
            return 1;
        }
        for (long i = 0; i < n_samples; i++)
            fprintf(f, "%.17g\n", samples[i]);
        fclose(f);
    }
    printf("{\"program\": \"bare_cvode\", \"mode\": \"%s\", \"t_end\": %.17g, \"rtol\": %g, "
           "\"out_step\": %g, \"n_out\": %ld, \"wall_s\": %.9f, \"steps\": %ld, "
           "\"rhs_evals\": %ld, \"rhs_evals_jac\": %ld, \"jac_evals\": %ld, "
           "\"lin_setups\": %ld, \"newton_iters\": %ld, \"newton_fails\": %ld, "
           "\"err_test_fails\": %ld, \"h_last\": %g, \"alpha_end\": %.17g, "
           "\"maxrss_kb\": %ld}\n",
           stoptime ? "stoptime" : "normal", t_end, rtol, out_step, n_out, wall, nst, nfe,
           nfels, nje, nsetups, nni, nncf, netf, (double)hlast, x[X_ALPHA], ru.ru_maxrss);

    CVodeFree(&cv);
    SUNLinSolFree(ls);
    SUNMatDestroy(jac);
    N_VDestroy(y);
    N_VDestroy(atol);
    SUNContext_Free(&ctx);
    free(samples);
    return 0;
}
