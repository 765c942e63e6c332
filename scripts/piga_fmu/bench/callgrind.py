"""The callgrind profile of the benchmark: run a program under valgrind's callgrind and read
self and inclusive instruction counts and call counts per function from callgrind_annotate."""
import os
import re

from .programs import BARE, DRIVER, OUT, SNAP_SO, check_run
from .runners import RTOL, log

LINE = re.compile(r"^\s*([\d,]+)\s+\(\s*[\d.]+%\)\s+(<|\*|>)?\s*(.*?)(?:\s+\(([\d,]+)x\))?"
                  r"(?:\s+\[(.*)\])?\s*$")


def fname(s):
    return s.split(":", 1)[1] if ":" in s else s


def callgrind(cmd, tag):
    """Run cmd under callgrind; returns self and inclusive Ir per function and call counts."""
    out = os.path.join(OUT, f"callgrind.{tag}.out")
    check_run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"] + cmd)
    def annotate(*opts):
        return check_run(["callgrind_annotate", "--threshold=100"] + list(opts) + [out]).stdout
    self_ir, incl_ir, calls = {}, {}, {}
    total = 0
    for text, table in ((annotate(), self_ir), (annotate("--inclusive=yes"), incl_ir)):
        for line in text.splitlines():
            if "PROGRAM TOTALS" in line:
                total = int(line.split()[0].replace(",", ""))
                continue
            m = LINE.match(line)
            if m and not m.group(2) and m.group(3):
                name = fname(m.group(3))
                table[name] = table.get(name, 0) + int(m.group(1).replace(",", ""))
    pending = 0
    for line in annotate("--tree=caller").splitlines():
        m = LINE.match(line)
        if not m:
            pending = 0
            continue
        if m.group(2) == "<" and m.group(4):
            pending += int(m.group(4).replace(",", ""))
        elif m.group(2) == "*":
            name = fname(m.group(3))
            calls[name] = calls.get(name, 0) + pending
            pending = 0
    return {"total": total, "self": self_ir, "incl": incl_ir, "calls": calls, "file": out}


def profile(quick):
    """Callgrind profiles of the C driver (constant and changing inputs) and of bare CVODE
    (stop time and CV_NORMAL); prints them and returns the figures."""
    T_prof = 2.0 if quick else 10.0
    log(f"callgrind: C driver, bare stop-time and bare CV_NORMAL, {T_prof:g} s at 1e-3")
    common = ["--tend", repr(T_prof), "--rtol", repr(RTOL)]
    cg = callgrind([DRIVER, "--so", SNAP_SO, "--step", "1e-3", "--mem-samples", "1"]
                   + common, "driver")
    cgs = callgrind([BARE, "--mode", "stoptime", "--out-step", "1e-3"] + common, "bare_st")
    cgn = callgrind([BARE, "--mode", "normal", "--out-step", "1e-3"] + common, "bare_nm")
    inc, c = cg["incl"], cg["calls"]
    fmi_ir = sum(inc.get(f, 0) for f in ("fmi2DoStep", "fmi2SetReal", "fmi2GetReal"))
    n_prof = int(round(T_prof / 1e-3))
    top_self = sorted(cg["self"].items(), key=lambda kv: -kv[1])[:15]
    prof = {
        "t_end": T_prof, "n_steps": n_prof, "total_ir": cg["total"],
        "fmi_ir_per_step": fmi_ir / n_prof,
        # bare runs: the whole output loop (CVode and the observables), as main
        "bare_st_ir_per_step": cgs["incl"].get("main", 0) / n_prof,
        "bare_nm_ir_per_step": cgn["incl"].get("main", 0) / n_prof,
        "top_self": [(k, v, 100.0 * v / fmi_ir) for k, v in top_self],
        "share": {k: 100.0 * inc.get(k, 0) / fmi_ir for k in
                  ("solver_advance", "CVode", "cvStep", "cvNls", "cvLsSetup",
                   "cvLsDenseDQJac", "cvode_rhs", "piga_derivatives", "cvPredict",
                   "cvCompleteStep", "cvRescale", "CVodeGetDky", "fmi2SetReal",
                   "fmi2GetReal", "SUNRpowerR")},
        "calls": {k: c.get(k, 0) for k in
                  ("fmi2DoStep", "CVode", "cvStep", "CVodeReInit", "cvode_rhs",
                   "cvLsDenseDQJac", "cvLsSetup", "SUNLinSolSetup_Dense",
                   "N_VCloneEmpty_Serial", "cvHin")},
    }
    prof["fmi_layer_share"] = 100.0 * (fmi_ir - inc.get("solver_advance", 0)) / fmi_ir
    # The changing-input path: CVodeReInit in every doStep.
    T_sine = 0.5 if quick else 2.0
    cgv = callgrind([DRIVER, "--so", SNAP_SO, "--step", "1e-3", "--mem-samples", "1",
                     "--sine", "0.5,1", "--tend", repr(T_sine), "--rtol", repr(RTOL)],
                    "driver_sine")
    incv = cgv["incl"]
    fmi_v = sum(incv.get(f, 0) for f in ("fmi2DoStep", "fmi2SetReal", "fmi2GetReal"))
    n_v = int(round(T_sine / 1e-3))
    prof["sine"] = {
        "t_end": T_sine, "ir_per_step": fmi_v / n_v,
        "share": {k: 100.0 * incv.get(k, 0) / fmi_v for k in
                  ("CVodeReInit", "cvHin", "cvStep", "cvLsSetup", "cvLsDenseDQJac",
                   "cvode_rhs", "malloc", "free")},
        "calls": {k: cgv["calls"].get(k, 0) for k in
                  ("fmi2DoStep", "CVodeReInit", "cvHin", "cvStep", "cvode_rhs",
                   "cvLsDenseDQJac")}}
    print(f"callgrind, {n_prof} doSteps: Ir per doStep (fmi2DoStep+SetReal+GetReal) "
          f"{prof['fmi_ir_per_step']:.0f}; bare CVode with stop time "
          f"{prof['bare_st_ir_per_step']:.0f}; bare CV_NORMAL "
          f"{prof['bare_nm_ir_per_step']:.0f} per output")
    print("call counts: " + ", ".join(f"{k} {v}" for k, v in prof["calls"].items()))
    print("inclusive share of the FMI calls [%]: " + ", ".join(
        f"{k} {v:.1f}" for k, v in prof["share"].items()))
    print(f"FMI layer itself (outside solver_advance): {prof['fmi_layer_share']:.1f} %")
    print("top self cost:")
    for k, v, pct in prof["top_self"]:
        print(f"  {pct:5.1f} %  {k}")
    sv = prof["sine"]
    print(f"changing inputs (--sine, {sv['t_end']:g} s): Ir per doStep {sv['ir_per_step']:.0f}; "
          "calls: " + ", ".join(f"{k} {v}" for k, v in sv["calls"].items()))
    print("  inclusive share [%]: " + ", ".join(f"{k} {v:.1f}" for k, v in
                                              sv["share"].items()))
    return prof
