"""The study file and its sampling: what a study is, its defaults and hash, and every run's
parameters and seed.

A study is one JSON file (the shipped ones are in piga_fmu/sweep/studies/; format in
docs/sweeps.md and STUDY_KEYS below): the FMU parameters to vary (a grid, or distributions
for Monte Carlo), the scenarios or identification experiments each run performs, the outputs
to record and a seed. Run i draws its parameters from SeedSequence(seed, spawn_key=(i,)), in
the driver, so results do not depend on worker count, scheduling order or resumption.
"""
import copy
import hashlib
import itertools
import json
import os

import numpy as np

from .. import DEFAULT_FMU, G

from .fmu_content import model_description
from .tasks import COEFFICIENT_EXPERIMENT, METRICS, corrected_harmonics

STUDIES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "studies")
# how reports name the folder of the shipped studies
STUDIES_LABEL = "scripts/piga_fmu/sweep/studies"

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
    # the identify module's cross-axis rate oscillation (quick mode: 10 s)
    cross_axis=dict(duration=10.0, amplitude=0.05, freqs=[1.3, 0.7], phases=[0.0, 1.0]),
    # the identify module's quadratic rates (quick mode: 8 outer-gimbal positions)
    quadratic_rates=dict(positions=8, rate=0.15, duration=1.5),
)


def fmu_parameter_defaults(fmu):
    """Start values of the FMU's parameters (fmu: a path or an FmuContent), read from its
    modelDescription.xml."""
    values = {}
    for v in model_description(fmu).modelVariables:
        if v.causality == "parameter":
            if v.type == "Real":
                values[v.name] = float(v.start)
            elif v.type == "Boolean":
                values[v.name] = v.start in ("true", "1", True)
            else:
                values[v.name] = int(v.start)
    return values


def load_study(study, fmu=DEFAULT_FMU):
    """The study (a path or a dict) with defaults filled in, nominal values resolved from the
    FMU (a path or an FmuContent) and, for identify, the harmonic each coefficient is
    summarised by."""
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
    defaults = fmu_parameter_defaults(fmu)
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


def as_loaded(study, fmu=DEFAULT_FMU):
    """A study that load_study returned, as it is; else load_study(study, fmu)."""
    return study if isinstance(study, dict) and "hash" in study else load_study(study, fmu)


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



def task_spec(s):
    """What a worker needs to execute a run (small, picklable)."""
    keys = ("name", "task", "fixed", "simulate", "scenarios", "identify", "outputs",
            "fmu_defaults")
    return {k: s[k] for k in keys if k in s}



def default_studies():
    """The shipped study files."""
    return sorted(os.path.join(STUDIES, f) for f in os.listdir(STUDIES) if f.endswith(".json"))
