"""The centrifuge procedure (piga_fmu.lab.centrifuge, docs/lab-centrifuge.md): its targets on
the realistic instrument, what a radius error does, the bias of a fit without the arm-rate
terms against its formula, and the command's user errors."""
import copy
import json
import os

import numpy as np
import pytest

from piga_fmu.lab import centrifuge, plan as plans


@pytest.fixture(scope="module")
def default_result():
    """The shipped plan, as `piga-fmu lab centrifuge` runs it without options."""
    return centrifuge.run_test(plans.load("centrifuge"))


def short_plan(**errors):
    """Three short levels (each dwell a few revolutions) with the given fixture errors."""
    plan = plans.load("centrifuge")
    plan["fixture"]["levels_g"] = [4.0, 7.0, 10.0]
    plan["fixture"]["errors"].update(errors)
    return plan


def test_k2_within_3_sigma_of_truth_with_the_ieee_836_sigma(default_result):
    k2 = default_result.coefficient("K2")
    k1 = default_result.coefficient("K1")
    assert abs(k2.normalised_error) <= 3.0, (k2.estimate, k2.sigma, k2.truth)
    assert k2.sigma <= 1e-7 * k1.truth, (k2.sigma, 1e-7 * k1.truth)
    # K3: the realistic instrument has none (1e-12); the fit's K3 carries the arm-rate terms'
    # truncation, +1.4e-8 (2 to 3.4 sigma over seeds 1-9, docs/lab-centrifuge.md): a finding,
    # not asserted here


def test_the_fit_describes_the_readings(default_result):
    """chi2/dof within a few: the counting sigma and the model hold (a missing term, such as
    the servo lag's a_i a_p w_p, makes it over 1e3)."""
    s = default_result.summary
    assert s["chi2"] / s["dof"] < 10.0, s["chi2"] / s["dof"]


def test_a_radius_error_moves_k1_and_not_k2():
    """Same seeds, radius_error 0 and 1e-4: K1 moves by e K1, K2 by 2 e K2 = 1e-9, far below
    its sigma (the two runs' counting errors are not the same: the gimbal's angles differ,
    so the difference has up to sqrt(2) sigma of noise). With K1 fixed from the tumble, K2
    does not move either (the error is odd in a_i), and K3 takes it."""
    e = 1e-4
    base = centrifuge.run_test(short_plan(radius_error=0.0, arm_rate_error=0.0))
    moved = centrifuge.run_test(short_plan(radius_error=e, arm_rate_error=0.0))
    k1 = base.coefficient("K1")
    dk1 = moved.coefficient("K1").estimate - k1.estimate
    assert dk1 == pytest.approx(e * k1.truth, rel=0.01), (dk1, e * k1.truth)
    k2 = base.coefficient("K2")
    dk2 = moved.coefficient("K2").estimate - k2.estimate
    assert abs(dk1) > 20 * k1.sigma
    assert abs(dk2 - 2 * e * k2.truth) <= 3 * 2 ** 0.5 * k2.sigma, (dk2, k2.sigma)
    # by formula (the error budget: the model equation through the fit's estimator)
    row = next(v for k, v in moved.error_budget.items() if k.startswith("radius"))
    assert abs(row["K1"]) > 20 and abs(row["K2"]) < 0.01, row
    fixed = []
    for result in (base, moved):
        plan = copy.deepcopy(result.plan)
        plan["fit"].update(k1="fixed", k1_value=k1.truth, k1_sigma=1e-6)
        fixed.append(centrifuge.analyse(plan, result.preset,
                                        centrifuge.instrument(plan)[2], result.data, 0.0))
    dk2_fixed = fixed[1].coefficient("K2").estimate - fixed[0].coefficient("K2").estimate
    assert abs(dk2_fixed) <= 3 * 2 ** 0.5 * fixed[0].coefficient("K2").sigma
    # ... and the odd terms take it: K3 moves by many sigma
    k3 = fixed[0].coefficient("K3")
    assert abs(fixed[1].coefficient("K3").estimate - k3.estimate) > 3 * k3.sigma


def test_k2_bias_without_the_arm_rate_terms_is_the_formula(default_result):
    """The same readings fitted as if the case did not turn with the arm: K2 is biased by
    G d (d the arm rate's effect per reading by the truth model), many sigma, and the
    measured bias is that within 3 sigma of the counting."""
    b = default_result.summary["without_arm_rate_terms"]
    measured, predicted, sigma = (b["measured"]["K2"], b["predicted_exact"]["K2"],
                                  b["sigma"]["K2"])
    assert abs(predicted) > 10 * sigma
    assert abs(measured - predicted) <= 3 * sigma, (measured, predicted, sigma)
    # the leading-order terms give the bias's size (they leave out the servo lag's higher
    # orders in E)
    assert b["predicted_leading_order"]["K2"] == pytest.approx(predicted, rel=0.5)


def test_the_report_and_the_json(default_result, tmp_path):
    from piga_fmu.lab.centrifuge_report import write_report
    path = write_report(default_result, str(tmp_path), "test")
    text = open(path).read()
    assert "| K2 |" in text and "Error budget" in text
    assert os.path.getsize(tmp_path / "residuals.png") > 1000
    doc = json.loads(json.dumps(default_result.as_json()))
    names = [c["name"] for c in doc["coefficients"]]
    assert names[:4] == ["K0", "K1", "K2", "K3"]
    assert set(doc["coefficients"][2]) >= {"name", "unit", "estimate", "sigma", "truth"}


def run_cli(*args, capsys):
    """The command in this process (piga_fmu.cli.main, as the console script runs it): exit
    status, stdout, stderr."""
    from piga_fmu import cli
    status = cli.main(["lab", "centrifuge", *args])
    out = capsys.readouterr()
    return status, out.out, out.err


@pytest.mark.parametrize("plan_text, message", [
    ('{"fixture": {"levels": [1, 2]}}', "unknown plan key 'fixture.levels'"),
    ('{"fixture": {"levels_g": [1, 2]}}', "fixture.levels_g must list at least 3"),
    ('{"fixture": {"mounts": ["sideways"]}}', "fixture.mounts"),
    ('{"fixture": {"arm_radii": [1.0, 1.0]}}', "fixture.arm_radii must list distinct"),
    ('{"fixture": {"arm_radius": 1.0}}', "unknown plan key 'fixture.arm_radius'"),
    ('{"fixture": {"platform": "free"}}', "fixture.platform = 'free' must be"),
    ('{"fixture": {"platform": "synchronous"}}', "must list some of up, down"),
    ('{"fit": {"k1": "fixed"}}', "fit.k1_value must be a number"),
    ('{"simulation": {"step": 0.5}}', "simulation.step = 0.5"),
    ('{"procedure": "tumble"}', "a plan of procedure 'tumble'"),
    ('{"fixture": ', "not a JSON file"),
    ('{"instrument": {"set": {"K9": 1.0}}}', "instrument.set: 'K9' is not a variable"),
])
def test_user_errors_are_one_line_exit_2_nothing_written(tmp_path, capsys, plan_text, message):
    plan = tmp_path / "plan.json"
    plan.write_text(plan_text)
    out, doc = tmp_path / "report", tmp_path / "out.json"
    status, stdout, stderr = run_cli("--plan", str(plan), "--json", str(doc), "--out",
                                     str(out), capsys=capsys)
    assert status == 2, stderr
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("piga-fmu lab centrifuge: "), stderr
    assert message in lines[0], lines[0]
    assert not out.exists() and not doc.exists()


def test_an_unknown_preset_is_one_line_exit_2(capsys):
    status, stdout, stderr = run_cli("--preset", "nosuch", capsys=capsys)
    assert status == 2 and stdout == "" and stderr.count("\n") == 1, stderr
    assert "the presets are" in stderr


def test_write_plan_round_trips(tmp_path, capsys):
    path = tmp_path / "mine.json"
    status, _, stderr = run_cli("--write-plan", str(path), capsys=capsys)
    assert status == 0, stderr
    assert plans.load("centrifuge", str(path)) == plans.load("centrifuge")


def test_mean_rate_from_counts_over_whole_revolutions():
    """The count fit on synthetic counts: a gimbal at E with the modulation of a cross-axis
    rate (harmonics of alpha) and an input that turns with the arm (a harmonic of the arm's
    angle) gives E within its sigma; without the arm's angle the same counts are biased."""
    import numpy as np
    cpr, E, W = 131072, 2.2, 6.26
    t = np.arange(0.0, 4.0, 0.01)
    alpha = E * t + 0.02 * np.sin(E * t + 0.3)            # the modulation over a revolution
    alpha = alpha + 3e-4 * np.sin(W * t)                   # what turns with the arm
    counts = np.floor(alpha * cpr / (2 * np.pi)).astype(np.int64)
    rate, sigma, turns, _ = centrifuge.mean_rate(t, counts, cpr, W * t)
    assert turns == 1
    assert abs(rate - E) <= 3 * sigma, (rate - E, sigma)
    biased, sigma_b, _, _ = centrifuge.mean_rate(t, counts, cpr)
    assert abs(biased - E) > 3 * sigma_b, (biased - E, sigma_b)


def counting_correlation(result, a, b):
    """corr(a, b) of the fit's estimates (the Birge widening cancels in a correlation)."""
    import numpy as np
    f = result.data["fit"]
    sd = np.sqrt(np.diag(f.covariance))
    i, j = f.names.index(a), f.names.index(b)
    return f.covariance[i, j] / (sd[i] * sd[j])


def test_a_second_arm_radius_separates_k3_from_the_arm_rate_terms(default_result):
    """On one radius W^2 = a g0 / R makes the servo lag's a_i W^2 term an a |a| column that
    leans on K3 (correlation -0.98); a second radius at the same loads changes W and not a, so
    K3's counting sigma falls several-fold and the correlation well below 0.9."""
    plan = plans.load("centrifuge")
    plan["fixture"].update(arm_radii=[1.0, 2.0], levels_g=[1.0, 4.0, 7.0, 10.0])
    two = centrifuge.run_test(plan)
    one_rho = counting_correlation(default_result, "K3", "Kaw_ipp")
    two_rho = counting_correlation(two, "K3", "Kaw_ipp")
    assert abs(one_rho) > 0.95 and abs(two_rho) < 0.8, (one_rho, two_rho)
    counting = lambda r: r.coefficient("K3").sigma / r.summary["sigma_scale"]
    assert counting(two) < 0.3 * counting(default_result), (counting(two),
                                                            counting(default_result))
    k2 = two.coefficient("K2")
    assert abs(k2.normalised_error) <= 3.0 and k2.sigma <= 1e-7 * two.coefficient("K1").truth
    assert abs(two.coefficient("K3").normalised_error) <= 3.0
    assert sorted(set(two.data["radius"])) == [1.0, 2.0]


SYNCHRONOUS = os.path.join(os.path.dirname(plans.__file__), "plans",
                           "centrifuge-synchronous.json")


@pytest.fixture(scope="module")
def synchronous_result():
    """The shipped synchronous plan, as `piga-fmu lab centrifuge --plan
    .../centrifuge-synchronous.json` runs it."""
    return centrifuge.run_test(plans.load("centrifuge", SYNCHRONOUS))


def test_the_synchronous_fit_explains_the_counts_to_their_quantisation(synchronous_result):
    """The time-domain fit (the model equation's terms integrated at the lab's inputs, the
    swing's lag terms, the angle's periodic parts at the counted alpha) leaves each dwell's
    residual near the encoder's quantisation (1/sqrt(12) count) and its noise: without the
    phi -+ alpha harmonics (the load turning relative to the gimbal) and the swing's lag it is
    4 counts at 10 g."""
    rms = synchronous_result.data["residual_rms"]
    assert max(rms) < 0.4, rms
    assert min(rms) > 12 ** -0.5


def test_synchronous_every_term_within_3_sigma_with_the_ieee_836_sigma(synchronous_result):
    """Every model-equation term within 3 sigma of its truth (coefficients.py), K2 from the
    tilted mounts (the load's share on the input axis, swinging the gimbal) with sigma <= 1e-7
    K1 per g: the columns carry the servo loop's known response to the swing. The case sees no
    arm rate: none is fitted. The servo lag of the load turning about the input axis (Kq, a
    nuisance) within 2 % of its leading-order truth."""
    r = synchronous_result
    k2, k1 = r.coefficient("K2"), r.coefficient("K1")
    assert k2.sigma <= 1e-7 * k1.truth, (k2.sigma, 1e-7 * k1.truth)
    for c in r.coefficients:
        if c.name != "Kq":
            assert abs(c.normalised_error) <= 3.0, (c.name, c.estimate, c.sigma, c.truth)
    kq = r.coefficient("Kq")
    assert kq.estimate == pytest.approx(kq.truth, rel=0.02), (kq.estimate, kq.truth)
    assert not any(c.name.startswith("Kw") for c in r.coefficients)
    # what the linearised loop leaves of the swing's lag: small against its quasi-static part
    lag2 = r.summary["nuisance"]["swing lag2"]
    assert abs(lag2["estimate"]) < 1e-6, lag2


def test_without_the_loop_response_the_swing_biases_the_odd_terms(synchronous_result):
    """The negative control: the same dwells fitted with quasi-static columns (the servo's
    response T(j W) to the swing left out) put the swing's amplitude error into K1, K3 and Kip,
    each more than 10 sigma off, K1 low, while K2 stays within 3 sigma."""
    off = synchronous_result.summary["without_loop_response"]
    assert off["K1"] < -10 and off["K3"] > 10 and off["Kip"] > 10, off
    assert abs(off["K2"]) <= 3.0, off


def test_the_rate_response_is_the_linearised_loop():
    """coefficients.rate_response against the linearised gimbal equations solved at s = j W
    (servo_design's plant, outer axis torqued by the compensator, inner axis by an input-axis
    torque): the gimbal rate per unit of its quasi-static value; T(0) = 1, and at the arm rates
    of 1 to 10 rad/s it leads by 1e-6 to 4e-4 rad (its magnitude within 1e-4 of 1)."""
    from piga_fmu import coefficients as coeffs
    from piga_fmu.servo_design import loop_polynomials
    p = coeffs.with_servo(coeffs.instrument_parameters("realistic"))
    num, den = coeffs.rate_response(p)
    _, _, K_num, K_den = loop_polynomials(p)
    J_a, M12, H = p["J_X1"] + p["I_X2"], -p["J_X2Y2"], p["H"]

    def solved(s):
        K = np.polyval(K_num, s) / np.polyval(K_den, s)
        A = np.array([[J_a * s * s + p["friction_viscous"] * s, M12 * s * s + H * s + K],
                      [M12 * s * s - H * s, p["I_Y2"] * s * s + p["c_Y2"] * s]])
        return s * np.linalg.solve(A, [0.0, 1.0])[0]

    assert np.polyval(num, 0.0) / np.polyval(den, 0.0) == pytest.approx(1.0, abs=1e-12)
    static = solved(1e-7j)
    for w in (1.0, 3.0, 10.0):
        T = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
        assert T == pytest.approx(solved(1j * w) / static, abs=1e-9)
        assert 1e-6 < np.angle(T) < 5e-4 and abs(abs(T) - 1) < 1e-4, (w, T)
def test_synchronous_vertical_input_axis_only(synchronous_result):
    """The input axis up and down only: no swing, K2 and K3 go with K0 and K1 (a_i = +-1 g),
    and every term is within 3 sigma of the truth (the same dwells as the shipped plan's)."""
    plan = plans.load("centrifuge", SYNCHRONOUS)
    plan["fixture"]["mounts"] = ["up", "down"]
    r = centrifuge.run_test(plan)
    names = [c.name for c in r.coefficients]
    assert names[:2] == ["K0+K2", "K1+K3"] and "K2" not in names
    for c in r.coefficients:
        if c.name != "Kq":
            assert abs(c.normalised_error) <= 3.0, (c.name, c.estimate, c.sigma, c.truth)
    assert max(r.data["residual_rms"]) < 0.35


def test_the_synchronous_report(synchronous_result, tmp_path):
    from piga_fmu.lab.centrifuge_report import write_report
    text = open(write_report(synchronous_result, str(tmp_path), "test")).read()
    assert "| K2 |" in text and "synchronous" in text
    for name in ("residuals.png", "angle_residual.png"):
        assert os.path.getsize(tmp_path / name) > 1000
    doc = json.loads(json.dumps(synchronous_result.as_json()))
    assert doc["platform"] == "synchronous" and doc["coefficients"][2]["name"] == "K2"
