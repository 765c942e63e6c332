"""The PIGA error model of the paper's eq. (6), printed and corrected (docs/error-model.md).

The corrected model comes from the derived inner-axis equation (docs/dynamics.md) with the
servo holding the inner gimbal still (beta_dot = beta_ddot = 0) and the outer gimbal's
inertial rate u = alpha_dot + omega_x0 quasi-steady (du/dt = alpha_ddot + dwx0 neglected; the
paper neglects alpha_ddot instead, which keeps a spurious dDelta_x term). The balance is

    (K1/2) u^2 + (H cos b + B) u - N = 0,
    B  = (G2 - I_Y2) wZ1 + 2 K2 wY1,
    N  = m l (aX1 cos b - aZ1 sin b) - M_Y2R + H sin b wZ1 + I_Y2 d1y + K2 d1z
         + M12 wY1 wZ1 + K2 wx0 wY1 - I_Y2 wx0 wZ1 + (K1/2) wZ1^2,

with the frame-1 components wY1, wZ1 of the base rate, d1y, d1z of its derivative, aX1, aZ1 of
the specific force, and K1, K2, G2, M12 functions of beta. Its root is the quasi-static model
(`quasi_static_alpha_dot`); its Taylor expansion to second order in the inputs gives every
coefficient of eq. (6) exactly (`corrected_coefficients`), including cross terms the printed
eq. (6) does not list. `printed_coefficients` transcribes eqs. (7)-(20) as printed.

Units: SI. Inputs a [m/s2], w [rad/s], dw [rad/s2] are base-frame components.
"""
import numpy as np

from .reference_model import PARAMS_DEFAULT

# The inputs of the expansion, in this order.
INPUT_NAMES = ("a_x", "a_y", "a_z", "w_x", "w_y", "w_z", "dw_x", "dw_y", "dw_z", "M_Y2R")
INPUT_UNITS = ("m/s2",) * 3 + ("rad/s",) * 3 + ("rad/s2",) * 3 + ("N m",)

# The paper's names for the terms of eq. (6), by the monomial they multiply *as derived*.
# Where the printed eq. (6) pairs a coefficient with another monomial the note says so.
PAPER_TERMS = {
    "K_0": ((), ""), "K_x": (("a_x",), ""), "K_y": (("a_y",), ""), "K_z": (("a_z",), ""),
    "K_xx": (("a_x", "a_x"), ""), "K_yy": (("a_y", "a_y"), ""), "K_zz": (("a_z", "a_z"), ""),
    "K_xy": (("a_x", "a_y"), ""), "K_xz": (("a_x", "a_z"), ""), "K_yz": (("a_y", "a_z"), ""),
    "Delta_x": (("w_x",), ""), "Delta_y": (("w_y",), ""), "Delta_z": (("w_z",), ""),
    "Delta_xx": (("w_x", "w_x"), ""), "Delta_yy": (("w_y", "w_y"), ""),
    "Delta_zz": (("w_z", "w_z"), ""), "Delta_xy": (("w_x", "w_y"), ""),
    "Delta_xz": (("w_x", "w_z"), ""), "Delta_yz": (("w_y", "w_z"), ""),
    "dDelta_x": (("dw_x",), ""), "dDelta_y": (("dw_y",), ""), "dDelta_z": (("dw_z",), ""),
    "delta_x": (("a_x", "w_x"), ""),
    "delta_y": (("a_x", "w_y"), "printed eq. (6) pairs delta_y with a_y w_y0; eq. (19) and "
                                "the derivation give the a_x w_y0 term"),
    "delta_z": (("a_x", "w_z"), "printed eq. (6) pairs delta_z with a_z w_z0; eq. (20) and "
                                "the derivation give the a_x w_z0 term"),
}


def beta_functions(p, beta):
    """K1, K2, G2, M12 of the derived equations (docs/dynamics.md)."""
    s2, c2 = np.sin(2 * beta), np.cos(2 * beta)
    sb, cb = np.sin(beta), np.cos(beta)
    K1 = (p["I_Z2"] - p["I_X2"]) * s2 - 2 * p["J_X2Z2"] * c2
    K2 = p["J_X2Y2"] * sb - p["J_Y2Z2"] * cb
    G2 = (p["I_Z2"] - p["I_X2"]) * c2 + 2 * p["J_X2Z2"] * s2
    M12 = -(p["J_X2Y2"] * cb + p["J_Y2Z2"] * sb)
    return K1, K2, G2, M12


def _balance_terms(p, x, alpha, beta):
    """(A, D + B, N1, N2) of the balance A u^2 + (D + B) u - (N1 + N2) = 0 for inputs
    x = (a_x, a_y, a_z, w_x, w_y, w_z, dw_x, dw_y, dw_z, M_Y2R) (arrays broadcast); N1 is
    linear in the inputs, N2 and B u quadratic."""
    ax, ay, az, wx, wy, wz, dx, dy, dz, MR = x
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    K1, K2, G2, M12 = beta_functions(p, beta)
    ml, H, I_Y2 = p["m"] * p["l"], p["H"], p["I_Y2"]
    wY1, wZ1 = wy * ca + wz * sa, -wy * sa + wz * ca
    d1y, d1z = dy * ca + dz * sa, -dy * sa + dz * ca
    aZ1 = -ay * sa + az * ca
    # M12 (alpha_ddot + dwx0) = M12 du/dt: the servo holds the inertial rate u, not alpha_dot,
    # so the input-axis angular acceleration drops out (alpha_ddot = -dwx0 when u is steady)
    N1 = ml * (ax * cb - aZ1 * sb) - MR + H * sb * wZ1 + I_Y2 * d1y + K2 * d1z
    N2 = M12 * wY1 * wZ1 + K2 * wx * wY1 - I_Y2 * wx * wZ1 + 0.5 * K1 * wZ1 ** 2
    B = (G2 - I_Y2) * wZ1 + 2 * K2 * wY1
    return 0.5 * K1, H * cb + B, N1, N2, H * cb, B


def inputs_vector(a=(0, 0, 0), w=(0, 0, 0), dw=(0, 0, 0), M_Y2R=0.0):
    return tuple(a) + tuple(w) + tuple(dw) + (M_Y2R,)


def quasi_static_alpha_dot(p, x, alpha, beta):
    """alpha_dot from the exact root of the quasi-static inner-axis balance."""
    A, DB, N1, N2, _, _ = _balance_terms(p, x, alpha, beta)
    N = N1 + N2
    # the root that tends to N / DB as A -> 0, in a form free of cancellation
    u = 2 * N / (DB + np.sqrt(DB * DB + 4 * A * N))
    return u - x[3]


def second_order_alpha_dot(p, x, alpha, beta):
    """alpha_dot from the second-order expansion u = u1 + u2 of the same balance."""
    A, _, N1, N2, D, B = _balance_terms(p, x, alpha, beta)
    u1 = N1 / D
    u2 = (N2 - A * u1 ** 2 - B * u1) / D
    return u1 + u2 - x[3]


def corrected_coefficients(p, alpha, beta):
    """Every coefficient of the second-order expansion at the operating point (alpha, beta):
    a dict mapping a monomial (tuple of input names, () for the constant) to its value in SI.
    Computed from the exact expansion by polarisation (it is a quadratic polynomial in the
    inputs), so nothing is truncated or transcribed."""
    n = len(INPUT_NAMES)
    f = lambda x: second_order_alpha_dot(p, x, alpha, beta)
    zero = np.zeros(n)
    f0 = f(zero)
    unit = np.eye(n)
    fp, fm = [f(unit[i]) for i in range(n)], [f(-unit[i]) for i in range(n)]
    coeffs = {(): f0}
    for i in range(n):
        coeffs[(INPUT_NAMES[i],)] = (fp[i] - fm[i]) / 2
        coeffs[(INPUT_NAMES[i], INPUT_NAMES[i])] = (fp[i] + fm[i]) / 2 - f0
    for i in range(n):
        for j in range(i + 1, n):
            fij = f(unit[i] + unit[j])
            coeffs[(INPUT_NAMES[i], INPUT_NAMES[j])] = (
                fij - f0 - coeffs[(INPUT_NAMES[i],)] - coeffs[(INPUT_NAMES[j],)]
                - coeffs[(INPUT_NAMES[i],) * 2] - coeffs[(INPUT_NAMES[j],) * 2])
    return coeffs


def paper_named(coeffs, M_Y2R=0.0):
    """The corrected coefficients under the paper's names; K_0 collects the terms of the
    disturbance torque M_Y2R (an input of the expansion) at the given value."""
    named = {name: coeffs[monomial] for name, (monomial, _) in PAPER_TERMS.items()}
    named["K_0"] = (coeffs[()] + coeffs[("M_Y2R",)] * M_Y2R
                    + coeffs[("M_Y2R", "M_Y2R")] * M_Y2R ** 2)
    return named


def printed_coefficients(p, alpha, beta):
    """Eqs. (7)-(20) as printed (small-beta forms where the paper gives only those). The
    paper gives no formula for K_y, K_z, K_yy .. K_yz, Delta_xx and delta_x; they are
    absent here. K_0 is printed as ((2 beta) I_y2'' + M_yR)/(H cos beta), whose first term
    has no recoverable meaning; only the M_yR part is kept."""
    H, ml = p["H"], p["m"] * p["l"]
    I_X2, I_Y2, I_Z2 = p["I_X2"], p["I_Y2"], p["I_Z2"]
    Jxy, Jxz, Jyz = p["J_X2Y2"], p["J_X2Z2"], p["J_Y2Z2"]
    sa, ca, cb, sb = np.sin(alpha), np.cos(alpha), np.cos(beta), np.sin(beta)
    X = (I_Z2 - I_X2) * beta - Jxz
    Y = Jxy + Jyz * beta
    A_yy = np.hypot(X, Y) / H
    phi_yy = np.arctan(Y / X)
    phi_zz = np.arctan(-X / Y)
    Xp = (I_X2 - I_Z2) * beta + Jxz
    A_yz = np.hypot(Y, Xp) / H
    phi_yz = np.arctan(Y / Xp)
    A_dy = np.hypot(Jxy * beta - Jyz, I_Y2) / H
    phi_dy = np.arctan(I_Y2 / (Jyz - Jxy * beta))
    phi_dz = np.arctan(I_Y2 / (Jxy * beta - Jyz))
    return {
        "K_0": p["M_Y2R"] / (H * cb),                                          # (7)
        "K_x": ml / H,                                                         # (8)
        "K_xx": ((I_X2 - I_Z2) * np.sin(2 * beta) + 2 * Jxz * np.cos(2 * beta))
                * ml ** 2 / (2 * H ** 3 * cb),                                 # (9)
        "Delta_x": -1.0,                                                       # (10)
        "Delta_y": -sb * sa / cb,                                              # (11)
        "Delta_z": sb * ca / cb,                                               # (11)
        "Delta_yy": A_yy * sa * np.sin(alpha + phi_yy),                        # (12)
        "Delta_zz": A_yy * ca * np.sin(alpha + phi_zz),                        # (13)
        "Delta_xy": (Jxy * beta - Jyz) * ca / H,                               # (14)
        "Delta_xz": -(Jyz - Jxy * beta) * sa / H,                              # (15)
        "Delta_yz": A_yz * np.sin(2 * alpha + phi_yz),                         # (16)
        "dDelta_x": -(Jxy * cb + Jyz * sb) / (H * cb),                         # (17)
        "dDelta_y": A_dy * np.sin(alpha + phi_dy),                             # (18)
        "dDelta_z": A_dy * np.sin(alpha + phi_dz),                             # (18)
        "delta_y": (-2 * (Jxy * beta - Jyz) * ml / H ** 2 * ca
                    + ((I_Z2 - I_X2) + 4 * Jxz * beta - I_Y2) * ml / H ** 2 * sa),   # (19)
        "delta_z": (-2 * (Jxy * beta - Jyz) * ml / H ** 2 * sa
                    + (I_Y2 - (I_Z2 - I_X2) - 4 * Jxz * beta) * ml / H ** 2 * ca),   # (20)
    }


def predict_from_coefficients(coeffs, x):
    """Evaluate a coefficient dict (monomial -> value) for inputs x (arrays broadcast)."""
    value = dict(zip(INPUT_NAMES, x))
    total = 0.0
    for monomial, c in coeffs.items():
        term = c
        for name in monomial:
            term = term * value[name]
        total = total + term
    return total


def printed_alpha_dot(p, x, alpha, beta):
    """alpha_dot from eq. (6) as printed, with its printed coefficients and pairings."""
    c = printed_coefficients(p, alpha, beta)
    ax, ay, az, wx, wy, wz, dx, dy, dz, _ = x
    return (c["K_0"] + c["K_x"] * ax + c["K_xx"] * ax ** 2
            + c["Delta_x"] * wx + c["Delta_y"] * wy + c["Delta_z"] * wz
            + c["Delta_yy"] * wy ** 2 + c["Delta_zz"] * wz ** 2 + c["Delta_xy"] * wx * wy
            + c["Delta_xz"] * wx * wz + c["Delta_yz"] * wy * wz
            + c["dDelta_x"] * dx + c["dDelta_y"] * dy + c["dDelta_z"] * dz
            + c["delta_y"] * ay * wy + c["delta_z"] * az * wz)


def compensated_specific_force(p, alpha_dot, x, alpha, beta):
    """Invert the quasi-static balance for a_x0, given the measured alpha_dot, the gimbal
    angles and the known base motion (x without a_x, which is ignored): the compensated
    indicated acceleration. Exact where the quasi-static model is."""
    x = list(x)
    x[0] = 0.0
    A, DB, N1, N2, _, _ = _balance_terms(p, tuple(x), alpha, beta)
    u = alpha_dot + x[3]
    ml_cb = p["m"] * p["l"] * np.cos(beta)
    return (A * u * u + DB * u - N1 - N2) / ml_cb


def params_with(**overrides):
    p = dict(PARAMS_DEFAULT)
    p.update(overrides)
    return p
