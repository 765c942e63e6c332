"""The servo design: the FMU's Routh-Hurwitz check agrees with the frequency-domain analysis
of piga_fmu.servo_design, and the default loop meets its documented margins."""
import numpy as np
import pytest

from piga_fmu import servo_design
from piga_fmu import simulate


def fmu_warns_unstable(fmu, log, params):
    s = fmu.instantiate(logger=log)
    s.setupExperiment()
    fmu.set_values(s, params)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.freeInstance()
    return any("servo loop" in m and "unstable" in m for _, _, m in log.records)


def test_default_loop_margins():
    r = servo_design.analyse(servo_design.default_parameters())
    assert r["stable"]
    assert 7.9 < r["nutation"] < 8.1
    assert r["crossover"] > 40 * r["nutation"]
    assert r["phase_margin"] > 45.0
    assert r["gain_margin_db"] > 12.0 and r["lower_gain_margin_db"] > 12.0


@pytest.mark.parametrize("seed", range(12))
def test_routh_hurwitz_in_the_fmu_agrees_with_closed_loop_poles(fmu, log, seed):
    rng = np.random.default_rng(seed)
    p = servo_design.default_parameters()
    overrides = dict(c_Y2=p["c_Y2"] * 10 ** rng.uniform(-2.5, 0.5),
                     servo_kp=p["servo_kp"] * 10 ** rng.uniform(-2, 1),
                     servo_kd=p["servo_kd"] * 10 ** rng.uniform(-2, 1),
                     servo_ki=p["servo_ki"] * 10 ** rng.uniform(-2, 1))
    p.update(overrides)
    stable = servo_design.analyse(p)["stable"]
    assert fmu_warns_unstable(fmu, log, overrides) == (not stable)


def test_undamped_output_axis_is_flagged_unstable(fmu, log):
    assert fmu_warns_unstable(fmu, log, dict(c_Y2=0.0))


def test_a_lost_gimbal_is_reported_at_once(fmu, log):
    """An unstable loop (no output-axis damping): fmi2DoStep returns fmi2Discard as soon as
    beta leaves the null, instead of CVODE grinding on a whirling gimbal."""
    from fmpy.fmi1 import FMICallException
    s = fmu.instantiate(logger=log)
    s.setupExperiment(tolerance=1e-8)
    fmu.set_values(s, dict(c_Y2=0.0))
    s.enterInitializationMode()
    s.exitInitializationMode()
    fmu.set_values(s, dict(a_x0=9.81, omega_y0=1.0))
    t = 0.0
    with pytest.raises(FMICallException) as err:
        for _ in range(20000):
            s.doStep(t, 1e-3)
            t += 1e-3
    assert err.value.status == 2
    assert "the servo lost the inner gimbal" in log.text()
    assert t < 5.0
    s.freeInstance()


@pytest.mark.parametrize("kd_factor, stable", [(7.0, True), (8.0, False)])
def test_the_inertial_coupling_bounds_the_derivative_gain(fmu, log, kd_factor, stable):
    """The product of inertia J_X2Y2 couples the axes (M12 = -J_X2Y2) and puts a right-half-
    plane zero at H/M12 = 4000 rad/s into the plant: the loop goes unstable between 7 and 8
    times the default kd (a linear model without M12 calls both stable). The FMU's warning
    says so, and in the FMU the null is lost at kd x8: beta settles into a limit cycle of
    1.5e-2 rad, fifteen times the instrument's 1e-3 rad, where kd x7 holds it to 3e-7."""
    p = servo_design.default_parameters()
    params = dict(servo_kd=p["servo_kd"] * kd_factor)
    assert servo_design.analyse({**p, **params})["stable"] == stable
    assert servo_design.analyse({**p, **params, "J_X2Y2": 0.0})["stable"]
    assert fmu_warns_unstable(fmu, log, params) == (not stable)
    r = simulate(fmu, 2.0, 1e-3, params=dict(params, beta_start=1e-6), rtol=1e-9,
                 inputs=dict(a_x0=9.81, omega_y0=1.0), outputs=("beta",))
    beta = np.max(np.abs(r["beta"][r.time >= 1.0]))
    assert (beta < 1e-5) if stable else (beta > 1e-3), beta
