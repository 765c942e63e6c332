/* Equations of motion of the PIGA gimbals on a moving base (docs/dynamics.md), integrated in
 * momentum form. The states are the gimbal angles and the generalized momenta
 *
 *   p_alpha = e_x1 . (h1 + h2),   p_beta = e_y2 . h2,
 *
 * with h1 = J1 w1 (outer gimbal), h2 = I2 w2 + H e_z2 (inner gimbal + rotor, gyrostat), whose
 * balances are the Newton-Euler axis equations
 *
 *   outer axis X1:  e_x1 . d(h1 + h2)/dt = -M_D + M_X1R + e_x1 . tau_p
 *   inner axis Y2:  e_y2 . dh2/dt        = e_y2 . tau_p + M_Y2R - c_Y2 beta_dot
 *
 * plus the turning of each axis, and tau_p = -m l e_z2 x f the pendulous torque of the
 * specific force f. The error sources (docs/dynamics.md, "Error sources") enter as torques
 * (the compliant mass's m^2 (C f2) x f2, the outer bearing's friction) and through the
 * rotor's momentum H(t) in h2 (hunting: the spin motor's torque is internal to body 2, so the
 * balances keep their form); each is skipped where its parameters are 0. The momenta are linear in (alpha_dot, beta_dot) through a symmetric 2x2
 * mass matrix, solved exactly. Why momenta rather than rates: a bounded torque cannot change
 * them in no time, so they stay continuous where the base rate jumps between communication
 * steps (the exact response to the angular-acceleration impulse), and the base angular
 * acceleration does not appear at all. CVODE then needs no restart for time-varying inputs.
 * Writing the balances in vector form, rather than expanding the paper's eqs. (2)-(3) term by
 * term, keeps every inertia and product-of-inertia term and leaves no room for typos.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "servo.h"

/* The bodies' helpers inlined into the right-hand side, which evaluates them all once per
 * call: its values then stay in registers, not in a Bodies struct spilled around calls. */
#if defined(__GNUC__) || defined(__clang__)
#define BODIES_INLINE __attribute__((always_inline)) inline
#else
#define BODIES_INLINE inline
#endif

typedef double Vec3[3];
typedef struct { double m[3][3]; } Mat3;  /* a struct: const-correct in C11 */

static double dot(const Vec3 a, const Vec3 b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Inertia tensor from moments and products, products defined as +integral(x y dm). */
static void inertia_tensor(double ixx, double iyy, double izz, double ixy, double ixz,
                           double iyz, Mat3 *out)
{
    const Mat3 t = {{{ixx, -ixy, -ixz}, {-ixy, iyy, -iyz}, {-ixz, -iyz, izz}}};
    *out = t;
}

/* Components in frame 1 of a base-frame vector (frame 1 = base rotated by alpha about x0). */
static void base_to_outer(double ca, double sa, const Vec3 v0, Vec3 v1)
{
    v1[0] = v0[0];
    v1[1] = v0[1] * ca + v0[2] * sa;
    v1[2] = -v0[1] * sa + v0[2] * ca;
}

/* Components in frame 2 of a frame-1 vector (frame 2 = frame 1 rotated by beta about Y1). */
static void outer_to_inner(double cb, double sb, const Vec3 v1, Vec3 v2)
{
    v2[0] = v1[0] * cb - v1[2] * sb;
    v2[1] = v1[1];
    v2[2] = v1[0] * sb + v1[2] * cb;
}

/* The two bodies at given gimbal angles: outer gimbal in frame 1 (w1, h1 = J1 w1), inner
 * gimbal + rotor in frame 2 (w2, h2 = I2 w2 + H e_z2, a gyrostat), and the mass matrix of the
 * gimbal rates, p = M (alpha_dot, beta_dot) + (the momenta at rest relative to the base):
 * M11 = J_X1 + e_x1.I2.e_x1, M12 = e_x1.I2.e_y2, M22 = I_Y2, e_x1 = (cos b, 0, sin b) in
 * frame 2. Velocities and momenta are linear in the rates, so the bodies are formed at rest
 * and the rates added afterwards. */
typedef struct {
    double ca, sa, cb, sb;
    Vec3 w1, h1, w2, h2;
    Vec3 J1_e_x1;  /* J1 e_x1, the outer body's momentum per unit alpha_dot (frame 1) */
    Vec3 I2_e_y2;  /* I2 e_y2, the inner body's momentum per unit beta_dot (frame 2) */
    Vec3 I2_e_x1;  /* I2 e_x1: the inner body's momentum per unit alpha_dot */
    double M11, M12, M22;
} Bodies;

/* a v for the inertia tensor a of moments (xx, yy, zz) and products (xy, xz, yz) (as
 * inertia_tensor): the tensor's rows written out, the same operations as the tensor's product
 * (a product with a negated entry is the negated product), without forming it on every
 * evaluation of the right-hand side. */
static void inertia_times(double xx, double yy, double zz, double xy, double xz, double yz,
                          const Vec3 v, Vec3 out)
{
    out[0] = xx * v[0] - xy * v[1] - xz * v[2];
    out[1] = -xy * v[0] + yy * v[1] - yz * v[2];
    out[2] = -xz * v[0] - yz * v[1] + zz * v[2];
}

static BODIES_INLINE void bodies_at_rest(const PigaParameters *p, double H, double alpha,
                                         double beta, const Vec3 omega0, Bodies *b)
{
    b->ca = cos(alpha); b->sa = sin(alpha);
    b->cb = cos(beta); b->sb = sin(beta);
    base_to_outer(b->ca, b->sa, omega0, b->w1);
    outer_to_inner(b->cb, b->sb, b->w1, b->w2);
    inertia_times(p->J_X1, p->J_Y1, p->J_Z1, p->J_X1Y1, p->J_X1Z1, p->J_Y1Z1, b->w1, b->h1);
    inertia_times(p->I_X2, p->I_Y2, p->I_Z2, p->J_X2Y2, p->J_X2Z2, p->J_Y2Z2, b->w2, b->h2);
    b->h2[2] += H;
    const Vec3 e_x1 = {b->cb, 0.0, b->sb};
    inertia_times(p->I_X2, p->I_Y2, p->I_Z2, p->J_X2Y2, p->J_X2Z2, p->J_Y2Z2, e_x1,
                  b->I2_e_x1);
    b->J1_e_x1[0] = p->J_X1;
    b->J1_e_x1[1] = -p->J_X1Y1;
    b->J1_e_x1[2] = -p->J_X1Z1;
    b->I2_e_y2[0] = -p->J_X2Y2;
    b->I2_e_y2[1] = p->I_Y2;
    b->I2_e_y2[2] = -p->J_Y2Z2;
    b->M11 = p->J_X1 + dot(e_x1, b->I2_e_x1);
    b->M12 = b->I2_e_x1[1];
    b->M22 = p->I_Y2;
}

/* Adds the gimbal rates: alpha_dot e_x1 on both bodies, beta_dot e_y2 on the inner one. */
static BODIES_INLINE void bodies_add_rates(double alpha_dot, double beta_dot, Bodies *b)
{
    b->w1[0] += alpha_dot;
    b->w2[0] += alpha_dot * b->cb;
    b->w2[1] += beta_dot;
    b->w2[2] += alpha_dot * b->sb;
    for (int i = 0; i < 3; i++) {
        b->h1[i] += alpha_dot * b->J1_e_x1[i];
        b->h2[i] += alpha_dot * b->I2_e_x1[i] + beta_dot * b->I2_e_y2[i];
    }
}

/* Generalized momenta: the angular momentum of everything the axis carries, along the axis. */
static double momentum_alpha(const Bodies *b)
{
    return b->h1[0] + b->cb * b->h2[0] + b->sb * b->h2[2];
}

static double momentum_beta(const Bodies *b)
{
    return b->h2[1];
}

/* Gimbal rates from the momenta: M (alpha_dot, beta_dot) = p - p(rates 0), with b the bodies
 * at rest. Returns 0, or -1 for a singular mass matrix. */
static BODIES_INLINE int rates_from_momenta(const Bodies *b, const double z[PIGA_NX],
                                            double rates[2])
{
    const double r1 = z[Z_P_ALPHA] - momentum_alpha(b);
    const double r2 = z[Z_P_BETA] - momentum_beta(b);
    const double det = b->M11 * b->M22 - b->M12 * b->M12;
    if (!(det > 0.0))
        return -1;
    rates[0] = (r1 * b->M22 - b->M12 * r2) / det;
    rates[1] = (b->M11 * r2 - b->M12 * r1) / det;
    return 0;
}

void piga_momenta(const PigaParameters *p, const double x[PIGA_NX], const double omega0[3],
                  double H, double z[PIGA_NX])
{
    Bodies b;
    bodies_at_rest(p, H, x[X_ALPHA], x[X_BETA], omega0, &b);
    bodies_add_rates(x[X_ALPHA_DOT], x[X_BETA_DOT], &b);
    memcpy(z, x, PIGA_NX * sizeof z[0]);
    z[Z_P_ALPHA] = momentum_alpha(&b);
    z[Z_P_BETA] = momentum_beta(&b);
}

/* The model state x of z, with b the bodies at rest. Returns 0, or -1 (singular). */
static int state_from_momenta(const PigaParameters *p, const double z[PIGA_NX],
                              const double omega0[3], double H, Bodies *b, double x[PIGA_NX])
{
    double rates[2];
    bodies_at_rest(p, H, z[X_ALPHA], z[X_BETA], omega0, b);
    if (rates_from_momenta(b, z, rates) != 0)
        return -1;
    memcpy(x, z, PIGA_NX * sizeof x[0]);
    x[X_ALPHA_DOT] = rates[0];
    x[X_BETA_DOT] = rates[1];
    return 0;
}

int piga_rates(const PigaParameters *p, const double z[PIGA_NX], const double omega0[3],
               double H, double x[PIGA_NX])
{
    Bodies b;
    return state_from_momenta(p, z, omega0, H, &b, x);
}

/* --- error sources ----------------------------------------------------------------------- */

void piga_derive_parameters(PigaParameters *p)
{
    /* v0 = A(o) B(p) v_c: B turns the case by -misalignment_p about z_c, A the result by
     * -misalignment_o about its y; the rows are frame 0's axes in the case, the first the
     * input axis (cos o cos p, -cos o sin p, sin o) = x_c + o z_c - p y_c to first order. */
    const double co = cos(p->misalignment_o), so = sin(p->misalignment_o);
    const double cp = cos(p->misalignment_p), sp = sin(p->misalignment_p);
    const double q[3][3] = {{co * cp, -co * sp, so}, {sp, cp, 0.0}, {-so * cp, so * sp, co}};
    memcpy(p->case_to_base, q, sizeof q);
    p->misaligned = p->misalignment_o != 0.0 || p->misalignment_p != 0.0;
    p->compliant = p->C_ii != 0.0 || p->C_oo != 0.0 || p->C_ss != 0.0 || p->C_is != 0.0;
}

void piga_case_to_base(const PigaParameters *p, const double v[3], double out[3])
{
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = p->misaligned ? p->case_to_base[i][0] * v[0] + p->case_to_base[i][1] * v[1]
                             + p->case_to_base[i][2] * v[2]
                             : v[i];
    memcpy(out, r, sizeof r);  /* (out may be v) */
}

void piga_base_to_case(const PigaParameters *p, const double v[3], double out[3])
{
    double r[3];
    for (int i = 0; i < 3; i++)
        r[i] = p->misaligned ? p->case_to_base[0][i] * v[0] + p->case_to_base[1][i] * v[1]
                             + p->case_to_base[2][i] * v[2]
                             : v[i];
    memcpy(out, r, sizeof r);
}

double piga_spin_momentum(const PigaParameters *p, const BaseMotion *u, double s)
{
    if (p->H_hunting == 0.0)
        return p->H;
    /* The whole cycles since t = 0 dropped before the angle is formed, so that the phase
     * keeps its precision far from t = 0 (t_k s apart, not t_k + s, for the same reason). */
    static const double two_pi = 6.283185307179586;
    const double cycles = p->H_hunting_frequency * u->t_k;
    const double phase = two_pi * ((cycles - floor(cycles)) + p->H_hunting_frequency * s)
                       + p->H_hunting_phase;
    return p->H * (1.0 + p->H_hunting * sin(phase));
}

/* d/dt (e . L) = e . dL/dt + (w x e) . L for an axis e turning with w: the axis torque plus
 * the turning of the axis through the momentum. The outer axis turns with the outer gimbal,
 * w1 x e_x1 = (0, w1z, -w1y) in frame 1; the inner axis with the inner gimbal,
 * w2 x e_y2 = (-w2z, 0, w2x) in frame 2. No angular acceleration of the base appears. */
int piga_derivatives(const PigaParameters *p, const BaseMotion *u, double s,
                     const double z[PIGA_NX], double zdot[PIGA_NX])
{
    Vec3 omega0, a0, f1, f2, h2_in_1;
    base_rate_hold_rate(u, s, omega0);
    base_rate_hold_force(u, s, a0);
    Bodies b;
    double rates[2];
    /* (without hunting the rotor's momentum is H: no call at every evaluation) */
    const double H = p->H_hunting == 0.0 ? p->H : piga_spin_momentum(p, u, s);
    bodies_at_rest(p, H, z[X_ALPHA], z[X_BETA], omega0, &b);
    if (rates_from_momenta(&b, z, rates) != 0)
        return -1;
    bodies_add_rates(rates[0], rates[1], &b);
    const double damping = p->servo_on ? p->c_Y2 * rates[1] : 0.0;
    const double pickoff = servo_pickoff(p, z[X_BETA], u->pickoff_noise);

    /* Pendulous torque -m l e_z2 x f2 = m l (f2y, -f2x, 0) of the specific force. */
    base_to_outer(b.ca, b.sa, a0, f1);
    outer_to_inner(b.cb, b.sb, f1, f2);
    const double ml = p->m * p->l;
    double Q_alpha = -servo_torque(p, z, pickoff) + p->M_X1R
                   + ml * (b.cb * f2[1]);  /* e_x1 . tau_p, tau_p z-component 0 */
    double Q_beta = p->M_Y2R - damping - ml * f2[0];
    if (p->compliant) {
        /* The mass displaced by d = C F under F = -m f2 adds d x F = m^2 (C f2) x f2. */
        const Vec3 cf = {p->C_ii * f2[0] + p->C_is * f2[2], p->C_oo * f2[1],
                         p->C_is * f2[0] + p->C_ss * f2[2]};
        const double m2 = p->m * p->m;
        const Vec3 tau = {m2 * (cf[1] * f2[2] - cf[2] * f2[1]),
                          m2 * (cf[2] * f2[0] - cf[0] * f2[2]),
                          m2 * (cf[0] * f2[1] - cf[1] * f2[0])};
        Q_alpha += b.cb * tau[0] + b.sb * tau[2];
        Q_beta += tau[1];
    }
    if (p->friction_viscous != 0.0)  /* outer bearing, at the rate relative to the case */
        Q_alpha -= p->friction_viscous * rates[0];
    if (p->friction_coulomb != 0.0)
        Q_alpha -= p->friction_coulomb * tanh(rates[0] / p->friction_slip_rate);

    /* Total angular momentum about the outer axis, in frame 1 (h2 rotated back by -beta). */
    h2_in_1[0] = b.cb * b.h2[0] + b.sb * b.h2[2];
    h2_in_1[1] = b.h2[1];
    h2_in_1[2] = -b.sb * b.h2[0] + b.cb * b.h2[2];
    const double L1y = b.h1[1] + h2_in_1[1], L1z = b.h1[2] + h2_in_1[2];

    zdot[X_ALPHA] = rates[0];
    zdot[Z_P_ALPHA] = Q_alpha + b.w1[2] * L1y - b.w1[1] * L1z;
    zdot[X_BETA] = rates[1];
    zdot[Z_P_BETA] = Q_beta - b.w2[2] * b.h2[0] + b.w2[0] * b.h2[2];
    servo_state_derivatives(p, z, pickoff, zdot);
    return 0;
}

/* Absolute tolerance of model state i is rtol * STATE_NOMINAL[i]. */
static const double STATE_NOMINAL[PIGA_NX] = {1.0, 1.0, 1e-3, 1e-2, 1e-4, 1e-3};

int piga_error_weights(const PigaParameters *p, const double z[PIGA_NX],
                       const double omega0[3], double H, double rtol, double ewt[PIGA_NX])
{
    double x[PIGA_NX];
    if (piga_rates(p, z, omega0, H, x) != 0)
        return -1;
    return piga_error_weights_of(p, z, x, rtol, ewt);
}

int piga_error_weights_of(const PigaParameters *p, const double z[PIGA_NX],
                          const double x[PIGA_NX], double rtol, double ewt[PIGA_NX])
{
    for (int i = 0; i < PIGA_NX; i++) {
        const double tolerated = rtol * (fabs(x[i]) + STATE_NOMINAL[i]);
        if (!(tolerated > 0.0))
            return -1;
        ewt[i] = 1.0 / tolerated;
    }
    /* The momenta's tolerated errors: the rates' through the diagonal masses at beta = 0, but
     * never below 100 ulp of the momentum itself, whose base-rate and rotor parts the rates
     * do not show (rtol 1e-14 asked for less than its rounding once omega_y0 > 1.1 rad/s:
     * CV_TOO_MUCH_ACC). At the usual tolerances the floor is far below and changes nothing. */
    const double mass[2] = {p->J_X1 + p->I_X2, p->I_Y2};
    const int momentum[2] = {Z_P_ALPHA, Z_P_BETA};
    for (int k = 0; k < 2; k++) {
        const int i = momentum[k];
        /* fmax without the call (a zero of either sign fails the test below either way) */
        const double by_mass = mass[k] / ewt[i], floor_ulp = 100.0 * DBL_EPSILON * fabs(z[i]);
        const double tolerated = by_mass >= floor_ulp || isnan(floor_ulp) ? by_mass : floor_ulp;
        if (!(tolerated > 0.0))
            return -1;
        ewt[i] = 1.0 / tolerated;
    }
    return 0;
}

/* --- parameter validation ------------------------------------------------------------ */

#define TWO_PI_THIRDS 2.0943951023931957

/* Smallest eigenvalue of a symmetric 3x3 matrix (closed form, Smith 1961). */
static double min_eigenvalue(const Mat3 *m)
{
    const double (*a)[3] = m->m;
    const double p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    if (p1 == 0.0)
        return fmin(a[0][0], fmin(a[1][1], a[2][2]));
    const double p2 = (a[0][0] - q) * (a[0][0] - q) + (a[1][1] - q) * (a[1][1] - q)
                    + (a[2][2] - q) * (a[2][2] - q) + 2.0 * p1;
    const double pp = sqrt(p2 / 6.0);
    double b[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            b[i][j] = (a[i][j] - (i == j ? q : 0.0)) / pp;
    const double det_b = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
                       - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
                       + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    const double r = fmax(-1.0, fmin(1.0, det_b / 2.0));
    const double phi = acos(r) / 3.0;
    return q + 2.0 * pp * cos(phi + TWO_PI_THIRDS);
}

/* Moments of a rigid body obey the triangle inequality: each is at most the sum of the others. */
static int violates_triangle(double a, double b, double c)
{
    const double slack = 1e-12 * (a + b + c);
    return a > b + c + slack || b > a + c + slack || c > a + b + slack;
}

#define FAIL(...) do { snprintf(msg, msg_size, __VA_ARGS__); return -1; } while (0)

int piga_check_parameters(const PigaParameters *p, char *msg, size_t msg_size, int *noted)
{
    const struct { const char *name; double value; } all[] = {
        {"m", p->m}, {"l", p->l}, {"H", p->H},
        {"J_X1", p->J_X1}, {"J_Y1", p->J_Y1}, {"J_Z1", p->J_Z1},
        {"J_X1Y1", p->J_X1Y1}, {"J_X1Z1", p->J_X1Z1}, {"J_Y1Z1", p->J_Y1Z1},
        {"I_X2", p->I_X2}, {"I_Y2", p->I_Y2}, {"I_Z2", p->I_Z2},
        {"J_X2Y2", p->J_X2Y2}, {"J_X2Z2", p->J_X2Z2}, {"J_Y2Z2", p->J_Y2Z2},
        {"M_X1R", p->M_X1R}, {"M_Y2R", p->M_Y2R},
        {"servo_kp", p->servo_kp}, {"servo_ki", p->servo_ki}, {"servo_kd", p->servo_kd},
        {"servo_tau", p->servo_tau}, {"c_Y2", p->c_Y2},
        {"pickoff_noise", p->pickoff_noise}, {"encoder_noise", p->encoder_noise},
        {"misalignment_o", p->misalignment_o}, {"misalignment_p", p->misalignment_p},
        {"compliance_ii", p->C_ii}, {"compliance_oo", p->C_oo}, {"compliance_ss", p->C_ss},
        {"compliance_is", p->C_is}, {"H_hunting", p->H_hunting},
        {"H_hunting_frequency", p->H_hunting_frequency},
        {"H_hunting_phase", p->H_hunting_phase}, {"friction_coulomb", p->friction_coulomb},
        {"friction_viscous", p->friction_viscous},
        {"friction_slip_rate", p->friction_slip_rate},
        {"torque_motor_scale_error", p->torque_motor_scale_error},
        {"pickoff_bias", p->pickoff_bias},
    };
    *noted = 0;
    msg[0] = '\0';
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (!isfinite(all[i].value))
            FAIL("parameter %s = %g is not a finite number", all[i].name, all[i].value);
    if (!(p->H > 0.0))
        FAIL("rotor angular momentum H = %g must be positive", p->H);
    if (!(p->m > 0.0))
        FAIL("pendulous mass m = %g must be positive", p->m);
    if (p->l == 0.0)
        FAIL("pendulum arm l must be non-zero (the indicated velocity is H/(m l) alpha)");
    const double scale = p->H / (p->m * p->l);
    if (!isfinite(scale) || scale == 0.0)
        FAIL("H/(m l) = %g (H = %g, m = %g, l = %g) is not a usable scale factor", scale,
             p->H, p->m, p->l);
    const struct { const char *name; double value; } moments[] = {
        {"J_X1", p->J_X1}, {"J_Y1", p->J_Y1}, {"J_Z1", p->J_Z1},
        {"I_X2", p->I_X2}, {"I_Y2", p->I_Y2}, {"I_Z2", p->I_Z2},
    };
    for (size_t i = 0; i < sizeof moments / sizeof moments[0]; i++)
        if (!(moments[i].value > 0.0))
            FAIL("moment of inertia %s = %g must be positive", moments[i].name,
                 moments[i].value);
    if (violates_triangle(p->J_X1, p->J_Y1, p->J_Z1))
        FAIL("outer-gimbal moments J_X1, J_Y1, J_Z1 = %g, %g, %g violate the triangle "
             "inequality", p->J_X1, p->J_Y1, p->J_Z1);
    if (violates_triangle(p->I_X2, p->I_Y2, p->I_Z2))
        FAIL("inner-gimbal moments I_X2, I_Y2, I_Z2 = %g, %g, %g violate the triangle "
             "inequality", p->I_X2, p->I_Y2, p->I_Z2);
    Mat3 I2, J1;
    inertia_tensor(p->I_X2, p->I_Y2, p->I_Z2, p->J_X2Y2, p->J_X2Z2, p->J_Y2Z2, &I2);
    if (!(min_eigenvalue(&I2) > 0.0))
        FAIL("inner-gimbal inertia tensor is not positive definite (smallest principal "
             "moment %g): check the products of inertia", min_eigenvalue(&I2));
    if (p->solver < 0 || p->solver > 2)
        FAIL("solver = %d is not 0 (auto), 1 (cvode_bdf) or 2 (arkode_erk)", p->solver);
    if (p->counts_per_rev < 1)
        FAIL("counts_per_rev = %d must be at least 1", p->counts_per_rev);
    if (p->pickoff_noise < 0.0 || p->encoder_noise < 0.0)
        FAIL("noise standard deviations pickoff_noise = %g, encoder_noise = %g must not be "
             "negative", p->pickoff_noise, p->encoder_noise);
    if (!(fabs(p->misalignment_o) <= 0.1 && fabs(p->misalignment_p) <= 0.1))
        FAIL("input-axis misalignments misalignment_o = %g, misalignment_p = %g rad must be "
             "small angles, at most 0.1 rad", p->misalignment_o, p->misalignment_p);
    if (p->C_ii < 0.0 || p->C_oo < 0.0 || p->C_ss < 0.0)
        FAIL("compliances compliance_ii = %g, compliance_oo = %g, compliance_ss = %g m/N must "
             "not be negative", p->C_ii, p->C_oo, p->C_ss);
    if (!(fabs(p->H_hunting) < 1.0))
        FAIL("spin-motor hunting amplitude H_hunting = %g must be below 1 in magnitude (the "
             "rotor's momentum H (1 + H_hunting sin ...) would reach 0)", p->H_hunting);
    if (p->H_hunting_frequency < 0.0)
        FAIL("spin-motor hunting frequency H_hunting_frequency = %g Hz must not be negative",
             p->H_hunting_frequency);
    if (p->friction_coulomb < 0.0 || p->friction_viscous < 0.0 || p->friction_slip_rate < 0.0)
        FAIL("outer-bearing friction friction_coulomb = %g N m, friction_viscous = %g N m s, "
             "friction_slip_rate = %g rad/s must not be negative", p->friction_coulomb,
             p->friction_viscous, p->friction_slip_rate);
    if (p->friction_coulomb > 0.0 && !(p->friction_slip_rate > 0.0))
        FAIL("friction_slip_rate = %g must be positive where friction_coulomb = %g N m is "
             "(the Coulomb torque is friction_coulomb tanh(alpha_dot/friction_slip_rate))",
             p->friction_slip_rate, p->friction_coulomb);
    if (!(fabs(p->torque_motor_scale_error) <= 0.5))
        FAIL("torque-motor scale-factor error torque_motor_scale_error = %g must be at most "
             "0.5 in magnitude", p->torque_motor_scale_error);
    if (!(fabs(p->pickoff_bias) <= 0.1))
        FAIL("pickoff null offset pickoff_bias = %g rad must be at most 0.1 rad in magnitude "
             "(the servo holds beta at -pickoff_bias)", p->pickoff_bias);
    if (p->servo_on) {
        if (!(p->servo_tau > 0.0))
            FAIL("servo derivative filter time constant servo_tau = %g must be positive",
                 p->servo_tau);
        if (p->c_Y2 < 0.0)
            FAIL("output-axis damping c_Y2 = %g must not be negative", p->c_Y2);
    }
    /* The outer gimbal enters the equations only through J_X1 in the mass matrix and through
     * bias terms, so a non-realisable outer tensor (the paper's own values: all six entries
     * 1e-8 give principal moments 2e-8, 2e-8, -1e-8) still gives well-posed dynamics. */
    inertia_tensor(p->J_X1, p->J_Y1, p->J_Z1, p->J_X1Y1, p->J_X1Z1, p->J_Y1Z1, &J1);
    if (!(min_eigenvalue(&J1) > 0.0)) {
        snprintf(msg, msg_size, "note: the outer-gimbal inertia tensor is not positive "
                 "definite (smallest principal moment %g), so no rigid body has these products "
                 "of inertia (the paper's values do this); accepted, because the outer gimbal "
                 "enters the dynamics only through J_X1 and bias terms (docs/dynamics.md)",
                 min_eigenvalue(&J1));
        *noted = 1;
    }
    /* A suspension stores positive energy: C_is^2 <= C_ii C_ss. A lone C_is (a K2 term
     * without the diagonal) gives well-posed dynamics all the same, so it is noted only. */
    if (p->C_is * p->C_is > p->C_ii * p->C_ss) {
        const size_t used = *noted ? strlen(msg) : 0;  /* after the note before, if any */
        snprintf(msg + used, msg_size - used, "%snote: the compliance tensor is not positive semi-definite "
                 "(compliance_is^2 = %g > compliance_ii compliance_ss = %g), so no elastic "
                 "suspension has it; accepted, the quasi-static torques are well defined",
                 *noted ? "; " : "", p->C_is * p->C_is, p->C_ii * p->C_ss);
        *noted = 1;
    }
    return 0;
}

/* --- encoder ----------------------------------------------------------------------------- */

int32_t piga_encoder_count(const PigaParameters *p, double alpha)
{
    return piga_encoder_reading(p, alpha, 0.0);
}

int32_t piga_encoder_reading(const PigaParameters *p, double alpha, double noise)
{
    static const double two_pi = 6.283185307179586;
    const double counts = floor(alpha * p->counts_per_rev / two_pi + noise);
    if (!(fabs(counts) < 9007199254740992.0))  /* 2^53: NaN, inf or beyond exact counting */
        return 0;
    /* reduce modulo 2^32 in floating point first: exact for |counts| < 2^53 */
    const double wrapped = counts - 4294967296.0 * floor(counts / 4294967296.0);
    const uint32_t raw = (uint32_t)wrapped;
    int32_t out;
    memcpy(&out, &raw, sizeof out);  /* two's-complement view without implementation-defined casts */
    return out;
}

/* --- compensated output ------------------------------------------------------------------- */

static double compensated_specific_force(const PigaParameters *p, double ca, double sa,
                                         double cb, double sb, double alpha_dot,
                                         const double omega0[3], const double domega0[3],
                                         const double a0[3])
{
    const double s2b = 2.0 * sb * cb, c2b = (cb - sb) * (cb + sb);
    const double K1 = (p->I_Z2 - p->I_X2) * s2b - 2.0 * p->J_X2Z2 * c2b;
    const double K2 = p->J_X2Y2 * sb - p->J_Y2Z2 * cb;
    const double G2 = (p->I_Z2 - p->I_X2) * c2b + 2.0 * p->J_X2Z2 * s2b;
    const double M12 = -(p->J_X2Y2 * cb + p->J_Y2Z2 * sb);
    const double wx = omega0[0];
    const double wY1 = omega0[1] * ca + omega0[2] * sa, wZ1 = -omega0[1] * sa + omega0[2] * ca;
    const double d1y = domega0[1] * ca + domega0[2] * sa;
    const double d1z = -domega0[1] * sa + domega0[2] * ca;
    const double aZ1 = -a0[1] * sa + a0[2] * ca;
    const double ml = p->m * p->l;
    const double u = alpha_dot + wx;  /* inertial rate of the outer gimbal */
    const double B = (G2 - p->I_Y2) * wZ1 + 2.0 * K2 * wY1;
    const double rest = -ml * aZ1 * sb - p->M_Y2R + p->H * sb * wZ1 + p->I_Y2 * d1y + K2 * d1z
                      + M12 * wY1 * wZ1 + K2 * wx * wY1 - p->I_Y2 * wx * wZ1 + 0.5 * K1 * wZ1 * wZ1;
    const double q = 0.5 * K1 * u * u + (p->H * cb + B) * u - rest;
    if (!p->compliant)
        return q / (ml * cb);
    /* The compliant mass's output-axis torque m^2 [C_is (f2x^2 - f2z^2) + (C_ss - C_ii) f2x f2z]
     * is t0 + t1 a_x + t2 a_x^2 in a_x (f2x = a_x cb - aZ1 sb, f2z = a_x sb + aZ1 cb), so the
     * balance q = ml cb a_x - t(a_x) is a quadratic; its root next to the rigid answer, in the
     * form that does not cancel. Past the fold (no real root: a load at which the compliance
     * would cancel the pendulum, far outside any suspension's range) the fold is returned. */
    const double m2 = p->m * p->m, dC = p->C_ss - p->C_ii;
    const double t2 = m2 * (p->C_is * c2b + 0.5 * dC * s2b);
    const double t1 = m2 * aZ1 * (dC * c2b - 2.0 * p->C_is * s2b);
    const double t0 = -m2 * aZ1 * aZ1 * (p->C_is * c2b + 0.5 * dC * s2b);
    const double k = ml * cb - t1, Q = q + t0;
    return 2.0 * Q / (k + copysign(sqrt(fmax(0.0, k * k - 4.0 * t2 * Q)), k));
}

double piga_compensated_specific_force(const PigaParameters *p, const double x[PIGA_NX],
                                       const double omega0[3], const double domega0[3],
                                       const double a0[3])
{
    return compensated_specific_force(p, cos(x[X_ALPHA]), sin(x[X_ALPHA]), cos(x[X_BETA]),
                                      sin(x[X_BETA]), x[X_ALPHA_DOT], omega0, domega0, a0);
}

int piga_observe(const PigaParameters *p, const double z[PIGA_NX], const double omega0[3],
                 const double domega0[3], const double a0[3], double H, double x[PIGA_NX],
                 double *a_comp)
{
    Bodies b;
    if (state_from_momenta(p, z, omega0, H, &b, x) != 0)
        return -1;
    *a_comp = compensated_specific_force(p, b.ca, b.sa, b.cb, b.sb, x[X_ALPHA_DOT], omega0,
                                         domega0, a0);
    return 0;
}
