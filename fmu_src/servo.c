#include "servo.h"

/* The derivative path is the filtered difference (beta - x_f)/tau with x_f' = (beta - x_f)/tau,
 * i.e. kd s/(tau s + 1) acting on beta, so the compensator needs no beta_dot measurement. */
static double filtered_beta_rate(const PigaParameters *p, const double x[PIGA_NX])
{
    return (x[X_BETA] - x[X_SERVO_FILT]) / p->servo_tau;
}

double servo_torque(const PigaParameters *p, const double x[PIGA_NX])
{
    if (!p->servo_on)
        return 0.0;
    return p->servo_kp * x[X_BETA] + p->servo_ki * x[X_SERVO_INT]
         + p->servo_kd * filtered_beta_rate(p, x);
}

void servo_state_derivatives(const PigaParameters *p, const double x[PIGA_NX],
                             double xdot[PIGA_NX])
{
    if (!p->servo_on) {
        xdot[X_SERVO_INT] = 0.0;
        xdot[X_SERVO_FILT] = 0.0;
        return;
    }
    xdot[X_SERVO_INT] = x[X_BETA];
    xdot[X_SERVO_FILT] = filtered_beta_rate(p, x);
}
