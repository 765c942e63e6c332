"""Instruction counts per regime (callgrind; exact and independent of the machine's load, where
wall times of these 1-70 ms runs move by tens of percent on the shared machine): the FMU under
the C master and bare SUNDIALS on the same right-hand side, split into the profile's groups.

Regimes, rtol 1e-8: servo on (a_x0 = 9.81, omega = 2, 2, 2 rad/s) and the open loop of Fig. 3
(servo off, omega_x0 = 10 rad/s) over 20 s at 0.1 s steps, the scenarios of `piga-fmu bench
scipy`; the 1.5 Hz sine on omega_y0 at 1 ms over 10 s, derivative-fed and as a zero-order
hold (`piga-fmu bench suite`'s); constant inputs at 1 ms over 10 s (the suite's 1.3x
comparison). Bare SUNDIALS (bare_cvode.c, CV_NORMAL, the FMU's rhs, weights, Jacobian) runs
with the FMU's vector and LU (small_vector.c, small_dense.c) and with SUNDIALS' serial vector
and dense solver. With --before FMU, the same runs of an earlier build's binary side by side.

Writes build/bench_instructions/instructions.md and results.json.
"""
import json
import os
import shutil
import tempfile
import zipfile

from .callgrind import callgrind, fmi_breakdown, GROUPS
from .programs import BARE, DRIVER, prepare
from .runners import log
from ..paths import BUILD, REPO

OUT = os.path.join(BUILD, "bench_instructions")
RTOL = "1e-8"
SINE = "0.5,1.5"
REGIMES = {  # key: (title, C master arguments, bare_cvode arguments or None)
    "servo_on": ("servo on, 20 s, 0.1 s steps",
                 ["--servo", "1", "--ax", "9.81", "--omega", "2.0,2.0,2.0", "--step", "0.1",
                  "--tend", "20"], ["--out-step", "0.1", "--tend", "20"]),
    "open_loop": ("open loop (Fig. 3), 20 s, 0.1 s steps",
                  ["--servo", "0", "--ax", "0.0", "--omega", "10.0,0.0,0.0", "--step", "0.1",
                   "--tend", "20"], None),
    "fed": ("sine, derivative-fed, 10 s, 1 ms", ["--sine", SINE, "--step", "1e-3", "--tend",
                                                "10"], None),
    "zoh": ("sine, zero-order hold, 10 s, 1 ms", ["--sine", SINE, "--zoh", "1", "--step",
                                                 "1e-3", "--tend", "10"], None),
    "constant": ("constant inputs, 10 s, 1 ms", ["--step", "1e-3", "--tend", "10"],
                 ["--out-step", "1e-3", "--tend", "10"]),
}
# one call per step tried (cvStep is inlined at -O2: one CVode call per BDF step)
STEPS = ("CVode", "erkStep_TakeStep", "exprb43_try")


def fmu_profile(so, key, tag):
    title, args, _ = REGIMES[key]
    path = os.path.join(OUT, f"callgrind.{tag}.{key}.out")
    callgrind([DRIVER, "--so", so, "--rtol", RTOL, "--mem-samples", "1"] + args,
              f"{tag}.{key}", out_dir=OUT)
    b = fmi_breakdown(path)
    n = b["counts"]["fmi2DoStep"]
    return {"ir": b["total"], "do_steps": n, "ir_per_do_step": b["total"] / n,
            "groups": b["groups"], "counts": b["counts"]}


def bare_profile(key, vector):
    _, _, args = REGIMES[key]
    cg = callgrind([BARE, "--mode", "normal", "--rtol", RTOL, "--vector", vector] + args,
                   f"bare_{vector}.{key}", out_dir=OUT)
    n = round(float(args[args.index("--tend") + 1]) / float(args[args.index("--out-step") + 1]))
    return {"ir_per_output": cg["incl"].get("main", 0) / n}


def unpack_so(fmu, into):
    with zipfile.ZipFile(fmu) as z:
        z.extract("binaries/linux64/PIGA.so", into)
    return os.path.join(into, "binaries", "linux64", "PIGA.so")


def add_arguments(parser):
    parser.add_argument("--before", help="an earlier build's PIGA.fmu, profiled side by side")
    parser.add_argument("--make", action="store_true", help="run `make fmu` first")
    parser.add_argument("--only", help="comma-separated regimes (" + ", ".join(REGIMES) + ")")


def table(R, keys):
    lines = ["| regime | build | Ir per doStep | internal steps | Ir per internal step | "
             + " | ".join(GROUPS) + " |", "|---|---|" + "---:|" * (3 + len(GROUPS))]
    for key in keys:
        for tag, r in R[key]["fmu"].items():
            steps = max(r["counts"].get(s, 0) for s in STEPS)
            shares = " | ".join(f"{100 * r['groups'][g] / r['ir']:.1f} %" for g in GROUPS)
            lines.append(f"| {REGIMES[key][0]} | {tag} | {r['ir_per_do_step']:.0f} | {steps} | "
                         f"{r['ir'] / max(steps, 1):.0f} | {shares} |")
    return "\n".join(lines)


def run(args):
    shutil.which("valgrind") or SystemExit("valgrind is needed")
    os.makedirs(OUT, exist_ok=True)
    prepare(args.make, log)
    so_now = os.path.join(BUILD, "bench", "fmu", "binaries", "linux64", "PIGA.so")
    builds = {"now": so_now}
    tmp = None
    if args.before:
        tmp = tempfile.mkdtemp(prefix="before_", dir=OUT)
        builds = {"before": unpack_so(args.before, tmp), "now": so_now}
    keys = args.only.split(",") if args.only else list(REGIMES)
    R = {}
    for key in keys:
        log(f"callgrind: {REGIMES[key][0]}")
        R[key] = {"fmu": {tag: fmu_profile(so, key, tag) for tag, so in builds.items()}}
        if REGIMES[key][2]:
            R[key]["bare"] = {v: bare_profile(key, v) for v in ("small", "serial")}
    lines = ["# Instructions per regime (callgrind, rtol 1e-8)", "", table(R, keys), ""]
    for key in keys:
        if "bare" in R[key]:
            f = R[key]["fmu"]["now"]["ir_per_do_step"]
            b = R[key]["bare"]
            lines.append(f"- {REGIMES[key][0]}: bare SUNDIALS {b['small']['ir_per_output']:.0f} "
                         f"Ir per output with the FMU's vector and LU "
                         f"({b['serial']['ir_per_output']:.0f} with SUNDIALS' serial vector and "
                         f"dense solver); the FMU {f / b['small']['ir_per_output']:.2f} times "
                         "the first")
    if "zoh" in R and "fed" in R:
        for tag in R["zoh"]["fmu"]:
            z, d = R["zoh"]["fmu"][tag], R["fed"]["fmu"][tag]
            lines.append(f"- zero-order hold over the derivative-fed path ({tag}): "
                         f"{z['ir_per_do_step'] / d['ir_per_do_step']:.1f} times in instructions")
    text = "\n".join(lines) + "\n"
    print(text)
    with open(os.path.join(OUT, "instructions.md"), "w") as f:
        f.write(text)
    with open(os.path.join(OUT, "results.json"), "w") as f:
        json.dump(R, f, indent=1)
    if tmp:
        shutil.rmtree(tmp, ignore_errors=True)
    log(f"results in {os.path.relpath(OUT, REPO)}")
