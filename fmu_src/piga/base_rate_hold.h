/* The base motion of a communication step: how the FMU holds the sampled base rate between
 * communication points (the first-order hold of omega_* and domega_*, with curvature, jerk
 * and a blend of the seam where the samples show a smooth signal), and how it tells a smooth
 * signal from a rate jump. docs/dynamics.md explains the design; piga_inputs.c tells the ODE
 * layer what it reports, and the layer (ode_step.c) decides whether CVODE stops or restarts. */
#ifndef PIGA_BASE_RATE_HOLD_H
#define PIGA_BASE_RATE_HOLD_H

/* Inputs over one communication step starting at t_k, in base-frame components: specific
 * force a + a_rate s (a_rate from the master's input derivatives, else 0: held), the pickoff
 * noise sample held over the step, and the angular rate
 *
 *   omega(t) = omega_k + domega s + curvature s^2 / 2 + jerk s^3 / 6 + c(s),   s = t - t_k,
 *
 * the first-order hold of the sampled rate and its derivative, with a curvature and a jerk
 * where the samples show a smooth signal, and a correction c that starts with the value and slope
 * mismatch of the previous step's hold (blend, blend_slope) and fades out over blend_span
 * (a cubic Hermite, zero from blend_span on). Set up by base_rate_hold_next, so that a
 * smooth sampled rate gives a continuously differentiable hold. */
typedef struct {
    double a[3];
    double a_rate[3];
    double omega_k[3];
    double domega[3];
    double curvature[3];
    double jerk[3];
    double slope_rate[3];  /* the last backward difference of domega, for the next jerk */
    double previous_span;  /* the length of the step before this one */
    double omega_before[3];  /* the omega_* sample before omega_k (estimate_domega) */
    double blend[3];
    double blend_slope[3];
    double blend_span;
    double t_k;
    double pickoff_noise;  /* rad, added to beta in the servo's input */
} BaseMotion;

/* The base rate of the hold u at time t, and its derivative. */
void piga_base_rate(const BaseMotion *u, double t, double omega0[3], double domega0[3]);
/* The specific force of the hold u at time t. */
void piga_specific_force(const BaseMotion *u, double t, double a[3]);
/* The same at s = t - t_k, for callers that know s better than t (the solvers' time is
 * measured from an origin of their own). */
void piga_base_rate_since(const BaseMotion *u, double s, double omega0[3], double domega0[3]);
void piga_specific_force_since(const BaseMotion *u, double s, double a[3]);

/* piga_base_rate_since's rate alone and piga_specific_force_since, inline: for the
 * right-hand side, which evaluates them at every stage (the same operations, so the same
 * bits, without the calls and the test for domega0). */
static inline void base_rate_hold_rate(const BaseMotion *u, double s, double omega0[3])
{
    double h00 = 0.0, h10 = 0.0;  /* cubic Hermite basis on the blend span */
    if (u->blend_span > 0.0 && s < u->blend_span) {
        const double h = u->blend_span, r = s / h;
        h00 = (2.0 * r - 3.0) * r * r + 1.0;
        h10 = ((r - 2.0) * r + 1.0) * s;
    }
    double w[3];  /* (a local: omega0 cannot alias u's members) */
    for (int i = 0; i < 3; i++)
        w[i] = u->omega_k[i]
             + (u->domega[i] + (0.5 * u->curvature[i] + u->jerk[i] * s / 6.0) * s) * s
             + u->blend[i] * h00 + u->blend_slope[i] * h10;
    omega0[0] = w[0];
    omega0[1] = w[1];
    omega0[2] = w[2];
}

static inline void base_rate_hold_force(const BaseMotion *u, double s, double a[3])
{
    const double f[3] = {u->a[0] + u->a_rate[0] * s, u->a[1] + u->a_rate[1] * s,
                         u->a[2] + u->a_rate[2] * s};
    a[0] = f[0];
    a[1] = f[1];
    a[2] = f[2];
}

/* What a master gives at a communication point: specific force and its rate, base rate, its
 * slope and, where the master knows it, its curvature (NAN where not given). */
typedef struct {
    double a[3], a_rate[3];
    double omega[3], domega[3];
    double curvature[3];
} MotionSample;

/* The derivative at t of the parabola through the last three omega samples (the secant of
 * the last two after the first step, 0 at the start): domega for masters that give none
 * (parameter estimate_domega). started: u holds the previous step's samples. */
void base_rate_hold_estimate_domega(const BaseMotion *u, int started, double t,
                                    const double omega[3], double domega[3]);

/* Whether u's rate and specific force are the same bits at every s >= 0: no slope,
 * curvature, jerk or blend (base_rate_hold_rate adds zeros) and no force rate. */
int base_rate_hold_is_steady(const BaseMotion *u);

/* Whether the samples at the next step's start are the constant motion u holds, unchanged. */
int base_rate_hold_unchanged(const BaseMotion *u, const MotionSample *x);
/* Carry that unchanged hold over to the step [t, t_end]. */
void base_rate_hold_continue(BaseMotion *u, double t, double t_end);

/* What base_rate_hold_next found: whether the hold changed (and the right-hand side with
 * it), whether the rate carries on smoothly (blended or an exact corner) or jumps, and
 * whether the specific force changed. */
typedef struct {
    int changed, smooth, a_changed;
} HoldChange;

/* The hold u of the step [t, t_end] from the samples x at t. A given curvature replaces the
 * one the hold finds in the samples (and the jerk). started: u holds the previous step's hold
 * (else this is the first step, and nothing is blended). The pickoff noise sample is left as
 * it is. */
HoldChange base_rate_hold_next(BaseMotion *u, int started, double t, double t_end,
                               const MotionSample *x);

#endif
