"""The ODE layer's example model (fmu_src/oscillator, docs/adding-a-model.md) on both
standards: x'' + 2 zeta omega0 x' + omega0^2 x = u against its closed-form solution, through
fmpy's simulate_fmu and step by step with a held input that jumps at every step (where the
layer's automatic choice moves to the explicit Runge-Kutta method), the loss check's Discard
where |x| reaches x_max, and FMU states. The state-machine tests run on it too
(test_state_machine.py, test_fmi3_state_machine.py)."""
import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime
from scipy.linalg import expm

OMEGA0, ZETA = 2 * np.pi, 0.1  # the defaults of its modelDescription.xml


@pytest.fixture(params=["fmi2", "fmi3"])
def osc(request, oscillator2, oscillator3):
    return oscillator2 if request.param == "fmi2" else oscillator3


def closed_form(t, x0, v0, u, omega0=OMEGA0, zeta=ZETA):
    """x(t) for constant u (underdamped)."""
    wd = omega0 * np.sqrt(1 - zeta ** 2)
    x_eq = u / omega0 ** 2
    a = x0 - x_eq
    b = (v0 + zeta * omega0 * a) / wd
    return x_eq + np.exp(-zeta * omega0 * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))


@pytest.mark.parametrize("rtol, bound", [(1e-8, 1e-6), (1e-10, 2e-8)])
def test_simulate_fmu_gives_the_closed_form_solution(osc, rtol, bound):
    """Ten periods with a constant force, started off equilibrium and moving: the error over
    the run follows the relative tolerance."""
    r = simulate_fmu(osc.path, stop_time=10.0, output_interval=1e-3, relative_tolerance=rtol,
                     start_values={"u": 3.0, "x_start": 1.0, "v_start": -2.0})
    x = closed_form(r["time"], 1.0, -2.0, 3.0)
    assert np.max(np.abs(r["x"] - x)) < bound


def exact_held(h, n, u, x0, v0):
    """x after each of n steps of h with u[k] held over step k: the exact discretisation of
    the linear system (its matrix exponential, input augmented as a constant state)."""
    a = np.array([[0.0, 1.0, 0.0], [-OMEGA0 ** 2, -2 * ZETA * OMEGA0, 1.0], [0, 0, 0]])
    phi = expm(a * h)
    y, xs = np.array([x0, v0, 0.0]), []
    for k in range(n):
        y[2] = u[k]
        y = phi @ y
        xs.append(y[0])
    return np.array(xs)


def test_a_held_input_that_jumps_at_every_step(osc, log):
    """A sampled force held over each 10 ms step (a master without derivatives): the result is
    the exact discretisation's, and the automatic choice moves from BDF to the held regime's
    one-step exponential integrator, which loses no history at the jumps."""
    h, n = 1e-2, 500
    t = np.arange(n) * h
    u = 20.0 * np.sin(2 * np.pi * 0.7 * t)
    s = osc.instantiate(logger=log, logging_on=True)
    s.setupExperiment(tolerance=1e-10, startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    xs = []
    for k in range(n):
        s.setReal([osc.vr["u"]], [u[k]])
        s.doStep(k * h, h)
        xs.append(s.getReal([osc.vr["x"]])[0])
    s.freeInstance()
    assert np.max(np.abs(np.array(xs) - exact_held(h, n, u, 1.0, 0.0))) < 2e-9
    assert "exprb43 from t = 0.02 on (the inputs jump at every step)" in log.text()


def test_leaving_the_range_stops_the_step_where_it_happens(osc, log):
    """|x| reaching x_max is a root of the model's loss margin: the 1 s step stops there with
    a Discard that says what and when, the outputs at that time."""
    s = osc.instantiate(logger=log)
    s.setupExperiment(startTime=0.0)
    osc.set_values(s, {"x_max": 2.0, "x_start": 0.0})
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.setReal([osc.vr["u"]], [100.0])
    with pytest.raises(FMICallException):
        s.doStep(0.0, 1.0)
    x = s.getReal([osc.vr["x"]])[0]
    assert abs(x - 2.0) < 1e-6
    message = log.records[-1][2]
    assert "the oscillator left its range at t = " in message and "x_max = 2" in message
    if osc.fmi_version == "2.0":  # where the closed form reaches x_max first
        t = np.linspace(0.0, 1.0, 1000001)
        crossing = t[np.argmax(closed_form(t, 0.0, 0.0, 100.0) >= 2.0)]
        assert abs(s.getRealStatus(fmi2LastSuccessfulTime) - crossing) < 2e-6
    s.freeInstance()


def test_fmu_states_continue_bit_for_bit(osc):
    """A restored FMU state continues as the original did, output for output, bits included
    (the layer restarts the solver at a snapshot in the original too)."""
    s = osc.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()

    def run(k0, k1):
        out = []
        for k in range(k0, k1):
            s.setReal([osc.vr["u"]], [np.sin(0.1 * k)])
            s.doStep(k * 1e-3, 1e-3)
            out.append(tuple(s.getReal([osc.vr["x"], osc.vr["v"]])))
        return out

    run(0, 50)
    state = s.getFMUstate()
    first = run(50, 150)
    s.setFMUstate(state)
    assert run(50, 150) == first
    s.freeFMUstate(state)
    s.freeInstance()
