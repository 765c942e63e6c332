#include "servo.h"

/* Characteristic polynomial of the loop linearised about beta = 0 (docs/servo.md):
 * K_num G_num + K_den G_den with G = (H - M12 s)/(s ((J_a I_Y2 - M12^2) s^2 + J_a c s + H^2)),
 * M12 = -J_X2Y2 the inertial coupling of the two axes (its right-half-plane zero at H/M12
 * bounds the derivative gain), and
 * K = (kp s (tau s + 1) + ki (tau s + 1) + kd s^2)/(s (tau s + 1)); highest power first. */
static void characteristic_polynomial(const PigaParameters *p, double c[6])
{
    const double J_a = p->J_X1 + p->I_X2, M12 = -p->J_X2Y2;
    const double A = J_a * p->I_Y2 - M12 * M12, B = J_a * p->c_Y2;
    const double C = p->H * p->H, tau = p->servo_tau;
    const double g = 1.0 + p->torque_motor_scale_error;  /* the motor scales every gain */
    const double kp = g * p->servo_kp, ki = g * p->servo_ki, kd = g * p->servo_kd;
    const double k2 = kp * tau + kd, k1 = kp + ki * tau;
    c[0] = tau * A;
    c[1] = tau * B + A;
    c[2] = tau * C + B - M12 * k2;
    c[3] = C + p->H * k2 - M12 * k1;
    c[4] = p->H * k1 - M12 * ki;
    c[5] = p->H * ki;
}

/* Routh-Hurwitz: all roots in the open left half-plane iff the first column of the Routh
 * array has no sign change and no zero. */
int servo_linear_loop_stable(const PigaParameters *p)
{
    enum { N = 6 };
    double c[N], row[2][(N + 1) / 2 + 1];
    characteristic_polynomial(p, c);
    for (int j = 0; j < (N + 1) / 2 + 1; j++) {
        row[0][j] = 2 * j < N ? c[2 * j] : 0.0;
        row[1][j] = 2 * j + 1 < N ? c[2 * j + 1] : 0.0;
    }
    double first = row[0][0];
    for (int k = 1; k < N; k++) {
        const double pivot = row[1][0];
        if (!(pivot != 0.0) || (pivot > 0.0) != (first > 0.0))
            return 0;
        double next[(N + 1) / 2 + 1] = {0.0};
        for (int j = 0; j < (N + 1) / 2; j++)
            next[j] = row[0][j + 1] - row[0][0] * row[1][j + 1] / pivot;
        for (int j = 0; j < (N + 1) / 2 + 1; j++) {
            row[0][j] = row[1][j];
            row[1][j] = next[j];
        }
        first = pivot;
    }
    return 1;
}
