#!/usr/bin/env python3
"""Parameter sweeps and Monte Carlo studies of build/PIGA.fmu on dask.distributed.

A study is one JSON file (scripts/studies/*.json; format in docs/sweeps.md and STUDY_KEYS
below): the FMU parameters to vary (a grid, or distributions for Monte Carlo), the scenarios
or identification experiments each run performs, the outputs to record and a seed. Every run
is one point of parameter space, evaluated by FMU simulations inside a dask worker; its
inputs and outputs become one row of a Parquet file, <out>/<name>.parquet.

    .venv/bin/python scripts/sweep.py run scripts/studies/tolerance_mc.json      # LocalCluster
    .venv/bin/python scripts/sweep.py run STUDY --workers 4                       # 4 processes
    .venv/bin/python scripts/sweep.py run STUDY --scheduler tcp://127.0.0.1:8786  # a cluster
    .venv/bin/python scripts/sweep.py run STUDY --serial                          # no dask
    .venv/bin/python scripts/sweep.py report                # build/report/sweeps.md + figures
    .venv/bin/python scripts/sweep.py bench STUDY --runs 16 --workers 1,2

Guarantees:
- determinism: run i draws its parameters from SeedSequence(seed, spawn_key=(i,)), in the
  driver, so results do not depend on worker count, scheduling order or resumption;
- every run is recorded: an FMU error (fmpy's FMICallException, an invalid parameter, a
  CVODE failure) gives status "failed" with the exception and the FMU's logged errors in
  `message`; a servo that loses the null (|beta| > abort_beta) "diverged"; a run over its
  wall-clock budget "timeout";
- resume: finished rows are flushed as Parquet part files while the study runs
  (<out>/<name>.parts/), merged into <out>/<name>.parquet at the end; a restarted study
  skips every run already in either. A lost dask worker's tasks are rescheduled by dask.
"""
import argparse
import atexit
import copy
import hashlib
import itertools
import json
import os
import shutil
import signal
import socket
import sys
import tempfile
import threading
import time
from dataclasses import dataclass

import numpy as np

SCRIPTS = os.path.dirname(os.path.abspath(__file__))
if SCRIPTS not in sys.path:
    sys.path.insert(0, SCRIPTS)

import error_model as em  # noqa: E402
import identify as idf  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from piga_fmu import DEFAULT_FMU, INPUTS, PigaFmu, REPO, STATUS, simulate  # noqa: E402

STUDIES = os.path.join(SCRIPTS, "studies")
DEFAULT_OUT = os.path.join(REPO, "build", "studies")
DEFAULT_REPORT = os.path.join(REPO, "build", "report")
G = 9.80665

STUDY_KEYS = {
    "name": "identifier: results in <out>/<name>.parquet",
    "description": "text (a string or a list of lines)",
    "seed": "integer; run i draws from numpy SeedSequence(seed, spawn_key=(i,))",
    "design": "'grid' (Cartesian product, last parameter fastest) or 'monte_carlo'",
    "n_runs": "monte_carlo: number of samples (may be raised later: runs 0..n-1 stay)",
    "fixed": "FMU parameter overrides common to every run",
    "seed_parameter": "optional Integer FMU parameter (noise_seed) set from each run's seed",
    "parameters": "name -> spec, see parameter_values / sample_parameter",
    "task": "'simulate' (scenarios + metrics) or 'identify' (eq. (6) coefficients)",
    "simulate": "simulate settings, see SIMULATE_DEFAULTS",
    "scenarios": "simulate: list of {name, inputs, motion (optional), params (optional)}",
    "identify": "identify settings, see IDENTIFY_DEFAULTS",
    "outputs": "simulate: metric names (METRICS); identify: coefficient names",
    "report": "{'kind': 'histograms'} or {'kind': 'heatmap', 'x', 'y', 'maps'}",
}
# Keys that define what a run computes: the hash of these guards resumption.
RUN_DEFINING = ("seed", "design", "fixed", "seed_parameter", "parameters", "task",
                "simulate", "scenarios", "identify", "outputs")

SIMULATE_DEFAULTS = dict(
    duration=4.0,           # [s] of every scenario
    step=1e-3,              # [s] communication step
    rtol=1e-8,
    analysis_start=1.0,     # [s] alpha_dot / a_comp metrics use t >= this
    beta_metric_start=0.1,  # [s] max |beta| and max |M_D| use t >= this
    abort_beta=0.05,        # [rad] |beta| above this: the servo lost the null, stop the run
    max_wall_s=60.0,        # [s] wall-clock budget of one scenario
)
IDENTIFY_DEFAULTS = dict(
    rtol=1e-10,
    abort_beta=0.05,
    max_wall_s=120.0,
    # K_x, K_xx: constant a_x0 at each level, 1 s each, samples after 0.5 s
    scale_factor=dict(levels=[G, -G], duration=1.0),
    # identify.py's cross-axis rate oscillation (quick mode: 10 s)
    cross_axis=dict(duration=10.0, amplitude=0.05, freqs=[1.3, 0.7], phases=[0.0, 1.0]),
    # identify.py's quadratic rates (quick mode: 8 outer-gimbal positions)
    quadratic_rates=dict(positions=8, rate=0.15, duration=1.5),
)
# coefficient -> experiment of the identify task
COEFFICIENT_EXPERIMENT = {
    "K_x": "scale_factor", "K_xx": "scale_factor",
    "delta_y": "cross_axis", "delta_z": "cross_axis",
    "dDelta_y": "cross_axis", "dDelta_z": "cross_axis",
    "Delta_yy": "quadratic_rates", "Delta_zz": "quadratic_rates",
    "Delta_yz": "quadratic_rates",
}
# metric of one simulate scenario -> (description, how the worst case over scenarios is taken)
METRICS = {
    "max_abs_beta": ("max |beta| [rad], t >= beta_metric_start", "max"),
    "max_abs_M_D": ("max |M_D| [N m], t >= beta_metric_start", "max"),
    "alpha_dot_mean": ("mean alpha_dot [rad/s], t >= analysis_start", "maxabs"),
    "alpha_dot_err_rms": ("RMS of alpha_dot minus the quasi-static model at beta = 0 (an "
                          "ideal servo) [rad/s], t >= analysis_start", "max"),
    "alpha_dot_err_mean": ("mean of the same [rad/s]: the velocity drift it causes", "maxabs"),
    "a_comp_err_rms": ("RMS of a_comp - a_x0 [m/s2], t >= analysis_start", "max"),
}
STATUS_ORDER = ("ok", "diverged", "timeout", "failed")  # worst last


# --- the study file ------------------------------------------------------------------------
def fmu_parameter_defaults(fmu_path):
    """Start values of the FMU's parameters, read from its modelDescription.xml."""
    from fmpy import read_model_description
    values = {}
    for v in read_model_description(fmu_path).modelVariables:
        if v.causality == "parameter":
            if v.type == "Real":
                values[v.name] = float(v.start)
            elif v.type == "Boolean":
                values[v.name] = v.start in ("true", "1", True)
            else:
                values[v.name] = int(v.start)
    return values


def load_study(study, fmu_path=DEFAULT_FMU):
    """The study (a path or a dict) with defaults filled in, nominal values resolved from the
    FMU and, for identify, the harmonic each coefficient is summarised by."""
    if isinstance(study, (str, os.PathLike)):
        with open(study) as f:
            study = json.load(f)
    s = copy.deepcopy(study)
    unknown = set(s) - set(STUDY_KEYS)
    if unknown:
        raise ValueError(f"unknown study keys {sorted(unknown)}; known: {sorted(STUDY_KEYS)}")
    for key in ("name", "seed", "design", "parameters", "task", "outputs"):
        if key not in s:
            raise ValueError(f"study lacks '{key}'")
    if s["design"] not in ("grid", "monte_carlo"):
        raise ValueError(f"design must be 'grid' or 'monte_carlo', not {s['design']!r}")
    if s["design"] == "monte_carlo" and "n_runs" not in s:
        raise ValueError("a monte_carlo study needs n_runs")
    defaults = fmu_parameter_defaults(fmu_path)
    s.setdefault("fixed", {})
    for name in list(s["fixed"]) + list(s["parameters"]) + [s.get("seed_parameter")]:
        if name is not None and name not in defaults:
            raise ValueError(f"{name} is not a parameter of the FMU")
    if s.get("seed_parameter") and not isinstance(defaults[s["seed_parameter"]], int):
        raise ValueError(f"seed_parameter {s['seed_parameter']} must be an Integer parameter")
    nominal_all = {**defaults, **s["fixed"]}
    for name, spec in s["parameters"].items():
        spec.setdefault("nominal", nominal_all[name])
    if s["task"] == "simulate":
        s["simulate"] = {**SIMULATE_DEFAULTS, **s.get("simulate", {})}
        if not s.get("scenarios"):
            raise ValueError("a simulate study needs scenarios")
        for m in s["outputs"]:
            if m not in METRICS:
                raise ValueError(f"unknown metric {m}; known: {sorted(METRICS)}")
    elif s["task"] == "identify":
        ident = {**IDENTIFY_DEFAULTS, **s.get("identify", {})}
        for exp in ("scale_factor", "cross_axis", "quadratic_rates"):
            ident[exp] = {**IDENTIFY_DEFAULTS[exp], **s.get("identify", {}).get(exp, {})}
        for c in s["outputs"]:
            if c not in COEFFICIENT_EXPERIMENT:
                raise ValueError(f"cannot identify {c}; known: {sorted(COEFFICIENT_EXPERIMENT)}")
        nominal_params = {**nominal_all, **{k: v["nominal"] for k, v in s["parameters"].items()}}
        corr = corrected_harmonics(nominal_params, s["outputs"])
        ident["harmonic"] = {c: int(np.argmax(np.abs(corr[c]))) for c in s["outputs"]}
        ident["nominal_corrected"] = {c: corr[c].tolist() for c in s["outputs"]}
        s["identify"] = ident
    else:
        raise ValueError(f"task must be 'simulate' or 'identify', not {s['task']!r}")
    s["fmu_defaults"] = defaults
    s["hash"] = study_hash(s)
    return s


def study_hash(s):
    blob = json.dumps({k: s.get(k) for k in RUN_DEFINING}, sort_keys=True, default=float)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def run_seed(study_seed, index):
    """The seed of run `index`: independent of how many runs there are and of their order."""
    ss = np.random.SeedSequence(int(study_seed), spawn_key=(int(index),))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def fmu_seed(seed):
    """A run seed as a value of an Integer FMU parameter (1 .. 2^31 - 1)."""
    return 1 + seed % (2 ** 31 - 1)


def parameter_values(spec):
    """Grid values: {"values": [...]} or {"scale": [...]} (multiples of the nominal)."""
    if "values" in spec:
        return [float(v) for v in spec["values"]]
    if "scale" in spec:
        return [float(spec["nominal"]) * float(k) for k in spec["scale"]]
    raise ValueError(f"grid parameter needs 'values' or 'scale': {spec}")


def sample_parameter(spec, rng):
    """One Monte Carlo draw: uniform {rel} (nominal (1 + U(-rel, rel))) or {low, high};
    normal {rel_sd} (nominal (1 + N(0, rel_sd^2))) or {mean, sd}."""
    nominal, dist = float(spec["nominal"]), spec.get("dist", "uniform")
    if dist == "uniform":
        if "rel" in spec:
            return nominal * (1.0 + rng.uniform(-spec["rel"], spec["rel"]))
        return rng.uniform(spec["low"], spec["high"])
    if dist == "normal":
        if "rel_sd" in spec:
            return nominal * (1.0 + spec["rel_sd"] * rng.standard_normal())
        return spec["mean"] + spec["sd"] * rng.standard_normal()
    raise ValueError(f"unknown distribution {dist!r}")


def design(s):
    """Every run of the study: dicts {run, seed, params}."""
    names = list(s["parameters"])
    integer = {n for n, v in s["fmu_defaults"].items() if type(v) is int}
    cast = lambda n, v: int(round(v)) if n in integer else float(v)  # noqa: E731
    runs = []
    if s["design"] == "grid":
        grids = [parameter_values(s["parameters"][n]) for n in names]
        for i, point in enumerate(itertools.product(*grids)):
            runs.append(dict(run=i, seed=run_seed(s["seed"], i),
                             params={n: cast(n, v) for n, v in zip(names, point)}))
    else:
        for i in range(int(s["n_runs"])):
            seed = run_seed(s["seed"], i)
            rng = np.random.default_rng(seed)
            runs.append(dict(run=i, seed=seed,
                             params={n: cast(n, sample_parameter(s["parameters"][n], rng))
                                     for n in names}))
    if s.get("seed_parameter"):
        for r in runs:
            r["params"][s["seed_parameter"]] = fmu_seed(r["seed"])
    return runs


def fmu_fingerprint(path):
    """Identity of an FMU's content (model description and binaries, not the zip's time
    stamps): the first 12 hex digits of a SHA-256."""
    import zipfile
    h = hashlib.sha256()
    with zipfile.ZipFile(path) as z:
        for name in sorted(z.namelist()):
            if name == "modelDescription.xml" or name.startswith("binaries/"):
                h.update(name.encode())
                h.update(z.read(name))
    return h.hexdigest()[:12]


def task_spec(s):
    """What a worker needs to execute a run (small, picklable)."""
    keys = ("name", "task", "fixed", "simulate", "scenarios", "identify", "outputs",
            "fmu_defaults")
    return {k: s[k] for k in keys if k in s}


# --- in the worker: one PigaFmu per process ---------------------------------------------------
_FMU_CACHE = {}
_FMU_LOCK = threading.Lock()


def get_fmu(path):
    """The unpacked FMU, loaded once per worker process (fmpy objects are not picklable, and
    unpacking per run would cost more than a short run)."""
    st = os.stat(path)
    key = (os.path.abspath(path), st.st_size, st.st_mtime_ns)
    with _FMU_LOCK:
        fmu = _FMU_CACHE.get(key)
        if fmu is None:
            fmu = PigaFmu(path)
            _FMU_CACHE[key] = fmu
            atexit.register(fmu.close)
        return fmu


def worker_info():
    return f"{socket.gethostname()}:{os.getpid()}"


class FmuLog:
    """The FMU's messages of one run: distinct warnings, and errors for failure messages."""

    def __init__(self):
        self.records = []

    def __call__(self, status, category, message):
        self.records.append((status, message))

    def warnings(self):
        return list(dict.fromkeys(m for s, m in self.records if STATUS[s] == "WARNING"))

    def errors(self):
        return list(dict.fromkeys(m for s, m in self.records if s >= 2))  # discard and worse

    def servo_unstable(self):
        return any("servo loop" in m and "unstable" in m for m in self.warnings())


class RunAborted(Exception):
    """A simulation stopped by the sweep: kind 'diverged' or 'timeout'."""

    def __init__(self, kind, message):
        super().__init__(message)
        self.kind = kind


def simulate_checked(fmu, log, t_end, step, params, inputs, rtol, outputs,
                     abort_beta=None, max_wall_s=None):
    """scripts/piga_fmu.simulate with the sweep's guards: stops with RunAborted when |beta|
    exceeds abort_beta (an unstable servo otherwise whirls the gimbals until CVODE gives up,
    after minutes of wall time) or the wall-clock budget is spent. Returns (times, U, values)
    with U the nine inputs at every communication point."""
    names = list(dict.fromkeys(list(outputs) + ["beta"]))
    i_beta = names.index("beta")
    U = np.zeros((int(round(t_end / step)) + 1, len(INPUTS)))
    wall0 = time.perf_counter()

    def guard(k, t, u, row):
        for name, value in (u or {}).items():
            U[k, INPUTS.index(name)] = value
        if abort_beta is not None and abs(row[i_beta]) > abort_beta:
            raise RunAborted("diverged", f"|beta| = {abs(row[i_beta]):.3g} rad > "
                             f"abort_beta {abort_beta:g} rad at t = {t:.3f} s")
        if max_wall_s is not None and time.perf_counter() - wall0 > max_wall_s:
            raise RunAborted("timeout", f"wall-clock budget {max_wall_s:g} s spent at "
                             f"t = {t:.3f} s of {t_end:g} s")

    slave = fmu.instantiate(name="sweep", logger=log)
    mark = len(log.records)
    try:
        r = simulate(fmu, t_end, step, params=params, inputs=inputs, rtol=rtol, outputs=names,
                     instance=slave, on_point=guard)
    except FMICallException:
        # beta can pass abort_beta and the FMU's own servo-lost limit (0.5 rad) in one step
        lost = [m for _, m in log.records[mark:] if "the servo lost the inner gimbal" in m]
        if lost:
            raise RunAborted("diverged", lost[-1]) from None
        raise
    finally:
        slave.freeInstance()
    return r.time, U, r.outputs


def failure_message(exc, log):
    msg = f"{type(exc).__name__}: {exc}"
    errors = log.errors()
    if errors:
        msg += " | FMU: " + " | ".join(errors[-3:])
    return msg


def worst(statuses):
    return max(statuses, key=STATUS_ORDER.index) if statuses else "ok"


def execute_run(spec, run, fmu_path):
    """Execute one run (inside a dask worker or in-process): returns its result row. Never
    raises for an FMU problem: the row says what went wrong."""
    wall0 = time.perf_counter()
    row = {"run": run["run"], "seed": run["seed"]}
    row.update({f"param.{k}": v for k, v in run["params"].items()})
    log = FmuLog()
    params = {**spec["fixed"], **run["params"]}
    try:
        fmu = get_fmu(fmu_path)
        task = TASKS[spec["task"]]
        status, message, outputs = task(spec, fmu, log, params, run)
    except Exception as exc:  # noqa: BLE001: anything unexpected is recorded, not lost
        status, message, outputs = "failed", failure_message(exc, log), {}
    row.update(outputs)
    row.update(status=status, message=message, warnings=" | ".join(log.warnings()),
               servo_unstable=log.servo_unstable(), wall_s=time.perf_counter() - wall0,
               worker=worker_info())
    return row


# --- task: simulate scenarios ------------------------------------------------------------------
def scenario_inputs(sc):
    """Constant inputs, or t -> dict with a base motion: the scenario suite's own
    run_scenarios.curve_inputs, so both tools read a scenario the same way."""
    constants = {k: float(v) for k, v in sc.get("inputs", {}).items()}
    if not sc.get("motion"):
        return constants
    from run_scenarios import curve_inputs  # imported only when a scenario moves
    return curve_inputs({}, dict(sc, inputs=constants))


def scenario_metrics(p, times, U, v, cfg):
    a = times >= cfg["analysis_start"]
    b = times >= cfg["beta_metric_start"]
    x = tuple(U[a, i] for i in range(len(INPUTS))) + (p.get("M_Y2R", 0.0),)
    ideal = em.quasi_static_alpha_dot(p, x, v["alpha"][a], 0.0)
    err = v["alpha_dot"][a] - ideal
    return {
        "max_abs_beta": float(np.max(np.abs(v["beta"][b]))),
        "max_abs_M_D": float(np.max(np.abs(v["M_D"][b]))),
        "alpha_dot_mean": float(np.mean(v["alpha_dot"][a])),
        "alpha_dot_err_rms": float(np.sqrt(np.mean(err ** 2))),
        "alpha_dot_err_mean": float(np.mean(err)),
        "a_comp_err_rms": float(np.sqrt(np.mean((v["a_comp"][a] - U[a, 0]) ** 2))),
    }


def linear_stability(p):
    """Largest real part of the closed-loop poles of the linearised servo loop
    (scripts/servo_design.py, the model of the FMU's Routh-Hurwitz warning): without and with
    the inertial coupling M12 = -J_X2Y2 of the two axes, whose right-half-plane zero at H/M12
    (4000 rad/s for the paper's J_X2Y2) the design once neglected."""
    import servo_design
    if not p.get("servo_on", True):
        return float("nan"), float("nan")

    def max_pole(q):
        G_num, G_den, K_num, K_den = servo_design.loop_polynomials(q)
        char = np.polyadd(np.polymul(K_num, G_num), np.polymul(K_den, G_den))
        return float(np.max(np.roots(char).real))
    return max_pole({**p, "J_X2Y2": 0.0}), max_pole(p)


def task_simulate(spec, fmu, log, params, run):
    cfg = spec["simulate"]
    p_all = {**spec["fmu_defaults"], **params}
    out, statuses, messages = {}, [], []
    pole, pole_m12 = linear_stability(p_all)
    out.update(linear_stable=bool(pole < 0), linear_max_pole_real=pole,
               linear_stable_m12=bool(pole_m12 < 0), linear_max_pole_real_m12=pole_m12)
    for sc in spec["scenarios"]:
        name = sc["name"]
        sc_params = {**params, **sc.get("params", {})}
        try:
            times, U, v = simulate_checked(
                fmu, log, cfg["duration"], cfg["step"], sc_params, scenario_inputs(sc),
                cfg["rtol"], ("alpha", "alpha_dot", "beta", "M_D", "a_comp"),
                abort_beta=cfg["abort_beta"], max_wall_s=cfg["max_wall_s"])
            metrics = scenario_metrics({**p_all, **sc.get("params", {})}, times, U, v, cfg)
            status = "ok"
        except RunAborted as exc:
            status, metrics = exc.kind, {}
            messages.append(f"{name}: {exc}")
        except Exception as exc:  # noqa: BLE001: an FMU error in one scenario
            status, metrics = "failed", {}
            messages.append(f"{name}: {failure_message(exc, log)}")
        statuses.append(status)
        out[f"{name}.status"] = status
        for m in spec["outputs"]:
            out[f"{name}.{m}"] = metrics.get(m, float("nan"))
    all_ok = all(st == "ok" for st in statuses)
    for m in spec["outputs"]:
        vals = np.array([out[f"{sc['name']}.{m}"] for sc in spec["scenarios"]])
        if not all_ok:
            out[m] = float("nan")
        elif METRICS[m][1] == "max":
            out[m] = float(np.max(vals))
        else:
            out[m] = float(vals[np.argmax(np.abs(vals))])
    return worst(statuses), " ; ".join(messages), out


# --- task: identify eq. (6) coefficients --------------------------------------------------------
def corrected_harmonics(p, names):
    """Harmonic vectors (1, cos a, sin a, cos 2a, sin 2a) of the corrected analytic
    coefficients at beta = 0 for parameters p (identify.analytic_harmonics, vectorised)."""
    p = {**em.params_with(), **p}
    named = em.paper_named(em.corrected_coefficients(p, idf.ALPHA_GRID, 0.0))
    basis = idf.harmonic_basis(idf.ALPHA_GRID)
    out = {}
    for n in names:
        values = np.broadcast_to(np.asarray(named[n], float), idf.ALPHA_GRID.shape)
        out[n] = np.linalg.lstsq(basis, values, rcond=None)[0]
    return out


def ident_samples(fmu, log, cfg, duration, inputs, params, t_from=0.5, every=10, step=1e-3):
    """identify.run through simulate_checked: samples every `every` steps after t_from."""
    params = dict(params, M_Y2R=0.0)
    times, U, v = simulate_checked(fmu, log, duration, step, params, inputs, cfg["rtol"],
                                   ("alpha", "alpha_dot"), abort_beta=cfg["abort_beta"],
                                   max_wall_s=cfg["max_wall_s"])
    keep = (times >= t_from) & (np.arange(len(times)) % every == 0)
    x = np.vstack([U[keep].T, np.zeros(int(keep.sum()))])
    return idf.Samples(v["alpha_dot"][keep], v["alpha"][keep], x)


def ident_experiment(name, fmu, log, cfg, params):
    """(samples, regressors) of one identification experiment."""
    if name == "scale_factor":
        e = cfg["scale_factor"]
        samples = idf.Samples.concat([ident_samples(fmu, log, cfg, e["duration"],
                                                    dict(a_x0=a), params)
                                      for a in e["levels"]])
        regressors = (idf.constant_term("K_x", lambda s: idf.X(s, idf.A_X))
                      + idf.constant_term("K_xx", lambda s: idf.X(s, idf.A_X) ** 2))
        return samples, regressors
    if name == "cross_axis":
        e = cfg["cross_axis"]
        inputs = idf.oscillation("yz", e["amplitude"], e["freqs"], e["phases"], dict(a_x0=G))
        samples = ident_samples(fmu, log, cfg, e["duration"], inputs, params)
        return samples, idf.EXPERIMENTS["cross-axis rate oscillation"]["regressors"]
    if name == "quadratic_rates":
        e = cfg["quadratic_rates"]
        w = e["rate"]
        positions = np.linspace(0, 2 * np.pi, e["positions"] + 1)[:-1]
        samples = idf.Samples.concat([
            ident_samples(fmu, log, cfg, e["duration"], dict(omega_y0=wy, omega_z0=wz),
                          dict(params, alpha_start=float(a0)), t_from=e["duration"] - 0.5)
            for a0 in positions
            for wy, wz in ((w, 0), (-w, 0), (0, w), (0, -w), (w, w), (w, -w))])
        return samples, idf.EXPERIMENTS["quadratic rates"]["regressors"]
    raise KeyError(name)


def task_identify(spec, fmu, log, params, run):
    cfg = spec["identify"]
    p_all = {**spec["fmu_defaults"], **params}
    corr = corrected_harmonics(p_all, spec["outputs"])
    experiments = list(dict.fromkeys(COEFFICIENT_EXPERIMENT[c] for c in spec["outputs"]))
    out, statuses, messages = {}, [], []
    for exp in experiments:
        try:
            samples, regressors = ident_experiment(exp, fmu, log, cfg, params)
            result = idf.fit(samples, regressors)
            out[f"{exp}.rms_residual"] = result.rms_residual
            status = "ok"
        except RunAborted as exc:
            status, result = exc.kind, None
            messages.append(f"{exp}: {exc}")
        except Exception as exc:  # noqa: BLE001
            status, result = "failed", None
            messages.append(f"{exp}: {failure_message(exc, log)}")
        statuses.append(status)
        for c in spec["outputs"]:
            if COEFFICIENT_EXPERIMENT[c] != exp:
                continue
            k = cfg["harmonic"][c]
            out[f"{c}.corrected"] = float(corr[c][k])
            out[f"{c}.corrected_vec"] = corr[c].tolist()
            if result is None:
                continue
            vec = idf.as_vector(idf.identified(result, c)[0])
            out[c] = float(vec[k])
            out[f"{c}.id_vec"] = vec.tolist()
            out[f"{c}.relerr"] = float(np.linalg.norm(vec - corr[c]) / np.linalg.norm(corr[c]))
    return worst(statuses), " ; ".join(messages), out


TASKS = {"simulate": task_simulate, "identify": task_identify}


# --- result files --------------------------------------------------------------------------------
def schema(s):
    import pyarrow as pa
    f = [("run", pa.int64()), ("seed", pa.uint64()), ("status", pa.string()),
         ("message", pa.string()), ("warnings", pa.string()), ("servo_unstable", pa.bool_())]
    integer = {n for n, v in s["fmu_defaults"].items() if type(v) is int}
    names = list(s["parameters"]) + ([s["seed_parameter"]] if s.get("seed_parameter") else [])
    f += [(f"param.{n}", pa.int64() if n in integer else pa.float64()) for n in names]
    if s["task"] == "simulate":
        f += [("linear_stable", pa.bool_()), ("linear_max_pole_real", pa.float64()),
              ("linear_stable_m12", pa.bool_()), ("linear_max_pole_real_m12", pa.float64())]
        f += [(m, pa.float64()) for m in s["outputs"]]
        for sc in s["scenarios"]:
            f += [(f"{sc['name']}.status", pa.string())]
            f += [(f"{sc['name']}.{m}", pa.float64()) for m in s["outputs"]]
    else:
        exps = dict.fromkeys(COEFFICIENT_EXPERIMENT[c] for c in s["outputs"])
        f += [(f"{e}.rms_residual", pa.float64()) for e in exps]
        for c in s["outputs"]:
            f += [(c, pa.float64()), (f"{c}.corrected", pa.float64()),
                  (f"{c}.relerr", pa.float64()), (f"{c}.id_vec", pa.list_(pa.float64())),
                  (f"{c}.corrected_vec", pa.list_(pa.float64()))]
    f += [("fmu", pa.string()), ("wall_s", pa.float64()), ("worker", pa.string())]
    meta = {"study": json.dumps({k: v for k, v in s.items() if k != "fmu_defaults"},
                                default=float),
            "study_hash": s["hash"]}
    return pa.schema(f, metadata=meta)


def result_path(s, out_dir):
    return os.path.join(out_dir, f"{s['name']}.parquet")


def parts_dir(s, out_dir):
    return os.path.join(out_dir, f"{s['name']}.parts")


def _check_hash(table, s, path):
    h = (table.schema.metadata or {}).get(b"study_hash", b"").decode()
    if h != s["hash"]:
        raise RuntimeError(f"{path} was written by a different version of study "
                           f"{s['name']} (hash {h or 'none'}, now {s['hash']}): use --fresh "
                           "to discard it, or another --out")


def read_rows(s, out_dir):
    """Every result row so far (the merged file, then the part files, later ones winning),
    as a dict run -> row."""
    import pyarrow.parquet as pq
    files = []
    if os.path.exists(result_path(s, out_dir)):
        files.append(result_path(s, out_dir))
    pdir = parts_dir(s, out_dir)
    if os.path.isdir(pdir):
        files += sorted(os.path.join(pdir, f) for f in os.listdir(pdir)
                        if f.endswith(".parquet"))
    rows = {}
    for path in files:
        table = pq.read_table(path)
        _check_hash(table, s, path)
        for row in table.to_pylist():
            rows[row["run"]] = row
    return rows


class ResultWriter:
    """Buffers finished rows and flushes them as numbered part files (written to a temporary
    name, then renamed, so a part is either complete or absent)."""

    def __init__(self, s, out_dir, batch_rows, batch_seconds):
        self.s, self.schema = s, schema(s)
        self.dir = parts_dir(s, out_dir)
        os.makedirs(self.dir, exist_ok=True)
        existing = [f for f in os.listdir(self.dir) if f.endswith(".parquet")]
        self.next_part = 1 + max([int(f[5:10]) for f in existing], default=-1)
        self.batch_rows, self.batch_seconds = batch_rows, batch_seconds
        self.pending, self.last_flush = [], time.monotonic()

    def add(self, row):
        self.pending.append(row)
        if (len(self.pending) >= self.batch_rows
                or time.monotonic() - self.last_flush >= self.batch_seconds):
            self.flush()

    def flush(self):
        import pyarrow as pa
        import pyarrow.parquet as pq
        self.last_flush = time.monotonic()
        if not self.pending:
            return
        table = pa.Table.from_pylist(self.pending, schema=self.schema)
        path = os.path.join(self.dir, f"part-{self.next_part:05d}.parquet")
        pq.write_table(table, path + ".tmp")
        os.replace(path + ".tmp", path)
        self.next_part += 1
        self.pending = []


def consolidate(s, out_dir):
    """Merge the result file and the part files into one file sorted by run; remove the parts."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    rows = read_rows(s, out_dir)
    path = result_path(s, out_dir)
    table = pa.Table.from_pylist([rows[k] for k in sorted(rows)], schema=schema(s))
    pq.write_table(table, path + ".tmp")
    os.replace(path + ".tmp", path)
    shutil.rmtree(parts_dir(s, out_dir), ignore_errors=True)
    return table


def read_results(study, out_dir=DEFAULT_OUT, fmu_path=DEFAULT_FMU):
    """The results of a study as a list of row dicts sorted by run."""
    s = study if isinstance(study, dict) and "hash" in study else load_study(study, fmu_path)
    rows = read_rows(s, out_dir)
    return [rows[k] for k in sorted(rows)]


# --- progress ----------------------------------------------------------------------------------
class Progress:
    """A one-line text bar on stderr (a line per 10 % when stderr is not a terminal)."""

    def __init__(self, name, total, done, enabled=True, stream=None):
        self.name, self.total, self.done0, self.done = name, total, done, done
        self.failed, self.enabled = 0, enabled and total > 0
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.t0, self.last_decile = time.monotonic(), -1
        self.show()

    def update(self, status):
        self.done += 1
        self.failed += status != "ok"
        self.show()

    def show(self):
        if not self.enabled:
            return
        frac = self.done / self.total
        new = self.done - self.done0
        dt = time.monotonic() - self.t0
        rate = new / dt if dt > 0 and new else 0.0
        eta = (self.total - self.done) / rate if rate else float("nan")
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        line = (f"{self.name} [{bar}] {self.done}/{self.total} runs, {self.failed} not ok, "
                f"{rate:.2f} runs/s, ETA {eta:.0f} s")
        if self.tty:
            self.stream.write("\r" + line)
        elif int(10 * frac) > self.last_decile or self.done == self.total:
            self.last_decile = int(10 * frac)
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self):
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


# --- execution -----------------------------------------------------------------------------------
@dataclass
class StudyRun:
    study: dict
    path: str          # the merged result file
    total: int         # runs in the study
    skipped: int       # already in the results when started
    executed: int      # executed now
    elapsed: float     # [s] from the first submission to the last result
    complete: bool


def open_client(scheduler=None, n_workers=2):
    """A dask Client: to `scheduler` if given, else to a new LocalCluster of n_workers worker
    processes with one thread each on loopback. Returns (client, cluster or None)."""
    from dask.distributed import Client, LocalCluster
    if scheduler:
        client = Client(scheduler)
        ensure_workers_can_import(client)
        return client, None
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address="127.0.0.1:0")
    return Client(cluster), cluster


def ensure_workers_can_import(client, timeout=60.0):
    """The scheduler (it unpickles the task graph) and the workers of an existing cluster
    need this directory's modules. The scheduler gets scripts/ on its sys.path (a shared
    file system is assumed, as for the FMU path); workers that cannot import them get
    scripts/ uploaded to their nannies (dask's UploadDirectory, which also serves workers
    that join or restart later) and are restarted, inheriting the nanny's sys.path."""
    import site
    import sweep
    client.run_on_scheduler(site.addsitedir, SCRIPTS)
    try:
        client.run(sweep.worker_info)
        return
    except Exception:  # noqa: BLE001: typically ModuleNotFoundError: No module named 'sweep'
        pass
    from distributed.diagnostics.plugin import UploadDirectory
    n = len(client.scheduler_info()["workers"])
    client.register_plugin(UploadDirectory(
        SCRIPTS, restart_workers=True, update_path=True,
        skip_words=("__pycache__", "bench", "studies")))
    deadline = time.monotonic() + timeout
    while True:
        try:
            client.wait_for_workers(max(1, n), timeout=max(1.0, deadline - time.monotonic()))
            client.run(sweep.worker_info)
            return
        except Exception:  # noqa: BLE001
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)


def run_study(study, out_dir=DEFAULT_OUT, *, fmu_path=DEFAULT_FMU, scheduler=None,
              n_workers=2, serial=False, client=None, limit=None, fresh=False,
              retry_failed=False, allow_fmu_change=False, batch_rows=None,
              batch_seconds=10.0, progress=True):
    """Run every run of the study that is not in its results yet; returns a StudyRun.

    serial: in this process without dask; client: an existing dask Client to use; else
    scheduler (address) or a new LocalCluster of n_workers processes. limit: execute at most
    this many runs now (the rest on a later call). retry_failed: execute again the runs whose
    status is not ok. batch_rows / batch_seconds: flush a part file when this many rows are
    pending or this long after the previous flush. Results of another FMU build (column
    `fmu`, see fmu_fingerprint) are refused unless allow_fmu_change."""
    s = study if isinstance(study, dict) and "hash" in study else load_study(study, fmu_path)
    fmu_path = os.path.abspath(fmu_path)
    os.makedirs(out_dir, exist_ok=True)
    if fresh:
        shutil.rmtree(parts_dir(s, out_dir), ignore_errors=True)
        if os.path.exists(result_path(s, out_dir)):
            os.remove(result_path(s, out_dir))
    done = read_rows(s, out_dir)
    fingerprint = fmu_fingerprint(fmu_path)
    other = sorted({r["fmu"] for r in done.values()} - {fingerprint})
    if other and not allow_fmu_change:
        raise RuntimeError(f"results in {out_dir} for {s['name']} come from another FMU build "
                           f"({', '.join(map(str, other))}; this one is {fingerprint}): use "
                           "--fresh, another --out, or --allow-fmu-change to mix them")
    runs = design(s)
    todo = [r for r in runs if r["run"] not in done
            or (retry_failed and done[r["run"]]["status"] != "ok")]
    skipped = len(runs) - len(todo)
    if limit is not None:
        todo = todo[:limit]
    spec = task_spec(s)
    import sweep  # tasks must refer to this module by name, also when run as __main__
    fn = sweep.execute_run
    writer = ResultWriter(s, out_dir, batch_rows or (1 if serial else 2 * n_workers),
                          batch_seconds)
    bar = Progress(s["name"], skipped + len(todo), skipped, enabled=progress)
    executed, t0 = 0, time.monotonic()
    own_client = cluster = None
    old_term = signal.signal(signal.SIGTERM, _raise_interrupt) \
        if threading.current_thread() is threading.main_thread() else None
    try:
        if serial:
            for r in todo:
                row = fn(spec, r, fmu_path)
                row["fmu"] = fingerprint
                writer.add(row)
                executed += 1
                bar.update(row["status"])
        elif todo:
            from dask.distributed import as_completed
            if client is None:
                own_client, cluster = open_client(scheduler, n_workers)
                client = own_client
            n_slots = max(1, 2 * len(client.scheduler_info()["workers"]))
            queue = iter(todo)
            pending = as_completed()

            by_key = {}

            def submit(r):
                key = f"{s['name']}-{s['hash']}-run-{r['run']}"
                by_key[key] = r
                pending.add(client.submit(fn, spec, r, fmu_path, pure=False, key=key))
            for r in itertools.islice(queue, n_slots):
                submit(r)
            for fut in pending:
                try:
                    row = fut.result()
                except Exception as exc:  # noqa: BLE001: e.g. KilledWorker: recorded
                    r = by_key[fut.key]
                    row = {"run": r["run"], "seed": r["seed"], "status": "failed",
                           "message": f"{type(exc).__name__}: {exc}", "warnings": "",
                           **{f"param.{k}": v for k, v in r["params"].items()}}
                fut.release()
                row["fmu"] = fingerprint
                writer.add(row)
                executed += 1
                bar.update(row["status"])
                nxt = next(queue, None)
                if nxt is not None:
                    submit(nxt)
    finally:
        writer.flush()
        bar.close()
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()
    elapsed = time.monotonic() - t0
    consolidate(s, out_dir)
    return StudyRun(s, result_path(s, out_dir), len(runs), skipped, executed, elapsed,
                    skipped + executed == len(runs))


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


# --- report ------------------------------------------------------------------------------------
def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def status_counts(rows):
    counts = {st: 0 for st in STATUS_ORDER}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return counts


def _fmt(x, digits=3):
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def _description(s):
    d = s.get("description", "")
    return " ".join(d) if isinstance(d, list) else d


def _parameter_lines(s):
    lines = []
    for name, spec in s["parameters"].items():
        nominal = spec["nominal"]
        if s["design"] == "grid":
            vals = spec.get("scale")
            what = (f"x {', '.join(f'{v:g}' for v in vals)} of {nominal:g}" if vals
                    else ", ".join(f"{v:g}" for v in spec["values"]))
        elif spec.get("dist", "uniform") == "uniform":
            what = (f"uniform +-{100 * spec['rel']:g} % about {nominal:g}" if "rel" in spec
                    else f"uniform [{spec['low']:g}, {spec['high']:g}]")
        else:
            what = (f"normal, sd {100 * spec['rel_sd']:g} % of {nominal:g}" if "rel_sd" in spec
                    else f"normal, mean {spec['mean']:g}, sd {spec['sd']:g}")
        lines.append(f"- `{name}`: {what}")
    return lines


def report_histograms(s, rows, out_dir):
    """Monte Carlo of identified coefficients: figures, table and summary lines."""
    plt = _plt()
    ok = [r for r in rows if r["status"] == "ok"]
    coefs = s["outputs"]
    harm = s["identify"]["harmonic"]
    nominal = {c: s["identify"]["nominal_corrected"][c][harm[c]] for c in coefs}
    ncol = 3
    nrow = (len(coefs) + ncol - 1) // ncol
    figs = {}
    for kind in ("values", "errors"):
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.0 * nrow), squeeze=False)
        for ax, c in zip(axes.flat, coefs):
            ident = np.array([r[c] for r in ok])
            corr = np.array([r[f"{c}.corrected"] for r in ok])
            label = f"{c} [{idf.HARMONICS[harm[c]]}]"
            if kind == "values":
                rel_i = 100 * (ident - nominal[c]) / abs(nominal[c])
                rel_c = 100 * (corr - nominal[c]) / abs(nominal[c])
                bins = np.histogram_bin_edges(np.r_[rel_i, rel_c], 25)
                ax.hist(rel_c, bins, histtype="stepfilled", alpha=0.4, label="corrected analytic")
                ax.hist(rel_i, bins, histtype="step", lw=1.5, label="identified (FMU)")
                ax.set_xlabel(f"deviation from nominal {nominal[c]:.4g} [%]")
            else:
                err = 100 * (ident - corr) / np.abs(corr)
                ax.hist(err, 25, histtype="stepfilled", alpha=0.6, color="C2")
                ax.set_xlabel("(identified - corrected) / |corrected| [%]")
            ax.set_title(label, fontsize=10)
            ax.grid(alpha=0.3)
        for ax in list(axes.flat)[len(coefs):]:
            ax.axis("off")
        if kind == "values":
            axes.flat[0].legend(fontsize=8)
        fig.suptitle(f"{s['name']}: {len(ok)} samples, "
                     + ("coefficient values" if kind == "values" else
                        "identification error against the corrected analytic value"))
        fig.tight_layout()
        path = os.path.join(out_dir, f"{s['name']}_{kind}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        figs[kind] = os.path.basename(path)

    pnames = list(s["parameters"])
    P = np.array([[r[f"param.{n}"] for n in pnames] for r in ok]) if ok else np.zeros((0, 0))
    table = ["| coefficient | harmonic | nominal (corrected) | corrected: sd, 95 % range | "
             "identified: sd | identified - corrected: mean +- sd | max vector error | "
             "identify tolerance | most correlated parameter |",
             "|---|---|---|---|---|---|---|---|---|"]
    summary = []
    for c in coefs:
        ident = np.array([r[c] for r in ok])
        corr = np.array([r[f"{c}.corrected"] for r in ok])
        relerr = np.array([r[f"{c}.relerr"] for r in ok])
        nom = abs(nominal[c])
        rc = 100 * (corr - nominal[c]) / nom
        err = 100 * (ident - corr) / np.abs(corr)
        lo, hi = np.percentile(rc, [2.5, 97.5])
        tol = idf.TOLERANCE.get(c, (np.nan, ""))[0]
        corrs = [abs(np.corrcoef(P[:, j], corr)[0, 1]) if np.std(P[:, j]) > 0 else 0
                 for j in range(len(pnames))]
        j = int(np.argmax(corrs))
        table.append(f"| {c} | {idf.HARMONICS[harm[c]]} | {nominal[c]:.5g} | "
                     f"{np.std(rc):.3g} %, [{lo:+.3g}, {hi:+.3g}] % | "
                     f"{np.std(100 * (ident - nominal[c]) / nom):.3g} % | "
                     f"{np.mean(err):+.3g} +- {np.std(err):.2g} % | {np.max(relerr):.2e} "
                     f"({np.sum(relerr > tol)} over) | {tol:g} | {pnames[j]} "
                     f"(r = {corrs[j]:.2f}) |")
        summary.append(f"{c}: corrected spread sd {np.std(rc):.3g} % of nominal; "
                       f"identified - corrected {np.mean(err):+.3g} +- {np.std(err):.2g} %; "
                       f"max vector error {np.max(relerr):.2e} (tolerance {tol:g})")
    lines = table + ["", f"![coefficient values]({figs['values']})", "",
                     f"![identification error]({figs['errors']})"]
    return lines, summary


def _grid_axes(s, rows, x, y):
    xs = sorted({r[f"param.{x}"] for r in rows})
    ys = sorted({r[f"param.{y}"] for r in rows})
    return xs, ys


def _scale_label(s, name, value):
    nominal = s["parameters"][name]["nominal"]
    return f"{value / nominal:g}"


def report_heatmap(s, rows, out_dir):
    """Grid over two parameters: heat maps, matrices and summary lines."""
    plt = _plt()
    rep = s["report"]
    x, y, maps = rep["x"], rep["y"], rep["maps"]
    xs, ys = _grid_axes(s, rows, x, y)
    cell = {(r[f"param.{x}"], r[f"param.{y}"]): r for r in rows}
    nom_x, nom_y = s["parameters"][x]["nominal"], s["parameters"][y]["nominal"]
    fig, axes = plt.subplots(1, len(maps), figsize=(6.4 * len(maps), 5.4), squeeze=False)
    for ax, m in zip(axes.flat, maps):
        Z = np.full((len(ys), len(xs)), np.nan)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                r = cell.get((xv, yv))
                if r is not None and r["status"] == "ok":
                    Z[i, j] = r[m]
        with np.errstate(divide="ignore"):
            im = ax.imshow(np.log10(Z), origin="lower", cmap="viridis", aspect="auto")
        cb = fig.colorbar(im, ax=ax)
        cb.set_label(f"log10 {m}")
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                r = cell.get((xv, yv))
                if r is None:
                    continue
                mark = {"diverged": "x", "failed": "F", "timeout": "T"}.get(r["status"], "")
                if r["status"] == "ok" and m == "max_abs_beta" and r[m] <= 1e-3:
                    mark = "."
                if mark:
                    ax.text(j, i, mark, ha="center", va="center", fontsize=11,
                            color="white" if r["status"] == "ok" else "black")
                if r["servo_unstable"]:
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False,
                                               hatch="///", ec="red", lw=0))
                elif not r["linear_stable_m12"]:
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False,
                                               hatch="\\\\", ec="magenta", lw=0))
                if np.isclose(xv, nom_x) and np.isclose(yv, nom_y):
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False,
                                               ec="orange", lw=2.5))
        ax.set_xticks(range(len(xs)), [_scale_label(s, x, v) for v in xs])
        ax.set_yticks(range(len(ys)), [_scale_label(s, y, v) for v in ys])
        ax.set_xlabel(f"{x} / {nom_x:g}")
        ax.set_ylabel(f"{y} / {nom_y:g}")
        ax.set_title(f"{m} (worst over {len(s['scenarios'])} scenarios)", fontsize=10)
    fig.suptitle(f"{s['name']}: red /// = FMU warns 'servo loop unstable', magenta \\\\ = "
                 "unstable only with the M12 coupling, x = diverged (|beta| > "
                 f"{s['simulate']['abort_beta']:g} rad), F = FMU error, T = timeout,\n"
                 ". = max |beta| <= 1e-3 rad (the paper's bound), orange box = default gains",
                 fontsize=9)
    fig.tight_layout()
    png = f"{s['name']}.png"
    fig.savefig(os.path.join(out_dir, png), dpi=110)
    plt.close(fig)

    lines = []
    for m in maps:
        lines += [f"{m} (worst over the scenarios; rows {y} / {nom_y:g}, columns {x} / "
                  f"{nom_x:g}; U = FMU warned the loop is unstable, div = diverged):", "",
                  "| " + f"{y} \\ {x} | " + " | ".join(_scale_label(s, x, v) for v in xs) + " |",
                  "|---" * (len(xs) + 1) + "|"]
        for yv in reversed(ys):
            cells = []
            for xv in xs:
                r = cell.get((xv, yv))
                if r is None:
                    cells.append("")
                    continue
                txt = _fmt(r[m], 2) if r["status"] == "ok" else {
                    "diverged": "div", "failed": "FAIL", "timeout": "time"}[r["status"]]
                cells.append(("U " if r["servo_unstable"] else "") + txt)
            lines.append(f"| {_scale_label(s, y, yv)} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += [f"![servo gain map]({png})"]

    n_unstable = sum(r["servo_unstable"] for r in rows)
    agree = sum(bool(r["servo_unstable"]) == (not r["linear_stable_m12"]) for r in rows)
    ok = [r for r in rows if r["status"] == "ok"]
    in_spec = [r for r in ok if r["max_abs_beta"] <= 1e-3]

    def confusion(key):
        st = [r for r in rows if r[key]]
        un = [r for r in rows if not r[key]]
        return (sum(r["status"] == "ok" for r in st), len(st),
                sum(r["status"] != "ok" for r in un), len(un))
    c0, c1 = confusion("linear_stable"), confusion("linear_stable_m12")
    summary = [f"{len(rows)} gain pairs: the FMU warned 'servo loop unstable' for {n_unstable}; "
               f"its Routh-Hurwitz test agrees with the poles of servo_design.py's plant "
               f"(with M12) for {agree}/{len(rows)}",
               f"{len(ok)} ran the whole envelope subset without losing the null; "
               f"{len(in_spec)} keep max |beta| <= 1e-3 rad (the paper's bound)",
               f"plant without M12: {c0[0]}/{c0[1]} linearly stable pairs ran, "
               f"{c0[2]}/{c0[3]} unstable ones diverged; with the M12 coupling: "
               f"{c1[0]}/{c1[1]} stable ran, {c1[2]}/{c1[3]} unstable diverged"]
    d = cell.get(min(cell, key=lambda k: abs(k[0] / nom_x - 1) + abs(k[1] / nom_y - 1)))
    if d is not None and d["status"] == "ok":
        summary.append("default gains: " + ", ".join(f"{m} {_fmt(d[m])}" for m in s["outputs"]))
    for m in maps:
        if ok:
            b = min(ok, key=lambda r: r[m])
            bx, by = _scale_label(s, x, b[f"param.{x}"]), _scale_label(s, y, b[f"param.{y}"])
            summary.append(f"lowest {m}: {_fmt(b[m])} at {x} x{bx}, {y} x{by}")
    return lines, summary


def study_report(s, rows, out_dir):
    """Markdown section and summary lines of one study."""
    counts = status_counts(rows)
    wall = [r["wall_s"] for r in rows if r.get("wall_s") is not None]
    head = [f"## {s['name']}", "", _description(s), "",
            f"Study file `scripts/studies/{s['name']}.json` (hash {s['hash']}), design "
            f"{s['design']}, seed {s['seed']}, task {s['task']}. Parameters:", ""]
    head += _parameter_lines(s)
    if s.get("fixed"):
        head += ["", "Fixed: " + ", ".join(f"`{k}` = {v:g}" for k, v in s["fixed"].items())]
    head += ["", f"Runs: {len(rows)}, " + ", ".join(f"{k} {v}" for k, v in counts.items())
             + f"; {sum(wall):.0f} s of worker time ({np.mean(wall) if wall else 0:.2f} s per "
             "run).", ""]
    bad = [r for r in rows if r["status"] == "failed"][:5]
    if bad:
        head += ["Failed runs (first 5):", ""] + [f"- run {r['run']}: {r['message']}"
                                                 for r in bad] + [""]
    kind = s.get("report", {}).get("kind", "histograms" if s["task"] == "identify" else None)
    if kind == "histograms":
        body, summary = report_histograms(s, rows, out_dir)
    elif kind == "heatmap":
        body, summary = report_heatmap(s, rows, out_dir)
    else:
        body, summary = [], []
    summary = [f"{len(rows)} runs: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v)] \
        + summary
    return head + body + ["", "Summary:", ""] + [f"- {x}" for x in summary] + [""], summary


def write_report(studies, out_dir=DEFAULT_OUT, report_dir=DEFAULT_REPORT,
                 fmu_path=DEFAULT_FMU, command="scripts/sweep.py report"):
    """build/report/sweeps.md for the studies that have results; returns {name: summary}."""
    os.makedirs(report_dir, exist_ok=True)
    lines = ["# Parameter sweeps and Monte Carlo studies", "",
             f"Generated by `{command}` from the Parquet results in "
             f"`{os.path.relpath(out_dir, REPO)}/`; method in docs/sweeps.md.", ""]
    summaries = {}
    for study in studies:
        s = load_study(study, fmu_path)
        rows = read_results(s, out_dir)
        if not rows:
            continue
        section, summary = study_report(s, rows, report_dir)
        lines += section
        summaries[s["name"]] = summary
    path = os.path.join(report_dir, "sweeps.md")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path, summaries


# --- benchmark ---------------------------------------------------------------------------------
COMPARE_IGNORE = ("wall_s", "worker")


def comparable(rows):
    """Rows without the fields that legitimately differ between executions."""
    return [{k: v for k, v in r.items() if k not in COMPARE_IGNORE} for r in rows]


def same_rows(a, b):
    """Equal rows, NaN equal to NaN."""
    def norm(v):
        if isinstance(v, float) and np.isnan(v):
            return "nan"
        if isinstance(v, list):
            return [norm(x) for x in v]
        return v
    return [{k: norm(v) for k, v in r.items()} for r in comparable(a)] == \
        [{k: norm(v) for k, v in r.items()} for r in comparable(b)]


def bench(study, n_runs, worker_counts, fmu_path=DEFAULT_FMU, serial=True):
    """Throughput of the first n_runs of a study: in-process (serial) and on LocalClusters of
    each worker count, measured one after another in this process. Workers are warmed up
    (modules imported, FMU unpacked) before the clock starts; cluster start-up is reported
    separately. Returns a list of dicts and whether all executions gave identical rows."""
    s = load_study(study, fmu_path)
    results, reference = [], None
    configs = (["serial"] if serial else []) + [int(n) for n in worker_counts]
    for cfg in configs:
        out = tempfile.mkdtemp(prefix="sweep_bench_")
        try:
            client = cluster = None
            t_start = 0.0
            if cfg != "serial":
                t0 = time.monotonic()
                client, cluster = open_client(None, cfg)
                import sweep
                client.run(sweep.get_fmu, os.path.abspath(fmu_path))
                t_start = time.monotonic() - t0
            else:
                get_fmu(os.path.abspath(fmu_path))
            r = run_study(s, out, fmu_path=fmu_path, serial=cfg == "serial", client=client,
                          limit=n_runs, progress=False, n_workers=1 if cfg == "serial" else cfg)
            rows = read_results(s, out)
            if reference is None:
                reference = rows
            results.append(dict(config=cfg, runs=r.executed, elapsed=r.elapsed,
                                rate=r.executed / r.elapsed, startup=t_start,
                                run_wall=float(np.mean([x["wall_s"] for x in rows])),
                                identical=same_rows(rows, reference)))
        finally:
            if client is not None:
                client.close()
                cluster.close()
            shutil.rmtree(out, ignore_errors=True)
    return results


# --- command line ------------------------------------------------------------------------------
def default_studies():
    return sorted(os.path.join(STUDIES, f) for f in os.listdir(STUDIES) if f.endswith(".json"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run studies (resuming), then write the report")
    run.add_argument("studies", nargs="*", help="study JSON files (default: scripts/studies/*)")
    run.add_argument("--out", default=DEFAULT_OUT, help="result directory (build/studies)")
    run.add_argument("--report", default=DEFAULT_REPORT, help="report directory (build/report)")
    run.add_argument("--no-report", action="store_true")
    run.add_argument("--fmu", default=DEFAULT_FMU)
    run.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    run.add_argument("--scheduler", help="address of an existing dask scheduler")
    run.add_argument("--serial", action="store_true", help="run in this process, no dask")
    run.add_argument("--limit", type=int, help="execute at most this many runs per study now")
    run.add_argument("--fresh", action="store_true", help="discard existing results")
    run.add_argument("--retry-failed", action="store_true",
                     help="execute again the runs whose status is not ok")
    run.add_argument("--allow-fmu-change", action="store_true",
                     help="resume with results of another FMU build")
    run.add_argument("--batch", type=int, help="rows per part file (default 2 x workers)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    rep = sub.add_parser("report", help="write build/report/sweeps.md from the results")
    rep.add_argument("studies", nargs="*")
    rep.add_argument("--out", default=DEFAULT_OUT)
    rep.add_argument("--report", default=DEFAULT_REPORT)
    rep.add_argument("--fmu", default=DEFAULT_FMU)
    b = sub.add_parser("bench", help="throughput vs number of workers")
    b.add_argument("study")
    b.add_argument("--runs", type=int, default=16)
    b.add_argument("--workers", default="1,2")
    b.add_argument("--fmu", default=DEFAULT_FMU)
    args = ap.parse_args(argv)

    if args.command == "bench":
        res = bench(args.study, args.runs, args.workers.split(","), args.fmu)
        print("| execution | runs | wall [s] | runs/s | speed-up vs 1 worker | mean wall time "
              "of a run [s] | cluster start [s] | rows identical to serial |")
        print("|---|---|---|---|---|---|---|---|")
        one = next((r["rate"] for r in res if r["config"] == 1), None)
        for r in res:
            name = "in-process (serial)" if r["config"] == "serial" else \
                f"LocalCluster, {r['config']} worker{'s' if r['config'] != 1 else ''}"
            sp = f"{r['rate'] / one:.2f}" if one else ""
            print(f"| {name} | {r['runs']} | {r['elapsed']:.1f} | {r['rate']:.3f} | {sp} | "
                  f"{r['run_wall']:.3f} | {r['startup']:.1f} | "
                  f"{'yes' if r['identical'] else 'NO'} |")
        return 0 if all(r["identical"] for r in res) else 1

    studies = args.studies or default_studies()
    if args.command == "run":
        for study in studies:
            s = load_study(study, args.fmu)
            r = run_study(s, args.out, fmu_path=args.fmu, scheduler=args.scheduler,
                          n_workers=args.workers, serial=args.serial, limit=args.limit,
                          fresh=args.fresh, retry_failed=args.retry_failed,
                          allow_fmu_change=args.allow_fmu_change,
                          batch_rows=args.batch, progress=not args.quiet)
            print(f"{s['name']}: {r.executed} runs executed in {r.elapsed:.1f} s "
                  f"({r.executed / r.elapsed if r.elapsed > 0 and r.executed else 0:.2f} "
                  f"runs/s), {r.skipped} already done, {r.total} in the study"
                  f"{'' if r.complete else ' (incomplete: run again to resume)'}; {r.path}")
        if args.no_report:
            return 0
    path, summaries = write_report(studies, args.out, args.report, args.fmu,
                                   command="scripts/sweep.py " + " ".join(
                                       sys.argv[1:] if argv is None else argv))
    for name, summary in summaries.items():
        print(f"{name}:")
        for line in summary:
            print(f"  {line}")
    print(f"written {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
