/* Equations of motion of the PIGA gimbals, in Newton-Euler form (docs/dynamics.md):
 *
 *   outer axis X1:  e_x1 . [dh1/dt + dh2/dt] = -M_D + M_X1R + e_x1 . tau_p
 *   inner axis Y2:  e_y2 . dh2/dt            = e_y2 . tau_p + M_Y2R - c_Y2 beta_dot
 *
 * with h1 = J1 w1 (outer gimbal), h2 = I2 w2 + H e_z2 (inner gimbal + rotor, gyrostat),
 * dh/dt = I dw/dt + w x h in the body frame, and tau_p = -m l e_z2 x f the pendulous torque of
 * the specific force f. Both equations are linear in (alpha_ddot, beta_ddot); they are
 * assembled as a symmetric 2x2 mass matrix and solved exactly. Writing them in vector form,
 * rather than expanding the paper's eqs. (2)-(3) term by term, keeps every inertia and
 * product-of-inertia term and leaves no room for transcription typos.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "servo.h"

typedef double Vec3[3];
typedef struct { double m[3][3]; } Mat3;  /* a struct: const-correct in C11 */

static void cross(const Vec3 a, const Vec3 b, Vec3 out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static void mat_vec(const Mat3 *a, const Vec3 v, Vec3 out)
{
    for (int i = 0; i < 3; i++)
        out[i] = a->m[i][0] * v[0] + a->m[i][1] * v[1] + a->m[i][2] * v[2];
}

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

/* Gimbal accelerations (alpha_ddot, beta_ddot) for the gimbal angles and rates, the base
 * rate omega0, its derivative domega0 and specific force a (base-frame components), and the
 * applied axis torques other than the pendulous one. Returns 0, or -1 for a singular mass
 * matrix. */
static int gimbal_accelerations(const PigaParameters *p, double alpha, double alpha_dot,
                                double beta, double beta_dot, const Vec3 omega0,
                                const Vec3 domega0, const Vec3 a, double applied_alpha,
                                double applied_beta, double acc[2])
{
    const double ca = cos(alpha), sa = sin(alpha);
    const double cb = cos(beta), sb = sin(beta);
    Vec3 omega1_base, domega1_base, w1, w2, f1, f2;

    /* Outer gimbal: w1 = base rate in frame 1 + alpha_dot e_x1. Its derivative splits into the
     * part known now (dw1_0) and alpha_ddot e_x1, which goes to the mass matrix. */
    base_to_outer(ca, sa, omega0, omega1_base);
    base_to_outer(ca, sa, domega0, domega1_base);
    w1[0] = omega1_base[0] + alpha_dot;
    w1[1] = omega1_base[1];
    w1[2] = omega1_base[2];
    const Vec3 dw1_0 = {
        domega1_base[0],
        domega1_base[1] + alpha_dot * omega1_base[2],
        domega1_base[2] - alpha_dot * omega1_base[1],
    };

    /* Inner gimbal: w2 = w1 in frame 2 + beta_dot e_y2; dw2 = dw2_0 + alpha_ddot e_x1 +
     * beta_ddot e_y2, where e_x1 = (cos b, 0, sin b) in frame 2. */
    outer_to_inner(cb, sb, w1, w2);
    w2[1] += beta_dot;
    Vec3 dw2_0;
    outer_to_inner(cb, sb, dw1_0, dw2_0);
    dw2_0[0] -= beta_dot * w2[2];
    dw2_0[2] += beta_dot * w2[0];
    const Vec3 e_x1 = {cb, 0.0, sb};

    Mat3 J1, I2;
    inertia_tensor(p->J_X1, p->J_Y1, p->J_Z1, p->J_X1Y1, p->J_X1Z1, p->J_Y1Z1, &J1);
    inertia_tensor(p->I_X2, p->I_Y2, p->I_Z2, p->J_X2Y2, p->J_X2Z2, p->J_Y2Z2, &I2);

    /* Rates of change of angular momentum without the unknown accelerations. */
    Vec3 h1, h2, tmp, gyro, dh1_0, dh2_0;
    mat_vec(&J1, w1, h1);
    mat_vec(&J1, dw1_0, dh1_0);
    cross(w1, h1, gyro);
    for (int i = 0; i < 3; i++) dh1_0[i] += gyro[i];
    mat_vec(&I2, w2, h2);
    h2[2] += p->H;
    mat_vec(&I2, dw2_0, dh2_0);
    cross(w2, h2, gyro);
    for (int i = 0; i < 3; i++) dh2_0[i] += gyro[i];

    /* Pendulous torque -m l e_z2 x f2 = m l (f2y, -f2x, 0) of the specific force. */
    base_to_outer(ca, sa, a, f1);
    outer_to_inner(cb, sb, f1, f2);
    const double ml = p->m * p->l;
    const Vec3 tau_p = {ml * f2[1], -ml * f2[0], 0.0};
    const double Q_alpha = applied_alpha + dot(e_x1, tau_p);
    const double Q_beta = applied_beta + tau_p[1];

    /* Mass matrix [[J_X1 + e_x1.I2.e_x1, e_x1.I2.e_y2], [sym, I_Y2]]. */
    mat_vec(&I2, e_x1, tmp);
    const double M11 = J1.m[0][0] + dot(e_x1, tmp);
    const double M12 = tmp[1];
    const double M22 = I2.m[1][1];
    const double r1 = Q_alpha - dh1_0[0] - dot(e_x1, dh2_0);
    const double r2 = Q_beta - dh2_0[1];
    const double det = M11 * M22 - M12 * M12;
    if (!(det > 0.0))
        return -1;
    acc[0] = (r1 * M22 - M12 * r2) / det;
    acc[1] = (M11 * r2 - M12 * r1) / det;
    return 0;
}

int piga_derivatives(const PigaParameters *p, const BaseMotion *u, double t,
                     const double x[PIGA_NX], double xdot[PIGA_NX])
{
    Vec3 omega0;
    for (int i = 0; i < 3; i++)
        omega0[i] = u->omega_k[i] + u->domega[i] * (t - u->t_k);
    const double damping = p->servo_on ? p->c_Y2 * x[X_BETA_DOT] : 0.0;
    const double pickoff = x[X_BETA] + u->pickoff_noise;
    double acc[2];
    if (gimbal_accelerations(p, x[X_ALPHA], x[X_ALPHA_DOT], x[X_BETA], x[X_BETA_DOT], omega0,
                             u->domega, u->a, -servo_torque(p, x, pickoff) + p->M_X1R,
                             p->M_Y2R - damping, acc) != 0)
        return -1;
    xdot[X_ALPHA] = x[X_ALPHA_DOT];
    xdot[X_ALPHA_DOT] = acc[0];
    xdot[X_BETA] = x[X_BETA_DOT];
    xdot[X_BETA_DOT] = acc[1];
    servo_state_derivatives(p, x, pickoff, xdot);
    return 0;
}

/* M dq_dot + B domega = 0 across an impulse: with zero rates, zero specific force and no
 * applied torque, the acceleration response to an angular acceleration domega is exactly
 * -M^-1 B domega, so the same code gives the velocity jump for a rate jump domega. */
int piga_rate_jump(const PigaParameters *p, double x[PIGA_NX], const double d_omega[3])
{
    static const Vec3 zero = {0.0, 0.0, 0.0};
    double jump[2];
    if (gimbal_accelerations(p, x[X_ALPHA], 0.0, x[X_BETA], 0.0, zero, d_omega, zero, 0.0,
                             0.0, jump) != 0)
        return -1;
    x[X_ALPHA_DOT] += jump[0];
    x[X_BETA_DOT] += jump[1];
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

int piga_check_parameters(const PigaParameters *p, char *msg, size_t msg_size, int *warned)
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
    };
    *warned = 0;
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
    if (p->counts_per_rev < 1)
        FAIL("counts_per_rev = %d must be at least 1", p->counts_per_rev);
    if (p->pickoff_noise < 0.0 || p->encoder_noise < 0.0)
        FAIL("noise standard deviations pickoff_noise = %g, encoder_noise = %g must not be "
             "negative", p->pickoff_noise, p->encoder_noise);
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
        snprintf(msg, msg_size, "outer-gimbal inertia tensor is not positive definite "
                 "(smallest principal moment %g); accepted because the dynamics stay well "
                 "posed, but no rigid body has these products of inertia", min_eigenvalue(&J1));
        *warned = 1;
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

double piga_compensated_specific_force(const PigaParameters *p, const double x[PIGA_NX],
                                       const double omega0[3], const double domega0[3],
                                       const double a0[3])
{
    const double alpha = x[X_ALPHA], beta = x[X_BETA];
    const double ca = cos(alpha), sa = sin(alpha), cb = cos(beta), sb = sin(beta);
    const double s2b = sin(2.0 * beta), c2b = cos(2.0 * beta);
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
    const double u = x[X_ALPHA_DOT] + wx;  /* inertial rate of the outer gimbal */
    const double B = (G2 - p->I_Y2) * wZ1 + 2.0 * K2 * wY1;
    const double rest = -ml * aZ1 * sb - p->M_Y2R + p->H * sb * wZ1 + p->I_Y2 * d1y + K2 * d1z
                      + M12 * wY1 * wZ1 + K2 * wx * wY1 - p->I_Y2 * wx * wZ1 + 0.5 * K1 * wZ1 * wZ1;
    return (0.5 * K1 * u * u + (p->H * cb + B) * u - rest) / (ml * cb);
}
