"""The servo design: the FMU's Routh-Hurwitz check agrees with the frequency-domain analysis
of scripts/servo_design.py, and the default loop meets its documented margins."""
import numpy as np
import pytest

import servo_design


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
