#!/usr/bin/env python
"""Symbolic derivation of the PIGA equations of motion (outer axis X1 / alpha,
inner axis Y2 / beta) with three independent methods, cross-checked.

Conventions (fixed by the project):
  * frame 0 (base): x0 = input axis; inertial angular velocity omega0 with
    frame-0 components (wx0, wy0, wz0) = prescribed functions of time, their
    derivatives (dwx0, dwy0, dwz0); specific force at the origin O
    f0 = (ax0, ay0, az0)  (= acceleration of O minus gravity).
  * frame 1 = frame 0 rotated by +alpha about x0
        v1x = v0x, v1y = v0y c(a) + v0z s(a), v1z = -v0y s(a) + v0z c(a)
  * frame 2 = frame 1 rotated by +beta about Y1
        v2x = v1x c(b) - v1z s(b), v2y = v1y, v2z = v1x s(b) + v1z c(b)
  * body 1 (outer gimbal): inertia about O in frame 1 (products +int(xy dm))
  * body 2 (inner gimbal + float + rotor equatorial inertia): inertia about O
    in frame 2, mass m with centre of mass at +l e_z2
  * gyrostat: constant rotor angular momentum H e_z2 (rotor axial inertia not
    contained in I_Z2).
  * torques: M_X1 = -M_D + M_X1R about X1 (base -> body 1);
    M_Y2R - c*beta_dot about Y2 (body 1 -> body 2); pendulous torque
    -m (l e_z2) x f on body 2.

Methods
  A  Kane's method (sympy.physics.mechanics).  O is taken as the origin of a
     non-rotating frame N translating with O; the inertial force of that
     frame plus gravity is the force -m f applied at the centre of mass of
     body 2.  The rotor is modelled as a real third body (axial inertia C,
     free spin angle phi, no axial torque), and is eliminated afterwards with
     its first integral C*(omega_Z2 + phi_dot) = H (Routh-type reduction).
  B  Newton-Euler with explicit component algebra: d/dt(h) = (component
     derivative) + omega x h; project d(h1 + h2)/dt on X1 and d(h2)/dt on Y2.
  C  Lagrange with the Routhian  R = T1 + T2 + H*omega_Z2 (free rotor,
     cyclic spin angle, p_phi = H) and generalised forces from virtual work.

Run:  piga-fmu derive-eom   -> writes piga_fmu/derived_eom.md (next to this
module; --out elsewhere) and prints it.
"""
import os
import time

import sympy as sp
from sympy.physics.mechanics import (ReferenceFrame, Point, RigidBody,
                                     KanesMethod, dynamicsymbols, inertia,
                                     inertia_of_point_mass, cross, dot)

t = sp.symbols('t')

# ----------------------------------------------------------------------------
# parameters
# ----------------------------------------------------------------------------
(J_X1, J_Y1, J_Z1, J_X1Y1, J_X1Z1, J_Y1Z1) = sp.symbols(
    'J_X1 J_Y1 J_Z1 J_X1Y1 J_X1Z1 J_Y1Z1', real=True)
(I_X2, I_Y2, I_Z2, J_X2Y2, J_X2Z2, J_Y2Z2) = sp.symbols(
    'I_X2 I_Y2 I_Z2 J_X2Y2 J_X2Z2 J_Y2Z2', real=True)
m, l, H, c, C_r, m1 = sp.symbols('m l H c_Y2 C_r m_1', real=True)
M_D, M_X1R, M_Y2R = sp.symbols('M_D M_X1R M_Y2R', real=True)
PARAMS = [J_X1, J_Y1, J_Z1, J_X1Y1, J_X1Z1, J_Y1Z1, I_X2, I_Y2, I_Z2,
          J_X2Y2, J_X2Z2, J_Y2Z2, m, l, H, c, M_D, M_X1R, M_Y2R]

# prescribed base motion (functions of time)
wx0f, wy0f, wz0f = [sp.Function(n)(t) for n in ('wx0', 'wy0', 'wz0')]
ax0f, ay0f, az0f = [sp.Function(n)(t) for n in ('ax0', 'ay0', 'az0')]

# generalized coordinates / speeds
alpha, beta, phi = dynamicsymbols('alpha beta phi')
u1, u2, u3 = dynamicsymbols('u1 u2 u3')

# plain symbols used for the final (algebraic) form
a, b = sp.symbols('alpha beta', real=True)
ad, bd, add, bdd = sp.symbols('alphadot betadot alphaddot betaddot', real=True)
wx0, wy0, wz0 = sp.symbols('omega_x0 omega_y0 omega_z0', real=True)
dwx0, dwy0, dwz0 = sp.symbols('domega_x0 domega_y0 domega_z0', real=True)
ax0, ay0, az0 = sp.symbols('a_x0 a_y0 a_z0', real=True)


def to_plain(expr):
    """Replace time functions / dynamicsymbols by plain symbols."""
    rep = {}
    for f, s, ds in ((wx0f, wx0, dwx0), (wy0f, wy0, dwy0), (wz0f, wz0, dwz0)):
        rep[f.diff(t)] = ds
    for q, s1, s2 in ((alpha, ad, add), (beta, bd, bdd)):
        rep[q.diff(t, 2)] = s2
        rep[q.diff(t)] = s1
    rep[u1.diff(t)] = add
    rep[u2.diff(t)] = bdd
    rep[u1] = ad
    rep[u2] = bd
    expr = sp.sympify(expr).subs(rep)
    rep2 = {wx0f: wx0, wy0f: wy0, wz0f: wz0, ax0f: ax0, ay0f: ay0,
            az0f: az0, alpha: a, beta: b}
    return expr.subs(rep2)


# ----------------------------------------------------------------------------
# algebraic normalisation / zero test
# ----------------------------------------------------------------------------
sa_, ca_, sb_, cb_ = sp.symbols('s_a c_a s_b c_b')


def to_poly_trig(expr):
    expr = sp.expand(sp.expand_trig(sp.sympify(expr)))
    return sp.expand(expr.subs({sp.sin(a): sa_, sp.cos(a): ca_,
                                sp.sin(b): sb_, sp.cos(b): cb_}))


def is_zero(expr):
    """Exact zero test modulo sin^2+cos^2=1 (polynomial reduction)."""
    p = to_poly_trig(expr)
    if p == 0:
        return True
    _, r = sp.reduced(p, [sa_**2 + ca_**2 - 1, sb_**2 + cb_**2 - 1],
                      sa_, sb_, ca_, cb_)
    return sp.expand(r) == 0


# ============================================================================
# Method A: Kane's method with an explicit free rotor
# ============================================================================
def derive_kane():
    N = ReferenceFrame('N')            # non-rotating, origin O
    B0 = ReferenceFrame('B0')          # base
    B0.set_ang_vel(N, wx0f * B0.x + wy0f * B0.y + wz0f * B0.z)
    B1 = B0.orientnew('B1', 'Axis', [alpha, B0.x])
    B1.set_ang_vel(B0, u1 * B1.x)
    B2 = B1.orientnew('B2', 'Axis', [beta, B1.y])
    B2.set_ang_vel(B1, u2 * B2.y)
    R = B2.orientnew('R', 'Axis', [phi, B2.z])
    R.set_ang_vel(B2, u3 * B2.z)

    O = Point('O')
    O.set_vel(N, 0)
    P = O.locatenew('P', l * B2.z)     # c.o.m. of body 2
    P.v2pt_theory(O, N, B2)

    I1 = inertia(B1, J_X1, J_Y1, J_Z1, -J_X1Y1, -J_Y1Z1, -J_X1Z1)
    I2O = inertia(B2, I_X2, I_Y2, I_Z2, -J_X2Y2, -J_Y2Z2, -J_X2Z2)
    I2c = I2O - inertia_of_point_mass(m, l * B2.z, B2)   # central inertia
    body1 = RigidBody('body1', O, B1, m1, (I1, O))
    body2 = RigidBody('body2', P, B2, m, (I2c, P))
    rotor = RigidBody('rotor', O, R, 0, (inertia(R, 0, 0, C_r), O))

    f_vec = ax0f * B0.x + ay0f * B0.y + az0f * B0.z
    T2 = (M_Y2R - c * u2) * B2.y
    loads = [
        (P, -m * f_vec),                               # gravity + frame force
        (B1, (-M_D + M_X1R) * B1.x),                   # base -> body 1
        (B2, T2), (B1, -T2),                           # body 1 <-> body 2
        # rotor: free about its spin axis (no torque)
    ]
    KM = KanesMethod(N, q_ind=[alpha, beta, phi], u_ind=[u1, u2, u3],
                     kd_eqs=[alpha.diff(t) - u1, beta.diff(t) - u2,
                             phi.diff(t) - u3])
    fr, frstar = KM.kanes_equations([body1, body2, rotor], loads)
    eqs = fr + frstar            # = applied - inertial = 0
    # rotor equation: C (omega_Z2 + u3)' = 0 -> solve for u3'
    u3d = sp.solve(eqs[2], u3.diff(t))[0]
    omega_Z2 = dot(B2.ang_vel_in(N), B2.z)
    res = []
    for i in range(2):
        e = eqs[i].subs(u3.diff(t), u3d)
        e = e.subs(u3, H / C_r - omega_Z2)         # first integral
        e = sp.expand(e).subs(sp.sin(phi)**2, 1 - sp.cos(phi)**2)
        e = sp.expand(e)
        assert not e.has(C_r), 'rotor inertia did not drop out'
        assert not e.has(phi), 'rotor angle did not drop out'
        res.append(to_plain(-e))   # inertial - applied
    return res


# ============================================================================
# Method B: Newton-Euler with explicit components
# ============================================================================
def rot_x(q):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(q), sp.sin(q)],
                      [0, -sp.sin(q), sp.cos(q)]])


def rot_y(q):
    return sp.Matrix([[sp.cos(q), 0, -sp.sin(q)], [0, 1, 0],
                      [sp.sin(q), 0, sp.cos(q)]])


def inertia_matrix(Ix, Iy, Iz, Pxy, Pxz, Pyz):
    return sp.Matrix([[Ix, -Pxy, -Pxz], [-Pxy, Iy, -Pyz], [-Pxz, -Pyz, Iz]])


def kinematics():
    """omega1 (frame-1 comps), omega2 (frame-2 comps), R1 (0->1), R2 (1->2)
    as expressions of alpha(t), beta(t), w0(t)."""
    R1, R2 = rot_x(alpha), rot_y(beta)
    w0 = sp.Matrix([wx0f, wy0f, wz0f])
    w1 = R1 * w0 + sp.Matrix([alpha.diff(t), 0, 0])
    w2 = R2 * w1 + sp.Matrix([0, beta.diff(t), 0])
    return w1, w2, R1, R2


def derive_newton_euler():
    w1, w2, R1, R2 = kinematics()
    J1 = inertia_matrix(J_X1, J_Y1, J_Z1, J_X1Y1, J_X1Z1, J_Y1Z1)
    I2 = inertia_matrix(I_X2, I_Y2, I_Z2, J_X2Y2, J_X2Z2, J_Y2Z2)
    h1 = J1 * w1                                   # frame 1 comps
    h2 = I2 * w2 + sp.Matrix([0, 0, H])            # frame 2 comps
    dh1 = h1.diff(t) + w1.cross(h1)
    dh2 = h2.diff(t) + w2.cross(h2)
    f2 = R2 * R1 * sp.Matrix([ax0f, ay0f, az0f])
    Tpend2 = sp.Matrix([0, 0, l]).cross(-m * f2)   # on body 2, frame 2
    ex1_in2 = R2 * sp.Matrix([1, 0, 0])
    ey2 = sp.Matrix([0, 1, 0])
    outer = dh1[0] + (ex1_in2.T * dh2)[0] - ((-M_D + M_X1R)
                                             + (ex1_in2.T * Tpend2)[0])
    inner = dh2[1] - (M_Y2R - c * beta.diff(t) + Tpend2[1])
    return [to_plain(outer), to_plain(inner)]


# ============================================================================
# Method C: Lagrange / Routhian
# ============================================================================
def derive_lagrange():
    w1, w2, R1, R2 = kinematics()
    J1 = inertia_matrix(J_X1, J_Y1, J_Z1, J_X1Y1, J_X1Z1, J_Y1Z1)
    I2 = inertia_matrix(I_X2, I_Y2, I_Z2, J_X2Y2, J_X2Z2, J_Y2Z2)
    L = (sp.Rational(1, 2) * (w1.T * J1 * w1)[0]
         + sp.Rational(1, 2) * (w2.T * I2 * w2)[0] + H * w2[2])
    # position of the c.o.m. in frame-0 components; force -m f (frame 0)
    rP0 = (R2 * R1).T * sp.Matrix([0, 0, l])
    F0 = -m * sp.Matrix([ax0f, ay0f, az0f])
    Q = [(F0.T * rP0.diff(q))[0] for q in (alpha, beta)]
    Q[0] += -M_D + M_X1R
    Q[1] += M_Y2R - c * beta.diff(t)
    res = []
    for q, Qq in zip((alpha, beta), Q):
        qd = q.diff(t)
        e = L.diff(qd).diff(t) - L.diff(q) - Qq
        res.append(to_plain(e))
    return res


# ============================================================================
# Mass matrix / rhs
# ============================================================================
def mass_matrix_rhs(res):
    qdd = [add, bdd]
    Mm = sp.zeros(2, 2)
    rhs = []
    for i, e in enumerate(res):
        e = sp.expand(e)
        for j, s in enumerate(qdd):
            Mm[i, j] = e.coeff(s)
        r = -(e - Mm[i, 0] * add - Mm[i, 1] * bdd)
        assert sp.expand(r).free_symbols.isdisjoint(qdd)
        rhs.append(sp.expand(r))
    return Mm, rhs


# ----------------------------------------------------------------------------
# "paper notation": frame-1 angular velocity components
#   omega_X1 = wx0 + alphadot, omega_Y1 = wy0 c(a) + wz0 s(a),
#   omega_Z1 = -wy0 s(a) + wz0 c(a);  d/dt = TOTAL time derivatives
#   (d omega_Y1/dt = dwy0 c + dwz0 s + alphadot omega_Z1,
#    d omega_Z1/dt = -dwy0 s + dwz0 c - alphadot omega_Y1,
#    d omega_X1/dt = dwx0 + alphaddot)
#   a_X1 = ax0, a_Y1 = ay0 c + az0 s, a_Z1 = -ay0 s + az0 c
# ----------------------------------------------------------------------------
wX1, wY1, wZ1 = sp.symbols('omega_X1 omega_Y1 omega_Z1', real=True)
dwX1, dwY1, dwZ1 = sp.symbols('omegadot_X1 omegadot_Y1 omegadot_Z1', real=True)
aX1, aY1, aZ1 = sp.symbols('a_X1 a_Y1 a_Z1', real=True)
M_X1 = sp.Symbol('M_X1', real=True)
M_Y2 = sp.Symbol('M_Y2', real=True)


def frame1_subs():
    ca, sa = sp.cos(a), sp.sin(a)
    A = dwY1 - ad * wZ1        # = dwy0 c + dwz0 s
    B = dwZ1 + ad * wY1        # = -dwy0 s + dwz0 c
    return {wx0: wX1 - ad,
            wy0: wY1 * ca - wZ1 * sa, wz0: wY1 * sa + wZ1 * ca,
            dwx0: dwX1 - add,
            dwy0: A * ca - B * sa, dwz0: A * sa + B * ca,
            ax0: aX1, ay0: aY1 * ca - aZ1 * sa, az0: aY1 * sa + aZ1 * ca}


def to_frame1(expr):
    """Rewrite an expression in frame-1 quantities; alpha must drop out."""
    e = to_poly_trig(sp.expand(expr).subs(frame1_subs()))
    e = sp.expand(e)
    _, r = sp.reduced(e, [sa_**2 + ca_**2 - 1, sb_**2 + cb_**2 - 1],
                      sa_, sb_, ca_, cb_)
    r = sp.expand(r)
    assert not r.has(sa_) and not r.has(ca_), 'alpha did not drop out'
    return r.subs({sb_: sp.sin(b), cb_: sp.cos(b)})


KIN = [wX1, wY1, wZ1, bd, dwX1, dwY1, dwZ1, bdd, add, ad, aX1, aY1, aZ1,
       M_D, M_X1R, M_Y2R, M_X1, M_Y2]


def collect_terms(expr, syms=KIN):
    """dict monomial -> simplified trig coefficient."""
    p = sp.Poly(sp.expand(expr), *syms)
    out = {}
    for monom, coeff in p.terms():
        mon = sp.Mul(*[s**k for s, k in zip(syms, monom)])
        out[mon] = sp.simplify(sp.fu(coeff))
    return out


# ============================================================================
# Corrected equations written "like the paper" (eq. (2), (3) layout).
# These are asserted equal to the derived equations below.
# ============================================================================
sb, cb = sp.sin(b), sp.cos(b)
s2b, c2b = sp.sin(2 * b), sp.cos(2 * b)
wY2 = wY1 + bd                              # omega_Y2
I_X1 = J_X1 + I_X2 * cb**2 + I_Z2 * sb**2   # paper eq (4)


J_Z2_paper = sp.Symbol('J_Z2', real=True)   # as printed in paper eq (2)


ERRATA = [
    r'eq. (2), body-1 term: printed $-(J_{Y1}-J_{Z2})\omega_{Y1}\omega_{Z1}$,'
    r' derived $-(J_{Y1}-J_{Z1})\omega_{Y1}\omega_{Z1}$ (body-1 Euler term,'
    r' $J_{Z2}$ does not exist).',
    r'eq. (2): printed $(J_{X2Y2}\sin\beta-J_{Y2Z2}\cos\beta)'
    r'[(\dot\beta+\dot\omega_{Y1})^2-\omega_{Z1}^2]$, derived '
    r'$[(\dot\beta+\omega_{Y1})^2-\omega_{Z1}^2]=\omega_{Y2}^2-\omega_{Z1}^2$'
    r' (rows $\dot\beta\omega_{Y1}$, $\dot\beta\dot\omega_{Y1}$,'
    r' $\omega_{Y1}^2$, $\dot\omega_{Y1}^2$).',
    r'eq. (2): printed $-[(I_{Y2}-I_{Z2})\cos2\beta-J_{X2Z2}\sin2\beta]'
    r'\omega_{Y1}\omega_{Z1}$, derived $-[I_{Y2}-I_{X2}\sin^2\beta'
    r'-I_{Z2}\cos^2\beta-J_{X2Z2}\sin2\beta]\omega_{Y1}\omega_{Z1}$ '
    r'$=-[(I_{Y2}-I_{Z2})\cos^2\beta+(I_{Y2}-I_{X2})\sin^2\beta'
    r'-J_{X2Z2}\sin2\beta]\omega_{Y1}\omega_{Z1}$ (equal only at '
    r'$\beta=0$; difference $(2I_{Y2}-I_{X2}-I_{Z2})\sin^2\beta$).',
    r'eq. (3): printed $-(J_{X2Y2}\cos\beta+J_{Y2Z2}\sin\beta)[\omega_{Y1}'
    r'\omega_{Z1}+(\dot\alpha+\dot\omega_{X0})]$, derived '
    r'$[\ldots+(\ddot\alpha+\dot\omega_{x0})]=[\ldots+\dot\omega_{X1}]$ '
    r'(this term is the symmetric mass-matrix entry $M_{21}=M_{12}$).',
    r'eq. (3): printed $I_{Y2}\ddot\beta+\ldots+I_{Y2}\dot\omega_{Y2}$ '
    r'counts $I_{Y2}\ddot\beta$ twice ($\dot\omega_{Y2}=\ddot\beta+'
    r'\dot\omega_{Y1}$); derived $I_{Y2}\ddot\beta+I_{Y2}\dot\omega_{Y1}$ '
    r'$=I_{Y2}\dot\omega_{Y2}$.',
    r'all other terms of (2) and (3) agree when $\dot\omega_{Y1}$, '
    r'$\dot\omega_{Z1}$ are read as total derivatives of the frame-1 '
    r'components (including $\pm\dot\alpha\,\omega_{Z1/Y1}$).',
]


def paper_outer():
    """Paper eq (2) transcribed literally, LHS - RHS (RHS = M_X1).
    omegadot_Y1, omegadot_Z1 read as total derivatives (this reading makes
    all but the listed terms agree); J_Z2 kept as printed."""
    wXa = wX1                 # (alphadot + omega_X0)
    return (H * bd * cb + I_X1 * add - J_X2Z2 * add * s2b
            + ((I_Z2 - I_X2) * s2b - 2 * J_X2Z2 * c2b)
            * (wXa * bd + dwZ1 / 2 + wXa * wY1 / 2)
            - (J_Y2Z2 * sb + J_X2Y2 * cb) * (bdd + dwY1 - wXa * wZ1)
            + (J_X2Y2 * sb - J_Y2Z2 * cb) * ((bd + dwY1)**2 - wZ1**2)
            + (I_X1 - J_X2Z2 * s2b) * (dwX1 - add)
            + H * wY1 * cb
            + ((2 * J_X2Z2 * s2b - I_Y2 - (I_X2 - I_Z2) * c2b) * wZ1 * bd
               - ((I_Y2 - I_Z2) * c2b - J_X2Z2 * s2b) * wY1 * wZ1
               - (J_Y1 - J_Z2_paper) * wY1 * wZ1
               - J_X1Y1 * (dwY1 - wX1 * wZ1)
               - J_X1Z1 * (wX1 * wY1 + dwZ1)
               - J_Y1Z1 * (wY1**2 - wZ1**2))
            - M_X1)


def paper_inner():
    """Paper eq (3) transcribed literally, written as RHS - LHS = 0."""
    wXa = wX1
    rhs = (I_Y2 * bdd - H * ((wX1 - ad) * cb - wZ1 * sb)
           + (sp.Rational(1, 2) * (I_X2 - I_Z2) * s2b + J_X2Z2 * c2b)
           * (wXa**2 - wZ1**2)
           - ((I_Z2 - I_X2) * c2b + 2 * J_X2Z2 * s2b) * (wXa * wZ1)
           - (J_X2Y2 * sb - J_Y2Z2 * cb) * (wXa * wY1 - dwZ1)
           - (J_X2Y2 * cb + J_Y2Z2 * sb) * (wY1 * wZ1 + (ad + (dwX1 - add)))
           + I_Y2 * (dwY1 + bdd)           # "I_Y2 omegadot_Y2"
           - M_Y2)
    lhs = H * ad * cb
    return rhs - lhs


def paper_MY2():
    """Paper eq (5): M_Y2 = -ml a_X1 cos b + M_Y2R + ml(a_Z0 cos a - a_Y0 sin a) sin b"""
    return -m * l * aX1 * cb + M_Y2R + m * l * aZ1 * sb


# ----------------------------------------------------------------------------
# Corrected forms in the layout of paper eqs (2), (3): lists of
# (sympy term, LaTeX) so that the printed order follows the paper.  Their
# sums are asserted equal to the derived equations in main().
# ----------------------------------------------------------------------------
def corrected_outer_terms():
    """outer axis: sum(terms) = M_X1."""
    K1 = (I_Z2 - I_X2) * s2b - 2 * J_X2Z2 * c2b
    K4 = I_Y2 - I_X2 * sb**2 - I_Z2 * cb**2 - J_X2Z2 * s2b
    return [
        (H * bd * cb, r'H\dot\beta\cos\beta'),
        ((I_X1 - J_X2Z2 * s2b) * add,
         r'\left[I_{X1}-J_{X2Z2}\sin2\beta\right]\ddot\alpha'),
        (K1 * (wX1 * bd + sp.Rational(1, 2) * (dwZ1 + wX1 * wY1)),
         r'\left[(I_{Z2}-I_{X2})\sin2\beta-2J_{X2Z2}\cos2\beta\right]'
         r'\left[\omega_{X1}\dot\beta+\tfrac12\dot\omega_{Z1}'
         r'+\tfrac12\omega_{X1}\omega_{Y1}\right]'),
        (-(J_Y2Z2 * sb + J_X2Y2 * cb) * (bdd + dwY1 - wX1 * wZ1),
         r'-\left(J_{Y2Z2}\sin\beta+J_{X2Y2}\cos\beta\right)'
         r'\left[\ddot\beta+\dot\omega_{Y1}-\omega_{X1}\omega_{Z1}\right]'),
        ((J_X2Y2 * sb - J_Y2Z2 * cb) * ((bd + wY1)**2 - wZ1**2),
         r'+\left(J_{X2Y2}\sin\beta-J_{Y2Z2}\cos\beta\right)'
         r'\left[(\dot\beta+\omega_{Y1})^2-\omega_{Z1}^2\right]'),
        ((I_X1 - J_X2Z2 * s2b) * (dwX1 - add),
         r'+\left[I_{X1}-J_{X2Z2}\sin2\beta\right]\dot\omega_{x0}'),
        (H * wY1 * cb, r'+H\omega_{Y1}\cos\beta'),
        ((2 * J_X2Z2 * s2b - I_Y2 - (I_X2 - I_Z2) * c2b) * wZ1 * bd,
         r'+\left(2J_{X2Z2}\sin2\beta-I_{Y2}-(I_{X2}-I_{Z2})\cos2\beta\right)'
         r'\omega_{Z1}\dot\beta'),
        (-K4 * wY1 * wZ1,
         r'-\left[I_{Y2}-I_{X2}\sin^2\beta-I_{Z2}\cos^2\beta'
         r'-J_{X2Z2}\sin2\beta\right]\omega_{Y1}\omega_{Z1}'),
        (-(J_Y1 - J_Z1) * wY1 * wZ1, r'-(J_{Y1}-J_{Z1})\omega_{Y1}\omega_{Z1}'),
        (-J_X1Y1 * (dwY1 - wX1 * wZ1),
         r'-J_{X1Y1}(\dot\omega_{Y1}-\omega_{X1}\omega_{Z1})'),
        (-J_X1Z1 * (wX1 * wY1 + dwZ1),
         r'-J_{X1Z1}(\omega_{X1}\omega_{Y1}+\dot\omega_{Z1})'),
        (-J_Y1Z1 * (wY1**2 - wZ1**2),
         r'-J_{Y1Z1}(\omega_{Y1}^2-\omega_{Z1}^2)'),
    ]


def corrected_inner_terms():
    """inner axis: sum(terms) = M_Y2."""
    return [
        (-H * ad * cb, r'-H\dot\alpha\cos\beta'),
        (I_Y2 * bdd, r'+I_{Y2}\ddot\beta'),
        (-H * ((wX1 - ad) * cb - wZ1 * sb),
         r'-H(\omega_{x0}\cos\beta-\omega_{Z1}\sin\beta)'),
        ((sp.Rational(1, 2) * (I_X2 - I_Z2) * s2b + J_X2Z2 * c2b)
         * (wX1**2 - wZ1**2),
         r'+\left[\tfrac12(I_{X2}-I_{Z2})\sin2\beta+J_{X2Z2}\cos2\beta\right]'
         r'\left[\omega_{X1}^2-\omega_{Z1}^2\right]'),
        (-((I_Z2 - I_X2) * c2b + 2 * J_X2Z2 * s2b) * wX1 * wZ1,
         r'-\left[(I_{Z2}-I_{X2})\cos2\beta+2J_{X2Z2}\sin2\beta\right]'
         r'\omega_{X1}\omega_{Z1}'),
        (-(J_X2Y2 * sb - J_Y2Z2 * cb) * (wX1 * wY1 - dwZ1),
         r'-\left(J_{X2Y2}\sin\beta-J_{Y2Z2}\cos\beta\right)'
         r'\left[\omega_{X1}\omega_{Y1}-\dot\omega_{Z1}\right]'),
        (-(J_X2Y2 * cb + J_Y2Z2 * sb) * (wY1 * wZ1 + dwX1),
         r'-\left(J_{X2Y2}\cos\beta+J_{Y2Z2}\sin\beta\right)'
         r'\left[\omega_{Y1}\omega_{Z1}+\ddot\alpha+\dot\omega_{x0}\right]'),
        (I_Y2 * dwY1, r'+I_{Y2}\dot\omega_{Y1}'),
    ]


def corrected_outer_eq():
    return sp.Add(*[e for e, _ in corrected_outer_terms()]) - M_X1


def corrected_inner_eq():
    return sp.Add(*[e for e, _ in corrected_inner_terms()]) - M_Y2


def terms_latex(terms):
    return ' \\\\\n'.join('&' + tex for _, tex in terms)


def compact_mass_rhs():
    """Hand-written compact mass matrix and rhs (as in reference_model.py),
    each as (sympy, LaTeX).  rhs in frame-1 notation with omegadot_x0."""
    K1 = (I_Z2 - I_X2) * s2b - 2 * J_X2Z2 * c2b
    K2 = J_X2Y2 * sb - J_Y2Z2 * cb
    K3 = 2 * J_X2Z2 * s2b - I_Y2 - (I_X2 - I_Z2) * c2b
    K4 = I_Y2 - I_X2 * sb**2 - I_Z2 * cb**2 - J_X2Z2 * s2b
    G2 = (I_Z2 - I_X2) * c2b + 2 * J_X2Z2 * s2b
    M11 = J_X1 + I_X2 * cb**2 + I_Z2 * sb**2 - J_X2Z2 * s2b
    M12 = -(J_X2Y2 * cb + J_Y2Z2 * sb)
    MX1, MY2 = applied_torques()
    r1 = MX1 - (M11 * dwx0 + M12 * (dwY1 - wX1 * wZ1) + H * wY2 * cb
                + K1 * (wX1 * bd + (dwZ1 + wX1 * wY1) / 2)
                + K2 * (wY2**2 - wZ1**2) + K3 * wZ1 * bd - K4 * wY1 * wZ1
                - (J_Y1 - J_Z1) * wY1 * wZ1 - J_X1Y1 * (dwY1 - wX1 * wZ1)
                - J_X1Z1 * (wX1 * wY1 + dwZ1) - J_Y1Z1 * (wY1**2 - wZ1**2))
    r2 = MY2 - (I_Y2 * dwY1 - H * (wX1 * cb - wZ1 * sb)
                - K1 / 2 * (wX1**2 - wZ1**2) - G2 * wX1 * wZ1
                - K2 * (wX1 * wY1 - dwZ1) + M12 * (wY1 * wZ1 + dwx0))
    r1_tex = (r'M_{X1} - \Big[M_{11}\dot\omega_{x0}'
              r' + M_{12}(\dot\omega_{Y1}-\omega_{X1}\omega_{Z1})'
              r' + H\omega_{Y2}\cos\beta'
              r' + K_1\big(\omega_{X1}\dot\beta + \tfrac12(\dot\omega_{Z1}'
              r'+\omega_{X1}\omega_{Y1})\big)'
              r' + K_2(\omega_{Y2}^2-\omega_{Z1}^2) + K_3\,\omega_{Z1}\dot\beta'
              r' - K_4\,\omega_{Y1}\omega_{Z1} \\ &\qquad'
              r' - (J_{Y1}-J_{Z1})\omega_{Y1}\omega_{Z1}'
              r' - J_{X1Y1}(\dot\omega_{Y1}-\omega_{X1}\omega_{Z1})'
              r' - J_{X1Z1}(\omega_{X1}\omega_{Y1}+\dot\omega_{Z1})'
              r' - J_{Y1Z1}(\omega_{Y1}^2-\omega_{Z1}^2)\Big]')
    r2_tex = (r'M_{Y2} - \Big[I_{Y2}\dot\omega_{Y1} - H\omega_{X2}'
              r' - \tfrac12 K_1(\omega_{X1}^2-\omega_{Z1}^2)'
              r' - G_2\,\omega_{X1}\omega_{Z1}'
              r' - K_2(\omega_{X1}\omega_{Y1}-\dot\omega_{Z1})'
              r' + M_{12}(\omega_{Y1}\omega_{Z1}+\dot\omega_{x0})\Big]')
    K_defs = [
        ('K_1', r'(I_{Z2}-I_{X2})\sin2\beta-2J_{X2Z2}\cos2\beta'),
        ('K_2', r'J_{X2Y2}\sin\beta-J_{Y2Z2}\cos\beta'),
        ('K_3', r'2J_{X2Z2}\sin2\beta-I_{Y2}-(I_{X2}-I_{Z2})\cos2\beta'),
        ('K_4', r'I_{Y2}-I_{X2}\sin^2\beta-I_{Z2}\cos^2\beta'
                r'-J_{X2Z2}\sin2\beta'),
        ('G_2', r'(I_{Z2}-I_{X2})\cos2\beta+2J_{X2Z2}\sin2\beta'),
    ]
    Mtex11 = (r'J_{X1}+I_{X2}\cos^2\beta+I_{Z2}\sin^2\beta'
              r'-J_{X2Z2}\sin2\beta \;=\; I_{X1}-J_{X2Z2}\sin2\beta')
    Mtex12 = r'-(J_{X2Y2}\cos\beta+J_{Y2Z2}\sin\beta)'
    Mh = {(0, 0): (M11, Mtex11), (0, 1): (M12, Mtex12),
          (1, 0): (M12, Mtex12), (1, 1): (I_Y2, 'I_{Y2}')}
    return Mh, [(r1, r1_tex), (r2, r2_tex)], K_defs


def applied_torques():
    """M_X1 (incl. pendulous X1 part) and M_Y2 in frame-1 notation."""
    MX1 = -M_D + M_X1R + m * l * aY1 * cb
    MY2 = M_Y2R - c * bd - m * l * aX1 * cb + m * l * aZ1 * sb
    return MX1, MY2


def numeric_checks(Mm, rhs):
    """Compare reference_model.eom_matrices with the sympy result at random
    states/inputs/parameters, and run the paper's Fig. 3 case."""
    lines = []
    try:
        import numpy as np
        from . import reference_model as rm
    except ImportError as exc:          # pragma: no cover
        return ['reference_model not importable: %s' % exc]
    args = [a, b, ad, bd, wx0, wy0, wz0, dwx0, dwy0, dwz0, ax0, ay0, az0] \
        + PARAMS
    fM = sp.lambdify(args, Mm, 'numpy')
    fr = sp.lambdify(args, rhs, 'numpy')
    rng = np.random.default_rng(1)
    pnames = [str(s_) for s_ in PARAMS]
    worst = 0.0
    for _ in range(200):
        x = rng.normal(size=13) * np.r_[3, 3, 5, 5, [2] * 9]
        pv = rng.normal(size=len(PARAMS)) * 1e-4
        pv[pnames.index('I_X2')] = 9.8e-5
        pv[pnames.index('I_Y2')] = 5.7e-5
        pv[pnames.index('I_Z2')] = 1.01e-4
        pd = dict(zip(pnames, pv))
        MD = pd.pop('M_D')
        Ms = np.array(fM(*x, *pv), float)
        rs = np.array(fr(*x, *pv), float).ravel()
        Mn, rn = rm.eom_matrices((x[0], x[1]), (x[2], x[3]), x[10:13],
                                 x[4:7], x[7:10], pd, M_D=MD, damping=True)
        scale = max(np.abs(rs).max(), 1e-30)
        worst = max(worst, np.abs(Mn - Ms).max() / np.abs(Ms).max(),
                    np.abs(rn - rs).max() / scale)
    lines.append('- reference_model.eom_matrices vs sympy (200 random '
                 'states, inputs, parameters): max relative error %.2e'
                 % worst)
    assert worst < 1e-12, worst
    t_, y_, inv = rm._fig3_check()
    lines.append('- Fig. 3 case (servo off, $\\omega_{x0}=10$ rad/s only, '
                 'zero initial state, 20 s, DOP853 rtol 1e-10): '
                 '$\\beta\\in[%.6f, %.6f]$ rad, '
                 '$\\dot\\alpha\\in[%.4f, %.2e]$ rad/s'
                 % (y_[2].min(), y_[2].max(), y_[1].min(), y_[1].max()))
    # alpha_dot at the beta = pi/2 crossings (up- and down-sweep differ by
    # the product of inertia J_Y2Z2: p_alpha contains -J_Y2Z2 beta_dot)
    bb = y_[2] - np.pi / 2
    idx = np.where(np.sign(bb[:-1]) != np.sign(bb[1:]))[0][:2]
    for j in idx:
        lines.append('  - at $\\beta=\\pi/2$, t = %.4f s: '
                     '$\\dot\\beta$ = %+.4f rad/s, $\\dot\\alpha$ = %.4f '
                     'rad/s' % (t_[j], y_[3][j], y_[1][j]))
    tops = np.where((y_[3][:-1] > 0) & (y_[3][1:] <= 0))[0]
    if len(tops) > 1:
        lines.append('  - period of the beta oscillation: %.4f s'
                     % np.mean(np.diff(t_[tops])))
    for k in ('jacobi', 'p_alpha', 'energy'):
        v = inv[k]
        lines.append('- Fig. 3 case, %s relative drift over 20 s: %.1e'
                     % (k, np.abs(v - v[0]).max() / abs(v[0])))
    # constant specific force in frame 0 + constant disturbance torques:
    # only the Jacobi integral is conserved
    for a0v, extra, keys in (((2.0, 9.81, -3.0), dict(M_Y2R=2e-6,
                                                      M_X1R=1e-6),
                              ('jacobi',)),
                             ((9.81, 0.0, 0.0), dict(M_Y2R=2e-6),
                              ('jacobi', 'p_alpha', 'energy'))):
        pp = dict(rm.PARAMS_DEFAULT)
        pp.update(extra)
        inp = rm.constant_inputs(a0=a0v, w0=(10.0, 0.0, 0.0))
        tt, yy = rm.simulate(pp, inp, 20.0, t_eval=np.linspace(0, 20, 4001))
        inv2 = rm.energy_and_momentum(yy, pp, 10.0, a0=a0v)
        for k in keys:
            v = inv2[k]
            lines.append('- a0 = %s, %s: %s relative drift over 20 s: %.1e'
                         % (a0v, extra, k,
                            np.abs(v - v[0]).max() / abs(v[0])))
    return lines


# ============================================================================
# main
# ============================================================================
def latex(e):
    return sp.latex(e, symbol_names={
        ad: r'\dot\alpha', bd: r'\dot\beta', add: r'\ddot\alpha',
        bdd: r'\ddot\beta', dwX1: r'\dot\omega_{X1}', dwY1: r'\dot\omega_{Y1}',
        dwZ1: r'\dot\omega_{Z1}', dwx0: r'\dot\omega_{x0}',
        dwy0: r'\dot\omega_{y0}', dwz0: r'\dot\omega_{z0}'})


DERIVED_EOM = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'derived_eom.md')


def derive(path=DERIVED_EOM):
    """Derive three ways, cross-check, write the markdown report to path and print it."""
    out = []
    P = out.append
    tA = time.time()
    resA = derive_kane()
    tB = time.time()
    resB = derive_newton_euler()
    tC = time.time()
    resC = derive_lagrange()
    tD = time.time()
    names = ['outer (alpha, X1)', 'inner (beta, Y2)']
    for i in range(2):
        assert is_zero(resA[i] - resB[i]), 'Kane != Newton-Euler ' + names[i]
        assert is_zero(resA[i] - resC[i]), 'Kane != Lagrange ' + names[i]
    Mm, rhs = mass_matrix_rhs(resB)

    # ---- frame-1 notation & corrected paper-like forms ---------------------
    MX1, MY2 = applied_torques()
    res1 = [to_frame1(r) for r in resB]
    corr = [corrected_outer_eq().subs(M_X1, MX1),
            corrected_inner_eq().subs(M_Y2, MY2)]
    for i in range(2):
        assert is_zero(res1[i] - corr[i]), 'corrected form mismatch ' + names[i]
    # paper eq (5) = derived M_Y2 without the damping term
    assert is_zero(paper_MY2() - (MY2 + c * bd)), 'paper eq (5)'
    # ---- differences to the paper ------------------------------------------
    pap = [paper_outer().subs(M_X1, MX1), paper_inner().subs(M_Y2, MY2)]
    diffs = [collect_terms(sp.expand(to_poly_trig(pap[i] - corr[i])
                                     .subs({sb_: sp.sin(b), cb_: sp.cos(b)})),
                           KIN + [J_Z2_paper])
             for i in range(2)]

    P('# PIGA equations of motion (generated by `piga-fmu derive-eom`)\n')
    P('Do not edit by hand. Three independent derivations (Kane with an '
      'explicit free rotor eliminated via its first integral; Newton-Euler; '
      'Lagrange/Routhian) were checked to agree exactly (polynomial reduction '
      'modulo $\\sin^2+\\cos^2=1$).\n')
    P('## Notation\n')
    P(r'- $\omega_{X1}=\omega_{x0}+\dot\alpha$, '
      r'$\omega_{Y1}=\omega_{y0}\cos\alpha+\omega_{z0}\sin\alpha$, '
      r'$\omega_{Z1}=-\omega_{y0}\sin\alpha+\omega_{z0}\cos\alpha$')
    P(r'- $\omega_{X2}=\omega_{X1}\cos\beta-\omega_{Z1}\sin\beta$, '
      r'$\omega_{Y2}=\omega_{Y1}+\dot\beta$, '
      r'$\omega_{Z2}=\omega_{X1}\sin\beta+\omega_{Z1}\cos\beta$')
    P(r'- dots on $\omega_{\cdot 1}$ are **total** time derivatives of the '
      r'frame-1 components: $\dot\omega_{X1}=\ddot\alpha+\dot\omega_{x0}$, '
      r'$\dot\omega_{Y1}=\dot\omega_{y0}\cos\alpha+\dot\omega_{z0}\sin\alpha'
      r'+\dot\alpha\,\omega_{Z1}$, '
      r'$\dot\omega_{Z1}=-\dot\omega_{y0}\sin\alpha+\dot\omega_{z0}\cos\alpha'
      r'-\dot\alpha\,\omega_{Y1}$')
    P(r'- $a_{X1}=a_{x0}$, $a_{Y1}=a_{y0}\cos\alpha+a_{z0}\sin\alpha$, '
      r'$a_{Z1}=-a_{y0}\sin\alpha+a_{z0}\cos\alpha$ (specific force)')
    P(r'- $I_{X1}=J_{X1}+I_{X2}\cos^2\beta+I_{Z2}\sin^2\beta$ (paper eq. 4)'
      '\n')
    P('## Applied torques\n')
    P('$$M_{X1} = %s$$\n' % latex(MX1))
    P('$$M_{Y2} = %s$$\n' % latex(MY2))
    P('(pendulous torque $-m\\,l\\,\\mathbf e_{Z2}\\times\\mathbf f$: '
      'component $m l a_{Y1}\\cos\\beta$ about $X1$ and '
      '$-m l (a_{X1}\\cos\\beta - a_{Z1}\\sin\\beta)$ about $Y2$)\n')
    P('## Outer axis (corrected paper eq. 2)\n')
    P('$$\\begin{aligned}\n%s\\\\\n= M_{X1}\n\\end{aligned}$$\n'
      % terms_latex(corrected_outer_terms()))
    P('## Inner axis (corrected paper eq. 3, moved to one side)\n')
    P('$$\\begin{aligned}\n%s\\\\\n= M_{Y2}\n\\end{aligned}$$\n'
      % terms_latex(corrected_inner_terms()))

    P('## Mass-matrix form  $M(\\beta)\\,[\\ddot\\alpha,\\ddot\\beta]^T = '
      '\\mathrm{rhs}$\n')
    M_hand, rhs_hand, K_defs = compact_mass_rhs()
    for i in range(2):
        for j in range(2):
            assert is_zero(Mm[i, j] - M_hand[i, j][0]), 'M%d%d' % (i, j)
    for i in range(2):
        r1 = to_frame1(rhs[i]).subs(dwX1, dwx0 + add)
        assert is_zero(r1 - rhs_hand[i][0]), 'compact rhs %d' % (i + 1)
    for (i, j) in ((0, 0), (0, 1), (1, 0), (1, 1)):
        P('$$M_{%d%d} = %s$$\n' % (i + 1, j + 1, M_hand[i, j][1]))
    P('Compact right-hand sides (frame-1 notation, verified equal to the '
      'derivation):\n')
    P('$$\\begin{aligned}\n%s\n\\end{aligned}$$\n'
      % ' \\\\\n'.join(r'\mathrm{rhs}_%d &= %s' % (i + 1, rhs_hand[i][1])
                          for i in range(2)))
    P('with\n')
    P('$$\\begin{aligned}\n%s\n\\end{aligned}$$\n'
      % ' \\\\\n'.join('%s &= %s' % kv for kv in K_defs))
    P('Term-by-term tables of the same right-hand sides:\n')
    # rhs in frame-1 notation, but with alphadot/alphaddot explicit
    for i in range(2):
        r1 = to_frame1(rhs[i])
        # dwX1 contains alphaddot: rhs has none, so substitute back dwx0
        r1 = r1.subs(dwX1, dwx0 + add)
        r1 = sp.expand(r1)
        assert not r1.has(add)
        terms = collect_terms(r1, KIN + [dwx0])
        P('### rhs %d (%s), term by term\n' % (i + 1, names[i]))
        P('(frame-1 notation; $\\dot\\omega_{Y1},\\dot\\omega_{Z1}$ total '
          'derivatives, $\\dot\\omega_{x0}$ base)\n')
        P('| monomial | coefficient |')
        P('|---|---|')
        for mon, co in sorted(terms.items(), key=lambda kv: str(kv[0])):
            P('| $%s$ | $%s$ |' % (latex(mon), latex(co)))
        P('')
    P('## Differences: paper (as printed) minus derived\n')
    P('Paper eq. (2)/(3) transcribed literally (with $M_{X1}$, $M_{Y2}$ from '
      'the derivation); each row is a term of (paper $-$ derived). '
      'Empty = identical.\n')
    for i in range(2):
        P('### %s\n' % names[i])
        P('| monomial | (paper - derived) coefficient |')
        P('|---|---|')
        for mon, co in sorted(diffs[i].items(), key=lambda kv: str(kv[0])):
            if co != 0:
                P('| $%s$ | $%s$ |' % (latex(mon), latex(co)))
        P('')
    P('Reading of the tables (paper eq. (2)/(3) as printed vs. derived):\n')
    for line in ERRATA:
        P('- ' + line)
    P('- eq. (4) and eq. (5) agree with the derivation (asserted); the '
      'derived $M_{X1}$ additionally contains the pendulous component '
      '$m l a_{Y1}\\cos\\beta$, which the paper\'s '
      '$M_{X1}=-M_D+M_{X1R}$ omits.\n')
    P('## Numerical cross-checks\n')
    for line in numeric_checks(Mm, rhs):
        P(line)
    P('')
    tE = time.time()
    P('Timing: Kane %.1f s, Newton-Euler %.1f s, Lagrange %.1f s, '
      'post-processing %.1f s.\n' % (tB - tA, tC - tB, tD - tC, tE - tD))
    text = '\n'.join(out)
    with open(path, 'w') as fh:
        fh.write(text)
    print(text)
    return resB, Mm, rhs


def add_arguments(parser):
    parser.add_argument('--out', default=DERIVED_EOM,
                        help='markdown file to write (default: derived_eom.md next to '
                        'this module)')


def run(args):
    derive(args.out)
