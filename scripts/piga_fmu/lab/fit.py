"""Weighted linear least squares with the model equation's terms, shared by the procedures.

A procedure describes what it estimates as a list of Terms: each a reported name (a
model-equation coefficient, or the combination of them that the test can identify, such as
"K0+K2" in a 1 g field), its unit, its regressor (a function of the lab's known inputs per
reading and of the current estimates, for the product terms such as K1 delta_o a_p) and the
truth of the simulated instrument for that name (a function of the model-equation
coefficients of piga_fmu.coefficients, never of a fit). Known terms (the Earth rate on the
input axis, Kw_i w_i with Kw_i = -1) are subtracted from the readings before the fit.

fit() solves by QR of the weighted design matrix (no normal equations: the columns differ by
orders of magnitude) and returns the estimate, its covariance (the weights are 1/sigma^2 of
the readings, so the covariance is (X^T W X)^-1 unscaled: the sigmas are the lab's error model,
and chi2/dof says whether the data agree with it), the residuals and the estimator matrix
(estimate = G y), which the error budgets propagate the fixture errors through.
"""
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Term:
    name: str                      # as the model equation writes it, or a combination "K0+K2"
    unit: str                      # rad/s per g^n, rad, 1, ...
    regressor: Callable            # (inputs, estimates dict) -> array over the readings
    truth: Callable                # ({model-equation name: truth}) -> this term's truth
    note: str = ""                 # what the name stands for where it is a combination


@dataclass
class Fit:
    terms: list
    estimate: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray          # reading - model [rad/s]
    sigma: np.ndarray              # the readings' 1 sigma used as weights [rad/s]
    design: np.ndarray             # unweighted design matrix (readings x terms)
    estimator: np.ndarray          # G with estimate = G (readings - known)

    @property
    def names(self):
        return [t.name for t in self.terms]

    @property
    def std(self):
        return np.sqrt(np.diag(self.covariance))

    @property
    def chi2(self):
        return float(np.sum((self.residuals / self.sigma) ** 2))

    @property
    def dof(self):
        return len(self.residuals) - len(self.terms)

    def value(self, name):
        return float(self.estimate[self.names.index(name)])

    def as_dict(self):
        return dict(zip(self.names, map(float, self.estimate)))


def scaled_qr(A):
    """QR of A with its columns scaled to unit norm (the terms' units make the columns differ
    by many orders of magnitude): (Q, R, scale). LinAlgError where the test does not excite
    every term."""
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    Q, R = np.linalg.qr(A / scale)
    if np.min(np.abs(np.diag(R))) < 1e-10 * np.max(np.abs(np.diag(R))):
        raise np.linalg.LinAlgError("the test does not excite every term: the design matrix "
                                    "is rank deficient")
    return Q, R, scale


def weighted_least_squares(X, y, sigma):
    """(estimate, covariance, estimator G) of y = X b + e, e ~ N(0, diag(sigma^2))."""
    w = 1.0 / np.asarray(sigma, float)
    A = X * w[:, None]
    Q, R, scale = scaled_qr(A)
    Rinv = np.linalg.inv(R)
    G = (Rinv @ Q.T) * w[None, :] / scale[:, None]
    cov = (Rinv @ Rinv.T) / np.outer(scale, scale)
    return G @ y, cov, G


def fit(terms, inputs, readings, sigma, known=0.0, start=None, passes=3):
    """Fit readings (rad/s) - known = sum_t estimate_t regressor_t(inputs). Regressors that
    depend on the estimates (products such as K1 delta_o) are re-evaluated with the previous
    pass's estimates, from `start` (a dict of first guesses) on."""
    y = np.asarray(readings, float) - known
    estimates = dict(start or {})
    for _ in range(passes):
        X = np.column_stack([np.asarray(t.regressor(inputs, estimates), float)
                             * np.ones(len(y)) for t in terms])
        b, cov, G = weighted_least_squares(X, y, sigma)
        estimates = dict(zip([t.name for t in terms], map(float, b)))
    return Fit(list(terms), b, cov, y - X @ b, np.asarray(sigma, float), X, G)


# --- what the procedures report -----------------------------------------------------------------
@dataclass
class Coefficient:
    name: str
    unit: str
    estimate: float
    sigma: float
    truth: float
    note: str = ""

    @property
    def normalised_error(self):
        return (self.estimate - self.truth) / self.sigma if self.sigma > 0 else float("inf")

    def as_json(self):
        return dict(name=self.name, unit=self.unit, estimate=self.estimate, sigma=self.sigma,
                    truth=self.truth, normalised_error=self.normalised_error,
                    **({"note": self.note} if self.note else {}))


def compare(fit_result, truth):
    """[Coefficient] of a fit against the truth ({model-equation name: value})."""
    return [Coefficient(t.name, t.unit, float(b), float(s), float(t.truth(truth)), t.note)
            for t, b, s in zip(fit_result.terms, fit_result.estimate, fit_result.std)]


@dataclass
class LabResult:
    """What a procedure hands to its report and JSON: the coefficients against the truth, and
    the procedure's own figures (test time, wall time, chi2, negative control, error budget,
    per-reading data for the plots)."""
    procedure: str
    preset: str
    coefficients: list                  # [Coefficient]
    plan: dict
    summary: dict = field(default_factory=dict)     # JSON-ready scalars and small dicts
    error_budget: dict = field(default_factory=dict)  # {source: {name: shift}}, JSON-ready
    data: dict = field(default_factory=dict)        # arrays for the plots (not in the JSON)

    def coefficient(self, name):
        return next(c for c in self.coefficients if c.name == name)

    def as_json(self):
        return {"procedure": self.procedure, "preset": self.preset,
                "coefficients": [c.as_json() for c in self.coefficients],
                **self.summary, "error_budget": self.error_budget, "plan": self.plan}


# --- time-domain fits with nuisance columns local to each dwell -------------------------------
@dataclass
class BlockFit:
    names: list
    estimate: np.ndarray
    covariance: np.ndarray
    residuals: list                # per block: the angle's residual [rad]
    rms: float                     # of all residuals [rad]

    @property
    def std(self):
        return np.sqrt(np.diag(self.covariance))

    def value(self, name):
        return float(self.estimate[self.names.index(name)])


def fit_blocks(names, blocks, noise=None):
    """Least squares of y = X b + L_j c_j over blocks j = (y, X, L): b shared by every block
    (the model's coefficients, X the integrated regressors), c_j each block's own nuisance
    (start angle, periodic parts), eliminated block by block by projecting y and X on the
    complement of L_j (the same b as one joint solve, with thousands of rows per block and a
    few columns each). The covariance is (X~^T X~)^-1 s^2 with s^2 from the residuals: the
    samples' noise is taken white, as the encoder's quantisation is. `noise`: each block's
    noise rms, its weight 1/noise^2 (default: all equal); s^2 is then relative to it."""
    noise = np.ones(len(blocks)) if noise is None else np.asarray(noise, float)
    xs, ys = [], []
    for (y, X, L), n in zip(blocks, noise):
        Q, _ = np.linalg.qr(L)
        w = 1.0 / n
        xs.append((X - Q @ (Q.T @ X)) * w)
        ys.append((y - Q @ (Q.T @ y)) * w)
    A, y = np.vstack(xs), np.concatenate(ys)
    Q, R, scale = scaled_qr(A)
    b = np.linalg.solve(R, Q.T @ y) / scale
    dof = len(y) - A.shape[1] - sum(L.shape[1] for _, _, L in blocks)
    residuals, start = [], 0
    for x, n in zip(xs, noise):
        residuals.append((y[start:start + len(x)] - x @ b) * n)
        start += len(x)
    s2 = float(sum(r @ r / n ** 2 for r, n in zip(residuals, noise))) / max(1, dof)
    Rinv = np.linalg.inv(R)
    cov = (Rinv @ Rinv.T) / np.outer(scale, scale) * s2
    rms = float(np.sqrt(sum(r @ r for r in residuals) / len(y)))
    return BlockFit(list(names), b, cov, residuals, rms)


def project_blocks(blocks, signals):
    """What a fit_blocks fit makes of an angle signal per block (the model's change, for an
    error budget): its estimate for y = signals, with the same X and L."""
    xs, ys = [], []
    for (_, X, L), s in zip(blocks, signals):
        Q, _ = np.linalg.qr(L)
        xs.append(X - Q @ (Q.T @ X))
        ys.append(s - Q @ (Q.T @ s))
    A, y = np.vstack(xs), np.concatenate(ys)
    return np.linalg.lstsq(A, y, rcond=None)[0]


def fit_counted_angle(t, angle, harmonics, extra=()):
    """A dwell's counted angle fitted as alpha0 + E t + sum_k (p_k cos k alpha + q_k sin k
    alpha), k = 1..harmonics, plus any extra columns: (theta = [alpha0, E, p_1, q_1, ...,
    extra...], its covariance from the fit's own scatter, the design matrix). The rate table
    and the centrifuge read their dwells with it."""
    cols = [np.ones_like(t), t]
    for k in range(1, harmonics + 1):
        cols += [np.cos(k * angle), np.sin(k * angle)]
    X = np.column_stack(cols + list(extra))
    theta, *_ = np.linalg.lstsq(X, angle, rcond=None)
    resid = angle - X @ theta
    cov = np.linalg.inv(X.T @ X) * float(resid @ resid) / max(1, len(t) - X.shape[1])
    return theta, cov, X
