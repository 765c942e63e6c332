"""Performance benchmark of the PIGA FMU (a benchmark, not a test: it never fails on a
target, it reports them). One process, everything on the same scenario:

    a_x0 = 9.81 m/s2, omega_x0 = omega_y0 = omega_z0 = 2 rad/s constant, servo on, default
    parameters (modelDescription.xml start values), zero initial state, rtol 1e-8,
    atol = rtol * (1, 1, 1e-3, 1e-2, 1e-4, 1e-3), 100 s simulated (10 s with --quick)

Measured side by side:
  (a) the FMU through fmpy (piga_fmu.driver's FMU2Slave loop), steps 1e-2, 1e-3, 1e-4 s
  (b) the FMU through a C master (bench/c/bench_driver.c, dlopen, no Python)
  (c) the reference Python model (piga_fmu.reference_model) with scipy solve_ivp, LSODA
      and BDF, rtol tuned until its error matches the FMU's at the 1e-3 s step
  (d) bare CVODE on the same right-hand side (bench/c/bare_cvode.c, model.c + servo.c
      compiled directly), CV_NORMAL to each output, and with CVodeSetStopTime per output
Accuracy of each: max |alpha - alpha_ref| on the 1e-2 s grid, alpha_ref = bare CVODE at
rtol 1e-12. Then: cost vs simulated time, per-step cost and RSS over 1e7 steps, malloc calls
inside doStep (LD_PRELOAD interposer), a callgrind profile, and solver experiments.

    piga-fmu bench            # full run (about 2 min on 2 cores)
    piga-fmu bench --quick    # 10 s simulated, 1 repetition (about 20 s)

The FMU is snapshotted from build/PIGA.fmu into build/bench/ first (run `make fmu` before,
or pass --make), and the C programs are compiled from the snapshot's own sources/ (the exact
model.c/servo.c of the benchmarked binary; bench.programs). Results also go to
build/bench/results.json.

Modules: programs (the C programs and their build), runners (the measurements), callgrind
(the profile), suite (the whole run and its report).
"""
from .suite import add_arguments, run  # the `piga-fmu bench` command

__all__ = ["add_arguments", "run"]
