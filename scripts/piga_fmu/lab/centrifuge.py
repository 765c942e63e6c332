"""The centrifuge procedure (`piga-fmu lab centrifuge`): BaseMotion's centrifuge (profile 7)
drives PIGA; the lab reads the encoder counts only, takes each dwell's mean gimbal rate, and
fits K0, K1, K2, K3 and the arm-rate terms by weighted least squares. Truth:
piga_fmu.coefficients, never a fit of these runs.

Two platform modes (fixture.platform, docs/lab-centrifuge.md).
- "fixed" (platform_mode 0, position mode): the case turns with the arm, so the load on a
  radial input axis is constant, and the case has the arm rate W about its pendulous axis
  (up). The PIGA senses it: Kw_p W (the misalignment, -delta_o W), Kw_pp W^2, and the servo
  lag's third-order terms a_i a_p W and a_i W^2. With W^2 = a g0 / R these go as sqrt(a),
  |a|, a^1.5, a |a| on one radius (fixture.arm_radii may list more); the design (input axis
  inward and outward, the arm turning both ways) and their own regressors keep them out of
  K2 (docs/lab-centrifuge.md derives the bias when they are not). Each dwell gives one mean
  rate.
- "synchronous" (platform_mode 1): the case keeps its orientation in the lab and sees no arm
  rate; the load turns in the case at W. The input axis vertical (up, down) or 45 deg from it
  (the load's share on it then swings the gimbal); the counted angle is fitted in the time
  domain with the model equation's terms integrated along every dwell, each through the
  servo loop's known response T(s) (coefficients.rate_response; run_synchronous).

The radius. An input a_i -> (1 + e) a_i (e = radius_error + 2 arm_rate_error) moves K1 by
e K1, K2 by 2 e K2 and K3 by 3 e K3: K1 takes it, K2 does not see it. fit.k1 "estimate"
(default) fits K1 with the radius error absorbed; "fixed" takes K1 from the tumble
(fit.k1_value, fit.k1_sigma), as IEEE 836 recommends, and the error then stays as an odd
residual e K1 a_i that the odd terms (K3, the servo lag's a_i W^2) take, not K2.
"""
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from .. import coefficients as coeffs
from .. import presets
from ..errors import UserError
from . import plan as plans
from .fit import LabResult, Term, compare, fit, fit_counted_angle

G0 = coeffs.G0
PROCEDURE = "centrifuge"
MOUNT_YAW = {"outward": 0.0, "inward": math.pi}   # case x0 along the arm, outward or inward
SIGN = {"outward": -1.0, "inward": 1.0}           # sign of the centripetal load on x0
EARTH_RATE = 7.292115e-05                         # BaseMotion's earth_rate [rad/s]
EARTH_RADIUS = 6371000.0                          # BaseMotion's earth_radius [m]
HARMONICS = 3   # of the gimbal angle, in the rate's modulation over a revolution
# synchronous platform: the case still in the lab, its input axis up or down (the gimbal turns
# at +-K1 g), or tilted by 45 deg from the vertical (the load then swings the gimbal):
# (mount_pitch, mount_roll)
SYNC_MOUNTS = {"up": (-math.pi / 2, 0.0), "down": (math.pi / 2, 0.0),
               "tilted-up": (-math.pi / 4, 0.0), "tilted-down": (math.pi / 4, 0.0)}


# --- the plan ---------------------------------------------------------------------------------
def check(plan):
    fx, sim, ft = plan["fixture"], plan["simulation"], plan["fit"]
    levels = fx["levels_g"]
    if len(levels) < 3 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                  and 0.1 <= v <= 100 for v in levels):
        raise UserError("fixture.levels_g must list at least 3 input-axis loads in g, 0.1 to "
                        f"100, not {levels}")
    radii = fx["arm_radii"]
    if not radii or not all(isinstance(r, (int, float)) and not isinstance(r, bool)
                            and 0.1 <= r <= 20 for r in radii) or len(set(radii)) < len(radii):
        raise UserError(f"fixture.arm_radii must list distinct arm radii in m, 0.1 to 20, not "
                        f"{radii}")
    for key in ("ramp_time", "min_dwell"):
        if not fx[key] > 0:
            raise UserError(f"fixture.{key} = {fx[key]} must be positive")
    if not fx["settle"] >= 0:
        raise UserError(f"fixture.settle = {fx['settle']} must not be negative")
    if fx["platform"] not in ("fixed", "synchronous"):
        raise UserError(f"fixture.platform = {fx['platform']!r} must be \"fixed\" (position "
                        "mode) or \"synchronous\" (counter-rotating)")
    mounts = MOUNT_YAW if fx["platform"] == "fixed" else SYNC_MOUNTS
    if not fx["mounts"] or any(m not in mounts for m in fx["mounts"]):
        raise UserError(f"fixture.mounts {fx['mounts']} must list some of "
                        f"{', '.join(mounts)} (fixture.platform {fx['platform']!r})")
    if not fx["directions"] or any(d not in (1, -1) for d in fx["directions"]):
        raise UserError(f"fixture.directions {fx['directions']} must list 1 and/or -1 (the "
                        "arm's sense of rotation)")
    if not 0 < sim["step"] <= 0.05:
        raise UserError(f"simulation.step = {sim['step']} s must be in (0, 0.05]: coarser "
                        "holds the spin-up's inputs too long")
    if sim["fmi"] not in ("2.0", "3.0"):
        raise UserError(f"simulation.fmi = {sim['fmi']!r} must be \"2.0\" or \"3.0\"")
    if ft["k1"] not in ("estimate", "fixed"):
        raise UserError(f"fit.k1 = {ft['k1']!r} must be \"estimate\" (the radius error "
                        "absorbed) or \"fixed\" (K1 from the tumble)")
    if ft["k1"] == "fixed":
        for key in ("k1_value", "k1_sigma"):
            if not isinstance(ft[key], (int, float)) or isinstance(ft[key], bool):
                raise UserError(f"fit.{key} must be a number with fit.k1 \"fixed\" (the "
                                "tumble's K1 and its 1 sigma)")


def instrument(plan):
    """(preset name, PIGA values to set, full parameters for the truth)."""
    inst = plan["instrument"]
    if inst["preset"] not in presets.names():
        raise UserError(f"instrument.preset {inst['preset']!r}: the presets are "
                        f"{', '.join(presets.names())}")
    values = dict(presets.fmu_values(inst["preset"]), **inst["set"])
    params = dict(coeffs.instrument_parameters(inst["preset"]), **inst["set"])
    return inst["preset"], values, params


# --- one run: BaseMotion -> PIGA, what the lab reads ------------------------------------------
@dataclass
class Run:
    mount: str
    direction: int
    radius: float            # nominal arm radius [m]
    arm_rate: float          # commanded [rad/s], signed
    a_i: float               # the lab's input-axis load [g0], signed
    rate: float              # the gimbal's mean rate [rad/s]
    sigma: float             # its 1 sigma [rad/s]
    revolutions: int         # whole gimbal revolutions in the window
    window: float            # [s]
    earth_i: float           # the Earth rate's mean on the input axis over the window [rad/s]
    simulated: float         # [s] of the run
    modulation: list         # alpha_dot's harmonics 1..HARMONICS over a revolution [rad/s]


def base_values(plan, level, mount, direction, radius):
    """BaseMotion's parameters for one run: the true fixture (its errors included)."""
    fx = plan["fixture"]
    values = dict(profile=7, latitude=math.radians(fx["latitude_deg"]),
                  arm_radius=radius, arm_rate=direction * math.sqrt(level * G0 / radius),
                  arm_ramp_time=fx["ramp_time"], platform_mode=0,
                  mount_yaw=MOUNT_YAW[mount], **fx["errors"])
    values.update(fx["set"])
    return values


def lab_input(plan, arm_rate, mount, radius):
    """The input-axis load the lab computes from the nominal radius and the commanded rate
    [g0]: centripetal, the Earth's Coriolis (Eotvos) term and gravity's horizontal gradient,
    all radial (docs/basemotion.md)."""
    fx = plan["fixture"]
    R, lat = radius, math.radians(fx["latitude_deg"])
    inward = (arm_rate ** 2 * R + 2 * EARTH_RATE * math.sin(lat) * arm_rate * R
              - G0 * R / EARTH_RADIUS)
    return SIGN[mount] * inward / G0


def mean_rate(t, counts, counts_per_rev, arm=None):
    """Mean rate [rad/s] of a dwell and its 1 sigma from the counts: least squares of the
    angle as alpha0 + E t + harmonics 1..HARMONICS of the angle itself. A cross-axis input
    makes alpha_dot vary with alpha; its time mean over whole revolutions is E, and with the
    angle's periodic part in the harmonics every sample's count gives that E (an endpoint
    difference over whole revolutions has several times the sigma). Needs one whole
    revolution. (rate, sigma, revolutions, alpha_dot's harmonics 1..HARMONICS)."""
    c = counts - counts[0]
    turns = int(abs(c[-1]) // counts_per_rev)
    if turns < 1:
        raise UserError(f"a dwell of {t[-1] - t[0]:.3g} s holds no whole gimbal revolution: "
                        "raise fixture.min_dwell")
    tt, angle = t - t[0], c * (2 * math.pi / counts_per_rev)
    # the first harmonic of the arm's own angle (its encoder): what turns with the arm in the
    # lab, such as gravity's share in the arm plane of a tilted spin axis, makes the input-axis
    # load oscillate once per arm revolution; its integral is taken here, not in E
    extra = [np.cos(arm), np.sin(arm)] if arm is not None else []
    theta, cov, _ = fit_counted_angle(tt, angle, HARMONICS, extra)
    # alpha_dot = E / (1 + sum_k k (p_k sin - q_k cos)): its k-th harmonic is k E |p_k, q_k|
    # to first order, the rate's modulation over a revolution
    modulation = [k * abs(theta[1]) * math.hypot(theta[2 * k], theta[2 * k + 1])
                  for k in range(1, HARMONICS + 1)]
    return float(theta[1]), float(math.sqrt(cov[1, 1])), turns, modulation


class Instances:
    """One BaseMotion and one PIGA instance for every run of a test, reset between runs
    (instantiating costs more than a short run)."""

    def __init__(self, pair):
        self.pair = pair
        self.base = pair[0].instantiate("basemotion")
        self.piga = pair[1].instantiate("piga")
        self.used = False

    def start(self, base_values, piga_values, rtol):
        if self.used:
            self.base.reset()
            self.piga.reset()
        self.used = True
        for slave, fmu, values in ((self.base, self.pair[0], base_values),
                                   (self.piga, self.pair[1], piga_values)):
            slave.setupExperiment(tolerance=rtol, startTime=0.0)
            fmu.set_values(slave, values)
            slave.enterInitializationMode()
            slave.exitInitializationMode()

    def read(self, base_values, piga_values, rtol, step, n, arm_angle=False):
        """One run of the pair from rest, n communication steps of `step` s, reading PIGA's
        encoder count at every point as the lab's counter latches it (and the arm's own
        encoder, BaseMotion's fixture_angle, where asked): (times, counts, arm angles or
        None)."""
        from ..driver import INPUTS
        bm, pg = self.pair
        times = np.arange(n + 1) * step
        counts = np.empty(n + 1, dtype=np.int64)
        arm = np.empty(n + 1) if arm_angle else None
        self.start(base_values, piga_values, rtol)
        b, s = self.base, self.piga
        out_vr = [bm.vr[v] for v in INPUTS] + ([bm.vr["fixture_angle"]] if arm_angle else [])
        in_vr, pulses_vr, m = [pg.vr[v] for v in INPUTS], [pg.vr["pulses"]], len(INPUTS)
        for k in range(n + 1):
            values = b.getReal(out_vr)
            s.setReal(in_vr, values[:m])
            if arm_angle:
                arm[k] = values[m]
            counts[k] = s.getInteger(pulses_vr)[0]
            if k < n:
                b.doStep(times[k], step)
                s.doStep(times[k], step)
        s.terminate()
        b.terminate()
        return times, counts, arm

    def close(self):
        self.base.freeInstance()
        self.piga.freeInstance()


def run_one(instances, plan, piga_values, k1, level, mount, direction, radius, seed):
    """Spin-up, settle, then at least one whole gimbal revolution, read at every step."""
    fx, sim = plan["fixture"], plan["simulation"]
    base = base_values(plan, level, mount, direction, radius)
    hold = fx["ramp_time"] + fx["settle"]
    dwell = max(fx["min_dwell"], 1.05 * 2 * math.pi / (abs(k1) * level))
    h = sim["step"]
    # (2.3e6 counts at most: no 2^32 wrap)
    times, counts, arm = instances.read(base, dict(piga_values, noise_seed=seed), sim["rtol"],
                                        h, int(math.ceil((hold + dwell) / h)), arm_angle=True)
    keep = times >= hold - 1e-9
    cpr = int(piga_values.get("counts_per_rev", 65536))
    rate, sigma, turns, modulation = mean_rate(times[keep], counts[keep], cpr, arm[keep])
    # the Earth's horizontal rate turns in the case with the arm: its mean on the (radial)
    # input axis over the window, from the arm angle the lab records: W cos(lat) sin(phi)
    lat = math.radians(fx["latitude_deg"])
    radial = np.sin(arm[keep]) * (1.0 if mount == "outward" else -1.0)
    earth_i = EARTH_RATE * math.cos(lat) * float(np.mean(radial))
    return Run(mount, direction, radius, base["arm_rate"],
               lab_input(plan, base["arm_rate"], mount, radius),
               rate, sigma, turns, float(times[keep][-1] - times[keep][0]), earth_i,
               float(times[-1]), modulation)


# --- the fit's terms ----------------------------------------------------------------------------
A_P = 1.0   # the vertical's specific force on the case's pendulous axis, in g0


def servo_ki(params):
    q = coeffs.with_servo(params)
    return (1.0 + params.get("torque_motor_scale_error", 0.0)) * q["servo_ki"]


def truths(params):
    """The truth of every term (piga_fmu.coefficients), with what each fitted term takes in
    this geometry: the constant K1 delta_o a_p and Kpp a_p^2 of the vertical 1 g on the
    pendulous axis, K1 Kip a_p and Kipp a_p^2, Kw_p the a_p w_p term Kaw_pp. Two third-order
    terms of the servo lag (docs/error-model.md: -cos b |m l a_perp - H w_perp|^2 Im Phi(j E)
    / (2H), Im Phi(j E) = E / k_i' to leading order, E = K1 a_i): its cross term a_i a_p w_p
    in Kaw_ip, cos b m l g0 a_p K1 / k_i'; its H^2 w_p^2 term as Kaw_ipp = -cos b H K1 /
    (2 k_i'). Those two are leading-order truths of nuisance terms."""
    t = coeffs.taylor_coefficients(params)
    cb, ki = math.cos(-params.get("pickoff_bias", 0.0)), servo_ki(params)
    ml = params["m"] * params["l"]
    return dict(t, **{
        "K0'": t["K0"] + t["K1"] * t["delta_o"] * A_P + t["Kpp"] * A_P ** 2,
        "K1'": t["K1"] + t["Kip"] * A_P + t["Kipp"] * A_P ** 2,
        "Kw_p'": t["Kw_p"] + t["Kaw_pp"] * A_P,
        "Kaw_ip'": t["Kaw_ip"] + cb * ml * G0 * A_P * t["K1"] / ki,
        "Kaw_ipp": -cb * params["H"] * t["K1"] / (2 * ki)})


def terms(k1_mode="estimate", arm_rate_terms=True):
    """The centrifuge's terms: regressors of the lab's inputs a_i [g0], w (the commanded arm
    rate, on the pendulous axis) [rad/s]. The names are the model equation's; where a term
    takes others in this geometry, the note says which, and its truth is that sum."""
    t = [Term("K0", "rad/s", lambda x, e: 1.0, lambda c: c["K0'"],
              "K0 + K1 delta_o a_p + Kpp a_p^2, a_p = 1 g (the vertical on the pendulous axis)")]
    if k1_mode == "estimate":
        t.append(Term("K1", "rad/s/g", lambda x, e: x["a_i"], lambda c: c["K1'"],
                      "K1 + Kip a_p + Kipp a_p^2; takes the radius and rate errors"))
    t += [Term("K2", "rad/s/g^2", lambda x, e: x["a_i"] ** 2, lambda c: c["K2"]),
          Term("K3", "rad/s/g^3", lambda x, e: x["a_i"] ** 3, lambda c: c["K3"])]
    if arm_rate_terms:
        t += [Term("Kw_p", "1", lambda x, e: x["w"], lambda c: c["Kw_p'"],
                   "Kw_p + Kaw_pp a_p: the arm rate on the pendulous axis"),
              Term("Kw_pp", "s/rad", lambda x, e: x["w"] ** 2, lambda c: c["Kw_pp"]),
              Term("Kaw_ip", "1/g", lambda x, e: x["a_i"] * x["w"], lambda c: c["Kaw_ip'"],
                   "nuisance: Kaw_ip + the servo lag's a_i a_p w_p (leading-order truth)"),
              Term("Kaw_ipp", "s/(rad g)", lambda x, e: x["a_i"] * x["w"] ** 2,
                   lambda c: c["Kaw_ipp"],
                   "nuisance: the servo lag's a_i w_p^2 (third order, leading-order truth)")]
    return t


# --- the test -------------------------------------------------------------------------------------
def run_all(one, pair, plan, piga_values, k1):
    """Every dwell of the plan, each radius, level, mount and arm direction, by `one`
    (run_one or run_sync_one) on one pair of instances, each with its own noise seed."""
    fx, runs, seed = plan["fixture"], [], int(plan["seeds"]["noise"])
    instances = Instances(pair)
    try:
        for radius in fx["arm_radii"]:
            for level in fx["levels_g"]:
                for mount in fx["mounts"]:
                    for direction in fx["directions"]:
                        runs.append(one(instances, plan, piga_values, k1, level, mount,
                                        direction, radius, seed))
                        seed += 1
    finally:
        instances.close()
    return runs


def run_test(plan, pair=None):
    """Run the plan's centrifuge test, fit, compare with the truth: a LabResult."""
    from . import cosim
    check(plan)
    started = time.perf_counter()
    preset, piga_values, params = instrument(plan)
    pair = pair or cosim.Pair.get(plan["simulation"]["fmi"])
    for section, values, fmu in (("instrument.set", plan["instrument"]["set"], pair[1]),
                                 ("fixture.set", plan["fixture"]["set"], pair[0])):
        unknown = sorted(set(values) - set(fmu.variables))
        if unknown:
            raise UserError(f"{section}: {unknown[0]!r} is not a variable of "
                            f"{os.path.basename(fmu.path)}")
    k1 = params["m"] * params["l"] * G0 / params["H"]
    fx = plan["fixture"]
    if fx["platform"] == "synchronous":
        return run_synchronous(plan, pair, preset, piga_values, params, k1, started)
    runs = run_all(run_one, pair, plan, piga_values, k1)
    data = {key: np.array([getattr(r, key) for r in runs]) for key in
            ("a_i", "arm_rate", "radius", "rate", "sigma", "revolutions", "window", "earth_i",
             "simulated")}
    data["w"] = data["arm_rate"]
    data["modulation"] = np.array([r.modulation for r in runs])
    data["mount"] = [r.mount for r in runs]
    return analyse(plan, preset, params, data, time.perf_counter() - started)


def analyse(plan, preset, params, data, wall):
    truth = truths(params)
    ft = plan["fit"]
    known = -data["earth_i"]        # Kw_i w_i with Kw_i = -1: the Earth rate on the input axis
    if ft["k1"] == "fixed":
        known = known + ft["k1_value"] * data["a_i"]
    tt = terms(ft["k1"], ft["arm_rate_terms"])
    result = fit(tt, data, data["rate"], data["sigma"], known)
    # chi2/dof above 1: the readings scatter more than the counting sigma says (the model's
    # truncation in the arm-rate terms): every sigma widened by sqrt(chi2/dof)
    birge = math.sqrt(max(1.0, result.chi2 / result.dof))
    result.covariance = result.covariance * birge ** 2
    if ft["k1"] == "fixed":   # the tumble's K1 sigma, through the fit: G a_i sigma(K1)
        spread = result.estimator @ data["a_i"] * ft["k1_sigma"]
        result.covariance = result.covariance + np.outer(spread, spread)
    coefficients = compare(result, truth)
    if ft["k1"] == "fixed":
        from .fit import Coefficient
        coefficients.insert(1, Coefficient("K1", "rad/s/g", ft["k1_value"], ft["k1_sigma"],
                                           truth["K1'"], "fixed from the tumble"))
    names = result.names
    k2 = names.index("K2")
    summary = dict(
        platform="fixed", test_time=float(np.sum(data["simulated"])), wall_time=wall,
        readings=len(data["rate"]),
        chi2=result.chi2, dof=result.dof, sigma_scale=birge, k1_mode=ft["k1"],
        sigma_K2_per_K1=float(result.std[k2] / truth["K1"]),
        target_sigma_K2_per_K1=1e-7, g0=G0,
        definition=coeffs.DEFINITION)
    out = LabResult(PROCEDURE, preset, coefficients, plan, summary,
                    error_budget(plan, truth, result, data),
                    dict(data, residual=result.residuals, fit=result))
    if ft["arm_rate_terms"]:
        out.summary["without_arm_rate_terms"] = no_arm_rate_bias(out, params, truth)
    return out


# --- what the fixture's errors and the arm rate do, by formula ------------------------------------
def projected(result, shift):
    """The estimates' shift for a rate change `shift` at every reading: G shift."""
    return dict(zip(result.names, map(float, result.estimator @ shift)))


def radius_shift(truth, a_i, e):
    """Rate change of a relative input error e (radius_error + 2 arm_rate_error + stretch):
    the model equation at (1 + e) a_i less at a_i."""
    a = np.asarray(a_i)
    return (truth["K1'"] * e * a + truth["K2"] * ((1 + e) ** 2 - 1) * a ** 2
            + truth["K3"] * ((1 + e) ** 3 - 1) * a ** 3)


def arm_rate_shift(truth, a_i, w):
    """What the arm rate adds to the gimbal's mean rate by the model (the terms of `terms`
    with arm_rate_terms): the bias of a fit that leaves them out."""
    a, w = np.asarray(a_i), np.asarray(w)
    return (truth["Kw_p'"] * w + truth["Kw_pp"] * w ** 2 + truth["Kaw_ip'"] * a * w
            + truth["Kaw_ipp"] * a * w ** 2)


def exact_arm_rate_shift(params, a_i, w):
    """The arm rate's effect on each reading by the truth model exactly: the time mean over a
    revolution (coefficients.revolution_mean_rate) with the arm rate on the pendulous axis less
    without it, at the same load (the vertical 1 g on the pendulous axis in both)."""
    return np.array([coeffs.revolution_mean_rate(params, (a, 0.0, A_P), (0.0, 0.0, v))
                     - coeffs.revolution_mean_rate(params, (a, 0.0, A_P))
                     for a, v in zip(a_i, w)])


def no_arm_rate_bias(result, params, truth):
    """A fit that leaves the arm-rate terms out (as one would where the platform kept the
    case from turning): its estimates from the same readings, and their bias predicted as
    G d, G the plain fit's estimator, d the arm rate's effect per reading: by the truth model
    exactly, and by the leading-order terms of `terms` (docs/lab-centrifuge.md)."""
    data = result.data
    plain = fit(terms("estimate", False), data, data["rate"], data["sigma"], -data["earth_i"])
    exact = projected(plain, exact_arm_rate_shift(params, data["a_i"], data["w"]))
    leading = projected(plain, arm_rate_shift(truth, data["a_i"], data["w"]))
    measured = {n: plain.value(n) - truth[{"K0": "K0'", "K1": "K1'"}.get(n, n)]
                for n in plain.names}
    sigma = dict(zip(plain.names, map(float, plain.std)))
    return dict(measured=measured, predicted_exact=exact, predicted_leading_order=leading,
                sigma=sigma, chi2=plain.chi2, dof=plain.dof)


def error_budget(plan, truth, result, data):
    """Each fixture error source's shift of each estimate, in units of its sigma: through the
    fit's estimator, the model equation's rate change at every reading."""
    fx = plan["fixture"]
    err = fx["errors"]
    sig = dict(zip(result.names, result.std))

    def row(shift):
        return {n: v / sig[n] for n, v in projected(result, shift).items()}

    budget = {}
    e = err["radius_error"] + 2 * err["arm_rate_error"]
    budget[f"radius {err['radius_error']:g} + 2 x rate {err['arm_rate_error']:g} (relative)"] \
        = row(radius_shift(truth, data["a_i"], e))
    for label, value in (("radius 1e-6 alone", 1e-6), ("rate 1e-6 alone", 2e-6)):
        budget[label] = row(radius_shift(truth, data["a_i"], value))
    # stretch: R (1 + s w^2 R) = R (1 + s g0 |a|): a relative input error growing with |a|
    stretch = err["arm_stretch"] or 1e-9
    budget[f"arm stretch {stretch:g} per m/s2"] = row(
        radius_shift(truth, data["a_i"], stretch * G0 * np.abs(data["a_i"])))
    budget["encoder counting (random, 1 sigma)"] = {
        n: float(np.sqrt(np.sum((g * data["sigma"]) ** 2)) / sig[n])
        for n, g in zip(result.names, result.estimator)}
    budget["Earth rate if not modelled"] = row(-data["earth_i"])
    if plan["fit"]["arm_rate_terms"]:
        budget["arm-rate terms if not fitted (their truth)"] = row(
            arm_rate_shift(truth, data["a_i"], data["w"]))
    return budget


# --- the synchronous counter-rotating platform -------------------------------------------------
# The case keeps its orientation in the lab: no arm rate, only the Earth's (constant); the load
# turns in the case at the arm rate W. Each dwell is read over whole arm turns, and the counted
# angle is fitted in the time domain: alpha(t) = alpha_0 + integral of sum_k K_k T r_k(a(t)) dt
# (the model equation's terms at the lab's inputs, carried by the servo loop's known response
# T, integrated along the dwell) + the angle's periodic parts at the counted alpha (its
# harmonics, and those of phi - alpha and phi + alpha: the load turning relative to the gimbal
# drives the servo at W -+ E, far from quasi-static), one set per dwell. The inputs are held
# over each communication step as the co-simulation hands them to PIGA, so the integrals are
# sums of the held values.
# the periodic parts of each dwell's angle: cos and sin of m phi + n alpha; the load turning
# relative to the gimbal (phi -+ alpha and their harmonics) and the swing's (2 phi -+ alpha)
SYNC_LOCAL = [(0, 1), (0, 2), (1, -1), (1, 1), (2, -2), (2, 2), (2, -1), (2, 1), (1, -2),
              (1, 2)]


@dataclass
class SyncRun:
    mount: str
    direction: int
    radius: float
    level: float
    arm_rate: float          # commanded [rad/s]
    t: np.ndarray            # [s] the dwell's samples, whole arm turns
    counts: np.ndarray
    arm: np.ndarray          # the arm's encoder [rad]
    simulated: float


def sync_mount(mount):
    """The case in the lab (case -> lab) for a synchronous mount: yaw 0, pitch, roll."""
    pitch, roll = SYNC_MOUNTS[mount]
    return _rot(1, pitch) @ _rot(0, roll)


def _rot(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(3)
    i, j = ((1, 2), (2, 0), (0, 1))[axis]
    m[i, i] = m[j, j] = c
    m[i, j], m[j, i] = -s, s
    return m


def run_sync_one(instances, plan, piga_values, k1, level, mount, direction, radius, seed):
    """Spin-up, settle, then whole arm turns covering at least min_dwell and one gimbal
    revolution at the mount's 1 g share on the input axis."""
    fx, sim = plan["fixture"], plan["simulation"]
    pitch, roll = SYNC_MOUNTS[mount]
    W = direction * math.sqrt(level * G0 / radius)
    base = dict(profile=7, latitude=math.radians(fx["latitude_deg"]), arm_radius=radius,
                arm_rate=W, arm_ramp_time=fx["ramp_time"], platform_mode=1,
                mount_pitch=pitch, mount_roll=roll, **fx["errors"])
    base.update(fx["set"])
    hold = fx["ramp_time"] + fx["settle"]
    turn = 2 * math.pi / abs(W)
    need = max(fx["min_dwell"], 1.05 * 2 * math.pi / (abs(k1) * abs(math.sin(pitch))))
    dwell = math.ceil(need / turn) * turn
    h = sim["step"]
    times, counts, arm = instances.read(base, dict(piga_values, noise_seed=seed), sim["rtol"],
                                        h, int(math.ceil((hold + dwell) / h)), arm_angle=True)
    # the window: from the end of the settling to the last sample within whole arm turns
    first = int(math.ceil(hold / h - 1e-9))
    last = first + int(math.floor(dwell / h + 1e-9))
    keep = slice(first, last + 1)
    return SyncRun(mount, direction, radius, level, W, times[keep], counts[keep], arm[keep],
                   float(times[-1]))


def sync_inputs(plan, run):
    """The lab's case inputs at the samples from the nominal radius, the commanded rate and
    the arm's encoder: a [g0] and da/dt [g0/s] (n x 3), and the Earth rate on the input axis.
    The load points at the spin axis: W^2 R with the Eotvos term and gravity's gradient
    (radial), and the Coriolis term of the Earth's horizontal rate (vertical)."""
    fx = plan["fixture"]
    lat, R, W, phi = math.radians(fx["latitude_deg"]), run.radius, run.arm_rate, run.arm
    M = sync_mount(run.mount)
    inward = W ** 2 * R + 2 * EARTH_RATE * math.sin(lat) * W * R - G0 * R / EARTH_RADIUS
    up = 2 * EARTH_RATE * math.cos(lat) * W * R
    c, s = np.cos(phi), np.sin(phi)
    f = np.stack([-inward * c, -inward * s, G0 + up * s], axis=1)
    df = np.stack([inward * W * s, -inward * W * c, up * W * c], axis=1)
    earth = np.array([0.0, EARTH_RATE * math.cos(lat), EARTH_RATE * math.sin(lat)])
    return f @ M / G0, df @ M / G0, float((M.T @ earth)[0])


def sync_terms(mounts):
    """(name, unit, regressor(ai, ao, ap, turn), truth(model-equation truths, params), note).
    With the input axis vertical a_i = +-1 g: K2 and K3 go with K0 and K1; a tilted mount puts
    the load on the input axis and the four separate."""
    tilted = any(m.startswith("tilted") for m in mounts)
    t = []
    if tilted:
        t += [("K0", "rad/s", lambda ai, ao, ap, q: np.ones_like(ai), lambda c, p: c["K0"], ""),
              ("K1", "rad/s/g", lambda ai, ao, ap, q: ai, lambda c, p: c["K1"], ""),
              ("K2", "rad/s/g^2", lambda ai, ao, ap, q: ai ** 2, lambda c, p: c["K2"], ""),
              ("K3", "rad/s/g^3", lambda ai, ao, ap, q: ai ** 3, lambda c, p: c["K3"], "")]
    else:
        t += [("K0+K2", "rad/s", lambda ai, ao, ap, q: np.ones_like(ai),
               lambda c, p: c["K0"] + c["K2"], "a_i = +-1 g: K2 a_i^2 is K2"),
              ("K1+K3", "rad/s/g", lambda ai, ao, ap, q: ai,
               lambda c, p: c["K1"] + c["K3"], "a_i = +-1 g: K3 a_i^3 is K3 a_i")]
    t += [("K1*delta_o", "rad/s/g", lambda ai, ao, ap, q: ap,
           lambda c, p: c["K1"] * c["delta_o"], "the a_p term"),
          ("K1*delta_p", "rad/s/g", lambda ai, ao, ap, q: -ao,
           lambda c, p: c["K1"] * c["delta_p"], "minus the a_o term"),
          ("Kio", "rad/s/g^2", lambda ai, ao, ap, q: ai * ao, lambda c, p: c["Kio"], ""),
          ("Kip", "rad/s/g^2", lambda ai, ao, ap, q: ai * ap, lambda c, p: c["Kip"], ""),
          ("Koo", "rad/s/g^2", lambda ai, ao, ap, q: ao ** 2, lambda c, p: c["Koo"], ""),
          ("Kpp", "rad/s/g^2", lambda ai, ao, ap, q: ap ** 2, lambda c, p: c["Kpp"], ""),
          ("Kpo", "rad/s/g^2", lambda ai, ao, ap, q: ao * ap, lambda c, p: c["Kpo"], ""),
          ("Kioo", "rad/s/g^3", lambda ai, ao, ap, q: ai * ao ** 2, lambda c, p: c["Kioo"], ""),
          ("Kipp", "rad/s/g^3", lambda ai, ao, ap, q: ai * ap ** 2, lambda c, p: c["Kipp"], ""),
          ("Kq", "1/g^2", lambda ai, ao, ap, q: q, lambda c, p: sync_lag_truth(p),
           "nuisance: the servo lag of the load turning about the input axis, a_o a_p' - "
           "a_p a_o' (leading-order truth cos b (m l g0)^2 / (2 H k_i'))")]
    return t


def sync_lag_truth(params):
    """The servo lag's -cos b |m l a_perp|^2 Im Phi(j w) / (2 H) (docs/error-model.md) with w
    the rate of the load relative to the gimbal, E - Omega, Omega the load's own turning about
    the input axis: the E part is in Kioo, Kipp; the Omega part is Kq (a_o a_p' - a_p a_o' =
    |a_perp|^2 Omega), leading order Im Phi(j w) = w / k_i'."""
    ml = params["m"] * params["l"] * G0
    return math.cos(-params.get("pickoff_bias", 0.0)) * ml ** 2 / (2 * params["H"]
                                                                  * servo_ki(params))


SWING = ["swing lag", "swing lag2", "swing lag3"]
PRE_ROLL = 0.5   # [s] of the arm's constant rate before a dwell: the loop's slowest pole, 88
                 # rad/s at damping 0.6 (realistic), has decayed by e^-26 by the window


def loop_filter(params, h):
    """The servo loop's dynamics as the lab knows them from its instrument's data sheet:
    coefficients.rate_response T(s), the gimbal rate's response to an output-axis torque.
    Every model-equation term is such a torque, and the gimbal carries its time-varying part
    with T(j w): its angle is the quasi-static integral plus F(s) = (T(s) - 1)/s of the input.
    F in modal form, discretised exactly for inputs held over the step h (as the co-simulation
    holds them): (e^(p h), r (e^(p h) - 1)/p, -r/p) per pole p with residue r."""
    num, den = coeffs.rate_response(params)
    extra = np.polysub(num, den)[:-1]        # T - 1 vanishes at s = 0: F's numerator
    poles = np.roots(den)
    residues = np.polyval(extra, poles) / np.polyval(np.polyder(den), poles)
    step = np.exp(poles * h)
    return step, residues * (step - 1.0) / poles, -residues / poles


def loop_lag(response, R):
    """F of the held regressors R (samples x terms) at the sample times, from its steady
    state at the first value, less its start: the columns' dynamic part."""
    step, gain, steady = response
    # z_k = step z_(k-1) + gain R_(k-1), z_0 the steady state: a prefix scan of the inputs
    # (z_k = sum_j step^(k-j) y_j), in log2(samples) vector passes
    y = np.empty((len(R),) + (len(step), R.shape[1]), dtype=complex)
    y[0] = steady[:, None] * R[0][None, :]
    y[1:] = gain[None, :, None] * R[:-1, None, :]
    d, power = 1, step.copy()
    while d < len(R):
        y[d:] = y[d:] + power[None, :, None] * y[:-d]
        d, power = 2 * d, power * power
    out = y.sum(axis=1).real
    return out - out[0]


def swing_columns(a, da, W, g_i):
    """The swing's remainder in the angle (a tilted mount), after the loop's known response:
    what the linearised loop does not carry, to third order in the derivatives of a_i: their
    integrals, a_i, da_i and dda_i less their start values (dda_i = -W^2 (a_i - g_i), g_i the
    vertical's share on the input axis)."""
    dda = -W ** 2 * (a[:, 0] - g_i)
    return [a[:, 0] - a[0, 0], da[:, 0] - da[0, 0], dda - dda[0]]


def _regressors(terms, a, da):
    ai, ao, ap = a.T
    turn = ao * da[:, 2] - ap * da[:, 1]
    return np.column_stack([np.asarray(f(ai, ao, ap, turn)) * np.ones_like(ai)
                            for _, _, f, _, _ in terms])


def sync_blocks(plan, runs, cpr, terms, response=None):
    """One (y, X, L) per dwell for fit.fit_blocks: y the counted angle plus the known Earth
    rate's input-axis share (Kw_i = -1) times t, X the terms' integrals of the held inputs, L
    the dwell's own start angle and periodic parts. With `response` (loop_filter) the
    model-equation terms' columns carry the servo loop's known dynamics (not Kq, itself the
    loop's lag), from PRE_ROLL s of the arm's constant rate before the window."""
    from dataclasses import replace
    blocks = []
    swings = any(m.startswith("tilted") for m in plan["fixture"]["mounts"])
    for run in runs:
        a, da, earth_i = sync_inputs(plan, run)
        R = _regressors(terms, a, da)
        X = np.vstack([np.zeros(len(terms)), np.cumsum(R[:-1] * np.diff(run.t)[:, None], axis=0)])
        if response is not None:
            h = float(run.t[1] - run.t[0])
            pre = h * np.arange(int(math.ceil(PRE_ROLL / h)), 0, -1)
            ext = replace(run, t=np.concatenate([run.t[0] - pre, run.t]),
                          arm=np.concatenate([run.arm[0] - run.arm_rate * pre, run.arm]))
            ea, eda, _ = sync_inputs(plan, ext)
            lag = loop_lag(response, _regressors(terms, ea, eda))[len(pre):]
            lag[:, [t[0] for t in terms].index("Kq")] = 0.0
            X = X + (lag - lag[0])
        if swings:
            g_i = float(sync_mount(run.mount)[2, 0])
            X = np.column_stack([X] + swing_columns(a, da, run.arm_rate, g_i))
        tt = run.t - run.t[0]
        alpha = (run.counts - run.counts[0]) * (2 * math.pi / cpr)
        cols = [np.ones_like(tt)]
        for m, n in SYNC_LOCAL:
            angle = m * run.arm + n * alpha
            cols += [np.cos(angle), np.sin(angle)]
        blocks.append((alpha + earth_i * tt, X, np.column_stack(cols)))
    return blocks


def sync_fit(plan, runs, params, cpr, loop_response=True):
    """The synchronous dwells' joint fit: (terms, blocks, BlockFit, coefficients). With
    loop_response the terms' columns carry the servo loop's known response (loop_filter);
    without, they are the quasi-static integrals (the swing's amplitude error then goes into
    K1, K3 and Kip: docs/lab-centrifuge.md)."""
    from .fit import Coefficient, fit_blocks
    mounts = plan["fixture"]["mounts"]
    terms = sync_terms(mounts)
    response = loop_filter(params, plan["simulation"]["step"]) if loop_response else None
    blocks = sync_blocks(plan, runs, cpr, terms, response)
    names = [t[0] for t in terms]
    if any(m.startswith("tilted") for m in mounts):
        names += SWING
    # each dwell weighted by its own residual's rms (it grows with the load): a first fit
    # gives it
    result = fit_blocks(names, blocks)
    result = fit_blocks(names, blocks, [np.sqrt(np.mean(r ** 2)) for r in result.residuals])
    truth = coeffs.taylor_coefficients(params)
    coefficients = [Coefficient(name, unit, float(b), float(sd), float(tr(truth, params)), note)
                    for (name, unit, _, tr, note), b, sd in zip(terms, result.estimate,
                                                                result.std)]
    return terms, blocks, result, coefficients


def run_synchronous(plan, pair, preset, piga_values, params, k1, started):
    from .fit import project_blocks
    fx = plan["fixture"]
    runs = run_all(run_sync_one, pair, plan, piga_values, k1)
    cpr = int(piga_values.get("counts_per_rev", 65536))
    terms, blocks, result, coefficients = sync_fit(plan, runs, params, cpr)
    names, truth = result.names, coeffs.taylor_coefficients(params)
    count = 2 * math.pi / cpr
    rms = [float(np.sqrt(np.mean(r ** 2)) / count) for r in result.residuals]
    summary = dict(
        platform="synchronous", test_time=float(sum(r.simulated for r in runs)),
        wall_time=time.perf_counter() - started, readings=len(runs),
        samples=int(sum(len(r.t) for r in runs)), residual_rms_counts=result.rms / count,
        # against the encoder's own noise: a count's quantisation and its encoder_noise
        chi2=float(sum(r @ r for r in result.residuals)) / (
            count ** 2 * (1 / 12 + piga_values.get("encoder_noise", 0.0) ** 2)),
        dof=int(sum(len(r.t) for r in runs) - len(names)
                - sum(b[2].shape[1] for b in blocks)),
        g0=G0, definition=coeffs.DEFINITION,
        nuisance={n: dict(estimate=result.value(n), sigma=float(result.std[i]))
                  for i, n in enumerate(result.names) if n in SWING})
    if any(n in SWING for n in names):
        # the negative control: the same dwells with quasi-static columns (the loop's response
        # left out), each term's error in its sigma
        plain = sync_fit(plan, runs, params, cpr, loop_response=False)[3]
        summary["without_loop_response"] = {c.name: c.normalised_error for c in plain}
    if "K2" in result.names:
        summary["sigma_K2_per_K1"] = float(result.std[result.names.index("K2")] / truth["K1"])
        summary["target_sigma_K2_per_K1"] = 1e-7
    # the radius and rate errors through the fit: the load scales by 1 + e (e = radius_error
    # + 2 arm_rate_error) in every term's regressor but the vertical g's
    err = fx["errors"]
    e = err["radius_error"] + 2 * err["arm_rate_error"]
    budget = {}
    if e:
        shifted = []
        for run, block in zip(runs, blocks):
            a, da, _ = sync_inputs(plan, run)
            true = _scaled_load(a, run, e)
            shifted.append(_model_angle(terms, true, da * (1 + e), run.t, coefficients)
                           - _model_angle(terms, a, da, run.t, coefficients))
        moved = project_blocks(blocks, shifted)
        budget[f"radius {err['radius_error']:g} + 2 x rate {err['arm_rate_error']:g} "
               "(relative)"] = {n: float(v / sd) for n, v, sd in
                                zip(result.names, moved, result.std)}
    data = dict(fit=result, runs=runs, residual_rms=np.array(rms),
                level=np.array([r.level for r in runs]), mount=[r.mount for r in runs],
                w=np.array([r.arm_rate for r in runs]),
                radius=np.array([r.radius for r in runs]), counts_per_rad=1.0 / count)
    return LabResult(PROCEDURE, preset, coefficients, plan, summary, budget, data)


def _scaled_load(a, run, e):
    """The true case load for a relative input error e: the centripetal part (all but the
    vertical g's share) scaled by 1 + e."""
    g_case = sync_mount(run.mount).T @ np.array([0.0, 0.0, 1.0])
    return g_case + (a - g_case) * (1 + e)


def _model_angle(terms, a, da, t, coefficients):
    ai, ao, ap = a.T
    turn = ao * da[:, 2] - ap * da[:, 1]
    rate = sum(c.truth * np.asarray(f(ai, ao, ap, turn)) * np.ones_like(ai)
               for (_, _, f, _, _), c in zip(terms, coefficients))
    return np.concatenate([[0.0], np.cumsum(rate[:-1] * np.diff(t))])


# --- command line -------------------------------------------------------------------------
def add_arguments(parser):
    from . import command
    command.add_arguments(parser, PROCEDURE)


def run(args):
    """The shared lab command (piga_fmu.lab.command) with the centrifuge's own report."""
    import json
    import shlex
    from . import command, cosim
    from ..errors import check_fmu
    from ..report_files import write_atomically
    plan = command.plan_of(args, PROCEDURE)
    check(plan)
    instrument(plan)
    if args.write_plan:
        write_atomically(args.write_plan, plans.text(plan))
        print(f"written {args.write_plan}")
        return 0
    for path in cosim.fmu_paths(plan["simulation"]["fmi"]):
        check_fmu(path)
    line = getattr(args, "command_line", None) or shlex.join(["piga-fmu", "lab", PROCEDURE])
    if args.monte_carlo:
        from .montecarlo import run_monte_carlo, write_monte_carlo
        mc = run_monte_carlo(plan, PROCEDURE, args.monte_carlo, args.workers)
        write_monte_carlo(mc, args.out or command.default_out(PROCEDURE) + "-montecarlo",
                          line, args.json)
        return 0
    result = run_test(plan)
    print(table(result))
    if not args.no_report:
        from .centrifuge_report import write_report
        path = write_report(result, args.out or command.default_out(PROCEDURE), line)
        print(f"written {path}")
    if args.json:
        write_atomically(args.json, json.dumps(result.as_json(), indent=1,
                                               default=_jsonable) + "\n")
        print(f"written {args.json}")
    return 0


def _jsonable(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")


def table(result):
    s = result.summary
    head = (f"centrifuge, preset {result.preset}: {s['readings']} dwells, "
            f"{s['test_time']:.0f} s simulated in {s['wall_time']:.1f} s; ")
    if s.get("platform") == "synchronous":
        head += (f"synchronous platform, residual {s['residual_rms_counts']:.3f} counts rms")
    else:
        head += f"chi2/dof {s['chi2'] / s['dof']:.2f}"
    lines = [head]
    for c in result.coefficients:
        lines.append(f"{c.name:10s} {c.estimate:+.6e} +- {c.sigma:.2e} {c.unit:10s} truth "
                     f"{c.truth:+.6e}  ({c.normalised_error:+.2f} sigma)")
    if "sigma_K2_per_K1" in s:
        lines.append(f"sigma(K2) / K1 = {s['sigma_K2_per_K1']:.2e} per g (target 1e-7)")
    return "\n".join(lines)
