/* Servo loop: beta pickoff -> PID compensator with filtered derivative -> torque motor on the
 * outer axis producing M_D. Design and margins: docs/servo.md. */
#ifndef PIGA_SERVO_H
#define PIGA_SERVO_H

#include "model.h"

/* The pickoff signal: beta plus its null offset pickoff_bias plus the noise sample. (These
 * three are inline: the right-hand side calls them at every evaluation.) */
static inline double servo_pickoff(const PigaParameters *p, double beta, double noise)
{
    const double signal = beta + noise;
    return p->pickoff_bias != 0.0 ? signal + p->pickoff_bias : signal;
}

/* The compensator acts on the pickoff signal b (beta plus pickoff noise). The derivative path
 * is the filtered difference (b - x_f)/tau with x_f' = (b - x_f)/tau, i.e. kd s/(tau s + 1)
 * acting on b, so the compensator needs no beta_dot measurement. */
static inline double servo_filtered_rate(const PigaParameters *p, const double x[PIGA_NX],
                                         double pickoff)
{
    return (pickoff - x[X_SERVO_FILT]) / p->servo_tau;
}

/* Motor torque M_D for the compensator states in x and the pickoff signal: the compensator's
 * command times (1 + torque_motor_scale_error); 0 when the servo is off. */
static inline double servo_torque(const PigaParameters *p, const double x[PIGA_NX],
                                  double pickoff)
{
    if (!p->servo_on)
        return 0.0;
    const double command = p->servo_kp * pickoff + p->servo_ki * x[X_SERVO_INT]
                         + p->servo_kd * servo_filtered_rate(p, x, pickoff);
    return p->torque_motor_scale_error != 0.0 ? (1.0 + p->torque_motor_scale_error) * command
                                              : command;
}

/* Derivatives of the compensator states X_SERVO_INT and X_SERVO_FILT (0 when off). */
static inline void servo_state_derivatives(const PigaParameters *p, const double x[PIGA_NX],
                                           double pickoff, double xdot[PIGA_NX])
{
    if (!p->servo_on) {
        xdot[X_SERVO_INT] = 0.0;
        xdot[X_SERVO_FILT] = 0.0;
        return;
    }
    xdot[X_SERVO_INT] = pickoff;
    xdot[X_SERVO_FILT] = servo_filtered_rate(p, x, pickoff);
}

/* With the servo on, servo_torque and servo_state_derivatives are affine in the
 * compensator's states: M_D's partial derivatives by X_SERVO_INT and X_SERVO_FILT, and the
 * filter rate's by X_SERVO_FILT (X_SERVO_INT's rate, the pickoff, depends on neither), for
 * the Jacobian's constant columns. */
static inline void servo_state_gradients(const PigaParameters *p, double *torque_by_int,
                                         double *torque_by_filt, double *filter_by_filt)
{
    const double scale = 1.0 + p->torque_motor_scale_error;
    *torque_by_int = scale * p->servo_ki;
    *torque_by_filt = -scale * p->servo_kd / p->servo_tau;
    *filter_by_filt = -1.0 / p->servo_tau;
}

/* 1 if the loop linearised about beta = 0 without base motion is asymptotically stable
 * (Routh-Hurwitz on its characteristic polynomial), else 0. */
int servo_linear_loop_stable(const PigaParameters *p);

#endif
