"""Numerics: first-order hold of the base rate, communication-step independence, agreement
with the independent numpy reference model (scripts/reference_model.py)."""
import numpy as np
import pytest

import reference_model as ref
from piga_fmu import simulate

NU, W = 2 * np.pi * 1.5, 2.0  # 1.5 Hz sinusoidal rate about y0, 2 rad/s amplitude


def sine_rate(t):
    return dict(a_x0=9.81, omega_y0=W * np.sin(NU * t), domega_y0=W * NU * np.cos(NU * t))


def held_rate(t):
    u = sine_rate(t)
    u["domega_y0"] = 0.0  # zero-order hold: what a master without domega gives
    return u


def alpha_at_1s(fmu, inputs, h):
    r = simulate(fmu, 1.0, h, inputs=inputs, rtol=1e-11, outputs=("alpha",))
    return r["alpha"][-1]


def test_first_order_hold_reproduces_a_sampled_sinusoid_to_second_order(fmu):
    """omega and domega sampled at the communication points: second order, because the FMU
    also turns the O(h^2) rate jump at each communication point into an impulse."""
    exact = alpha_at_1s(fmu, sine_rate, 1.25e-4)
    err = {h: abs(alpha_at_1s(fmu, sine_rate, h) - exact) for h in (4e-3, 2e-3, 1e-3)}
    # halving h divides the error by about 4: O(h^2)
    assert err[4e-3] / err[2e-3] > 3.3 and err[2e-3] / err[1e-3] > 3.3
    # and the zero-order hold is first order only, far worse at 1 ms
    zoh = abs(alpha_at_1s(fmu, held_rate, 1e-3) - exact)
    assert zoh > 50 * err[1e-3]


@pytest.mark.parametrize("params, beta_bound", [(dict(), 1e-8), (dict(servo_on=False), 1e-6)])
def test_result_does_not_depend_on_communication_step(fmu, params, beta_bound):
    """rtol 1e-9: alpha (a few rad), alpha_dot and beta agree to ~1000 rtol |x|; beta is
    ~1e-4 rad with the servo and O(1) without."""
    inputs = dict(a_x0=9.81, omega_x0=2.0, omega_y0=1.0, omega_z0=-0.5)
    finals = []
    for h in (1e-4, 1e-3, 1e-2):
        r = simulate(fmu, 2.0, h, params=params, inputs=inputs, rtol=1e-9)
        finals.append(np.array([r["alpha"][-1], r["alpha_dot"][-1], r["beta"][-1]]))
    spread = np.max(np.abs(np.array(finals) - finals[0]), axis=0)
    assert spread[0] < 1e-6 and spread[1] < 1e-6 and spread[2] < beta_bound


RAMP = dict(a=(9.81, 0.4, -0.3), w0=(1.0, 0.5, -0.8), dw=(0.3, 0.2, -0.25))


def ramp_inputs_fmu(t):
    """Base rates ramping linearly on all three axes: the first-order hold is exact."""
    u = {f"a_{ax}0": RAMP["a"][i] for i, ax in enumerate("xyz")}
    for i, ax in enumerate("xyz"):
        u[f"omega_{ax}0"] = RAMP["w0"][i] + RAMP["dw"][i] * t
        u[f"domega_{ax}0"] = RAMP["dw"][i]
    return u


def ramp_inputs_ref(t):
    return (np.array(RAMP["a"]), np.array(RAMP["w0"]) + np.array(RAMP["dw"]) * t,
            np.array(RAMP["dw"]))


PRODUCTS = dict(J_X1Y1=2e-9, J_X1Z1=-1e-9, J_Y1Z1=3e-9, J_X2Y2=-1.5e-7, J_X2Z2=4e-8,
                J_Y2Z2=8e-8, J_X1=2e-6, J_Y1=3e-6, J_Z1=4e-6)


@pytest.mark.parametrize("servo_on", [True, False])
def test_fmu_agrees_with_reference_model(fmu, servo_on):
    """All three base rates and angular accelerations non-zero and time-varying, non-zero
    products of inertia, open and closed loop: max deviation below 1e-7 rad over 10 s."""
    params = dict(PRODUCTS, servo_on=servo_on)
    t_end = 10.0
    r = simulate(fmu, t_end, 1e-2, params=params, inputs=ramp_inputs_fmu, rtol=1e-12)
    p = dict(ref.PARAMS_DEFAULT)
    p.update({k: fmu.start_value(k) for k in
              ("servo_kp", "servo_ki", "servo_kd", "servo_tau", "c_Y2")})
    p.update(params)
    t, y = ref.simulate(p, ramp_inputs_ref, t_end, t_eval=r.time, rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(r["alpha"] - y[0])) < 1e-7
    assert np.max(np.abs(r["beta"] - y[2])) < 1e-7
