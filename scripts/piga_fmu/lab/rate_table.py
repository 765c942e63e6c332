"""The rate-table procedure (`piga-fmu lab rate-table`): identify.py's experiments as lab
procedures on BaseMotion's rate table about any axis (profile 6), with the table axis
misaligned. The lab reads PIGA's encoder counts only, never alpha_dot. It compares the
coefficients of eq. (6) with the corrected ones (error_model.corrected_coefficients), as
identify.py does with the FMU's own alpha_dot.

From counts to coefficients. On a table turning at a constant rate the case-frame inputs are
constant, so alpha_dot is a function of alpha alone. Each dwell's counts are fitted as
alpha0 + E t + sum_k (p_k cos k alpha + q_k sin k alpha), with alpha the counted angle. That
gives alpha_dot(alpha) = E / (1 + sum_k k (p_k sin k alpha - q_k cos k alpha)), and its
harmonics 1, cos a, sin a, cos 2a, sin 2a over a uniform alpha grid are the dwell's reading.
Every coefficient of eq. (6) is such a trigonometric polynomial (identify.HARMONICS). The
readings of all dwells are regressed on the inputs, harmonic by harmonic.

The gimbal's response. The corrected coefficients are the quasi-static balance's; the
gimbal's rate follows it through the closed servo loop (ServoResponse, from the instrument's
parameters: a lead of M12/H = 0.25 ms and more with the servo, and the outer-axis torque's
leak through c beta_dot). Every fit takes that response as known (plan fit.servo_response).

What a rate table can do. Gravity is 1 g at every position, and the table turns at a constant
rate about one axis. So a = g u and w = W u along the same case direction u when the axis is
vertical. This is what each of identify's experiments becomes:
- *scale factor* (K_0, K_x, K_xx, Delta_x): the input axis up and down on the vertical
  table, W = -2, 0, 2 rad/s, and along the horizontal East axis at W = +-2 rad/s
  (a_x = 0). With M_Y2R = 1e-6 N m, as in identify.
- *input-axis rate cross terms* (Delta_xy, Delta_xz): the input axis tilted by
  atan(0.2) toward +-y or +-z from the vertical table axis, W = +-1/cos, so that
  w_x = +-1 and w_y or w_z = +-0.2 rad/s, as in identify. Gravity adds a_x = g cos(tilt) and
  its a_x w_y, a_x w_z terms (delta_y, delta_z), which the two table directions separate from
  the w_x w_y ones.
- *input-axis angular acceleration* (dDelta_x): the table oscillating, rate A sin(W t)
  (table_osc_amplitude, table_osc_frequency), about the vertical axis with the input axis
  up: w_x = A sin W t, dw_x = A W cos W t, a_x = g, A = 1 rad/s at 2 Hz as in identify.
- *cross-axis rate oscillation* (delta_y, delta_z, dDelta_y, dDelta_z): the table
  oscillating about the horizontal East axis with the input axis up and the output axis (then
  the pendulous axis) on the table axis: w_y (w_z) = 0.05 sin W t at 1.3 (0.7) Hz with a_x =
  g cos(theta), theta within +-6 mrad.
  With inputs varying in time the counted angle itself is fitted, on the regressors
  integrated along the dwell (fit_integrated).
- *quadratic rates* (Delta_yy, Delta_zz, Delta_yz): the input axis horizontal on the
  vertical table (a_x = 0, the rate and 1 g in the y-z plane), the gimbal set at 8 angles,
  8 rate directions, each dwell two whole table turns at 1 rad/s: identify's 0.15 rad/s
  moves the gimbal by 0.3 count in 10 s (docs/lab-rate-table.md).
"""
import math
import os
import time

import numpy as np

from .. import error_model as em
from .. import identify
from ..errors import UserError
from . import plan as plans
from .fit import fit_counted_angle

PROCEDURE = "rate-table"
G = 9.80665
EARTH_RATE = 7.292115e-05
ARCSEC = math.pi / 180 / 3600
HARMONICS_ANGLE = 6       # of the angle, in each dwell's count fit
ALPHA = np.linspace(0.0, 2 * np.pi, 361)[:-1]
BASIS = identify.harmonic_basis(ALPHA)


# --- the experiments' positions ------------------------------------------------------------
def positions(name, fx):
    """[(mount, axis, table rate)] of an experiment: mount a (yaw, pitch) of the case on the
    table, axis "vertical" or "east", the table rate [rad/s]."""
    if name == "scale factor":
        out = [((90.0, 0.0), "vertical", w) for w in fx["scale_rates"]]
        out += [((-90.0, 0.0), "vertical", w) for w in fx["scale_rates"]]
        # on the horizontal axis both ways round: the axis's level error puts +-g tilt on
        # the input axis, which then cancels in the mean (odd in the mounting)
        out += [((yaw, 0.0), "east", w) for yaw in (90.0, -90.0) for w in fx["scale_rates"]
                if w != 0.0]
        return out
    if name == "input-axis rate cross terms":
        tilt = math.degrees(math.atan(fx["cross_ratio"]))
        w = fx["cross_rate"] * math.hypot(1.0, fx["cross_ratio"])
        out = []
        for s in (1.0, -1.0):
            out += [((90.0 - s * tilt, 0.0), "vertical", d * w) for d in (1.0, -1.0)]
            out += [((90.0, s * tilt), "vertical", d * w) for d in (1.0, -1.0)]
        return out
    raise KeyError(name)


def case_direction(mount):
    """The table axis in case components for the case mounted at (yaw, pitch) [deg]: u =
    M^T y_H, M = R_z(yaw) R_y(pitch) (docs/basemotion.md)."""
    from .. import fixtures
    M = fixtures.mounting(dict(mount_yaw=math.radians(mount[0]),
                               mount_pitch=math.radians(mount[1]), mount_roll=0.0))
    return M.T @ np.array([0.0, 1.0, 0.0])


def lab_inputs(fx, mount, axis, rate):
    """The case-frame inputs the lab knows (SI): the nominal geometry, the Earth rate's
    component along the table axis (the rest turns in the case and averages out)."""
    u = case_direction(mount)
    lat = math.radians(fx["latitude_deg"])
    if axis == "vertical":
        a = G * u
        w = (rate + EARTH_RATE * math.sin(lat)) * u
    else:                       # horizontal East: gravity turns about the input axis
        a = np.zeros(3)
        w = rate * u
    return dict(a_x0=a[0], a_y0=a[1], a_z0=a[2], omega_x0=w[0], omega_y0=w[1], omega_z0=w[2])


# The table's rate errors (plan fixture.errors, relative): the true rate, oscillation
# amplitude and frequency are the commanded ones times 1 + e. BaseMotion gets the true ones;
# the lab's kinematics keep the commanded ones (it does not know the errors).
TABLE_ERRORS = {"rate_error": "table_rate", "osc_amplitude_error": "table_osc_amplitude",
                "osc_frequency_error": "table_osc_frequency"}


def true_table(base, errors):
    """BaseMotion's parameters of the true table: base (the commanded one) with each rate
    error applied; the start angle stays the commanded one."""
    out = dict(base)
    for key, name in TABLE_ERRORS.items():
        if name in out:
            out[name] = out[name] * (1.0 + errors[key])
    return out


def base_values(fx, mount, axis, rate, ramp_time=None):
    """BaseMotion's rate table (profile 6) about the vertical or the East axis, with the
    plan's axis tilts; mount (yaw, pitch[, roll]) in degrees; ramp_time the plan's unless
    given."""
    values = dict(profile=6, latitude=math.radians(fx["latitude_deg"]),
                  axis_heading=0.0 if axis == "vertical" else math.pi / 2,
                  axis_elevation=math.pi / 2 if axis == "vertical" else 0.0,
                  axis_tilt_x=fx["axis_tilt_arcsec"]["x"] * ARCSEC,
                  axis_tilt_z=fx["axis_tilt_arcsec"]["z"] * ARCSEC,
                  mount_yaw=math.radians(mount[0]), mount_pitch=math.radians(mount[1]),
                  table_rate=rate,
                  table_ramp_time=fx["ramp_time"] if ramp_time is None else ramp_time)
    if len(mount) > 2:
        values["mount_roll"] = math.radians(mount[2])
    return values


# --- one dwell ------------------------------------------------------------------------------
def harmonics_from_counts(t, counts, counts_per_rev):
    """The harmonic vector of alpha_dot(alpha) (identify.HARMONICS, over a uniform alpha grid)
    from a dwell's counts, and the 1 sigma of each entry (from the count fit's scatter)."""
    c = counts - counts[0]
    if abs(c[-1]) < counts_per_rev:
        raise UserError(f"a dwell of {t[-1] - t[0]:.3g} s holds no whole gimbal revolution: "
                        "raise fixture.dwell")
    # the counter counts from alpha = 0 (alpha_start): the counted angle is alpha itself,
    # whose phase the harmonics need
    tt, angle = t - t[0], counts * (2 * math.pi / counts_per_rev)
    theta, cov, X = fit_counted_angle(tt, angle, HARMONICS_ANGLE)

    def vector(th):
        f = np.zeros_like(ALPHA)
        for k in range(1, HARMONICS_ANGLE + 1):
            f += k * (th[2 * k] * np.sin(k * ALPHA) - th[2 * k + 1] * np.cos(k * ALPHA))
        rate = th[1] / (1.0 + f)
        return np.linalg.lstsq(BASIS, rate, rcond=None)[0]

    h = vector(theta)
    # sigma (and the error budget's shifts) by linear propagation (the map is smooth;
    # differences of 1e-3 sigma)
    J = np.empty((len(h), len(theta)))
    sd = np.sqrt(np.diag(cov))
    for j in range(len(theta)):
        step = np.zeros_like(theta)
        step[j] = 1e-3 * sd[j] if sd[j] > 0 else 1e-12
        J[:, j] = (vector(theta + step) - h) / step[j]
    # the reading's change per change of the counted angle at each sample: estimate = G y
    return h, np.sqrt(np.diag(J @ cov @ J.T)), J @ np.linalg.pinv(X)


def read_counts(instances, base, piga_values, seed, sim, duration):
    """One run of the pair from rest for `duration` s: PIGA's encoder count read at every
    communication step, as the lab's counter latches it. (times, counts, the run's end)."""
    h = sim["step"]
    times, counts, _ = instances.read(base, dict(piga_values, noise_seed=seed), sim["rtol"],
                                      h, int(math.ceil(duration / h)))
    return times, counts, float(times[-1])


def run_dwell(instances, fx, sim, piga_values, mount, axis, rate, seed, counts_per_rev):
    """One table run (instances: the centrifuge's pair reset between runs): spin-up, settle,
    the dwell read at every step; its harmonic reading and the run's length."""
    hold = fx["ramp_time"] + fx["settle"]
    times, counts, end = read_counts(instances, true_table(base_values(fx, mount, axis, rate),
                                                          fx["errors"]),
                                     piga_values, seed, sim, hold + fx["dwell"])
    keep = times >= hold - 1e-9
    return (harmonics_from_counts(times[keep], counts[keep], counts_per_rev), end,
            times[keep], counts[keep])



# --- the servo loop's dynamic response (docs/lab-rate-table.md, "The gimbal's response") -----
class ServoResponse:
    """The closed servo loop's known response of the gimbal's rate (the instrument's data
    sheet: coefficients.gimbal_rate_responses, never a fit): the inertial rate u = alpha_dot +
    omega_x0 follows its quasi-static value through R(s) (a lead of M12/H = 0.25 ms at low
    frequency, 0.27 to 0.33 ms at the oscillations' 0.7 to 1.3 Hz), and the outer-axis torque
    the servo carries, T_x / H = cos b ((m l / H) aY1 - wY1), leaks into alpha_dot through
    Rx(s) ~ (c / ki) s^2. For the integrated fits both as convolutions of the 5 ms samples
    ((R - 1)/s and Rx/s, the samples linearly interpolated); for a constant rate's harmonics
    R(j k E)."""

    def __init__(self, params, step):
        from .. import coefficients
        r = coefficients.gimbal_rate_responses(params)
        self.inner, self.outer = r["inner"], r["outer"]
        lead_num = np.trim_zeros(np.polysub(self.inner[0], self.inner[1]), "f")   # R - 1
        if abs(lead_num[-1]) > 1e-9 * np.max(np.abs(lead_num)):
            raise ValueError("the inner response is not 1 at s = 0")
        self.step = step
        # the integrated responses (R - 1)/s and Rx/s, strictly proper
        self.kernels = {"inner": self.kernel(lead_num[:-1], self.inner[1], step),
                        "outer": self.kernel(np.trim_zeros(self.outer[0], "f")[:-1],
                                             self.outer[1], step)}
        self.ml_over_H = params["m"] * params["l"] / params["H"]
        self.cos_b = math.cos(em.held_beta(params))

    @staticmethod
    def kernel(num, den, step):
        """The samples' response of num/den (strictly proper, distinct stable poles) to the
        input linearly interpolated between them: the response to a hat of half-width
        `step` at m steps after it, summed over the poles p with residues r (0 at m < 0):
        r (e^{p h} - 1 - p h) / (p^2 h) at m = 0, r e^{p m h} (e^{p h} + e^{-p h} - 2) /
        (p^2 h) after (scipy.signal is not needed, and its import costs seconds)."""
        poles = np.roots(den)
        if np.any(poles.real >= 0):
            raise ValueError("the closed servo loop is not stable")
        residues = np.polyval(num, poles) / np.polyval(np.polyder(den), poles)
        slowest = np.min(-poles.real)
        m = np.arange(int(math.ceil(40.0 / (slowest * step))) + 2)
        ph = poles * step
        h = np.where(m[:, None] == 0, (np.exp(ph) - 1 - ph) / (ph * poles),
                     np.exp(np.outer(m, ph)) * (np.exp(ph) + np.exp(-ph) - 2) / (ph * poles))
        return np.real(h @ residues)

    def integrated(self, key, x):
        """int_t0^t (R - 1 or Rx) x ds along the columns of x (the samples at the step), up
        to a constant (the start angle takes it): x taken as x[0] before t0 (no start
        transient)."""
        h = self.kernels[key]
        x = np.asarray(x, dtype=float)
        x2 = x.reshape(len(x), -1)
        n = 1 << (len(x2) + len(h)).bit_length()      # a fast FFT length
        y = np.fft.irfft(np.fft.rfft(x2, n, axis=0) * np.fft.rfft(h, n)[:, None], n,
                         axis=0)[:len(x2)]
        # the input's steady value before the dwell: sum of the kernel's later taps
        tail = np.cumsum(h[::-1])[::-1]
        later = np.zeros(len(x2))
        k = min(len(x2), len(h) - 1)
        later[:k] = tail[1:k + 1]
        return (y + later[:, None] * x2[0][None, :]).reshape(x.shape)

    def outer_torque(self, x):
        """T_x / H [rad/s] of the lab's kinematics at the counted alpha."""
        ca, sa = np.cos(x["alpha"]), np.sin(x["alpha"])
        aY1 = x["a"][1] * ca + x["a"][2] * sa
        wY1 = x["w"][1] * ca + x["w"][2] * sa
        return self.cos_b * (self.ml_over_H * aY1 - wY1)

    def at(self, key, s):
        num, den = getattr(self, key)
        return np.polyval(num, s) / np.polyval(den, s)

    def harmonic_map(self, rate):
        """The 5 x 5 map from the quasi-static harmonic vector (identify.HARMONICS) of a dwell
        at the gimbal rate `rate` to the one the gimbal shows: harmonic k times R(j k rate),
        a cos + b sin as Re((a - j b) e^{j k alpha})."""
        M = np.eye(len(identify.HARMONICS))
        for k in (1, 2):
            R = self.at("inner", 1j * k * rate)
            M[2 * k - 1:2 * k + 1, 2 * k - 1:2 * k + 1] = [[R.real, R.imag],
                                                           [-R.imag, R.real]]
        return M

    def corrected_reading(self, h, x):
        """The quasi-static harmonic vector of a constant-rate dwell's reading h (its mean
        h[0] the gimbal rate), x the lab's case-frame inputs: the outer-axis leak of T_x / H's
        first harmonic taken off, then the inner response undone. And the map applied."""
        rate = h[0]
        X = self.cos_b * complex(self.ml_over_H * x["a_y0"] - x["omega_y0"],
                                 -(self.ml_over_H * x["a_z0"] - x["omega_z0"]))
        leak = self.at("outer", 1j * rate) * X
        h = np.array(h, dtype=float)
        h[1] -= leak.real
        h[2] -= -leak.imag
        M = np.linalg.inv(self.harmonic_map(rate))
        return M @ h, M


# --- the fit ----------------------------------------------------------------------------------
def regressor_inputs(x, level_sign=0.0):
    """identify's Samples.x layout for one dwell's constant inputs (no angular acceleration
    on a table at its rate), and in the last place the sign of the input axis along a
    horizontal table axis (0 on the vertical one): the axis's unknown level error puts
    level_sign g tilt on the input axis."""
    return np.array([x["a_x0"], x["a_y0"], x["a_z0"], x["omega_x0"], x["omega_y0"],
                     x["omega_z0"], 0.0, 0.0, 0.0, level_sign])


# Each experiment's regressors as (name, alpha-dependent, function of the inputs row);
# identify's, with the a_x w_y, a_x w_z terms that gravity adds on a table.
REGRESSORS = {
    "scale factor": [("K_0", False, lambda v: 1.0), ("K_x", False, lambda v: v[0]),
                     ("K_xx", False, lambda v: v[0] ** 2), ("Delta_x", False, lambda v: v[3]),
                     # nuisance: K_x g tilt of the horizontal axis's level error
                     ("level", False, lambda v: v[9])],
    "input-axis rate cross terms": [
        ("const", False, lambda v: 1.0), ("Delta_x", False, lambda v: v[3]),
        ("Delta_xy", True, lambda v: v[3] * v[4]), ("Delta_xz", True, lambda v: v[3] * v[5]),
        ("delta_y", True, lambda v: v[0] * v[4]), ("delta_z", True, lambda v: v[0] * v[5]),
        ("yy", True, lambda v: v[4] ** 2), ("zz", True, lambda v: v[5] ** 2),
        ("xyy", True, lambda v: v[3] * v[4] ** 2), ("xzz", True, lambda v: v[3] * v[5] ** 2)],
}
COMPARED = {"scale factor": ("K_0", "K_x", "K_xx", "Delta_x"),
            "input-axis rate cross terms": ("Delta_xy", "Delta_xz")}
M_Y2R = {"scale factor": identify.M_Y2R_SCALE_FACTOR, "input-axis rate cross terms": 0.0}


def fit_harmonics(readings, sigmas, rows, regressors, changes=None):
    """Weighted least squares of the dwells' harmonic vectors: a constant term enters the
    first harmonic (the mean) only, an alpha-dependent one each harmonic with its own
    coefficient. {name: (vector of 5 or scalar, its 1 sigma)}, chi2/dof, the residuals, and
    for each of `changes` ({source: the readings' change}) the estimates' shift through the
    same estimator ({source: {name: vector}})."""
    nh = len(identify.HARMONICS)
    columns, labels = [], []
    for name, alpha_dependent, f in regressors:
        values = np.array([f(r) for r in rows])
        for k in (range(nh) if alpha_dependent else (0,)):
            col = np.zeros((len(rows), nh))
            col[:, k] = values
            columns.append(col.ravel())
            labels.append((name, k))
    A = np.column_stack(columns)
    y, sig = np.asarray(readings).ravel(), np.asarray(sigmas).ravel()
    w = 1.0 / sig
    theta, *_ = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)
    cov = np.linalg.pinv((A * w[:, None]).T @ (A * w[:, None]))
    resid = y - A @ theta
    chi2 = float(np.sum((resid * w) ** 2)) / max(1, len(y) - np.linalg.matrix_rank(A))
    cov = cov * max(1.0, chi2)           # widened where the readings scatter more
    out = {}
    for name, alpha_dependent, _ in regressors:
        idx = [i for i, (n, _) in enumerate(labels) if n == name]
        vec, sd = np.zeros(nh), np.zeros(nh)
        for i in idx:
            vec[labels[i][1]] = theta[i]
            sd[labels[i][1]] = math.sqrt(max(cov[i, i], 0.0))
        out[name] = (vec, sd)
    shifts = {source: named_vectors(np.linalg.lstsq(A * w[:, None],
                                                    np.asarray(d).ravel() * w, rcond=None)[0],
                                    labels, regressors)
              for source, d in (changes or {}).items()}
    return out, chi2, resid.reshape(len(rows), nh), shifts


def named_vectors(theta, labels, regressors):
    nh = len(identify.HARMONICS)
    out = {}
    for name, _, _ in regressors:
        vec = np.zeros(nh)
        for i, (n, k) in enumerate(labels):
            if n == name:
                vec[k] = theta[i]
        out[name] = vec
    return out


def run_test(plan):
    from . import cosim
    from .centrifuge import Instances
    check(plan)
    started = time.perf_counter()
    from .. import presets
    inst = plan["instrument"]
    piga_values = dict(presets.fmu_values(inst["preset"]), **inst["set"])
    params = dict(em.params_with(), **{k: v for k, v in inst["set"].items()
                                       if k in em.params_with()})
    if inst["preset"] != "paper":
        raise UserError("instrument.preset: the rate table compares with identify's corrected "
                        "coefficients of the paper's instrument: use \"paper\"")
    cpr = int(piga_values.get("counts_per_rev", 65536))
    fx, sim = plan["fixture"], plan["simulation"]
    instances = Instances(cosim.Pair.get(sim["fmi"]))
    # the servo loop's response, from the instrument's parameters (its data sheet)
    response = (ServoResponse(em.params_with(**{k: v for k, v in piga_values.items()
                                                if k in em.params_with()}), sim["step"])
                if plan["fit"]["servo_response"] else None)
    seed, simulated, rows_out, comparisons = int(plan["seeds"]["noise"]), 0.0, [], []
    try:
        for name in plan["experiments"]:
            if name in OSCILLATING:
                run_one = run_quadratic if name == QUADRATIC else (
                    lambda *a: run_oscillating(instances, name, *a[1:]))
                fitted, dwell_rows, t_sim, seed, shifts = run_one(
                    instances, fx, sim, piga_values, seed, cpr, response)
                simulated += t_sim
                rows_out += dwell_rows
                comparisons += compare(name, fitted, None, params, shifts)
                continue
            readings, sigmas, rows, changes, axes = [], [], [], [], []
            values = dict(piga_values, M_Y2R=M_Y2R[name])
            model = em.params_with(**dict(params, M_Y2R=M_Y2R[name]))
            for mount, axis, rate in positions(name, fx):
                (h, sd, L), t_run, t, counts = run_dwell(instances, fx, sim, values, mount,
                                                         axis, rate, seed, cpr)
                seed += 1
                simulated += t_run
                x = lab_inputs(fx, mount, axis, rate)
                if response is not None:     # the gimbal's response at the harmonics of E
                    h, M = response.corrected_reading(h, x)
                    L = M @ L
                readings.append(h)
                sigmas.append(np.maximum(sd, 1e-12))
                level = math.copysign(1.0, mount[0]) if axis == "east" else 0.0
                rows.append(regressor_inputs(x, level))
                changes.append({k: L @ d for k, d in angle_changes(
                    base_values(fx, mount, axis, rate), t, counts, model, cpr,
                    fx["errors"]).items()})
                axes.append(axis)
                rows_out.append(dict(experiment=name, mount=mount, axis=axis, rate=rate,
                                     harmonics=h.tolist(), sigma=sd.tolist()))
            fitted, chi2, resid, shifts = fit_harmonics(readings, sigmas, rows,
                                                        REGRESSORS[name],
                                                        grouped_changes(changes, axes, fx))
            comparisons += compare(name, fitted, chi2, params, shifts)
            for row, r in zip(rows_out[-len(rows):], resid):
                row["residual"] = r.tolist()
    finally:
        instances.close()
    return dict(procedure=PROCEDURE, preset=inst["preset"], comparisons=comparisons,
                dwells=rows_out, test_time=simulated, wall_time=time.perf_counter() - started,
                plan=plan, error_budget=error_budget(comparisons))


def compare(name, fitted, chi2, params, shifts=None):
    """identify's comparison: the identified harmonic vector against the corrected one,
    relative to the corrected one's norm (the printed one's where the corrected is 0); and
    each budget source's shift of it ({source: {name: vector}}) in the same measure."""
    p = em.params_with(**dict(params, M_Y2R=M_Y2R[name]))
    corrected_at = lambda a: em.paper_named(em.corrected_coefficients(p, a, 0.0), M_Y2R[name])
    out = []
    for coefficient in COMPARED[name]:
        vec, sd = fitted[coefficient]
        corr = identify.analytic_harmonics(corrected_at, coefficient)
        scale = np.linalg.norm(corr)
        if scale == 0.0:    # as identify: a vanishing coefficient against its printed size
            scale = np.linalg.norm(identify.analytic_harmonics(
                lambda a: em.printed_coefficients(p, a, 0.0), coefficient))
        out.append(dict(name=coefficient, experiment=name, identified=vec.tolist(),
                        sigma=sd.tolist(), corrected=corr.tolist(),
                        relative_error=float(np.linalg.norm(vec - corr) / scale),
                        relative_sigma=float(np.linalg.norm(sd) / scale),
                        tolerance=identify.TOLERANCE[coefficient][0], chi2_per_dof=chi2,
                        budget={source: dict(shift=v[coefficient].tolist(),
                                             relative=float(np.linalg.norm(v[coefficient])
                                                            / scale))
                                for source, v in (shifts or {}).items()}))
    return out


# --- the oscillating table (input-axis angular acceleration, cross-axis rate oscillation) --
# The table's rate is A sin(W t) (table_osc_amplitude, table_osc_frequency; docs/basemotion.md)
# about the vertical axis with the input axis up (w_x, dw_x), or about the horizontal East
# axis with the output or the pendulous axis on it and the input axis up (w_y or w_z with a_x
# = g). The inputs now vary in time, so alpha_dot is no function of alpha alone: the counted
# angle itself is fitted as alpha(t) = alpha0 + sum_j c_j int r_j dt, the regressors r_j
# those of identify's experiment built from the lab's nominal kinematics and the counted
# alpha, integrated along the dwell.
OSCILLATING = {
    "input-axis angular acceleration": [
        ("const", False, lambda x: np.ones_like(x["alpha"])),
        ("Delta_x", False, lambda x: x["w"][0]),
        ("dDelta_x", False, lambda x: x["dw"][0])],
    "cross-axis rate oscillation": [
        ("const", False, lambda x: np.ones_like(x["alpha"])),
        # nuisance: the table's tilt theta takes a_x to g cos(theta) (K_x g theta^2 / 2)
        ("K_x", False, lambda x: x["a"][0] - G),
        ("delta_y", True, lambda x: x["a"][0] * x["w"][1]),
        ("delta_z", True, lambda x: x["a"][0] * x["w"][2]),
        ("dDelta_y", True, lambda x: x["dw"][1]),
        ("dDelta_z", True, lambda x: x["dw"][2])],
}
COMPARED.update({"input-axis angular acceleration": ("dDelta_x",),
                 "cross-axis rate oscillation": ("delta_y", "delta_z", "dDelta_y",
                                                 "dDelta_z")})
M_Y2R.update({name: 0.0 for name in OSCILLATING})


def oscillating_positions(name, fx):
    """[(mount (yaw, pitch, roll) [deg], axis, amplitude [rad/s], frequency [Hz])]."""
    osc = fx["oscillation"][name]
    if name == "input-axis angular acceleration":
        return [((90.0, 0.0, 0.0), "vertical", osc["amplitude"], osc["frequency"])]
    if name == "cross-axis rate oscillation":
        # the output axis (y0), then the pendulous axis (z0) on the East axis: x0 up at 0
        return [((0.0, 0.0, 0.0), "east", osc["amplitude"], osc["frequency"][0]),
                ((0.0, 0.0, -90.0), "east", osc["amplitude"], osc["frequency"][1])]
    raise KeyError(name)


def oscillating_base_values(fx, mount, axis, amplitude, frequency):
    # the angle (A / W)(1 - cos W t) centred on 0: gravity's tilt on the input axis is then
    # even in time, at 2 W, apart from the rate's W
    return dict(base_values(fx, mount, axis, 0.0, ramp_time=0.0),
                axis_start=-amplitude / (2 * math.pi * frequency),
                table_osc_amplitude=amplitude, table_osc_frequency=frequency)


def oscillating_lab_inputs(base, t):
    """The case-frame inputs the lab knows at the times t: its nominal table (the commanded
    angle, no axis tilts) and the Earth rate: w = theta' u + C^T W_E, dw = theta'' u -
    theta' u x C^T W_E, a = C^T (0, 0, g) (docs/basemotion.md)."""
    from .. import fixtures
    p = fixtures.parameters(**dict(base, axis_tilt_x=0.0, axis_tilt_z=0.0))
    om = 2 * math.pi * p["table_osc_frequency"]
    A = p["table_osc_amplitude"]
    M = fixtures.mounting(p)
    u = M.T @ np.array([0.0, 1.0, 0.0])
    # the head frame F from the pose at angle 0: C = F R_y(theta) M
    F = fixtures.pose(dict(p, table_rate=0.0, table_osc_amplitude=0.0, axis_start=0.0),
                      0.0)[0] @ M.T
    theta = p["axis_start"] + A / om * (1.0 - np.cos(om * t))
    c, s = np.cos(theta), np.sin(theta)

    def in_case(v_lab):         # C^T v = M^T R_y(theta)^T F^T v, at every time
        v = F.T @ v_lab
        return M.T @ np.array([c * v[0] - s * v[2], np.full_like(c, v[1]), s * v[0] + c * v[2]])

    we = in_case(fixtures.earth_rate(p))
    rate, accel = A * np.sin(om * t), A * om * np.cos(om * t)
    a = in_case(np.array([0.0, 0.0, G]))
    w = rate * u[:, None] + we
    dw = accel * u[:, None] - rate * np.cross(u[:, None], we, axis=0)
    return dict(a=a, w=w, dw=dw)


def run_oscillating_dwell(instances, fx, sim, piga_values, base, seed):
    """One run: settle, then the dwell's times and counts read at every step."""
    times, counts, end = read_counts(instances, true_table(base, fx["errors"]), piga_values,
                                     seed, sim, fx["settle"] + fx["oscillation_dwell"])
    keep = times >= fx["settle"] - 1e-9
    return times[keep], counts[keep], end


def fit_integrated(dwells, regressors, counts_per_rev, changes=None, response=None):
    """Least squares of the counted angles of all dwells on the integrated regressors (an
    alpha-dependent one with a coefficient per harmonic of the counted alpha) and one start
    angle per dwell. With `response` (a ServoResponse) each regressor is the gimbal's known
    response to it, the quasi-static one through R(s), and the counted angle has the known
    parts taken off: (R - 1) omega_x0 (alpha is counted against the case, whose rate has
    no lag) and the outer-axis torque's leak. {name: (vector of 5, its 1 sigma)}, the residual rms [rad], and for
    each of `changes` ({source: [each dwell's angle change]}) the estimates' shift through
    the same estimator ({source: {name: vector}})."""
    from scipy.integrate import cumulative_simpson
    nh = len(identify.HARMONICS)
    blocks, ys = [], []
    for j, (t, counts, x) in enumerate(dwells):
        angle = counts * (2 * math.pi / counts_per_rev)
        x = dict(x, alpha=angle)
        basis = identify.harmonic_basis(angle)
        cols = []
        for name, alpha_dependent, f in regressors:
            r = f(x)
            for k in (range(nh) if alpha_dependent else (0,)):
                cols.append(cumulative_simpson(r * basis[:, k], x=t, initial=0.0))
        cols = np.column_stack(cols)
        if response is not None:
            raw = np.column_stack([f(x) * basis[:, k] for name, alpha_dependent, f in regressors
                                   for k in (range(nh) if alpha_dependent else (0,))])
            cols = cols + response.integrated("inner", raw)
            angle = angle - (response.integrated("inner", x["w"][0])
                             + response.integrated("outer", response.outer_torque(x)))
        starts = np.zeros((len(t), len(dwells)))
        starts[:, j] = 1.0
        blocks.append(np.column_stack([cols, starts]))
        ys.append(angle)
    A, y = np.vstack(blocks), np.concatenate(ys)
    sources = list(changes or {})
    rhs = np.column_stack([y] + [np.concatenate(changes[c]) for c in sources])
    solved, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    theta = solved[:, 0]
    resid = y - A @ theta
    s2 = float(resid @ resid) / max(1, len(y) - A.shape[1])
    cov = np.linalg.pinv(A.T @ A) * s2
    out, i = {}, 0
    for name, alpha_dependent, _ in regressors:
        vec, sd = np.zeros(nh), np.zeros(nh)
        for k in (range(nh) if alpha_dependent else (0,)):
            vec[k], sd[k] = theta[i], math.sqrt(max(cov[i, i], 0.0))
            i += 1
        out[name] = (vec, sd)
    labels = [(name, k) for name, alpha_dependent, _ in regressors
              for k in (range(nh) if alpha_dependent else (0,))]
    shifts = {c: named_vectors(solved[:len(labels), j + 1], labels, regressors)
              for j, c in enumerate(sources)}
    return out, math.sqrt(s2), shifts


def run_oscillating(instances, name, fx, sim, piga_values, seed, cpr, response=None):
    """An oscillating-table experiment: the fitted coefficients, the residual rms [rad],
    the dwells' rows for the report, the simulated time."""
    dwells, rows, simulated, changes, axes = [], [], 0.0, [], []
    model = em.params_with(**{k: v for k, v in piga_values.items() if k in em.params_with()},
                           M_Y2R=M_Y2R[name])
    for mount, axis, amplitude, frequency in oscillating_positions(name, fx):
        base = oscillating_base_values(fx, mount, axis, amplitude, frequency)
        t, counts, t_run = run_oscillating_dwell(instances, fx, sim,
                                                 dict(piga_values, M_Y2R=M_Y2R[name]),
                                                 base, seed)
        seed += 1
        simulated += t_run
        dwells.append((t, counts, oscillating_lab_inputs(base, t)))
        changes.append(angle_changes(base, t, counts, model, cpr, fx["errors"]))
        axes.append(axis)
        rows.append(dict(experiment=name, mount=mount, axis=axis, amplitude=amplitude,
                         frequency=frequency))
    fitted, rms, shifts = fit_integrated(dwells, OSCILLATING[name], cpr,
                                         grouped_changes(changes, axes, fx), response)
    for row in rows:
        row["residual_rms"] = rms
    return fitted, rows, simulated, seed, shifts


# --- quadratic rates: the input axis horizontal on the vertical table ------------------------
# identify's a = 0, w_x = 0 with (w_y, w_z) in {(+-w, 0), (0, +-w), +-(w, w), +-(w, -w)} and the
# gimbal at chosen angles: the table axis (and gravity) in the y-z plane (mount roll 0, -90,
# -45, 45 deg), the gimbal set to alpha_start, each dwell one whole table turn at the held
# rate. The gimbal then hardly moves (a few counts), so only a rate the counts resolve in a
# turn will do. Nuisance: the Earth rate's w_x and dw turning in the case, and the axis
# tilts' unknown g on the input axis, turning with the table (K_x a_x, two tilt components).
QUADRATIC = "quadratic rates"
OSCILLATING[QUADRATIC] = [
    ("const", False, lambda x: np.ones_like(x["alpha"])),
    ("Delta_x", False, lambda x: x["w"][0]),
    # the tilts' g on the input axis, a_x = g tilt, through K_x and through the a_x w_y,
    # a_x w_z terms (delta_y, delta_z: first harmonics of alpha) with the held cross rate;
    # those turn with the table too, and over a turn their angle projects on the rate
    # regressors, even in the rate (docs/lab-rate-table.md, "The axis tilts' g")
    ("tilt_x", False, lambda x: x["tilt"][0] * input_gain(x, 0)),
    ("tilt_z", False, lambda x: x["tilt"][1] * input_gain(x, 0)),
    ("y", True, lambda x: x["w"][1]), ("z", True, lambda x: x["w"][2]),
    # the Earth rate turning in the case is an angular acceleration W u x C^T W_E, 5e-5
    # rad/s2 at 1 rad/s, against which dDelta_y, dDelta_z (0.095 s) give 5e-6 rad/s
    ("dDelta_y", True, lambda x: x["dw"][1]), ("dDelta_z", True, lambda x: x["dw"][2]),
    ("Delta_yy", True, lambda x: x["w"][1] ** 2), ("Delta_zz", True, lambda x: x["w"][2] ** 2),
    ("Delta_yz", True, lambda x: x["w"][1] * x["w"][2])]
COMPARED[QUADRATIC] = ("Delta_yy", "Delta_zz", "Delta_yz")
M_Y2R[QUADRATIC] = 0.0


def input_gain(x, i):
    """The response to a small change of input i (error_model.INPUT_NAMES, 0: a_x) along a
    quadratic dwell relative to its linear coefficient: d alpha_dot / d x_i of the
    quasi-static balance (error_model, x["params"], at the held beta) at the counted alpha
    and the lab's nominal a, w, dw, over the corrected coefficient of x_i. For a_x it is 1 +
    (delta_y w_y + delta_z w_z) / K_x to first order in w (the a_x w^2 terms add to it at 1
    rad/s). The fitted coefficient stays K_x g tilt; the a_x w terms it carries are known
    from the corrected model, not fitted."""
    p, h = x["params"], 1e-3
    beta = em.held_beta(p)
    nominal = np.vstack([x["a"], x["w"], x["dw"]])

    def rate(step):
        v = nominal.copy()
        v[i] = v[i] + step
        return em.quasi_static_alpha_dot(p, tuple(v) + (0.0,), x["alpha"], beta)
    c = em.corrected_coefficients(p, 0.0, beta)[(em.INPUT_NAMES[i],)]
    return (rate(h) - rate(-h)) / (2 * h * c)


def quadratic_positions(fx):
    """[(alpha_start, mount roll [deg], table rate)]."""
    q = fx["quadratic"]
    w = q["rate"]
    # identify's (w, w) and (w, -w) both ways round too: at a rate the counts resolve, the
    # odd third-order terms (k w = 9 % at 1 rad/s) cancel only so
    d = w * math.sqrt(2)
    combos = ((0.0, w), (0.0, -w), (-90.0, w), (-90.0, -w), (-45.0, d), (-45.0, -d),
              (45.0, d), (45.0, -d))
    return [(a0, roll, rate) for a0 in np.linspace(0, 2 * np.pi, q["positions"] + 1)[:-1]
            for roll, rate in combos]


def quadratic_base_values(fx, roll, rate):
    return base_values(fx, (0.0, 0.0, roll), "vertical", rate)


def quadratic_lab_inputs(base, t):
    """At the held rate W (t >= the ramp): theta = W (t - T/2), w = W u + C^T W_E, dw =
    -W u x C^T W_E, a = g u nominally; "tilt": the input-axis components of the head frame's
    x_H and z_H in the case, along which the axis tilts put g."""
    from .. import fixtures
    p = fixtures.parameters(**dict(base, axis_tilt_x=0.0, axis_tilt_z=0.0))
    W, T = p["table_rate"], p["table_ramp_time"]
    M = fixtures.mounting(p)
    u = M.T @ np.array([0.0, 1.0, 0.0])
    F = fixtures.pose(dict(p, table_rate=0.0, axis_start=0.0), 0.0)[0] @ M.T
    theta = p["axis_start"] + W * (t - 0.5 * T)
    c, s = np.cos(theta), np.sin(theta)

    def head_to_case(v):        # M^T R_y(theta)^T v for v in the head frame
        return M.T @ np.array([c * v[0] - s * v[2], np.full_like(c, v[1]), s * v[0] + c * v[2]])

    we = head_to_case(F.T @ fixtures.earth_rate(p))
    w = W * u[:, None] + we
    dw = -W * np.cross(u[:, None], we, axis=0)
    tilt = np.array([head_to_case(np.array([1.0, 0.0, 0.0]))[0],
                     head_to_case(np.array([0.0, 0.0, 1.0]))[0]])
    return dict(a=G * np.repeat(u[:, None], len(t), axis=1), w=w, dw=dw, tilt=tilt)


def run_quadratic(instances, fx, sim, piga_values, seed, cpr, response=None):
    dwells, rows, simulated, changes = [], [], 0.0, []
    turns = fx["quadratic"]["turns"]
    params = em.params_with(**{k: v for k, v in piga_values.items()
                               if k in em.params_with()}, M_Y2R=0.0)
    for a0, roll, rate in quadratic_positions(fx):
        base = quadratic_base_values(fx, roll, rate)
        dwell_fx = dict(fx, settle=fx["ramp_time"] + fx["settle"],
                        oscillation_dwell=turns * 2 * math.pi / abs(rate))
        t, counts, t_run = run_oscillating_dwell(
            instances, dwell_fx, sim, dict(piga_values, M_Y2R=0.0, alpha_start=float(a0)),
            base, seed)
        seed += 1
        simulated += t_run
        dwells.append((t, counts, dict(quadratic_lab_inputs(base, t), params=params)))
        changes.append(angle_changes(base, t, counts, params, cpr, fx["errors"]))
        rows.append(dict(experiment=QUADRATIC, mount=(0.0, 0.0, roll), axis="vertical",
                         rate=rate, alpha_start=float(a0)))
    fitted, rms, shifts = fit_integrated(dwells, OSCILLATING[QUADRATIC], cpr,
                                         grouped_changes(changes, ["vertical"] * len(changes),
                                                         fx), response)
    for row in rows:
        row["residual_rms"] = rms
    return fitted, rows, simulated, seed, shifts


# --- the plan and the command -------------------------------------------------------------------
def check(plan):
    fx, sim = plan["fixture"], plan["simulation"]
    for key in ("dwell", "ramp_time"):
        if not fx[key] > 0:
            raise UserError(f"fixture.{key} = {fx[key]} must be positive")
    for key in TABLE_ERRORS:
        e = fx["errors"][key]
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not abs(e) <= 1e-3:
            raise UserError(f"fixture.errors.{key} = {e} must be a relative error within "
                            "+-1e-3 (the true rate is the commanded one times 1 + e; the "
                            "budget is linear in it)")
    if not 0 < sim["step"] <= 0.05:
        raise UserError(f"simulation.step = {sim['step']} s must be in (0, 0.05]")
    if sim["fmi"] not in ("2.0", "3.0"):
        raise UserError(f"simulation.fmi = {sim['fmi']!r} must be \"2.0\" or \"3.0\"")
    known = list(REGRESSORS) + list(OSCILLATING)
    unknown = [e for e in plan["experiments"] if e not in known]
    if unknown or not plan["experiments"]:
        raise UserError(f"experiments {plan['experiments']}: the rate table runs "
                        f"{', '.join(known)}")
    if any(e in OSCILLATING for e in plan["experiments"]):
        if not fx["oscillation_dwell"] > 0:
            raise UserError(f"fixture.oscillation_dwell = {fx['oscillation_dwell']} must be "
                            "positive")
        if QUADRATIC in plan["experiments"]:
            q = fx["quadratic"]
            if not (q["rate"] > 0 and int(q["positions"]) == q["positions"] >= 5
                    and int(q["turns"]) == q["turns"] >= 1):
                raise UserError(f"fixture.quadratic = {q}: rate must be positive, positions "
                                "at least 5 (the harmonics to 2 alpha) and turns a whole "
                                "number of at least 1 (the axis tilts cancel over turns)")
        for e in (e for e in OSCILLATING if e != QUADRATIC):
            osc = fx["oscillation"][e]
            if not (osc["amplitude"] > 0 and np.all(np.asarray(osc["frequency"]) > 0)):
                raise UserError(f"fixture.oscillation[{e!r}]: amplitude and frequency must "
                                "be positive")


def add_arguments(parser):
    from . import command
    command.add_arguments(parser, PROCEDURE)


def as_json(result):
    """The lab's JSON: one coefficient per harmonic the corrected coefficient has."""
    rows = []
    for c in result["comparisons"]:
        for k, label in enumerate(identify.HARMONICS):
            if abs(c["corrected"][k]) > 1e-9 * max(map(abs, c["corrected"])) or k == 0:
                name = c["name"] if label == "1" else f"{c['name']}[{label}]"
                rows.append(dict(name=name, unit="SI (eq. (6))", estimate=c["identified"][k],
                                 sigma=c["sigma"][k], truth=c["corrected"][k]))
    return dict(procedure=PROCEDURE, preset=result["preset"], coefficients=rows,
                agreement=[{k: c[k] for k in ("name", "experiment", "relative_error",
                                              "relative_sigma", "tolerance")}
                           for c in result["comparisons"]],
                error_budget=result["error_budget"],
                test_time=result["test_time"], wall_time=result["wall_time"],
                plan=result["plan"])


def markdown(result, command):
    lines = ["# Lab: rate table (paper instrument)", "", f"Generated by `{command}`. Method: "
             "docs/lab-rate-table.md. The coefficients of eq. (6) from the encoder counts of "
             "dwells on BaseMotion's rate table (profile 6, axis misaligned), against the "
             "corrected coefficients (error_model), as `piga-fmu identify` compares the "
             "FMU's alpha_dot.", "",
             f"{len(result['dwells'])} dwells, {result['test_time']:.0f} s simulated, "
             f"{result['wall_time']:.1f} s wall.", "",
             "| coefficient | experiment | identified | corrected | relative error | "
             "relative 1 sigma | identify's tolerance |", "|---|---|---|---|---|---|---|"]
    for c in result["comparisons"]:
        lines.append(
            f"| {c['name']} | {c['experiment']} | "
            f"{identify.format_vector(np.array(c['identified']), np.array(c['sigma']))} | "
            f"{identify.format_vector(np.array(c['corrected']))} | {c['relative_error']:.2e} | "
            f"{c['relative_sigma']:.1e} | {c['tolerance']:g} "
            f"{'ok' if c['relative_error'] <= c['tolerance'] else 'EXCEEDS'} |")
    lines += budget_lines(result)
    rms = {r["experiment"]: r["residual_rms"] for r in result["dwells"] if "residual_rms" in r}
    if rms:
        lines += [""] + [f"{name}: the counted angle's residual rms {v:.2g} rad (one count "
                         f"is {2 * math.pi / 65536:.2g} rad)." for name, v in rms.items()]
    return "\n".join(lines) + "\n"


def plot_agreement(result, path):
    """Each coefficient's relative error against the corrected one, its 1 sigma and
    identify's tolerance."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cs = result["comparisons"]
    x = np.arange(len(cs))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.bar(x - 0.2, [c["relative_error"] for c in cs], 0.4, label="|identified - corrected|")
    ax.bar(x + 0.2, [c["relative_sigma"] for c in cs], 0.4, label="1 sigma (counting)")
    ax.plot(x, [c["tolerance"] for c in cs], "k_", ms=18, mew=2,
            label="identify's tolerance (its FMU alpha_dot)")
    ax.set_xticks(x, [c["name"] for c in cs])
    ax.set_yscale("log")
    ax.set_ylabel("relative to the corrected coefficient")
    ax.set_title("rate table from the counts against the corrected coefficients")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_residuals(result, path):
    """Each dwell's residual, harmonic by harmonic, with its 1 sigma."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    # the constant-rate dwells' harmonic readings (an oscillating dwell's residual is the
    # counted angle's, its rms in the dwell's row)
    d = [r for r in result["dwells"] if "residual" in r]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for k, label in enumerate(identify.HARMONICS):
        x = np.arange(len(d)) + 0.12 * (k - 2)
        ax.errorbar(x, [r["residual"][k] * 1e6 for r in d], [r["sigma"][k] * 1e6 for r in d],
                    fmt="o", ms=3, capsize=2, label=label)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xticks(range(len(d)), [f"{r['axis'][0]}{r['mount'][0]:+.0f}/{r['mount'][1]:+.0f} "
                                  f"{r['rate']:+.2f}" for r in d], rotation=90, fontsize=5)
    ax.set_ylabel("reading - fit [urad/s]")
    ax.set_title("residuals per dwell (axis, mount yaw/pitch deg, table rate rad/s)")
    ax.legend(fontsize=6, ncol=5)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args):
    import json
    import shlex
    from . import command, cosim
    from ..errors import check_fmu
    from ..report_files import write_atomically
    plan = command.plan_of(args, PROCEDURE)
    check(plan)
    if plan["instrument"]["preset"] != "paper":
        raise UserError("--preset / instrument.preset: the rate table compares with identify's "
                        "corrected coefficients of the paper's instrument: use \"paper\"")
    if args.write_plan:
        write_atomically(args.write_plan, plans.text(plan))
        print(f"written {args.write_plan}")
        return 0
    if args.monte_carlo:
        raise UserError("--monte-carlo: not available for the rate table (its result is a "
                        "comparison with the corrected coefficients, not a truth with sigmas)")
    for path in cosim.fmu_paths(plan["simulation"]["fmi"]):
        check_fmu(path)
    result = run_test(plan)
    line = getattr(args, "command_line", None) or shlex.join(["piga-fmu", "lab", PROCEDURE])
    for c in result["comparisons"]:
        print(f"{c['name']:9s} {c['experiment']:31s} relative error {c['relative_error']:.2e} "
              f"(1 sigma {c['relative_sigma']:.1e}, identify's tolerance {c['tolerance']:g})")
    if not args.no_report:
        out = args.out or command.default_out(PROCEDURE)
        os.makedirs(out, exist_ok=True)
        report = os.path.join(out, "index.md")
        plot_agreement(result, os.path.join(out, "agreement.png"))
        plot_residuals(result, os.path.join(out, "residuals.png"))
        plot_budget(result, os.path.join(out, "budget.png"))
        write_atomically(report, markdown(result, line) + "\n![agreement](agreement.png)\n"
                         "\n![residuals](residuals.png)\n\n![error budget](budget.png)\n")
        print(f"written {report}")
    if args.json:
        write_atomically(args.json, json.dumps(as_json(result), indent=1) + "\n")
        print(f"written {args.json}")
    return 0


# --- the error budget ---------------------------------------------------------------------------
def table_motion(p, t):
    """The table angle, rate and angular acceleration of BaseMotion's parameters p (the
    commanded ones, or the true ones with a rate error) at the times t (after the ramp): a
    constant rate or the oscillation (A/W)(1 - cos W t)."""
    A = p["table_osc_amplitude"]
    if A != 0.0:
        om = 2 * math.pi * p["table_osc_frequency"]
        return (p["axis_start"] + A / om * (1.0 - np.cos(om * t)), A * np.sin(om * t),
                A * om * np.cos(om * t))
    W, T = p["table_rate"], p["table_ramp_time"]
    return p["axis_start"] + W * (t - 0.5 * T), np.full_like(t, W), np.zeros_like(t)


# a rate error the plan sets to 0 still gets its budget row, at this reference value
REFERENCE_ERROR = 1e-6


def budget_error(errors, key):
    """The relative rate error a budget row is propagated at: the plan's, or the reference
    where the plan has 0 (the row is then the error's sensitivity)."""
    return errors[key] if errors[key] != 0.0 else REFERENCE_ERROR


def source_rates(base, t, alpha, params, errors):
    """Each fixture error source's change of alpha_dot at the times t of a dwell: the
    quasi-static balance of the corrected model (params, at the held beta and the counted
    alpha) at the inputs with the source against those without. The axis tilts at the
    plan's values ("tilt_x", "tilt_z"; the tilt turns the head frame, so gravity and the
    Earth rate reach the case in other directions), the Earth rate ("earth": what a fit
    without it would leave in the data), and the table's rate errors (TABLE_ERRORS, on the
    dwells they act on: the true table's angle, rate and angular acceleration against the
    commanded ones)."""
    from .. import fixtures
    p = fixtures.parameters(**base)
    M = fixtures.mounting(p)
    u = M.T @ np.array([0.0, 1.0, 0.0])
    we_lab, g_lab = fixtures.earth_rate(p), np.array([0.0, 0.0, G])
    beta = em.held_beta(params)
    heads = {}

    def head(tilt_x, tilt_z):               # F^T: the lab to the tilted head frame
        if (tilt_x, tilt_z) not in heads:
            q = dict(p, axis_tilt_x=tilt_x, axis_tilt_z=tilt_z, table_rate=0.0,
                     table_osc_amplitude=0.0, axis_start=0.0)
            heads[tilt_x, tilt_z] = (fixtures.pose(q, 0.0)[0] @ M.T).T
        return heads[tilt_x, tilt_z]

    def alpha_dot(tilt_x, tilt_z, earth=1.0, table=p):
        theta, rate, accel = table_motion(table, t)
        c, s = np.cos(theta), np.sin(theta)

        def in_case(v_lab):                 # C^T v with C = F R_y(theta) M, F tilted
            v = head(tilt_x, tilt_z) @ v_lab
            return M.T @ np.array([c * v[0] - s * v[2], np.full_like(c, v[1]),
                                   s * v[0] + c * v[2]])
        we = earth * in_case(we_lab)
        v = np.vstack([in_case(g_lab), rate * u[:, None] + we,
                       accel * u[:, None] - rate * np.cross(u[:, None], we, axis=0)])
        return em.quasi_static_alpha_dot(params, tuple(v) + (0.0,), alpha, beta)

    nominal = alpha_dot(0.0, 0.0)
    out = {"tilt_x": alpha_dot(p["axis_tilt_x"], 0.0) - nominal,
           "tilt_z": alpha_dot(0.0, p["axis_tilt_z"]) - nominal,
           "earth": nominal - alpha_dot(0.0, 0.0, earth=0.0)}
    oscillating = p["table_osc_amplitude"] != 0.0
    for key, name in TABLE_ERRORS.items():
        if (name == "table_rate") == oscillating or p[name] == 0.0:
            continue                        # not an error of this dwell's motion
        e = budget_error(errors, key)
        out[key] = alpha_dot(0.0, 0.0, table=dict(p, **{name: p[name] * (1.0 + e)})) - nominal
    return out


def angle_changes(base, t, counts, params, cpr, errors):
    """source_rates integrated along the dwell: the counted angle's change [rad]."""
    from scipy.integrate import cumulative_simpson
    rates = source_rates(base, t, counts * (2 * math.pi / cpr), params, errors)
    return {k: cumulative_simpson(v, x=t, initial=0.0) for k, v in rates.items()}


TABLE_ERROR_NAMES = {"rate_error": "table rate error",
                     "osc_amplitude_error": "oscillation amplitude error",
                     "osc_frequency_error": "oscillation frequency error"}


def budget_label(source, axis, fx):
    """The budget's row for a source on a dwell about `axis`: on the vertical axis the two
    tilt components, on the horizontal East axis its heading (about x_H, up) and its level
    (about z_H) error; a table rate error on either axis."""
    if source == "earth":
        return "Earth rate if not modelled"
    if source in TABLE_ERRORS:
        value = fx["errors"][source]
        if value == 0.0:
            return (f"{TABLE_ERROR_NAMES[source]} {REFERENCE_ERROR:g} (relative; the plan "
                    "has 0)")
        return f"{TABLE_ERROR_NAMES[source]} {value:g} (relative)"
    component = source[-1]
    value = fx["axis_tilt_arcsec"][component]
    if axis == "vertical":
        return f"vertical axis tilt {component} {value:g} arcsec"
    return (f"East axis {'heading' if component == 'x' else 'level'} error (tilt "
            f"{component}) {value:g} arcsec")


def grouped_changes(changes, axes, fx):
    """{budget row: [each dwell's change]}: a dwell about another axis has none of it."""
    rows = {}
    for j, (ch, axis) in enumerate(zip(changes, axes)):
        for source, d in ch.items():
            label = budget_label(source, axis, fx)
            rows.setdefault(label, [None] * len(changes))[j] = d
    return {label: [np.zeros_like(changes[j]["earth"]) if d is None else d
                    for j, d in enumerate(ds)] for label, ds in rows.items()}


def error_budget(comparisons):
    """{source: {coefficient: shift relative to the corrected coefficient}} (identify's
    measure, the norm of the harmonic vector's shift), with the counting's 1 sigma as the
    random row; JSON-ready."""
    budget = {}
    for c in comparisons:
        for source, b in c["budget"].items():
            budget.setdefault(source, {})[c["name"]] = b["relative"]
    budget["encoder counting (random, 1 sigma)"] = {c["name"]: c["relative_sigma"]
                                                    for c in comparisons}
    return budget


def budget_lines(result):
    """The error budget as a Markdown table: a row per source, a column per coefficient."""
    budget = result["error_budget"]
    names = [c["name"] for c in result["comparisons"]]
    lines = ["", "Error budget: each fixture error source's shift of each coefficient through "
             "its fit's estimator (the corrected model's alpha_dot with and without the "
             "source, along every dwell), relative to the corrected coefficient; the counting "
             "row is the fit's 1 sigma. The table's rate errors are relative.", "",
             "| source | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for source, row in budget.items():
        lines.append(f"| {source} | " + " | ".join(
            f"{row[n]:.1e}" if n in row else "" for n in names) + " |")
    return lines


def plot_budget(result, path):
    """Which source limits which coefficient: each source's relative shift per coefficient."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    budget = result["error_budget"]
    names = [c["name"] for c in result["comparisons"]]
    x = np.arange(len(names))
    width = 0.8 / len(budget)
    fig, ax = plt.subplots(figsize=(8, 4.8))
    for j, (source, row) in enumerate(budget.items()):
        ax.bar(x - 0.4 + (j + 0.5) * width, [max(row.get(n, 0.0), 1e-14) for n in names],
               width, label=source)
    ax.set_xticks(x, names, rotation=45, fontsize=7)
    ax.set_yscale("log")
    ax.set_ylim(1e-10, 1e-1)
    ax.set_ylabel("shift relative to the corrected coefficient")
    ax.set_title("rate table: error budget per source")
    # below the axes: nine sources would hide the bars
    ax.legend(fontsize=6, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.22))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
