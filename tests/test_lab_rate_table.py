"""The rate-table procedure (piga_fmu.lab.rate_table, docs/lab-rate-table.md): identify's
experiments on BaseMotion's rate table from the encoder counts agree with the corrected
coefficients, coefficient by coefficient."""
import subprocess
import sys

import pytest

from piga_fmu import identify
from piga_fmu.lab import plan as plans, rate_table


@pytest.fixture(scope="module")
def both_fits():
    """The shipped plan without the quadratic rates (64 dwells, 20 s; left to
    test_quadratic_rates_with_the_shipped_encoder), fitted with the servo loop's known
    response (the shipped fit) and, on the same counts, without it."""
    import json
    cache, read = {}, rate_table.read_counts

    def once(*args):
        key = json.dumps(args[1:], sort_keys=True, default=str)
        if key not in cache:
            cache[key] = read(*args)
        return cache[key]
    out = {}
    try:
        rate_table.read_counts = once
        for flag in (True, False):
            plan = plans.load("rate-table")
            plan["experiments"] = [e for e in plan["experiments"] if e != rate_table.QUADRATIC]
            plan["fit"]["servo_response"] = flag
            out[flag] = {c["name"]: c for c in rate_table.run_test(plan)["comparisons"]}
    finally:
        rate_table.read_counts = read
    return out


@pytest.fixture(scope="module")
def comparisons(both_fits):
    return both_fits[True]


@pytest.mark.parametrize("name", ["K_x", "Delta_x", "Delta_xy", "Delta_xz"])
def test_agreement_within_identifys_tolerance(comparisons, name):
    """As identify.py states them for the FMU's own alpha_dot (identify.TOLERANCE): 1e-6 for
    K_x and Delta_x, 0.5 % for the cross terms."""
    c = comparisons[name]
    assert c["relative_error"] <= identify.TOLERANCE[name][0], c


@pytest.mark.parametrize("name", ["K_0", "K_xx"])
def test_bias_and_curvature_agree_within_the_countings_sigma(comparisons, name):
    """K_0 and K_xx are limited by the encoder's resolution over a 6 s dwell (their sigma
    is 2e-4 and 1e-2 relative, above identify's 1e-6 and 1e-4): within 3 sigma, and K_0
    within the 0.03 % of today's agreement."""
    c = comparisons[name]
    assert c["relative_error"] <= 3 * c["relative_sigma"], c
    if name == "K_0":
        assert c["relative_error"] <= 3e-4, c


@pytest.mark.parametrize("name", ["delta_y", "delta_z", "dDelta_y", "dDelta_z"])
def test_cross_axis_oscillation_within_the_band_and_3_sigma(comparisons, name):
    """The oscillating East table with the output, then the pendulous axis on it (a_x = g),
    fitted with the servo loop's known rate response: the a_x w and dw cross terms within
    the 0.7 % band and 3 sigma (measured 0.07 to 0.22 %, up to 1.4 sigma)."""
    c = comparisons[name]
    assert c["experiment"] == "cross-axis rate oscillation"
    assert c["relative_error"] <= 7e-3, c
    assert c["relative_error"] <= 3 * c["relative_sigma"], c


@pytest.mark.parametrize("name", ["Delta_xy", "Delta_xz"])
def test_input_axis_rate_cross_terms_within_3_sigma(comparisons, name):
    """With the gimbal's response at the harmonics of its rate known (a rotation by the
    lead times E, and the outer-axis leak) Delta_xy, Delta_xz are within 3 sigma (measured
    0.6 and 2.1; 4.6 and 6.4 without)."""
    c = comparisons[name]
    assert c["relative_error"] <= 3 * c["relative_sigma"], c


def test_without_the_servo_response_delta_y_is_off(both_fits):
    """The negative control, the same counts: the quasi-static fit puts the response's
    -tau W^2 dDelta_y into delta_y's cos a part, beyond 3 sigma (measured 3.7 sigma,
    0.73 %), and Delta_xz beyond 3 sigma (6.4)."""
    for name in ("delta_y", "Delta_xz"):
        c = both_fits[False][name]
        assert c["relative_error"] > 3 * c["relative_sigma"], c
        assert both_fits[True][name]["relative_error"] < 0.5 * c["relative_error"]


def _sine_response(frequency, amplitude=0.1, duration=5.0, step=0.005):
    """PIGA alone (the paper's instrument, no noise) with a_x0 = g (1 + amplitude sin w t),
    its exact slope given as the input's derivative (so no hold lag): the complex ratio of
    alpha_dot's component at w to the quasi-static (m l / H) a_x0's."""
    import math
    import numpy as np
    from piga_fmu import error_model as em, presets
    from piga_fmu.lab import cosim
    fmu = cosim.Pair.get("2.0")[1]
    s = fmu.instantiate("piga")
    try:
        s.setupExperiment(tolerance=1e-10, startTime=0.0)
        fmu.set_values(s, dict(presets.fmu_values("paper")))
        s.enterInitializationMode()
        s.exitInitializationMode()
        w, g = 2 * math.pi * frequency, rate_table.G
        n = int(round(duration / step))
        t, rate = np.arange(n + 1) * step, np.empty(n + 1)
        a, ad = fmu.vr["a_x0"], fmu.vr["alpha_dot"]
        for k in range(n + 1):
            s.setReal([a], [g * (1 + amplitude * math.sin(w * t[k]))])
            rate[k] = s.getReal([ad])[0]
            if k < n:
                s.setRealInputDerivatives([a], [1], [g * amplitude * w * math.cos(w * t[k])])
                s.doStep(t[k], step)
        s.terminate()
    finally:
        s.freeInstance()
    keep = t > 1.0
    X = np.column_stack([np.ones(keep.sum()), t[keep], np.sin(w * t[keep]), np.cos(w * t[keep])])
    c = np.linalg.lstsq(X, rate[keep], rcond=None)[0]
    p = em.params_with()
    return complex(c[2], c[3]) / (p["m"] * p["l"] / p["H"] * g * amplitude)


@pytest.mark.parametrize("frequency", [0.7, 1.3])
def test_the_servo_response_is_the_fmus(frequency):
    """The response the fit takes from the instrument's servo loop (ServoResponse, from
    coefficients.gimbal_rate_responses), against a direct measurement: alpha_dot's phase
    lead on a sinusoidal input-axis specific force (a sinusoidal output-axis torque), as
    a time, within 10 % (measured 1e-4: 0.275 ms at 0.7 Hz, 0.331 ms at 1.3 Hz, where the
    servo's s^3 term adds to the low-frequency lead M12/H = 0.25 ms)."""
    import math
    import numpy as np
    from piga_fmu import error_model as em
    response = rate_table.ServoResponse(em.params_with(), 0.005)
    w = 2 * math.pi * frequency
    measured = np.angle(_sine_response(frequency)) / w
    predicted = np.angle(response.at("inner", 1j * w)) / w
    assert measured == pytest.approx(predicted, rel=0.1), (measured, predicted)
    assert measured > 2e-4, measured
    p = em.params_with()
    low = np.angle(response.at("inner", 1e-2j)) / 1e-2
    assert low == pytest.approx(-p["J_X2Y2"] / p["H"], rel=1e-3), low


def test_input_axis_angular_acceleration_is_limited_by_the_counting(comparisons):
    """dDelta_x (0 corrected, 2.5e-4 s printed): the counts give it to 1 sigma = 4e-3 of the
    printed value over a 10 s dwell, above identify's 1e-3, so within 3 sigma; the sigma is
    the counting's (a count is 9.6e-5 rad against dDelta_x dw_x = 2.5e-4 rad)."""
    c = comparisons["dDelta_x"]
    assert c["experiment"] == "input-axis angular acceleration"
    assert c["relative_error"] <= 3 * c["relative_sigma"], c
    assert 1e-3 < c["relative_sigma"] < 1e-2, c


@pytest.mark.parametrize("mount,axis", [((90.0, 0.0, 0.0), "vertical"),
                                        ((0.0, 0.0, -90.0), "east"),
                                        ((20.0, 30.0, 40.0), "east")])
def test_the_labs_kinematics_of_the_oscillating_table(mount, axis):
    """The lab's closed-form inputs agree with the independent numpy model's numerical
    differentiation of the nominal attitude (piga_fmu.fixtures.kinematics)."""
    import numpy as np
    from piga_fmu import fixtures
    fx = plans.load("rate-table")["fixture"]
    base = rate_table.oscillating_base_values(fx, mount, axis, 0.3, 1.3)
    t = np.linspace(0.05, 3.0, 23)
    x = rate_table.oscillating_lab_inputs(base, t)
    p = fixtures.parameters(**dict(base, axis_tilt_x=0.0, axis_tilt_z=0.0))
    for k, tk in enumerate(t):
        a, w, dw = fixtures.kinematics(p, tk)
        np.testing.assert_allclose(x["a"][:, k], a, rtol=0, atol=1e-12)
        np.testing.assert_allclose(x["w"][:, k], w, rtol=0, atol=1e-10)
        np.testing.assert_allclose(x["dw"][:, k], dw, rtol=0, atol=1e-8)


def test_quadratic_rates_one_position():
    """The quadratic-rates measurement at one gimbal angle (alpha = 45 deg, where Delta_yy is
    its sin 2a part): the input axis horizontal, the output axis on the vertical table, one
    whole turn at +1 and at -1 rad/s. The mean of the two counted rates (the odd terms
    cancel) is Delta_yy(45 deg) w^2 = -1.27e-4 rad/s within 1 % (measured 0.06 %)."""
    import math
    import numpy as np
    from piga_fmu import error_model as em, presets
    from piga_fmu.lab import cosim
    from piga_fmu.lab.centrifuge import Instances
    plan = plans.load("rate-table")
    fx, sim = plan["fixture"], plan["simulation"]
    values = dict(presets.fmu_values("paper"), **plan["instrument"]["set"], M_Y2R=0.0,
                  alpha_start=math.pi / 4)
    instances = Instances(cosim.Pair.get(sim["fmi"]))
    rates = []
    try:
        for w in (1.0, -1.0):
            dwell_fx = dict(fx, settle=fx["ramp_time"] + fx["settle"],
                            oscillation_dwell=2 * math.pi)
            t, counts, _ = rate_table.run_oscillating_dwell(
                instances, dwell_fx, sim, values, rate_table.quadratic_base_values(fx, 0.0, w),
                1)
            rates.append(np.polyfit(t, counts * (2 * math.pi / 65536), 1)[0])
    finally:
        instances.close()
    p = em.params_with(M_Y2R=0.0)
    expected = em.paper_named(em.corrected_coefficients(p, math.pi / 4, 0.0), 0.0)["Delta_yy"]
    assert abs(np.mean(rates) / expected - 1.0) < 0.01, (rates, expected)
    # and each direction alone is off by the odd third-order term, k w of a few %
    assert abs(rates[0] - rates[1]) > 0.01 * abs(expected), rates


def test_an_oscillation_and_the_quadratic_dwells_are_checked():
    plan = plans.load("rate-table")
    plan["fixture"]["oscillation"]["cross-axis rate oscillation"]["frequency"] = [1.3, 0.0]
    with pytest.raises(rate_table.UserError, match="amplitude and frequency must be positive"):
        rate_table.check(plan)
    plan = plans.load("rate-table")
    plan["fixture"]["quadratic"]["turns"] = 0.5
    with pytest.raises(rate_table.UserError, match="turns a whole number"):
        rate_table.check(plan)


def test_the_level_error_is_what_the_two_way_mounting_removes():
    """Only one mounting on the horizontal axis: the 2 arcsec level error's K_x g tilt
    (3.2e-5 rad/s, 2 % of K_0) goes into K_0 unless the fit has the level term."""
    plan = plans.load("rate-table")
    plan["experiments"] = ["scale factor"]
    fx = plan["fixture"]
    # the horizontal dwells with the input axis East only
    positions = [p for p in rate_table.positions("scale factor", fx)
                 if not (p[1] == "east" and p[0][0] < 0)]
    original = rate_table.positions
    try:
        rate_table.positions = lambda name, f: positions
        regressors = rate_table.REGRESSORS["scale factor"]
        rate_table.REGRESSORS["scale factor"] = [r for r in regressors if r[0] != "level"]
        result = rate_table.run_test(plan)
    finally:
        rate_table.positions = original
        rate_table.REGRESSORS["scale factor"] = regressors
    k0 = next(c for c in result["comparisons"] if c["name"] == "K_0")
    from piga_fmu import error_model as em
    p = em.params_with()
    # about z_H (North): the East axis's level (about x_H, up, is its heading)
    tilt = fx["axis_tilt_arcsec"]["z"] * rate_table.ARCSEC
    k_x, k_0 = p["m"] * p["l"] / p["H"], identify.M_Y2R_SCALE_FACTOR / p["H"]
    predicted = k_x * rate_table.G * tilt / k_0
    assert k0["relative_error"] == pytest.approx(predicted, rel=0.1), (k0, predicted)


@pytest.mark.parametrize("content, message", [
    ('{"experiments": ["tumble"]}', "experiments"),
    ('{"fixture": {"errors": {"rate_error": 0.5}}}', "fixture.errors.rate_error"),
])
def test_a_user_error_is_one_line_exit_2(tmp_path, content, message):
    plan = tmp_path / "plan.json"
    plan.write_text(content)
    r = subprocess.run([sys.executable, "-m", "piga_fmu", "lab", "rate-table", "--plan",
                        str(plan), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_quadratic_rates_with_the_shipped_encoder():
    """The quadratic-rates experiment alone (64 dwells of two whole table turns, seed 1) with
    the shipped 65536-count encoder and 0.1 count noise. The axis tilts' g on the horizontal
    input axis turns with the table; through delta_y, delta_z (a_x w_y, a_x w_z, first
    harmonics of alpha) it biased Delta_yy by +8.1e-7 sin a when the fit took it as K_x a_x
    only, and one turn per dwell left the counting's first harmonics at 3-5.6 sigma. With the
    a_x response known from the corrected model (rate_table.input_gain) and two turns:
    Delta_yy, Delta_zz, Delta_yz within the 0.7 % band (measured 0.32 %, 0.34 %, 0.16 %) and
    every first harmonic within 3 sigma (measured up to 2.8)."""
    import numpy as np
    plan = plans.load("rate-table")
    plan["experiments"] = [rate_table.QUADRATIC]
    result = {c["name"]: c for c in rate_table.run_test(plan)["comparisons"]}
    first = [identify.HARMONICS.index(h) for h in ("cos a", "sin a")]
    for name in ("Delta_yy", "Delta_zz", "Delta_yz"):
        c = result[name]
        assert c["relative_error"] <= 7e-3, c
        excess = np.array(c["identified"]) - np.array(c["corrected"])
        assert np.all(np.abs(excess[first]) <= 3 * np.array(c["sigma"])[first]), c


def test_the_error_budget_is_what_a_rerun_with_the_tilt_changed_gives(comparisons):
    """The budget's entry for the vertical axis's 2 arcsec tilt about x_H, propagated
    through the cross-term fit's estimator, against a direct rerun of the cross-term
    experiment with that tilt 62 arcsec (the same seeds): the change of Delta_xy and
    Delta_xz is 30 times the entry (linear in the tilt), within 3 sqrt(2) sigma per
    harmonic (the two runs count differently), and Delta_xy's within 15 % (measured 9 % at
    30 arcsec)."""
    import numpy as np
    plan = plans.load("rate-table")
    plan["experiments"] = ["input-axis rate cross terms"]
    plan["fixture"]["axis_tilt_arcsec"]["x"] = 62.0
    rerun = {c["name"]: c for c in rate_table.run_test(plan)["comparisons"]}
    source = "vertical axis tilt x 2 arcsec"
    for name in ("Delta_xy", "Delta_xz"):
        c = comparisons[name]
        predicted = 30 * np.array(c["budget"][source]["shift"])
        change = np.array(rerun[name]["identified"]) - np.array(c["identified"])
        assert np.all(np.abs(change - predicted) <= 3 * np.sqrt(2) * np.array(c["sigma"])), (
            name, change, predicted)
        if name == "Delta_xy":
            assert np.linalg.norm(change - predicted) <= 0.15 * np.linalg.norm(predicted), (
                change, predicted)
    budget = rate_table.error_budget(list(comparisons.values()))
    assert budget[source]["Delta_xy"] == comparisons["Delta_xy"]["budget"][source]["relative"]


def test_the_outer_axis_leak_is_the_fmus():
    """The other half of the response: a constant specific force across the input axis,
    a_y0 = 2 m/s2 at a_x0 = g, puts the torque m l aY1 on the outer axis, turning with the
    gimbal at E. The quasi-static balance has no first harmonic from it (at beta = 0); the
    servo carries it and leaks Rx(j E) (m l / H) a_y0 through c beta_dot. PIGA alone, no
    noise: alpha_dot's first harmonic (over the FMU's alpha) is the ServoResponse's within
    1 % (measured 1e-3; -5.6e-5 cos a)."""
    import numpy as np
    from piga_fmu import error_model as em, presets
    from piga_fmu.lab import cosim
    fmu = cosim.Pair.get("2.0")[1]
    s = fmu.instantiate("piga")
    step, n = 0.005, 1000
    try:
        s.setupExperiment(tolerance=1e-10, startTime=0.0)
        fmu.set_values(s, dict(presets.fmu_values("paper"), a_x0=rate_table.G, a_y0=2.0))
        s.enterInitializationMode()
        s.exitInitializationMode()
        t, rate, alpha = np.arange(n + 1) * step, np.empty(n + 1), np.empty(n + 1)
        for k in range(n + 1):
            rate[k], alpha[k] = s.getReal([fmu.vr["alpha_dot"], fmu.vr["alpha"]])
            if k < n:
                s.doStep(t[k], step)
        s.terminate()
    finally:
        s.freeInstance()
    keep = t > 1.0
    a = alpha[keep]
    X = np.column_stack([np.ones_like(a), np.cos(a), np.sin(a)])
    c = np.linalg.lstsq(X, rate[keep], rcond=None)[0]
    response = rate_table.ServoResponse(em.params_with(), step)
    leak = response.at("outer", 1j * c[0]) * response.cos_b * response.ml_over_H * 2.0
    assert abs(complex(c[1], -c[2]) - leak) <= 0.01 * abs(leak), (c, leak)
    assert abs(leak) > 3e-5, leak


@pytest.mark.parametrize("key,experiment,name,scale", [
    ("rate_error", "scale factor", "Delta_x", 30.0),
    ("osc_frequency_error", "input-axis angular acceleration", "dDelta_x", 30.0)])
def test_the_error_budget_is_what_a_rerun_with_the_rate_error_changed_gives(
        comparisons, key, experiment, name, scale):
    """The budget's entry for a table rate error the lab does not know (BaseMotion turns at
    the commanded rate, or oscillates at the commanded frequency, times 1 + e; the lab's
    kinematics are the commanded ones), propagated through the fit's estimator, against a
    direct rerun with the error raised by 30 times the entry's (the plan's, or the reference
    1e-6 where the plan has 0; the same seeds): the change is 30 times the entry within
    3 sqrt(2) sigma per harmonic (the two runs count differently) and within 2 % of its norm
    (measured 0.26 % for Delta_x, 0.13 % for dDelta_x). On the scale factor the rate error
    enters Delta_x w_x one to one (Delta_x = -1: the counted angle is against the turning
    case), so the entry is the rate error itself within 1 %; the frequency error's phase
    drift W e t moves dDelta_x by Delta_x e t, t the dwell's mid time (6 s: 2.4e-2 of the
    printed value per 1e-6)."""
    import numpy as np
    plan = plans.load("rate-table")
    e = plan["fixture"]["errors"][key] or rate_table.REFERENCE_ERROR
    source = next(s for s in comparisons[name]["budget"] if s.startswith(
        rate_table.TABLE_ERROR_NAMES[key]))
    plan["experiments"] = [experiment]
    plan["fixture"]["errors"][key] = plan["fixture"]["errors"][key] + scale * e
    rerun = {c["name"]: c for c in rate_table.run_test(plan)["comparisons"]}
    c = comparisons[name]
    predicted = scale * np.array(c["budget"][source]["shift"])
    change = np.array(rerun[name]["identified"]) - np.array(c["identified"])
    assert np.all(np.abs(change - predicted) <= 3 * np.sqrt(2) * np.array(c["sigma"])), (
        change, predicted, c["sigma"])
    assert np.linalg.norm(change - predicted) <= 0.02 * np.linalg.norm(predicted), (
        change, predicted)
    if key == "rate_error":
        assert c["budget"][source]["relative"] == pytest.approx(e, rel=0.01), c["budget"]
    else:
        fx = plan["fixture"]
        mid = fx["settle"] + fx["oscillation_dwell"] / 2
        assert c["budget"][source]["shift"][0] == pytest.approx(-e * mid, rel=0.02), c


def test_the_table_rate_errors_are_checked():
    for bad in (2e-3, float("nan"), -1.0):
        plan = plans.load("rate-table")
        plan["fixture"]["errors"]["osc_frequency_error"] = bad
        with pytest.raises(rate_table.UserError,
                           match="fixture.errors.osc_frequency_error .* within"):
            rate_table.check(plan)


def test_the_true_table_is_the_commanded_one_times_1_plus_e():
    """BaseMotion gets the true rate, amplitude and frequency; the start angle (and with
    it the lab's centring of the swing) stays the commanded one."""
    fx = plans.load("rate-table")["fixture"]
    errors = dict(rate_error=1e-5, osc_amplitude_error=2e-5, osc_frequency_error=-3e-5)
    base = rate_table.oscillating_base_values(fx, (90.0, 0.0, 0.0), "vertical", 1.0, 2.0)
    true = rate_table.true_table(base, errors)
    assert true["table_osc_amplitude"] == pytest.approx(1.0 + 2e-5, rel=1e-12)
    assert true["table_osc_frequency"] == pytest.approx(2.0 * (1 - 3e-5), rel=1e-12)
    assert true["axis_start"] == base["axis_start"]
    base = rate_table.base_values(fx, (90.0, 0.0), "vertical", 2.0)
    assert rate_table.true_table(base, errors)["table_rate"] == pytest.approx(2.0 * (1 + 1e-5),
                                                                              rel=1e-12)
