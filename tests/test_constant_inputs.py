"""The constant-input fast path: where the master sets the inputs a step held constant to the
same values again, the FMU takes the next step without forming the samples and the hold's
test (the core's inputs_as_loaded). The outputs must be those of the full path bit for bit,
and any change the master makes (a value, a restored state) must take the full path.

The full path is forced here by setting each input to another value first and then to its
own within the same communication point: the FMU then sees a change, the step the same
inputs."""
import numpy as np
import pytest

from piga_fmu.driver import INPUTS, OUTPUTS

pytestmark = pytest.mark.both_standards

H = 1e-3
BASE = {"a_x0": 9.81, "a_y0": 0.0, "a_z0": -0.0, "omega_x0": 0.0, "omega_y0": 1e-3,
        "omega_z0": -2e-3, "domega_x0": 0.0, "domega_y0": 0.0, "domega_z0": 0.0}


def quiet(*args):
    pass


def inputs_at(k, jump_at):
    """Constant inputs with one rate jump at step jump_at and a force change 30 steps on."""
    v = dict(BASE)
    if k >= jump_at:
        v["omega_y0"] = 0.02
    if k >= jump_at + 30:
        v["a_x0"] = 9.5
    return v


def set_inputs(fmu, s, values, full_path):
    vr = [fmu.vr[n] for n in INPUTS]
    if full_path:  # another value first: the FMU sees a change, the step the same inputs
        s.setReal(vr, [values[n] + 1.0 for n in INPUTS])
    s.setReal(vr, [values[n] for n in INPUTS])


def run(fmu, full_path, n=120, jump_at=40, snapshot_at=None):
    """Outputs at every communication point. With snapshot_at: an FMU state taken at that
    point (inputs set, before its step), the run on to the end, the state restored and the
    run from there repeated: (the first pass's outputs from there, the repeat's)."""
    s = fmu.instantiate(logger=quiet)
    s.setupExperiment(tolerance=1e-8, startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    out_vr = [fmu.vr[n] for n in OUTPUTS]

    def steps(first, take_state):
        out, state = [], None
        for k in range(first, n):
            set_inputs(fmu, s, inputs_at(k, jump_at), full_path)
            if take_state and k == snapshot_at:
                state = s.getFMUState()
            s.doStep(k * H, H)
            out.append(s.getReal(out_vr))
        return np.array(out), state

    out, state = steps(0, snapshot_at is not None)
    if state is None:
        s.freeInstance()
        return out
    s.setFMUState(state)
    s.freeFMUState(state)
    repeat, _ = steps(snapshot_at, False)
    s.freeInstance()
    return out[snapshot_at:], repeat


def bits(a):
    return np.ascontiguousarray(a).view(np.uint64)


def test_same_inputs_again_give_the_full_paths_outputs_bit_for_bit(fmu):
    fast, full = run(fmu, False), run(fmu, True)
    assert fast.shape == full.shape == (120, len(OUTPUTS))
    assert np.array_equal(bits(fast), bits(full))
    # the jumps reach the outputs: a fast path that held the old inputs on would miss them
    steady = run(fmu, False, jump_at=10**9)
    assert np.array_equal(bits(fast[:40]), bits(steady[:40]))
    assert not np.array_equal(fast[40:], steady[40:])


def test_a_restored_state_takes_the_inputs_it_holds(fmu):
    """The state is taken after the jump's inputs are set and before its step; the instance
    goes on with them to the end, where its hold is constant at the new rate. After the
    restore the master's same values are no change to the instance's variables, but are to
    the restored hold: the repeat must be the first pass again."""
    first, repeat = run(fmu, False, snapshot_at=40)
    assert repeat.shape == (80, len(OUTPUTS))
    assert np.array_equal(bits(repeat), bits(first))
