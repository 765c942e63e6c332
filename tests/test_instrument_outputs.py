"""The instrument's own outputs: encoder pulses and the velocity increments derived from them."""
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

TWO_PI = 2 * math.pi
SCALE = 6e-4 / (0.02 * 0.01)  # H/(m l)


def started(fmu, log, params=None):
    s = fmu.instantiate(logger=log)
    s.setupExperiment(tolerance=1e-8)
    fmu.set_values(s, params or {})
    if params and "counts_per_rev" in params:
        s.setInteger([fmu.vr["counts_per_rev"]], [params["counts_per_rev"]])
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s


def wrap32(n):
    return (n + 2 ** 31) % 2 ** 32 - 2 ** 31


@pytest.mark.parametrize("counts_per_rev", [65536, 1000, 7])
def test_pulses_quantize_alpha_exactly_and_dv_sums_to_v_ind(fmu, log, counts_per_rev):
    """Variable step sizes, 200000 steps: every count is floor(alpha N / 2 pi); the dV_ind
    increments add up exactly to the counted velocity, within one count of V_ind."""
    s = fmu.instantiate(logger=log)
    s.setupExperiment(tolerance=1e-8)
    s.setInteger([fmu.vr["counts_per_rev"]], [counts_per_rev])
    s.enterInitializationMode()
    s.exitInitializationMode()
    fmu.set_values(s, dict(a_x0=9.81, omega_y0=1.0, omega_x0=0.5))
    q = TWO_PI / counts_per_rev * SCALE
    vr_alpha, vr_v, vr_dv = fmu.vr["alpha"], fmu.vr["V_ind"], fmu.vr["dV_ind"]
    rng = np.random.default_rng(counts_per_rev)
    steps = rng.choice([1e-5, 3e-5, 1e-4, 7e-4], size=200_000)
    t, total_dv = 0.0, 0.0
    first = s.getInteger([fmu.vr["pulses"]])[0]
    for k, h in enumerate(steps):
        s.doStep(t, h)
        t += h
        total_dv += s.getReal([vr_dv])[0]
        if k % 997 == 0:
            alpha = s.getReal([vr_alpha])[0]
            assert s.getInteger([fmu.vr["pulses"]])[0] == wrap32(
                math.floor(alpha * counts_per_rev / TWO_PI))
    last = s.getInteger([fmu.vr["pulses"]])[0]
    v_ind = s.getReal([vr_v])[0]
    assert total_dv == pytest.approx((last - first) * q, rel=1e-12, abs=1e-12)
    assert abs(total_dv - v_ind) <= q
    s.freeInstance()


def test_pulses_wrap_like_a_32_bit_counter_without_losing_counts(fmu, log):
    N = 65536
    alpha0 = (2 ** 31 - 50) * TWO_PI / N  # just below the wrap of a signed 32-bit count
    s = started(fmu, log, dict(alpha_start=alpha0, counts_per_rev=N))
    fmu.set_values(s, dict(a_x0=9.81))  # alpha_dot = 3.27 rad/s: about 34000 counts per s
    before = s.getInteger([fmu.vr["pulses"]])[0]
    assert before == 2 ** 31 - 50
    s.doStep(0.0, 0.01)
    after = s.getInteger([fmu.vr["pulses"]])[0]
    alpha = s.getReal([fmu.vr["alpha"]])[0]
    assert after < 0  # wrapped
    assert after == wrap32(math.floor(alpha * N / TWO_PI))
    counted = wrap32(after - before)
    assert s.getReal([fmu.vr["dV_ind"]])[0] == pytest.approx(counted * TWO_PI / N * SCALE,
                                                             rel=1e-12)
    assert counted > 0
    s.freeInstance()


def test_counts_per_rev_must_be_positive(fmu, log):
    s = fmu.instantiate(logger=log)
    s.setupExperiment()
    s.setInteger([fmu.vr["counts_per_rev"]], [0])
    s.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert "counts_per_rev = 0 must be at least 1" in log.text()
    s.freeInstance()


def allan_deviation(y, m_values):
    """Overlapping Allan deviation of the rate samples y at cluster sizes m."""
    x = np.concatenate([[0.0], np.cumsum(y)])  # integrated signal
    out = []
    for m in m_values:
        d = x[2 * m:] - 2 * x[m:-m] + x[:-2 * m]
        out.append(np.sqrt(np.mean(d * d) / (2.0 * m * m)))
    return np.array(out)


def run_noisy(fmu, log, n, h, params, seed=3):
    s = fmu.instantiate(logger=log)
    s.setupExperiment(tolerance=1e-8)
    fmu.set_values(s, params)
    s.setInteger([fmu.vr["noise_seed"]], [seed])
    s.enterInitializationMode()
    s.exitInitializationMode()
    fmu.set_values(s, dict(a_x0=9.81))
    names = ("alpha", "beta", "beta_pickoff", "dV_ind")
    vrs = [fmu.vr[k] for k in names]
    rows, pulses = [], []
    for k in range(n):
        s.doStep(k * h, h)
        rows.append(s.getReal(vrs))
        pulses.append(s.getInteger([fmu.vr["pulses"]])[0])
    s.freeInstance()
    rows = np.array(rows)
    return {k: rows[:, i] for i, k in enumerate(names)} | {"pulses": np.array(pulses)}


def test_noise_is_off_by_default_and_reproducible_with_a_seed(fmu, log):
    quiet = run_noisy(fmu, log, 200, 1e-3, {})
    assert np.array_equal(quiet["beta_pickoff"], quiet["beta"])
    a = run_noisy(fmu, log, 200, 1e-3, dict(pickoff_noise=1e-6, encoder_noise=2.0), seed=5)
    b = run_noisy(fmu, log, 200, 1e-3, dict(pickoff_noise=1e-6, encoder_noise=2.0), seed=5)
    c = run_noisy(fmu, log, 200, 1e-3, dict(pickoff_noise=1e-6, encoder_noise=2.0), seed=6)
    assert np.array_equal(a["pulses"], b["pulses"]) and not np.array_equal(a["pulses"], c["pulses"])


def test_encoder_noise_statistics_match_the_parameter(fmu, log):
    """pulses - alpha N/2 pi = e + quantization: mean -1/2, variance sigma^2 + 1/12; the rate
    from the counts has white angle noise, so its Allan deviation falls as tau^-1."""
    sigma, n, h = 4.0, 20000, 1e-3
    r = run_noisy(fmu, log, n, h, dict(encoder_noise=sigma))
    N = 65536
    residual = r["pulses"] - r["alpha"] * N / TWO_PI
    assert abs(residual.mean() + 0.5) < 4 * sigma / np.sqrt(n)
    assert residual.var() == pytest.approx(sigma ** 2 + 1 / 12, rel=5 * np.sqrt(2 / n))
    rate = r["dV_ind"] / h
    m = np.array([4, 16, 64, 256])
    adev = allan_deviation(rate - rate.mean(), m)
    slope = np.polyfit(np.log(m), np.log(adev), 1)[0]
    assert -1.1 < slope < -0.9


def test_pickoff_noise_statistics_match_the_parameter(fmu, log):
    """beta_pickoff - beta: white, mean 0, standard deviation sigma, Allan slope -1/2; the
    servo still holds beta."""
    sigma, n, h = 2e-5, 20000, 1e-3
    r = run_noisy(fmu, log, n, h, dict(pickoff_noise=sigma))
    e = r["beta_pickoff"] - r["beta"]
    assert abs(e.mean()) < 4 * sigma / np.sqrt(n)
    assert e.std() == pytest.approx(sigma, rel=5 / np.sqrt(2 * n))
    adev = allan_deviation(e, np.array([4, 16, 64, 256]))
    slope = np.polyfit(np.log([4, 16, 64, 256]), np.log(adev), 1)[0]
    assert -0.6 < slope < -0.4
    assert np.max(np.abs(r["beta"][200:])) < 1e-3
