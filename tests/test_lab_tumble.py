"""The tumble procedure of the virtual lab (piga_fmu.lab, `piga-fmu lab tumble`): issue 23's
targets as assertions on its shipped plan (realistic instrument, 24 equal-angle positions, two
mountings at two offsets about the head's axis, encoder and pickoff noise, 1 arcsec fixture
errors), the negative control against its formula on both presets, the plan file's round trip
and the command's user errors."""
import json
import math

import numpy as np
import pytest

from piga_fmu import cli, coefficients, fixtures
from piga_fmu.lab import plan as plans
from piga_fmu.lab import tumble


@pytest.fixture(scope="module")
def realistic():
    return tumble.run_test(plans.default_plan("tumble"))


@pytest.fixture(scope="module")
def paper():
    plan = plans.default_plan("tumble")
    plan["instrument"]["preset"] = "paper"
    return tumble.run_test(plan)


def test_every_estimate_is_within_3_sigma_of_the_truth(realistic):
    bad = {c.name: round(c.normalised_error, 2) for c in realistic.coefficients
           if not abs(c.estimate - c.truth) <= 3 * c.sigma}
    assert not bad, f"|estimate - truth| > 3 sigma: {bad}"
    # the lab's error model explains the scatter: chi2 within its 99.9 % range
    s = realistic.summary
    assert s["chi2"] < s["dof"] + 3.1 * math.sqrt(2 * s["dof"]), s["chi2"]


def test_scale_factor_to_3_ppm_within_one_hour(realistic):
    s = realistic.summary
    assert s["relative_sigma_K1"] <= 3e-6
    assert s["test_time"] <= 3600.0
    assert s["poses"] == 4 and s["positions_per_pose"] == 24
    # whole gimbal revolutions wherever the dwell holds one
    assert s["whole_revolution_dwells"] >= 4


def test_truth_comes_from_the_parameters_not_the_runs(realistic):
    _, _, params = tumble.instrument(realistic.plan)
    model = coefficients.taylor_coefficients(params)
    c = {x.name: x for x in realistic.coefficients}
    assert c["K1+K3"].truth == model["K1"] + model["K3"]
    assert c["K0+K2"].truth == model["K0"] + model["K2"]
    assert c["head_s2"].truth == pytest.approx(math.radians(1 / 3600), rel=1e-12)
    # another seed: other estimates, the same truth
    plan = plans.with_repetition(realistic.plan, 1)
    other = tumble.run_test(plan)
    assert [x.truth for x in other.coefficients] == [x.truth for x in realistic.coefficients]
    assert other.coefficient("K1+K3").estimate != c["K1+K3"].estimate


@pytest.mark.parametrize("which, ppm", [("realistic", 93.75), ("paper", 15.77)])
def test_negative_control_shows_the_earth_rate_bias(which, ppm, realistic, paper):
    result = {"realistic": realistic, "paper": paper}[which]
    n = result.summary["negative_control"]
    latitude = math.radians(result.plan["fixture"]["latitude_deg"])
    k1 = result.coefficient("K1+K3").truth
    formula = -fixtures.DEFAULTS["earth_rate"] * math.sin(latitude) / k1
    assert n["predicted_relative_bias"] == pytest.approx(formula, rel=1e-5)
    assert -n["predicted_relative_bias"] * 1e6 == pytest.approx(ppm, abs=0.01)
    # the fit without the Earth term is off by the formula, within its sigma
    assert abs(n["measured_minus_predicted_in_sigma"]) <= 3.0
    # and it is the Earth term that does it: the two fits of the same readings differ by it
    assert n["difference_of_fits_relative"] == pytest.approx(formula, rel=1e-2)
    # while the fit with it is unbiased
    assert abs(result.coefficient("K1+K3").normalised_error) <= 3.0


def test_error_budget_names_what_limits_which_coefficient(realistic):
    b = realistic.error_budget
    # unmodelled, the head's first harmonics would bias the g^2 cross terms by over a sigma
    assert abs(b["index c1 1 arcsec (unmodelled)"]["Kip"]) > 1.0
    # estimated, they go into the head's own terms and leave the instrument's alone
    fitted = b["index c1 (as fitted)"]
    assert abs(fitted["head_c1"]) > 1.0
    assert max(abs(v) for k, v in fitted.items() if not k.startswith("head_")) < 0.01
    # the Earth rate, not modelled, is the largest systematic on K1
    assert abs(b["Earth rate if not modelled"]["K1+K3"]) > 100


def test_json_and_report(realistic, tmp_path):
    from piga_fmu.lab import report
    doc = json.loads(report.json_text(realistic))
    first = doc["coefficients"][0]
    assert set(first) >= {"name", "unit", "estimate", "sigma", "truth"}
    assert [c["name"] for c in doc["coefficients"]][:2] == ["K0+K2", "K1+K3"]
    path = report.write(realistic, str(tmp_path), "piga-fmu lab tumble")
    text = open(path).read()
    assert "## Error budget" in text and "residuals.png" in text
    for png in ("residuals.png", "harmonics.png", "error_budget.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_plan_round_trip(tmp_path):
    path = tmp_path / "plan.json"
    assert cli.main(["lab", "tumble", "--write-plan", str(path), "--seed", "7"]) == 0
    written = json.loads(path.read_text())
    assert written["seeds"] == {"noise": 7, "fixture": 7}
    assert plans.load("tumble", str(path)) == written
    # a partial plan is overlaid on the defaults
    partial = tmp_path / "partial.json"
    partial.write_text(json.dumps({"fixture": {"positions": 12}}))
    loaded = plans.load("tumble", str(partial))
    assert loaded["fixture"]["positions"] == 12
    assert loaded["fixture"]["dwell"] == plans.default_plan("tumble")["fixture"]["dwell"]


@pytest.mark.parametrize("content, message", [
    ("{not json", "not a JSON file"),
    ('{"fixture": {"positons": 12}}', "unknown plan key 'fixture.positons'"),
    ('{"fixture": {"dwell": "long"}}', "'fixture.dwell' must be a number"),
    ('{"procedure": "centrifuge"}', "a plan of procedure 'centrifuge'"),
    ('{"fixture": {"dwell": -1}}', "fixture.dwell = -1 must be positive"),
    ('[1, 2]', "a plan is a JSON object"),
    ('{"instrument": {"set": {"encoder_nosie": 0.1}}}', "no PIGA variable 'encoder_nosie'"),
    ('{"poses": [{"mounting": "sideways", "offset_deg": 0.0}]}',
     "poses[0].mounting 'sideways'"),
    ('{"fixture": {"positions": 4, "dwell": 2.0}, '
     '"poses": [{"mounting": "output_axis", "offset_deg": 0.0}]}',
     "the plan's poses do not separate the terms of the fit"),
])
def test_bad_plan_is_one_line_exit_2_nothing_written(tmp_path, capsys, content, message):
    plan = tmp_path / "bad.json"
    plan.write_text(content)
    out, js = tmp_path / "report", tmp_path / "out.json"
    status = cli.main(["lab", "tumble", "--plan", str(plan), "--out", str(out),
                       "--json", str(js)])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert err.startswith("piga-fmu lab tumble: ")
    assert not out.exists() and not js.exists()


def test_missing_plan_file(tmp_path, capsys):
    assert cli.main(["lab", "tumble", "--plan", str(tmp_path / "none.json")]) == 2
    err = capsys.readouterr().err
    assert "No such file" in err and len(err.strip().splitlines()) == 1


def test_monte_carlo_on_dask_repeats_with_advanced_seeds():
    """The Monte Carlo machinery on a small plan (the 100-repetition coverage is in docs/lab.md,
    from `piga-fmu lab tumble --monte-carlo 100 --workers 2`)."""
    pytest.importorskip("distributed")
    from piga_fmu.lab import montecarlo
    plan = plans.default_plan("tumble")
    plan["fixture"]["positions"] = 12
    plan["poses"] = [{"mounting": "output_axis", "offset_deg": 0.0},
                     {"mounting": "pendulous_axis", "offset_deg": 0.0}]
    plan["fit"]["head_harmonics"] = False
    mc = montecarlo.run_monte_carlo(plan, "tumble", 2, 2)
    assert mc["repetitions"] == 2 and mc["workers"] == 2
    z = np.array(mc["z"])
    assert z.shape == (2, len(mc["names"])) and not np.array_equal(z[0], z[1])
    assert mc["coverage_2sigma"] == np.mean(np.abs(z) <= 2)
    # repetition 1 is the plan with every seed advanced by one, run on its own
    one = tumble.run_test(plans.with_repetition(plan, 1))
    assert [c.normalised_error for c in one.coefficients] == list(z[1])


def test_both_standards_read_the_same_counts(realistic):
    """The FMI 3.0 pair (build/fmi3) runs the same core: the same readings, bit for bit."""
    plan = plans.default_plan("tumble")
    plan["simulation"]["fmi"] = "3.0"
    fmi3 = tumble.run_test(plan)
    assert np.array_equal(fmi3.data["rate"], realistic.data["rate"])
    assert [c.estimate for c in fmi3.coefficients] == [c.estimate for c in realistic.coefficients]


def test_a_shipped_plan_by_name(tmp_path, capsys):
    """--plan takes a shipped plan's name where no such file exists (the centrifuge's
    synchronous variant), and a wrong name says which names there are."""
    path = tmp_path / "sync.json"
    assert cli.main(["lab", "centrifuge", "--plan", "centrifuge-synchronous",
                     "--write-plan", str(path)]) == 0
    assert json.loads(path.read_text())["fixture"]["platform"] == "synchronous"
    assert plans.shipped("centrifuge") == ["centrifuge", "centrifuge-synchronous"]
    capsys.readouterr()
    assert cli.main(["lab", "centrifuge", "--plan", "centrifuge-synchronus"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "centrifuge-synchronous" in err, err
