"""The model-equation coefficients of a parameter set: the truth a simulated lab compares its
fitted K0, K1, K2, ... against (docs/error-model.md, "Error sources and the model-equation
coefficients").

    piga-fmu coefficients [--preset NAME] [--json FILE]

The quantity is E, the outer gimbal's rate relative to the case (alpha_dot, what the encoder
counts), averaged over whole revolutions and whole spin-motor hunting periods, servo on, for
a constant case-frame specific force a (in g0 = 9.80665 m/s2) and case rate w (rad/s). Case
axes i, o, p = x_c, y_c, z_c. The model equation is

    E = K0 + K1 (a_i + delta_o a_p - delta_p a_o) + K2 a_i^2 + K3 a_i^3
        + Kioo a_i a_o^2 + Kipp a_i a_p^2 + Koo a_o^2 + Kpp a_p^2
        + Kio a_i a_o + Kip a_i a_p + Kpo a_p a_o
        + Kw_i w_i + Kw_o w_o + Kw_p w_p + sum Kw_jk w_j w_k + sum Kaw_jk a_j w_k.

How the truth is computed: from the parameters, never from an FMU run.
- The quasi-static balance of error_model.py is solved exactly (its root) at every outer-gimbal
  angle alpha and every hunting phase of H(t): the servo holds beta = -pickoff_bias with
  integral action (so friction, the torque-motor scale error and M_X1R change nothing
  statically), compliance's torque is in it, the inputs are rotated exactly by the
  misalignment. The root is averaged by the trapezoidal rule over both angles (exact for the
  trigonometric polynomials the coefficients are, to rounding).
- To it adds the one dynamic term that survives the revolution average: the servo's lag behind
  the outer-axis torque of a cross-axis input, which turns with the gimbal
  (`servo_lag_rectification`, from the linear closed loop of servo_design). It makes Kioo, Kipp
  and the servo's part of Koo, Kpp.
- Each coefficient is the Taylor coefficient of that average at zero input, taken by Cauchy's
  integral on a circle in the complex plane of the input (again the trapezoidal rule, exact to
  rounding for a function analytic well beyond the circle): no finite-difference step and no
  fit. error_model.model_equation_formulas gives the same coefficients in closed form;
  tests/test_coefficients.py checks the two against each other and both against FMU runs.
Outside the model: spin-motor hunting fast enough that the servo lags H(t). For the paper's
servo with eps = 0.3 it adds, relative to K1, 3e-7 at 0.5 Hz, 5e-6 at 1 Hz, 7e-5 at 2 Hz and
1.5e-3 at 5 Hz (it goes as eps^2).

Which mean: the time mean of alpha_dot over a revolution is the harmonic mean over alpha,
2 pi / integral(d alpha / alpha_dot), not the arithmetic one. They are equal wherever
alpha_dot does not depend on alpha (any input along x0, any rate about it). Otherwise the
time mean is the polynomial plus a rectification -<d^2>/E + ..., with d the part of alpha_dot
that varies with alpha: not a polynomial of the inputs (it goes as a_p^2 / a_i, or 1/K0 near
a_i = 0). The coefficients are those of the arithmetic mean, the model equation's polynomial;
`revolution_mean_rate` gives the exact time mean of one condition for a lab to compare against.
"""
import json
import math

import numpy as np

from . import error_model as em
from .errors import UserError

G0 = em.G0
VARIABLES = ("a_i", "a_o", "a_p", "w_i", "w_o", "w_p")
# Quadrature sizes: alpha (harmonics up to 2n in the order-n coefficient), Cauchy circle; the
# hunting phase's in hunting_points.
N_ALPHA, N_CIRCLE = 64, 32
# Circle radii, in g0 and rad/s: far inside the balance's radius of convergence (the root's
# branch point, tens of g and over 10 rad/s for the paper's weak rotor), large enough that
# rounding stays far below K3.
RADIUS = {"a": 2.0, "w": 1.0}

DEFINITION = (
    "E = mean over whole revolutions of the outer gimbal and whole spin-motor hunting periods "
    "of alpha_dot (outer-gimbal rate relative to the case, rad/s), servo on, constant "
    "case-frame specific force a in units of g0 = 9.80665 m/s2 and case rate w in rad/s; case "
    "axes i, o, p = x, y, z of the case. E = K0 + K1 (a_i + delta_o a_p - delta_p a_o) "
    "+ K2 a_i^2 + K3 a_i^3 + Kioo a_i a_o^2 + Kipp a_i a_p^2 + Koo a_o^2 + Kpp a_p^2 "
    "+ Kio a_i a_o + Kip a_i a_p + Kpo a_p a_o + Kw_j w_j + Kw_jk w_j w_k + Kaw_jk a_j w_k "
    "(j, k in i, o, p). Each coefficient is the Taylor coefficient at zero input of the "
    "quasi-static model averaged over the outer-gimbal angle and the hunting phase, plus the "
    "servo lag's rectification of cross-axis inputs (piga_fmu.coefficients; the exact time "
    "mean of one condition is coefficients.revolution_mean_rate)")

# name, unit, one-line source (b = the held beta = -pickoff_bias, <.> the hunting mean,
# A = ((I_Z2 - I_X2) sin 2b - 2 J_X2Z2 cos 2b)/2, Gamma = C_is cos 2b + (C_ss - C_ii) sin 2b/2)
COEFFICIENTS = [
    ("K0", "rad/s", "-M_Y2R / (H cos b) <H/H(t)>"),
    ("K1", "rad/s/g", "m l g0 / H <H/H(t)>, times cos(mis_o) cos(mis_p)"),
    ("delta_o", "rad", "tan(misalignment_o) / cos(misalignment_p)"),
    ("delta_p", "rad", "tan(misalignment_p)"),
    ("K2", "rad/s/g^2", "-A (m l)^2 g0^2 / (H^3 cos b) <(H/H(t))^3> - m^2 Gamma g0^2 / (H cos b)"),
    ("K3", "rad/s/g^3", "2 A^2 (m l)^3 g0^3 / H^5 + 2 A m^3 l Gamma g0^3 / H^3 (b = 0)"),
    ("Kioo", "rad/s/g^3", "servo lag: -K1^2 m l g0 cos b / (2 (1 + eps_tm) servo_ki)"),
    ("Kipp", "rad/s/g^3", "as Kioo (the revolution averages o and p alike)"),
    ("Koo", "rad/s/g^2", "m^2 Gamma g0^2 / (2 H) - A (m l sin b)^2 g0^2 / (2 H^3) + servo lag"),
    ("Kpp", "rad/s/g^2", "as Koo (the revolution averages o and p alike)"),
    ("Kio", "rad/s/g^2", "misalignment: 2 delta_p (Koo - K2)"),
    ("Kip", "rad/s/g^2", "misalignment: 2 delta_o (K2 - Kpp)"),
    ("Kpo", "rad/s/g^2", "misalignment: products of both angles"),
    ("Kw_i", "1", "-1: the encoder reads alpha, the gyro holds alpha_dot + w_x0"),
    ("Kw_o", "1", "misalignment: +delta_p"),
    ("Kw_p", "1", "misalignment: -delta_o"),
    ("Kw_ii", "s/rad", "0 without misalignment"),
    ("Kw_oo", "s/rad", "(A cos 2b / cos^3 b - (G2 - I_Y2) sin b / cos^2 b) / (2 H)"),
    ("Kw_pp", "s/rad", "as Kw_oo"),
    ("Kw_io", "s/rad", "misalignment"),
    ("Kw_ip", "s/rad", "misalignment"),
    ("Kw_op", "s/rad", "misalignment"),
] + [(f"Kaw_{j}{k}", "1/g",
      {"oo": "(A m l sin^2 b / cos^3 b + (G2 - I_Y2) m l sin b / (2 cos^2 b)) g0 / H^2",
       "pp": "as Kaw_oo", "op": "-K2(b) m l sin b g0 / (H^2 cos^2 b)",
       "po": "+K2(b) m l sin b g0 / (H^2 cos^2 b)"}.get(j + k, "misalignment"))
     for j in "iop" for k in "iop"]
UNITS = {name: unit for name, unit, _ in COEFFICIENTS}


# --- the averaged model ----------------------------------------------------------------------
SERVO = ("servo_kp", "servo_ki", "servo_kd", "servo_tau", "c_Y2")


def with_servo(p):
    """p with a servo: the truth is defined servo on, with integral action. A parameter set
    without one (the reference model's PARAMS_DEFAULT, servo off, gains 0) gets the FMU's
    default servo (modelDescription.xml), which is what PIGA.fmu runs it with."""
    if p.get("servo_ki", 0.0) > 0.0:
        return p
    from .servo_design import default_parameters
    defaults = default_parameters()
    return dict(p, **{name: defaults[name] for name in SERVO}, servo_on=True)


def instrument_parameters(preset):
    """A preset's full parameter set as PIGA.fmu runs it: the reference model's parameter
    names, the model description's start values, the preset's values."""
    from . import presets
    from .reference_model import PARAMS_DEFAULT
    from .servo_design import preset_parameters
    return dict(PARAMS_DEFAULT, **preset_parameters(preset), servo_on=True)


def _base_inputs(p, a_case_g, w_case):
    """Frame-0 specific force (m/s2) and rate of case inputs, rotated by the misalignment."""
    R = em.case_to_base(p)
    a = [sum(R[k, j] * a_case_g[j] for j in range(3)) * G0 for k in range(3)]
    w = [sum(R[k, j] * w_case[j] for j in range(3)) for k in range(3)]
    return a, w


def hunting_points(eps):
    """Trapezoidal points over a hunting period: its error falls as exp(-acosh(1/eps) N) (the
    singularity of 1/H(t) at sin = -1/eps), so 40 / acosh(1/eps) of them reach 1e-17; a power
    of two, 8 at least, 1 without hunting."""
    if eps == 0.0:
        return 1
    return max(8, 2 ** math.ceil(math.log2(40.0 / math.acosh(1.0 / abs(eps)))))


def _rate_grid(p, a, w):
    """alpha_dot of the quasi-static root on the grid (..., alpha, hunting phase) for frame-0
    inputs a (m/s2) and w (rad/s), arrays broadcasting against that grid's leading axes."""
    alpha = 2 * np.pi * np.arange(N_ALPHA)[:, None] / N_ALPHA
    eps = p.get("H_hunting", 0.0)
    n = hunting_points(eps)
    theta = 2 * np.pi * np.arange(n) / n
    q = dict(p, H=p["H"] * (1.0 + eps * np.sin(theta)))  # H(t) over a hunting period
    expand = lambda v: np.asarray(v)[..., None, None]
    x = tuple(expand(v) for v in a + w) + (0.0, 0.0, 0.0, p["M_Y2R"])
    return em.quasi_static_alpha_dot(q, x, alpha, em.held_beta(p))


def disturbance_to_beta(p, s):
    """Phi(s) = beta / T_d of the closed servo loop for a torque T_d on the outer axis:
    G / (1 + (1 + eps_tm) K G), with G and K of servo_design (linearised at beta = 0)."""
    from .servo_design import loop_polynomials
    G_num, G_den, K_num, K_den = loop_polynomials(with_servo(p))
    return (np.polyval(G_num, s) * np.polyval(K_den, s)
            / (np.polyval(G_den, s) * np.polyval(K_den, s)
               + np.polyval(K_num, s) * np.polyval(G_num, s)))


def servo_lag_rectification(p, a, w, rate):
    """The mean rate the servo's lag adds (frame-0 inputs a in m/s2, w in rad/s; `rate` the
    gimbal's mean rate). A cross-axis specific force or rate makes the outer-axis torque
    T_d = cos b (m l aY1 - H wY1), turning with the gimbal at `rate`; the servo carries it
    with beta lagging by Phi(j rate) T_d, and that beta tilts the inner-axis balance by
    cos b (-m l aZ1 + H wZ1) beta / D, whose mean over a revolution is
    -cos b |m l a_perp - H w_perp|^2 Im Phi(j rate) / (2 H); Im Phi(j w) = w / ((1 + eps_tm)
    servo_ki) + O(w^3). Written analytically in the inputs (squares, not moduli), so that the
    Cauchy integral takes its Taylor coefficients too."""
    ml, H, cb = p["m"] * p["l"], p["H"], np.cos(em.held_beta(p))
    vy, vz = ml * a[1] - H * w[1], ml * a[2] - H * w[2]
    im_phi = (disturbance_to_beta(p, 1j * rate) - disturbance_to_beta(p, -1j * rate)) / 2j
    return -cb * (vy * vy + vz * vz) * im_phi / (2 * H)


def averaged_rate(p, a_case_g=(0.0, 0.0, 0.0), w_case=(0.0, 0.0, 0.0), servo_lag=True):
    """The model equation's function: the quasi-static rate's arithmetic mean over alpha and
    the hunting phase, plus the servo lag's rectification (inputs may be arrays, complex
    too). Its Taylor coefficients are the model equation's."""
    a, w = _base_inputs(p, a_case_g, w_case)
    mean = _rate_grid(p, a, w).mean(axis=(-2, -1))
    total = mean + servo_lag_rectification(p, a, w, mean) if servo_lag else mean
    return total if np.iscomplexobj(mean) else np.real(total)


def revolution_mean_rate(p, a_case_g=(0.0, 0.0, 0.0), w_case=(0.0, 0.0, 0.0), servo_lag=True):
    """E of one condition exactly as a lab measures it: revolutions over time. At each alpha
    the rate is averaged over the hunting phase (hunting taken much faster than a revolution;
    exact whatever its speed where alpha_dot depends on alpha and H(t) as N(alpha)/H(t)), then
    the time per revolution is integral(d alpha / alpha_dot); the servo lag's rectification
    added. Real inputs; raises ValueError where alpha_dot changes sign on the circle (the
    gimbal stops there). servo_lag False: the quasi-static part alone."""
    a, w = _base_inputs(p, a_case_g, w_case)
    rate = _rate_grid(p, a, w).mean(axis=-1)
    if not (np.all(rate > 0) or np.all(rate < 0)):
        raise ValueError("alpha_dot changes sign over the revolution: the gimbal stalls")
    mean = 1.0 / np.mean(1.0 / rate, axis=-1)
    if not servo_lag:
        return mean
    return mean + np.real(servo_lag_rectification(with_servo(p), a, w, mean))


def _series(p, direction, radius, orders, servo_lag=True):
    """Taylor coefficients c_n (n in orders) of t -> averaged_rate at t * direction (a six-
    vector a_i, a_o, a_p in g0, w_i, w_o, w_p in rad/s), by Cauchy's integral on |t| = radius,
    each with its rounding bound (16 ulp of the largest value on the circle, over radius^n)."""
    t = radius * np.exp(2j * np.pi * np.arange(N_CIRCLE) / N_CIRCLE)
    d = np.asarray(direction, float)
    values = averaged_rate(p, [t * d[k] for k in range(3)], [t * d[k] for k in range(3, 6)],
                           servo_lag)
    rounding = 16 * np.finfo(float).eps * np.max(np.abs(values))
    return {n: (float(np.real(np.mean(values * t ** -n))), rounding / radius ** n)
            for n in orders}


def _significant(value, rounding):
    """0 where the value is below its rounding (a coefficient zero by symmetry)."""
    return 0.0 if abs(value) <= rounding else value


def taylor_coefficients(p, servo_lag=True):
    """Every coefficient of the model equation, by exact evaluation of the averaged model:
    {name: value} in the units of UNITS. K0 is the average at zero input itself. servo_lag
    False leaves the servo lag's rectification out (the quasi-static part alone)."""
    unit = np.eye(6)
    radius = lambda v: min(RADIUS[VARIABLES[k][0]] for k in np.flatnonzero(v))
    p = with_servo(p)
    single = {k: _series(p, unit[k], radius(unit[k]), (1, 2, 3), servo_lag) for k in range(6)}
    second = {(k, k): _significant(*single[k][2]) for k in range(6)}
    for k in range(6):
        for j in range(k + 1, 6):
            v = unit[k] + unit[j]
            pair, rounding = _series(p, v, radius(v), (2,), servo_lag)[2]
            second[(k, j)] = _significant(pair - single[k][2][0] - single[j][2][0],
                                          rounding + single[k][2][1] + single[j][2][1])
    c1 = [_significant(*single[k][1]) for k in range(6)]
    names = {"K0": float(averaged_rate(p, servo_lag=servo_lag)), "K1": c1[0],
             "delta_o": c1[2] / c1[0], "delta_p": 0.0 - c1[1] / c1[0], "K2": second[(0, 0)],
             "K3": _significant(*single[0][3]),
             "Koo": second[(1, 1)], "Kpp": second[(2, 2)], "Kio": second[(0, 1)],
             "Kip": second[(0, 2)], "Kpo": second[(1, 2)]}
    # a_i a_j^2 from the third order along e_i + e_j and e_i - e_j (their mean: K3 + K_ijj)
    for j, axis in ((1, "o"), (2, "p")):
        both = [_series(p, unit[0] + sign * unit[j], RADIUS["a"], (3,), servo_lag)[3]
                for sign in (1, -1)]
        names[f"Ki{axis}{axis}"] = _significant(
            0.5 * (both[0][0] + both[1][0]) - single[0][3][0],
            0.5 * (both[0][1] + both[1][1]) + single[0][3][1])
    for k, axis in enumerate("iop"):
        names[f"Kw_{axis}"] = c1[3 + k]
        for j in range(k, 3):
            names[f"Kw_{axis}{'iop'[j]}"] = second[(3 + k, 3 + j)]
        for j in range(3):
            names[f"Kaw_{axis}{'iop'[j]}"] = second[(k, 3 + j)]
    return names


def coefficients(p):
    """The lab's truth for parameter set p: [{"name", "unit", "truth"}, ...] in the order of
    COEFFICIENTS (SI inside; per g0^n for the specific force)."""
    values = taylor_coefficients(p)
    return [dict(name=name, unit=unit, truth=values[name]) for name, unit, _ in COEFFICIENTS]


def document(p, preset):
    """The JSON document of `--json`."""
    return {"coefficients": coefficients(p), "preset": preset, "g0": G0,
            "definition": DEFINITION}


def table(rows, sources=None):
    """The printed table: name, value, unit, source."""
    sources = sources or {name: source for name, _, source in COEFFICIENTS}
    width = max(len(r["name"]) for r in rows)
    return "\n".join(f"{r['name']:<{width}}  {r['truth']:>+14.6e}  {r['unit']:<9}  "
                     f"{sources.get(r['name'], '')}" for r in rows)


# --- command line -------------------------------------------------------------------------
def add_arguments(parser):
    from . import presets
    presets.add_argument(parser)
    parser.add_argument("--json", metavar="FILE",
                        help="also write the coefficients as the lab's JSON "
                        '({"coefficients": [{"name", "unit", "truth"}, ...], ...})')


def checked_parameters(p, what):
    """p if the quasi-static model can take it (what the FMU would refuse, refused here)."""
    eps = p.get("H_hunting", 0.0)
    if not abs(eps) < 1.0:
        raise UserError(f"{what}: H_hunting = {eps:g} must be below 1 in magnitude")
    for name in ("H", "m", "l"):
        if not (math.isfinite(p[name]) and p[name] != 0.0):
            raise UserError(f"{what}: {name} = {p[name]:g} must be a non-zero finite number")
    return p


def run(args):
    from .report_files import write_atomically
    p = checked_parameters(instrument_parameters(args.preset), f"preset {args.preset}")
    doc = document(p, args.preset)
    print(f"model-equation coefficients of preset {args.preset} (a in g0 = {G0} m/s2, "
          "w in rad/s; b = held beta = -pickoff_bias)")
    print(table(doc["coefficients"]))
    if args.json:
        write_atomically(args.json, json.dumps(doc, indent=1) + "\n")
        print(f"written {args.json}")
    return 0


def gimbal_rate_responses(p):
    """The closed servo loop's responses of the gimbal's rate, as rational transfer functions
    (numerator, denominator; highest power first) of the linearised gimbals and compensator
    of servo_design (beta = 0), what a lab has from the instrument's data sheet:
    - "inner": u / u_qs, the inertial rate u = alpha_dot + omega_x0 over its quasi-static
      value -T_y / H for a torque T_y on the inner (output) axis. 1 at s = 0; to first order
      1 + (M12 / H) s, a lead of M12 / H (the inertial coupling M12 du/dt the quasi-static
      balance leaves out), then the servo's J_a c s^3 / (H ki) (it accelerates the outer
      gimbal through beta);
    - "outer": alpha_dot / (T_x / H) for a torque T_x on the outer axis, which the servo
      carries but leaks through beta as (c / ki) s^2 at low frequency.
    Common factors s are cancelled."""
    from .servo_design import loop_polynomials
    q = with_servo(p)
    _, _, Kn, Kd = loop_polynomials(q)        # K (1 + eps_tm) = Kn / Kd
    H, M12 = q["H"], -q["J_X2Y2"]
    J_a, I, c = q["J_X1"] + q["I_X2"], q["I_Y2"], q["c_Y2"]
    visc = q.get("friction_viscous", 0.0)    # the outer bearing's viscous friction
    s1 = np.array([1.0, 0.0])
    outer_diag = np.polyadd(np.polymul([M12, H, 0.0], Kd), Kn)     # (M12 s^2 + H s + K) Kd
    inner_diag = np.array([I, c, 0.0])                               # I s^2 + c s
    # det Kd of [[J_a s^2 + visc s, M12 s^2 + H s + K], [M12 s^2 - H s, I s^2 + c s]]
    den = np.polysub(np.polymul(np.polymul([J_a, visc, 0.0], inner_diag), Kd),
                     np.polymul(outer_diag, [M12, -H, 0.0]))
    inner = (H * np.polymul(s1, outer_diag), den)
    outer = (H * np.polymul(s1, np.polymul(inner_diag, Kd)), den)

    def reduced(num, d):
        while abs(num[-1]) == 0.0 and abs(d[-1]) < 1e-12 * np.max(np.abs(d)):
            num, d = num[:-1], d[:-1]
        return num / d[0], d / d[0]
    return {"inner": reduced(*inner), "outer": reduced(*outer)}


def rate_response(p):
    """T(s) = alpha_dot / (its quasi-static value) for an input-axis torque (m l a_i, any
    model-equation term's torque about the output axis) varying in time: the closed servo loop
    of servo_design, linearised at beta = 0. (numerator, denominator), highest power first,
    T(0) = 1. A load that swings the gimbal at a rate W is carried by the gimbal with T(j W):
    the servo must supply the outer gimbal's J_a alpha_ddot, and its lag behind that torque is
    what T - 1 holds (mostly J_a / k_i')."""
    return gimbal_rate_responses(p)["inner"]
