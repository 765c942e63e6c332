/* The base-rate hold (base_rate_hold.h). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "base_rate_hold.h"

void piga_base_rate(const BaseMotion *u, double t, double omega0[3], double domega0[3])
{
    piga_base_rate_since(u, t - u->t_k, omega0, domega0);
}

void piga_specific_force(const BaseMotion *u, double t, double a[3])
{
    piga_specific_force_since(u, t - u->t_k, a);
}

static inline uint64_t bits_of(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

/* Whether u holds the rate constant at s > 0: no slope, curvature or jerk (all +0.0) and no
 * blend (+-0.0). Then every term the hold adds to omega_k is a zero, the polynomial's +0.0
 * and the blend's +-0.0 whatever its basis, so the rate is omega_k + 0.0 and its derivative
 * +0.0, the same bits as the full formula at a fraction of its cost. */
static int base_rate_hold_is_constant(const BaseMotion *u, double s)
{
    const uint64_t plus_zero = bits_of(u->domega[0]) | bits_of(u->domega[1])
                             | bits_of(u->domega[2]) | bits_of(u->curvature[0])
                             | bits_of(u->curvature[1]) | bits_of(u->curvature[2])
                             | bits_of(u->jerk[0]) | bits_of(u->jerk[1]) | bits_of(u->jerk[2]);
    const uint64_t any_zero = bits_of(u->blend[0]) | bits_of(u->blend[1])
                            | bits_of(u->blend[2]) | bits_of(u->blend_slope[0])
                            | bits_of(u->blend_slope[1]) | bits_of(u->blend_slope[2]);
    return (plus_zero | (any_zero << 1)) == 0 && s > 0.0;  /* (<< 1: a zero of either sign) */
}

int base_rate_hold_is_steady(const BaseMotion *u)
{
    const uint64_t rate_bits = bits_of(u->a_rate[0]) | bits_of(u->a_rate[1])
                             | bits_of(u->a_rate[2]);
    /* (a_rate s is +-0.0 for s >= 0 with a zero of either sign, so a + a_rate s is a) */
    return base_rate_hold_is_constant(u, 1.0) && (rate_bits << 1) == 0;
}

void piga_base_rate_since(const BaseMotion *u, double s, double omega0[3], double domega0[3])
{
    if (base_rate_hold_is_constant(u, s)) {
        for (int i = 0; i < 3; i++)
            omega0[i] = u->omega_k[i] + 0.0;
        if (domega0)
            domega0[0] = domega0[1] = domega0[2] = 0.0;
        return;
    }
    if (domega0) {
        double dh00 = 0.0, dh10 = 0.0;  /* the derivatives of the cubic Hermite basis */
        if (u->blend_span > 0.0 && s < u->blend_span) {
            const double h = u->blend_span, r = s / h;
            dh00 = 6.0 * (r - 1.0) * r / h;
            dh10 = (3.0 * r - 4.0) * r + 1.0;
        }
        for (int i = 0; i < 3; i++)
            domega0[i] = u->domega[i] + (u->curvature[i] + 0.5 * u->jerk[i] * s) * s
                       + u->blend[i] * dh00 + u->blend_slope[i] * dh10;
    }
    base_rate_hold_rate(u, s, omega0);
}

void piga_specific_force_since(const BaseMotion *u, double s, double a[3])
{
    base_rate_hold_force(u, s, a);
}

void base_rate_hold_estimate_domega(const BaseMotion *u, int started, double t,
                                    const double omega[3], double domega[3])
{
    const double h1 = t - u->t_k, h2 = u->previous_span;
    for (int i = 0; i < 3; i++) {
        if (!started || !(h1 > 0.0))
            domega[i] = 0.0;
        else if (!(h2 > 0.0))
            domega[i] = (omega[i] - u->omega_k[i]) / h1;
        else
            domega[i] = omega[i] * (2.0 * h1 + h2) / (h1 * (h1 + h2))
                      - u->omega_k[i] * (h1 + h2) / (h1 * h2)
                      + u->omega_before[i] * h1 / (h2 * (h1 + h2));
    }
}

int base_rate_hold_unchanged(const BaseMotion *u, const MotionSample *x)
{
    for (int i = 0; i < 3; i++)
        if (x->domega[i] != 0.0 || u->domega[i] != 0.0 || u->curvature[i] != 0.0
            || u->jerk[i] != 0.0 || u->slope_rate[i] != 0.0
            || u->blend[i] != 0.0 || u->blend_slope[i] != 0.0 || x->a[i] != u->a[i]
            || x->a_rate[i] != 0.0 || u->a_rate[i] != 0.0
            || !(x->curvature[i] == 0.0 || isnan(x->curvature[i]))
            || x->omega[i] != u->omega_k[i])
            return 0;
    return 1;
}

void base_rate_hold_continue(BaseMotion *u, double t, double t_end)
{
    memcpy(u->omega_before, u->omega_k, sizeof u->omega_before);
    u->previous_span = t - u->t_k;
    u->t_k = t;
    u->blend_span = t_end - t;
}

/* Where the samples of two steps agree with a smooth signal (the trapezoidal rule holds to a
 * quarter of the slope change), the hold also gets the curvature the slope change shows,
 * and where two successive steps did, the jerk.
 * Where the previous step's hold ended elsewhere, there are two cases:
 *  - a master sampling a smooth rate leaves a value mismatch below the step times the slope
 *    mismatch plus the slope change (O(h^2 omega'') for the bare first-order hold, O(h^4)
 *    with curvature and jerk, against O(h omega'') for the slope change). Value and slope
 *    mismatch are blended out over the step by a cubic Hermite, so the rate stays
 *    continuously differentiable: CVODE then needs no restart, and few steps for the seams;
 *  - a larger mismatch is a rate jump, i.e. an angular-acceleration impulse. The integrated
 *    momenta are continuous through it, so the jump needs no change of state; the gimbal
 *    rates follow from the same momenta at the new rate. */
HoldChange base_rate_hold_next(BaseMotion *u, int started, double t, double t_end,
                               const MotionSample *x)
{
    const double *a_new = x->a, *omega_new = x->omega, *domega_new = x->domega;
    const double h_prev = t - u->t_k;
    double omega_end[3], slope_end[3], mismatch[3], slope_mismatch[3], curvature[3];
    double slope_rate[3], jerk[3], a_end[3];
    piga_base_rate(u, t, omega_end, slope_end);
    piga_specific_force(u, t, a_end);
    int changed = 0, smooth = 1, a_changed = 0;
    for (int i = 0; i < 3; i++) {
        /* a master sampling omega(t) = w0 + dw t differs from the hold by rounding only */
        mismatch[i] = omega_end[i] - omega_new[i];
        if (fabs(mismatch[i]) <= 1e-14 * fmax(1.0, fabs(omega_end[i])))
            mismatch[i] = 0.0;
        slope_mismatch[i] = slope_end[i] - domega_new[i];
        if (fabs(slope_mismatch[i]) <= 1e-14 * fmax(1.0, fabs(slope_end[i])))
            slope_mismatch[i] = 0.0;
        const double slope_change = domega_new[i] - u->domega[i];
        /* (either bound alone fails where its quantity crosses zero) */
        smooth &= fabs(mismatch[i]) <= (fabs(slope_mismatch[i]) + fabs(slope_change)) * h_prev;
        const double trapezoid = omega_new[i] - u->omega_k[i]
                               - 0.5 * h_prev * (u->domega[i] + domega_new[i]);
        slope_rate[i] = started && h_prev > 0.0
                            && fabs(trapezoid) <= 0.25 * fabs(slope_change) * h_prev
                        ? slope_change / h_prev : 0.0;
        /* The jerk from two successive slope rates; each belongs to the middle of its step,
         * and a backward difference is the curvature half a step back. A kink inside a
         * short step also looks like a large slope rate: harmless over a step like it, not
         * over a far longer one. So over more than twice the step it was measured on, a
         * slope rate is used only where it agrees with the one before to half its size. */
        const double change = slope_rate[i] - u->slope_rate[i];
        const int reach = t_end - t <= 2.0 * h_prev
                        || (u->slope_rate[i] != 0.0
                            && fabs(change)
                               <= 0.5 * fmax(fabs(slope_rate[i]), fabs(u->slope_rate[i])));
        jerk[i] = reach && slope_rate[i] != 0.0 && u->slope_rate[i] != 0.0
                          && u->previous_span > 0.0
                  ? change / (0.5 * (h_prev + u->previous_span)) : 0.0;
        curvature[i] = reach ? slope_rate[i] + 0.5 * jerk[i] * h_prev : 0.0;
        if (!isnan(x->curvature[i])) {  /* the master knows it: no estimate */
            curvature[i] = x->curvature[i];
            jerk[i] = 0.0;
        }
        /* the specific force's value jumps (the right-hand side with it), or only its rate */
        a_changed |= a_new[i] != a_end[i];
        changed |= mismatch[i] != 0.0 || slope_mismatch[i] != 0.0
                 || curvature[i] != u->curvature[i] || jerk[i] != u->jerk[i] || a_changed
                 || x->a_rate[i] != u->a_rate[i];
    }
    for (int i = 0; i < 3; i++) {
        u->a[i] = a_new[i];
        u->a_rate[i] = x->a_rate[i];
        u->omega_before[i] = u->omega_k[i];
        u->omega_k[i] = omega_new[i];
        u->domega[i] = domega_new[i];
        u->curvature[i] = curvature[i];
        u->jerk[i] = jerk[i];
        u->slope_rate[i] = slope_rate[i];
        u->blend[i] = smooth ? mismatch[i] : 0.0;
        /* where the value carries on exactly, a slope mismatch is a corner of the signal
         * itself (a ramp starting at a communication point): kept, not smoothed */
        u->blend_slope[i] = smooth && mismatch[i] != 0.0 ? slope_mismatch[i] : 0.0;
    }
    u->blend_span = t_end - t;
    u->previous_span = h_prev;
    u->t_k = t;
    if (!started) {
        /* the start state's rates are relative to the base rate at the start */
        memset(u->blend, 0, sizeof u->blend);
        memset(u->blend_slope, 0, sizeof u->blend_slope);
    }
    return (HoldChange){changed, smooth, a_changed};
}
