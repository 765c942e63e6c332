"""The callgrind profile of the benchmark: run a program under valgrind's callgrind and read
self and inclusive instruction counts and call counts per function from callgrind_annotate;
read the call graph from the profile file and split the cost of FMI calls into groups (right-
hand side, Jacobian, linear solve, vector operations, solver, FMI layer)."""
import fnmatch
import os
import re
from collections import defaultdict

from .programs import BARE, DRIVER, OUT, SNAP_SO, check_run
from .runners import RTOL, log

LINE = re.compile(r"^\s*([\d,]+)\s+\(\s*[\d.]+%\)\s+(<|\*|>)?\s*(.*?)(?:\s+\(([\d,]+)x\))?"
                  r"(?:\s+\[(.*)\])?\s*$")


def fname(s):
    return s.split(":", 1)[1] if ":" in s else s


def callgrind(cmd, tag, out_dir=OUT):
    """Run cmd under callgrind; returns self and inclusive Ir per function and call counts."""
    out = os.path.join(out_dir, f"callgrind.{tag}.out")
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


# --- the call graph and its cost groups ------------------------------------------------------
class CallGraph:
    """Self cost, object and outgoing calls (callee, count, inclusive cost) per function, read
    from a callgrind profile file (one event, Ir)."""

    def __init__(self, path):
        self.self_ir = defaultdict(int)
        self.obj = {}
        self.calls = defaultdict(list)
        self._read(path)

    def _read(self, path):
        names, objs = {}, {}
        fn = ob = callee = None
        n_calls = 0
        with open(path) as f:
            for line in f:
                key, _, rest = line.partition("=")
                if key in ("fn", "cfn", "ob", "cob"):
                    table = objs if key in ("ob", "cob") else names
                    name = compressed(table, rest.strip())
                    if key == "fn":
                        fn = name
                        self.obj.setdefault(fn, ob)
                    elif key == "cfn":
                        callee = name
                    elif key == "ob":
                        ob = name
                elif key == "calls":
                    n_calls = int(rest.split()[0])
                elif line[:1].isdigit() or line[:1] in "+-*":
                    cost = int(line.split()[-1])
                    if callee is None:
                        self.self_ir[fn] += cost
                    else:   # the line after calls=: the call's inclusive cost
                        self.calls[fn].append((callee, n_calls, cost))
                        callee = None

    def inclusive(self, fn):
        return self.self_ir[fn] + sum(c for _, _, c in self.calls[fn])

    def n_calls(self, fn):
        return sum(n for calls in self.calls.values() for g, n, _ in calls if g == fn)

    def callees_of(self, caller, pattern):
        """Inclusive cost of caller's calls to functions matching the pattern."""
        return sum(c for g, _, c in self.calls[caller] if fnmatch.fnmatch(g, pattern))


def compressed(table, text):
    """A name of callgrind's name compression: "(id) name" defines id, "(id)" refers to it."""
    m = re.match(r"\((\d+)\)\s*(.*)", text)
    if not m:
        return text
    if m.group(2):
        table[m.group(1)] = m.group(2)
    return table[m.group(1)]


# The groups of an FMU profile. A function of a "whole" group takes its callees along (the
# right-hand side evaluations inside the difference-quotient Jacobian are the Jacobian's
# cost), the outermost such function wins; the other groups own a function's own instructions
# only, and library code (libm, libc) counts for its caller.
WHOLE_GROUPS = (
    ("right-hand side", ("cvode_rhs", "call_rhs", "instance_rhs", "piga_derivatives")),
    ("Jacobian (DQ, matrix setup)", ("cvLsLinSys", "cvode_jacobian", "dq_jacobian*",
                                     "dq_rhs", "SUNMat*")),
    ("linear solve (getrf, getrs)", ("SUNLinSol*", "SUNDlsMat_*", "dense*", "sd_*")),
    ("matrix functions (exprb43's phi)", ("exprb43_phi*", "mat_vec", "mat_mul", "mat_fma*",
                                          "poly_block", "norm1", "phi_double", "balance")),
    ("vector operations (N_V*)", ("N_V*", "V*_Serial", "small_linear_combination", "sv_*")),
    ("error weights, root functions", ("cvode_weights", "instance_error_weights",
                                       "piga_error_weights", "instance_roots", "eval_roots",
                                       "ode_weights", "ode_roots", "piga_ode_weights",
                                       "piga_ode_margins")),
)
SOLVER = ("cv*", "CV*", "ark*", "ARK*", "erk*", "ERK*", "SUN*", "sun*", "exprb43_*", "exp_*")
SOLVER_GROUP = "solver overhead (rest of CVODE/ARKODE/exprb43)"
FMI_GROUP = "FMI layer (fmi2*, instance_*)"
GROUPS = [g for g, _ in WHOLE_GROUPS] + [SOLVER_GROUP, FMI_GROUP]


def matches(name, patterns):
    return any(fnmatch.fnmatch(name, p) for p in patterns)


def whole_group(name):
    return next((g for g, pats in WHOLE_GROUPS if matches(name, pats)), None)


def own_group(graph, name, library, inherited):
    """The group of a function's own instructions: solver, FMI layer, or its caller's (the
    platform's libm wrappers, __wrap_pow and __wrap_log, count as library code)."""
    if name.startswith("__wrap_"):
        return inherited
    if matches(name, SOLVER):
        return SOLVER_GROUP
    if graph.obj.get(name) == library:
        return FMI_GROUP
    return inherited


def split_cost(graph, fn, library, inherited=FMI_GROUP, memo=None, active=None):
    """fn's inclusive Ir by group. A callee's cost divides as its whole profile does (callgrind
    keeps one level of callers: the one approximation, exact where a callee's split does not
    depend on who calls it)."""
    memo = {} if memo is None else memo
    active = set() if active is None else active
    key = (fn, inherited)
    if key in memo:
        return memo[key]
    whole = whole_group(fn)
    if whole or key in active:     # a recursion cycle: its cost stays with fn
        return {whole or own_group(graph, fn, library, inherited): graph.inclusive(fn)}
    active.add(key)
    own = own_group(graph, fn, library, inherited)
    out = defaultdict(float, {own: graph.self_ir[fn]})
    for callee, _, cost in graph.calls[fn]:
        total = graph.inclusive(callee)
        for group, ir in split_cost(graph, callee, library, own, memo, active).items():
            out[group] += cost * ir / total if total else 0.0
    active.discard(key)
    memo[key] = dict(out)
    return memo[key]


def fmi_breakdown(path, caller="main", skip=("fmi2Instantiate", "fmi2FreeInstance")):
    """The Ir of caller's fmi2* calls (the timed loop: not instantiation) by group, with the
    counts that explain them: integrator steps, right-hand side evaluations, Jacobians."""
    graph = CallGraph(path)
    roots = [(g, c) for g, _, c in graph.calls[caller]
             if g.startswith("fmi2") and g not in skip]
    library = graph.obj.get(roots[0][0]) if roots else None   # the FMU's shared object
    groups = defaultdict(float)
    memo = {}
    for callee, cost in roots:
        total = graph.inclusive(callee)
        for group, ir in split_cost(graph, callee, library, memo=memo).items():
            groups[group] += cost * ir / total if total else 0.0
    counts = {k: graph.n_calls(k) for k in ("fmi2DoStep", "cvStep", "CVode", "erkStep_TakeStep",
                                            "exprb43_try", "piga_derivatives",
                                            "instance_rhs", "cvode_jacobian",
                                            "SUNLinSolSetup", "SUNLinSolSolve")}
    return {"total": sum(groups.values()), "groups": {g: groups.get(g, 0.0) for g in GROUPS},
            "counts": counts, "file": path}
