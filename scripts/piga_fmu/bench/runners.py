"""The measurements of the benchmark, each on its one scenario: the C master and bare CVODE
(as subprocesses), the FMU through fmpy and the reference model with scipy, the repetition
helpers and the accuracy measure. Each runner returns a dict with wall_s and, where asked,
alpha on the SAMPLE grid."""
import os
import statistics
import time

import numpy as np

from .. import reference_model as rm
from ..driver import simulate
from .programs import BARE, DRIVER, OUT, SNAP_SO, run_json

AX, OMEGA = 9.81, (2.0, 2.0, 2.0)
INPUTS = {"a_x0": AX, "omega_x0": OMEGA[0], "omega_y0": OMEGA[1], "omega_z0": OMEGA[2]}
RTOL = 1e-8
NOMINAL = np.array([1.0, 1.0, 1e-3, 1e-2, 1e-4, 1e-3])   # as STATE_NOMINAL in model.c
SAMPLE = 1e-2                 # accuracy grid
T0 = time.perf_counter()


def log(msg):
    print(f"[{time.perf_counter() - T0:6.1f} s] {msg}", flush=True)


def load():
    return "%.2f" % os.getloadavg()[0]


def median(xs):
    return statistics.median(xs)


# --- runners: each returns a dict with wall_s and alpha (on the 1e-2 s grid) ---------------
def alpha_file(tag):
    return os.path.join(OUT, f"alpha_{tag}.txt")


def c_driver(step, t_end, extra=(), env=None, tag=None, so=SNAP_SO):
    cmd = [DRIVER, "--so", so, "--step", repr(step), "--tend", repr(t_end),
           "--rtol", repr(RTOL), "--ax", repr(AX), "--omega", ",".join(map(repr, OMEGA)),
           "--sample-step", repr(SAMPLE)] + list(extra)
    return run_with_alpha(cmd, env, tag)


def run_with_alpha(cmd, env, tag):
    """Run a C program; with a tag, also have it write alpha samples and load them."""
    if tag:
        cmd = cmd + ["--alpha-out", alpha_file(tag)]
    r = run_json(cmd, env)
    if tag:
        r["alpha"] = np.loadtxt(alpha_file(tag))
    return r


def bare(out_step, t_end, mode, rtol=RTOL, extra=(), env=None, tag=None):
    cmd = [BARE, "--mode", mode, "--out-step", repr(out_step), "--tend", repr(t_end),
           "--rtol", repr(rtol), "--ax", repr(AX), "--omega", ",".join(map(repr, OMEGA)),
           "--sample-step", repr(max(SAMPLE, out_step))] + list(extra)
    return run_with_alpha(cmd, env, tag)


def fmpy_run(fmu, step, t_end):
    slave = fmu.instantiate()
    try:
        t0 = time.perf_counter()
        res = simulate(fmu, t_end, step=step, inputs=INPUTS, rtol=RTOL, outputs=("alpha",),
                       instance=slave)
        wall = time.perf_counter() - t0
    finally:
        slave.freeInstance()
    every = int(round(SAMPLE / step))
    return {"wall_s": wall, "alpha": res["alpha"][::every]}


def scipy_run(method, rtol, t_end, params, step=1e-3):
    from scipy.integrate import solve_ivp
    inputs = rm.constant_inputs(a0=(AX, 0.0, 0.0), w0=OMEGA)
    n = int(round(t_end / step))
    t_eval = np.arange(n + 1) * step
    p = rm._p(params)
    t0 = time.perf_counter()
    sol = solve_ivp(rm.rhs, (0.0, t_end), np.zeros(6), method=method, t_eval=t_eval,
                    rtol=rtol, atol=rtol * NOMINAL, args=(p, inputs))
    wall = time.perf_counter() - t0
    if not sol.success:
        raise SystemExit(f"solve_ivp {method} failed: {sol.message}")
    every = int(round(SAMPLE / step))
    return {"wall_s": wall, "alpha": sol.y[0][::every], "rhs_evals": int(sol.nfev),
            "jac_evals": int(sol.njev), "rtol": rtol}


def scipy_cosim(method, rtol, t_end, params, step=1e-3):
    """The reference model used the way a master uses the FMU: one solve_ivp per
    communication step, restarted from the previous end state."""
    from scipy.integrate import solve_ivp
    inputs = rm.constant_inputs(a0=(AX, 0.0, 0.0), w0=OMEGA)
    p = rm._p(params)
    y = np.zeros(6)
    n = int(round(t_end / step))
    nfev = 0
    t0 = time.perf_counter()
    for k in range(n):
        sol = solve_ivp(rm.rhs, (k * step, (k + 1) * step), y, method=method, rtol=rtol,
                        atol=rtol * NOMINAL, args=(p, inputs))
        y = sol.y[:, -1]
        nfev += sol.nfev
    return {"wall_s": time.perf_counter() - t0, "rhs_evals": nfev, "n": n}


def interleaved(fns, reps):
    """Run the measurements of fns (name -> fn) round-robin, reps times each, so that a
    change of machine load during the run hits all of them alike; median wall time."""
    runs = {k: [] for k in fns}
    for i in range(reps):
        for k, fn in fns.items():
            runs[k].append(fn())
        log("  rep %d/%d: %s (load %s)" % (i + 1, reps, ", ".join(
            f"{k} {v[-1]['wall_s']:.4f} s" for k, v in runs.items()), load()))
    out = {}
    for k, v in runs.items():
        out[k] = dict(v[-1])
        out[k]["walls"] = [r["wall_s"] for r in v]
        out[k]["wall_s"] = median(out[k]["walls"])
    return out


def repeat(fn, reps, what):
    runs = []
    for i in range(reps):
        runs.append(fn())
        log(f"  {what}: rep {i + 1}/{reps} {runs[-1]['wall_s']:.4f} s (load {load()})")
    best = dict(runs[-1])
    best["walls"] = [r["wall_s"] for r in runs]
    best["wall_s"] = median(best["walls"])
    return best


def max_err(alpha, ref):
    n = min(len(alpha), len(ref))
    if len(alpha) != len(ref):
        log(f"  warning: {len(alpha)} vs {len(ref)} accuracy samples")
    return float(np.max(np.abs(np.asarray(alpha[:n]) - ref[:n])))
