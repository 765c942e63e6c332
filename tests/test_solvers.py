"""The integrator per regime (issue 16): CVODE's BDF for the stiff servo loop, ARKODE's
explicit Runge-Kutta (Fehlberg 13-7-8) for the free gimbals, chosen by the parameter
`solver` (auto by default); rtol means what it says in both, and with constant inputs the
result does not depend on the communication grid."""
import ctypes

import numpy as np
import pytest

from piga_fmu import simulate

from test_meaningless_results import deserialize, serialized

W, F = 0.5, 1.5
CASES = {
    # Fig. 3: free gimbals, a rate about the input axis
    "open_loop": (dict(servo_on=False), dict(a_x0=9.81, omega_x0=10.0), 0.1),
    # the servo loop with rates on all three axes
    "servo_on": (dict(), dict(a_x0=9.81, omega_x0=2.0, omega_y0=2.0, omega_z0=2.0), 0.1),
    # a 1.5 Hz rate sampled at 1 ms with its derivative
    "sampled_sine": (dict(), lambda t: dict(
        a_x0=9.81, omega_y0=W * np.sin(2 * np.pi * F * t),
        domega_y0=W * 2 * np.pi * F * np.cos(2 * np.pi * F * t)), 1e-3),
}


def alpha(fmu, case, rtol, step=None, solver=None, t_end=20.0):
    params, inputs, h = CASES[case]
    if solver is not None:
        params = dict(params, solver=solver)
    return simulate(fmu, t_end, step or h, params=params, inputs=inputs, rtol=rtol,
                    outputs=("alpha",))["alpha"]


@pytest.mark.parametrize("servo, method", [(False, 2), (True, 1)])
def test_auto_is_erk_for_free_gimbals_and_bdf_for_the_servo(fmu, servo, method):
    params, inputs = dict(servo_on=servo), dict(a_x0=9.81, omega_x0=2.0, omega_y0=1.0)
    runs = [simulate(fmu, 1.0, 0.01, params=dict(params, solver=s), inputs=inputs,
                     outputs=("alpha",))["alpha"] for s in (0, method, 3 - method)]
    assert np.array_equal(runs[0], runs[1])      # auto is this method
    assert not np.array_equal(runs[0], runs[2])  # and the other one differs


@pytest.mark.parametrize("case", sorted(CASES))
def test_rtol_1e8_means_what_it_says(fmu, case):
    """Over 20 s at rtol 1e-8 the error of alpha (against rtol 1e-13) is at most
    10 rtol max|alpha|. Measured: 6.3 (open loop; CVODE's BDF gave 156), 0.0, 0.0."""
    reference = alpha(fmu, case, 1e-13)
    error = np.max(np.abs(alpha(fmu, case, 1e-8) - reference))
    assert error <= 10 * 1e-8 * np.max(np.abs(reference)), error


@pytest.mark.parametrize("case", ["open_loop", "servo_on"])
def test_constant_inputs_give_a_grid_independent_result(fmu, case):
    """alpha(20 s) over communication steps of 0.1, 0.01 and 1e-3 s agrees within 10 rtol
    max|alpha| at rtol 1e-8. Measured: 6.3 (open loop; BDF: 1.2e-4 rad, 190), 0.00."""
    runs = [alpha(fmu, case, 1e-8, step=h) for h in (0.1, 0.01, 1e-3)]
    ends = [r[-1] for r in runs]
    scale = max(np.max(np.abs(r)) for r in runs)
    assert max(ends) - min(ends) <= 10 * 1e-8 * scale, ends


def test_the_solver_is_part_of_the_fmu_state(fmu, log):
    """A state taken from a free-gimbal run (ERK) and restored into an instance set up for
    the servo (BDF) continues as the original, bit for bit."""
    def started(params):
        s = fmu.instantiate(logger=log)
        s.setupExperiment(tolerance=1e-8, startTime=0.0)
        fmu.set_values(s, params)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.setReal([fmu.vr["a_x0"], fmu.vr["omega_x0"]], [9.81, 10.0])
        return s

    def run_on(s, k0, n):
        out = []
        for k in range(k0, k0 + n):
            s.doStep(k * 0.01, 0.01)
            out.append(s.getReal([fmu.vr["alpha"], fmu.vr["beta"]]))
        return np.array(out)

    a = started(dict(servo_on=False))
    run_on(a, 0, 50)
    blob = serialized(fmu, a)
    original = run_on(a, 50, 100)
    b = started(dict(servo_on=True))
    status, copy = deserialize(b, blob)
    assert status == 0
    assert b.fmi2SetFMUstate(b.component, copy) == 0
    assert np.array_equal(run_on(b, 50, 100), original)
    b.fmi2FreeFMUstate(b.component, ctypes.byref(copy))
    for s in (a, b):
        s.freeInstance()


@pytest.mark.parametrize("rtol", [1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 0.1])
@pytest.mark.parametrize("servo", [False, True])
def test_every_accepted_tolerance_runs_at_the_edge_of_the_input_ranges(fmu, log, rtol, servo):
    """fmi2SetupExperiment accepts rtol 1e-14 .. 0.1: each runs with the fastest rate allowed
    on each axis (at 1e-14 the first step failed with CV_TOO_MUCH_ACC above 1.1 rad/s on y0
    before the momenta's error weights got their relative part)."""
    for axis in "xyz":
        s = fmu.instantiate(logger=log)
        s.setupExperiment(tolerance=rtol, startTime=0.0)
        fmu.set_values(s, dict(servo_on=servo))
        s.enterInitializationMode()
        s.exitInitializationMode()
        fmu.set_values(s, {"a_x0": 9.81, f"omega_{axis}0": 20.0})
        for k in range(50):
            s.doStep(k * 2e-3, 2e-3)
        assert np.isfinite(s.getReal([fmu.vr["alpha"]])[0])
        s.freeInstance()


# --- the automatic choice follows the inputs' regime (issue 16, item 4) --------------------

def held_sine(t):
    """What a master without derivatives sends: the sampled rate only (a zero-order hold)."""
    return dict(a_x0=9.81, omega_y0=W * np.sin(2 * np.pi * F * t))


def events(fmu, log, inputs, t_end, params=None, rtol=1e-8):
    s = fmu.instantiate(logger=log)
    s.setDebugLogging(True, ["logEvents"])
    r = simulate(fmu, t_end, 1e-3, params=params, inputs=inputs, rtol=rtol,
                 outputs=("alpha",), instance=s)
    s.freeInstance()
    return r["alpha"], [m for _, _, m in log.records if " from t = " in m]


def test_a_master_without_derivatives_gets_the_one_step_method(fmu, log):
    """Servo on, auto: inputs that jump at every communication step move the integration to
    the one-step exponential integrator exprb43 after two such steps (BDF would restart at
    order 1 each step), and the result is still the hold's exact solution: alpha(10 s) within
    1e-9 rad of the held inputs at rtol 1e-12 with BDF, as with the fixed `arkode_erk`, which
    stays ARKODE's ERKStep."""
    alpha_auto, switches = events(fmu, log, held_sine, 10.0)
    assert len(switches) == 1 and "exprb43 from t = 0.002 " in switches[0], switches
    alpha_erk, _ = events(fmu, log, held_sine, 10.0, params=dict(solver=2))
    reference = simulate(fmu, 10.0, 1e-3, params=dict(solver=1), inputs=held_sine,
                         rtol=1e-12, outputs=("alpha",))["alpha"]
    assert abs(alpha_auto[-1] - reference[-1]) <= 1e-9
    assert abs(alpha_erk[-1] - reference[-1]) <= 1e-9


def test_held_inputs_under_a_right_hand_side_that_moves_inside_the_step(fmu, log):
    """Held inputs where dz/dt moves with t inside each step (the rotor's speed hunting at
    40 Hz): exprb43 takes f's time derivative (its non-autonomous form), and alpha(2 s) stays
    within 1e-9 rad of the same inputs at rtol 1e-12 with BDF."""
    params = dict(H_hunting=0.01, H_hunting_frequency=40.0)
    alpha_auto, switches = events(fmu, log, held_sine, 2.0, params=params)
    assert len(switches) == 1 and "exprb43 from t = " in switches[0], switches
    reference = simulate(fmu, 2.0, 1e-3, params=dict(params, solver=1), inputs=held_sine,
                         rtol=1e-12, outputs=("alpha",))["alpha"]
    assert abs(alpha_auto[-1] - reference[-1]) <= 1e-9


def test_smooth_inputs_bring_bdf_back(fmu, log):
    """Held samples for 0.5 s, then constant inputs: ERK, then CVODE again two steps later."""
    def inputs(t):
        return held_sine(t) if t < 0.5 else held_sine(0.5)
    _, switches = events(fmu, log, inputs, 1.0)
    assert len(switches) == 2, switches
    assert "exprb43 from t = 0.002 " in switches[0]
    assert "CVODE from t = 0.50" in switches[1] and "smooth again" in switches[1], switches


@pytest.mark.parametrize("params", [dict(), dict(solver=1), dict(servo_on=False)],
                         ids=["auto, one jump", "BDF forced", "servo off"])
def test_no_switch_for_one_jump_a_forced_method_or_the_free_gimbals(fmu, log, params):
    one_jump = (lambda t: dict(a_x0=9.81, omega_y0=0.0 if t < 0.3 else 1.0)) if not params \
        else held_sine
    _, switches = events(fmu, log, one_jump, 1.0, params=params)
    assert switches == []


@pytest.mark.parametrize("repeated", [(), (100,), (100, 150)], ids=["jumps", "first-repeated",
                                                                   "two-repeated"])
def test_the_regime_is_part_of_the_fmu_state(fmu, log, repeated):
    """A state taken while the held inputs run on the held regime's integrator continues bit
    for bit after restoring it into a new instance (whose own choice would start with BDF),
    also where a step's inputs repeat the step before's (no jump, so no restart of the
    original, while the copy restarts after the restore)."""
    def run_on(s, k0, n):
        out = []
        for k in range(k0, k0 + n):
            k_in = k - 1 if k in repeated else k
            s.setReal([fmu.vr["a_x0"], fmu.vr["omega_y0"]],
                      list(held_sine(k_in * 1e-3).values()))
            s.doStep(k * 1e-3, 1e-3)
            out.append(s.getReal([fmu.vr["alpha"], fmu.vr["beta"]]))
        return np.array(out)

    def started():
        s = fmu.instantiate(logger=log)
        s.setupExperiment(tolerance=1e-8, startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s

    a = started()
    run_on(a, 0, 100)
    blob = serialized(fmu, a)
    original = run_on(a, 100, 200)
    b = started()
    status, copy = deserialize(b, blob)
    assert status == 0 and b.fmi2SetFMUstate(b.component, copy) == 0
    assert np.array_equal(run_on(b, 100, 200), original)
    b.fmi2FreeFMUstate(b.component, ctypes.byref(copy))
    for s in (a, b):
        s.freeInstance()
