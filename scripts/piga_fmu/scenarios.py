"""Run the section-3 scenarios of the paper (and a few extras) through build/PIGA.fmu.

Reads scenarios.json (package data next to this module), simulates every curve of every
figure with fmpy, and writes per figure a PNG and a CSV plus an index.md summary table into
the output directory.

    piga-fmu demo --out build/report           # full run (make demo)
    piga-fmu demo --only fig6,fig7 --quick     # fast check

Per-curve metrics are computed by the functions listed in METRICS; a later comparison
(e.g. against an error model) adds a column by appending a Metric to that list.
"""
import json
import os
import re
import shlex
import textwrap
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend must be chosen first)

from . import error_model as em  # noqa: E402
from .driver import DEFAULT_FMU, OUTPUTS, PigaFmu, simulate  # noqa: E402

SCENARIOS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scenarios.json")
QUICK_DURATION = 2.0          # [s] duration used by --quick
FREQ_MIN_AMPLITUDE = 1e-5     # [rad/s] below this alpha_dot is flat: no dominant frequency
AXES = ("x", "y", "z")


# --- scenario file ---------------------------------------------------------------------------
def load_figures(path, only=None, quick=False):
    """The figures of the scenario file with its defaults filled in, optionally filtered by
    id (only: list of ids) and shortened to QUICK_DURATION (quick)."""
    with open(path) as f:
        doc = json.load(f)
    figures = [{**doc.get("defaults", {}), **fig} for fig in doc["figures"]]
    if only:
        known = {fig["id"] for fig in figures}
        unknown = [i for i in only if i not in known]
        if unknown:
            raise SystemExit(f"unknown figure id(s) {unknown}; known: {sorted(known)}")
        figures = [fig for fig in figures if fig["id"] in only]
    if quick:
        for fig in figures:
            fig["duration"] = min(fig["duration"], QUICK_DURATION)
    return figures


# --- base motion: time functions of the base rate ------------------------------------------
def sine_motion(spec):
    """omega_<axis> = A sin(2 pi f t + phase) and its derivative."""
    amp, w = spec["amplitude"], 2 * np.pi * spec["frequency_hz"]
    phase = spec.get("phase_rad", 0.0)
    axis = spec["axis"]

    def values(t):
        return {f"omega_{axis}0": amp * np.sin(w * t + phase),
                f"domega_{axis}0": amp * w * np.cos(w * t + phase)}
    return values


def coning_motion(spec):
    """omega_a = W cos(Om t), omega_b = W sin(Om t) (axes [a, b]) and their derivatives."""
    amp, w = spec["amplitude"], 2 * np.pi * spec["frequency_hz"]
    a, b = spec["axes"]

    def values(t):
        c, s = np.cos(w * t), np.sin(w * t)
        return {f"omega_{a}0": amp * c, f"domega_{a}0": -amp * w * s,
                f"omega_{b}0": amp * s, f"domega_{b}0": amp * w * c}
    return values


MOTIONS = {"sine": sine_motion, "coning": coning_motion}


def curve_inputs(fig, curve):
    """FMU inputs of one curve: a constant dict, or a function t -> dict when the curve has a
    base motion (its omega_* and domega_* are added to the constant inputs)."""
    constants = {**fig.get("inputs", {}), **curve.get("inputs", {})}
    motions = [MOTIONS[spec["kind"]](spec) for spec in curve.get("motion", [])]
    if not motions:
        return constants
    keys = [f"{p}_{a}0" for p in ("omega", "domega") for a in AXES]

    def inputs(t):
        u = {k: float(constants.get(k, 0.0)) for k in keys}
        u.update({k: v for k, v in constants.items() if k not in u})
        for motion in motions:
            for k, v in motion(t).items():
                u[k] += v
        return u
    return inputs


# --- running ---------------------------------------------------------------------------------
@dataclass
class CurveRun:
    """One simulated curve: its figure and curve specs, the FMU parameters in effect, the
    input definition, the fmpy Result and the wall-clock time it took."""
    fig: dict
    curve: dict
    params: dict
    inputs: object
    result: object
    elapsed: float
    metrics: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)  # computed signals, by name

    @property
    def label(self):
        return self.curve["label"]


class MessageLog:
    """FMU logger callback that keeps each distinct message once with the runs it came from."""

    def __init__(self):
        self.messages = {}
        self.current = ""

    def __call__(self, status, category, message):
        self.messages.setdefault((status, category, message), []).append(self.current)


def effective_params(fmu, fig):
    """Every FMU parameter value in effect for a figure (start values overridden by its params)."""
    params = {name: fmu.start_value(name) for name, v in fmu.variables.items()
              if v.causality == "parameter"}
    params.update(fig.get("params", {}))
    return params


def run_curve(fmu, fig, curve, log):
    """Simulate one curve; FMU messages go to log."""
    inputs = curve_inputs(fig, curve)
    log.current = f"{fig['id']} {curve['label']}"
    slave = fmu.instantiate(name="piga", logger=log)
    start = time.perf_counter()
    try:
        result = simulate(fmu, fig["duration"], fig["step"], params=fig.get("params", {}),
                          inputs=inputs, rtol=fig["rtol"], instance=slave)
    finally:
        slave.freeInstance()
    return CurveRun(fig, curve, effective_params(fmu, fig), inputs, result,
                    time.perf_counter() - start)


def run_all(fmu, figures, log):
    """Run every curve of every figure, printing one progress line per run."""
    total = sum(len(fig["curves"]) for fig in figures)
    runs, k = {}, 0
    for fig in figures:
        runs[fig["id"]] = []
        for curve in fig["curves"]:
            k += 1
            run = run_curve(fmu, fig, curve, log)
            run.metrics = compute_metrics(run)
            runs[fig["id"]].append(run)
            print(f"[{k:2d}/{total}] {fig['id']:<13} {curve['label']:<20} "
                  f"{fig['duration']:5.1f} s simulated in {run.elapsed:5.2f} s", flush=True)
    return runs


# --- signals ---------------------------------------------------------------------------------
def base_motion(run):
    """The error model's input vector (a, omega, domega, M_Y2R) of a run on its time grid."""
    names = [f"{q}_{a}0" for q in ("a", "omega", "domega") for a in AXES]
    return tuple(signal(run, n) for n in names) + (run.params["M_Y2R"],)


def model_signal(predict):
    """A DERIVED signal: an error-model prediction of alpha_dot from the run's base motion and
    the FMU's own alpha(t), beta(t) (the operating point); n/a (NaN) with the servo off."""
    def derived(run):
        r = run.result
        if not run.params["servo_on"]:
            return np.full_like(r.time, np.nan)
        return predict(run.params, base_motion(run), r["alpha"], r["beta"])
    return derived


def compensated(run):
    """a_x0 recovered from the FMU's alpha_dot by inverting the quasi-static error model."""
    r = run.result
    if not run.params["servo_on"]:
        return np.full_like(r.time, np.nan)
    return em.compensated_specific_force(run.params, r["alpha_dot"], base_motion(run),
                                         r["alpha"], r["beta"])


DERIVED = {
    "alpha_ddot": lambda run: np.gradient(run.result["alpha_dot"], run.result.time),
    "beta_ddot": lambda run: np.gradient(run.result["beta_dot"], run.result.time),
    "alpha_dot_model": model_signal(em.quasi_static_alpha_dot),
    "alpha_dot_eq6": model_signal(em.second_order_alpha_dot),
    "alpha_dot_printed": model_signal(em.printed_alpha_dot),
    "a_comp": compensated,
    "a_ind_error": lambda run: run.result["a_ind"] - signal(run, "a_x0"),
    "a_comp_error": lambda run: compensated(run) - signal(run, "a_x0"),
}
for _name in ("model", "eq6", "printed"):
    DERIVED[f"residual_{_name}"] = (
        lambda run, _n=_name: run.result["alpha_dot"] - signal(run, f"alpha_dot_{_n}"))


def signal(run, name):
    """A signal of a run on its time grid: an FMU output, a DERIVED signal or an FMU input
    (computed once per run)."""
    r = run.result
    if name in r.outputs:
        return r[name]
    if name not in run.signals:
        if name in DERIVED:
            run.signals[name] = DERIVED[name](run)
        elif callable(run.inputs):
            run.signals[name] = np.array([run.inputs(t).get(name, 0.0) for t in r.time])
        else:
            run.signals[name] = np.full_like(r.time, float(run.inputs.get(name, 0.0)))
    return run.signals[name]


def window(run, name, t_start):
    """The samples of a signal at t >= t_start."""
    return signal(run, name)[run.result.time >= t_start - 1e-12]


def dominant_frequency(x, dt, pad=16):
    """Frequency [Hz] of the largest non-DC peak of the Hann-windowed spectrum of x,
    zero-padded pad-fold and refined by parabolic interpolation between bins."""
    x = (x - x.mean()) * np.hanning(len(x))
    n = pad * len(x)
    spec = np.abs(np.fft.rfft(x, n))
    k = 1 + int(np.argmax(spec[1:]))
    shift = 0.0
    if 1 < k < len(spec) - 1:
        a, b, c = spec[k - 1], spec[k], spec[k + 1]
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom else 0.0
    return (k + shift) / (n * dt)


# --- per-curve metrics (extend METRICS to add columns) --------------------------------------
@dataclass
class Metric:
    """One column of the summary tables: key, header, number format and function of a run
    returning a float or None (shown as n/a)."""
    key: str
    header: str
    fmt: str
    func: Callable[[CurveRun], Optional[float]]


def analysis(run, name="alpha_dot"):
    """A signal over the analysis window (t >= analysis_start)."""
    return window(run, name, run.fig["analysis_start"])


def mean_alpha_dot(run):
    return float(analysis(run).mean())


def whole_period_mean(x, period):
    """Mean of x over a whole number of its periods (period in samples): between its last
    upward crossing of its plain mean and the upward crossing closest to a whole number of
    periods earlier. Crossing the mean level makes the window ends nearly bias-free."""
    level = x.mean()
    up = np.flatnonzero((x[:-1] < level) & (x[1:] >= level)) + 1
    if len(up) < 2 or up[-1] - up[0] < 0.5 * period:
        return float(level)
    end = up[-1]
    n = max(1, int((end - up[0]) / period + 0.25))
    start = up[np.argmin(np.abs(up - (end - n * period)))]
    return float(x[start:end].mean())


def mean_alpha_dot_periods(run):
    """Mean of alpha_dot over a whole number of periods of its dominant frequency: free of
    the bias of a plain mean over a fractional period."""
    x, freq = analysis(run), frequency_alpha_dot(run)
    if freq is None:
        return float(x.mean())
    return whole_period_mean(x, 1.0 / (freq * run.fig["step"]))


def amplitude_alpha_dot(run):
    return float(np.ptp(analysis(run)) / 2)


def min_alpha_dot(run):
    return float(analysis(run).min())


def max_alpha_dot(run):
    return float(analysis(run).max())


def frequency_alpha_dot(run):
    if amplitude_alpha_dot(run) < FREQ_MIN_AMPLITUDE:
        return None
    return dominant_frequency(analysis(run), run.fig["step"])


def max_abs_beta(run):
    return float(np.abs(window(run, "beta", run.fig["beta_metric_start"])).max())


def ideal_alpha_dot(run):
    """(m l / H) a_x0 - omega_x0 averaged over the analysis window; n/a with the servo off,
    where the gimbal is not rebalanced and the formula does not apply."""
    p = run.params
    if not p["servo_on"]:
        return None
    t0 = run.fig["analysis_start"]
    return float(p["m"] * p["l"] / p["H"] * window(run, "a_x0", t0).mean()
                 - window(run, "omega_x0", t0).mean())


def error_vs_ideal(run):
    ideal = ideal_alpha_dot(run)
    return None if ideal is None else mean_alpha_dot_periods(run) - ideal


def rms_after_start(name):
    """Metric function: RMS of a signal over the analysis window (None where it is NaN)."""
    def rms(run):
        x = analysis(run, name)
        return None if np.isnan(x).any() else float(np.sqrt(np.mean(x * x)))
    return rms


def model_amplitude(run):
    x = analysis(run, "alpha_dot_model")
    return None if np.isnan(x).any() else float(np.ptp(x) / 2)


def compensation_gain(run):
    """How many times smaller the compensated acceleration error is than the raw one."""
    raw, comp = rms_after_start("a_ind_error")(run), rms_after_start("a_comp_error")(run)
    return None if raw is None or comp is None or comp == 0 else raw / comp


METRICS = [
    Metric("mean_alpha_dot", "mean", "{:.5f}", mean_alpha_dot),
    Metric("mean_alpha_dot_periods", "mean(periods)", "{:.5f}", mean_alpha_dot_periods),
    Metric("amp_alpha_dot", "amp", "{:.3e}", amplitude_alpha_dot),
    Metric("freq_alpha_dot", "freq[Hz]", "{:.3f}", frequency_alpha_dot),
    Metric("min_alpha_dot", "min", "{:.4f}", min_alpha_dot),
    Metric("max_alpha_dot", "max", "{:.4f}", max_alpha_dot),
    Metric("max_abs_beta", "max abs(beta)", "{:.2e}", max_abs_beta),
    Metric("ideal_alpha_dot", "ideal", "{:.5f}", ideal_alpha_dot),
    Metric("error_vs_ideal", "mean(periods)-ideal", "{:+.2e}", error_vs_ideal),
    Metric("amp_model", "amp model", "{:.3e}", model_amplitude),
    Metric("rms_residual_model", "rms res model", "{:.2e}", rms_after_start("residual_model")),
    Metric("rms_residual_eq6", "rms res eq6", "{:.2e}", rms_after_start("residual_eq6")),
    Metric("rms_residual_printed", "rms res printed", "{:.2e}",
           rms_after_start("residual_printed")),
    Metric("rms_a_ind_error", "rms a_ind-a", "{:.2e}", rms_after_start("a_ind_error")),
    Metric("rms_a_comp_error", "rms a_comp-a", "{:.2e}", rms_after_start("a_comp_error")),
    Metric("compensation_gain", "comp gain", "{:.3g}", compensation_gain),
]
METRIC_NOTES = (
    "Columns (alpha_dot in rad/s, over t >= analysis_start = 1 s): mean; mean(periods) = mean "
    "over a whole number of periods of the dominant frequency, between upward crossings of "
    "the mean level (a plain mean over a "
    "fractional period is biased by up to amp/(2 pi f T); exact for periodic alpha_dot, only "
    "approximate for quasi-periodic ones such as extra_sine); amp = half peak-to-peak; freq = "
    "largest non-DC peak of the Hann-windowed, zero-padded FFT (n/a when amp < "
    f"{FREQ_MIN_AMPLITUDE:g} rad/s); min, max; max abs(beta) [rad] for t >= 0.1 s; ideal = "
    "(m l/H) a_x0 - omega_x0 (n/a with the servo off); mean(periods) - ideal. "
    "Error model (piga_fmu/error_model.py, docs/error-model.md; n/a with the servo off), "
    "evaluated at the FMU's own alpha(t), beta(t): amp model = half peak-to-peak of the "
    "quasi-static model's alpha_dot; rms res model / eq6 / printed = RMS of alpha_dot(FMU) "
    "minus the quasi-static model, its second-order expansion (corrected eq. (6)) and eq. (6) "
    "as printed [rad/s]; rms a_ind-a = RMS error of the raw indicated acceleration "
    "(H/(m l)) alpha_dot against a_x0, rms a_comp-a the same after compensating with the "
    "quasi-static model [m/s2]; comp gain = their ratio.")


def compute_metrics(run, metrics=METRICS):
    """The metric values of one run, keyed by Metric.key."""
    return {m.key: m.func(run) for m in metrics}


def metric_row(run, metrics=METRICS):
    """The formatted metric values of one run."""
    return [("n/a" if run.metrics[m.key] is None else m.fmt.format(run.metrics[m.key]))
            for m in metrics]


# --- outputs ---------------------------------------------------------------------------------
def slug(text):
    """A CSV-column- and file-name-safe version of a label."""
    return re.sub(r"[^A-Za-z0-9=.+-]+", "_", text).strip("_")


def write_csv(runs, path):
    """time plus every output of every curve, columns '<curve>/<output>'."""
    header = ["time"] + [f"{slug(run.label)}/{o}" for run in runs for o in OUTPUTS]
    data = np.column_stack([runs[0].result.time]
                           + [run.result[o] for run in runs for o in OUTPUTS])
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.10g")


def plot_panel(ax, runs, panel):
    """One panel: 'name' is a time history, 'x:y' a phase portrait."""
    if ":" in panel:
        x, y = panel.split(":")
        for run in runs:
            ax.plot(signal(run, x), signal(run, y), lw=0.6, label=run.label)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(f"phase portrait {y} vs {x}", fontsize=9)
    else:
        first, *overlays = panel.split("+")
        for run in runs:
            line, = ax.plot(run.result.time, signal(run, first), lw=0.8, label=run.label)
            for name in overlays:
                ax.plot(run.result.time, signal(run, name), lw=0.8, ls="--",
                        color=line.get_color())
        ax.set_xlabel("t [s]")
        ax.set_ylabel(panel if not overlays else f"{first} (solid), {', '.join(overlays)} "
                      "(dashed)", fontsize=8 if overlays else None)
        if first.startswith("residual"):
            zoom_after_start(ax, runs, first)
    ax.grid(True, alpha=0.3)


def zoom_after_start(ax, runs, name):
    """Scale the y axis to the signal after the start transient (t >= analysis_start)."""
    values = np.concatenate([analysis(run, name) for run in runs])
    values = values[np.isfinite(values)]
    if values.size and np.ptp(values) > 0:
        pad = 0.1 * np.ptp(values)
        ax.set_ylim(values.min() - pad, values.max() + pad)
    ax.set_title(f"{name} (y range from t >= {runs[0].fig['analysis_start']:g} s)", fontsize=8)


def plot_figure(fig, runs, path):
    """Time histories in the left column, phase portraits (if any) in the right one."""
    series = [p for p in fig["panels"] if ":" not in p]
    phases = [p for p in fig["panels"] if ":" in p]
    ncols, nrows = (2 if phases else 1), max(len(series), len(phases))
    f, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 2.6 * nrows + 0.6),
                           squeeze=False)
    for col, panels in enumerate([series, phases][:ncols]):
        for row in range(nrows):
            if row < len(panels):
                plot_panel(axes[row, col], runs, panels[row])
            else:
                axes[row, col].set_visible(False)
    axes[0, 0].legend(fontsize=7, ncol=min(len(runs), 4), loc="best")
    f.suptitle(textwrap.fill(f"{fig['id']}: {fig['title']}", 75 * ncols), fontsize=10)
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)


def table_rows(figures, runs):
    """Header and body rows (strings) of the summary table over all figures and curves."""
    header = ["figure", "curve"] + [m.header for m in METRICS]
    body = [[fig["id"], run.label] + metric_row(run)
            for fig in figures for run in runs[fig["id"]]]
    return header, body


def markdown_table(header, body):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in body]


def text_table(header, body):
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
    fmt = lambda row: "  ".join(c.rjust(w) if i > 1 else c.ljust(w)  # noqa: E731
                                for i, (c, w) in enumerate(zip(row, widths)))
    return [fmt(header), "  ".join("-" * w for w in widths)] + [fmt(r) for r in body]


def message_lines(log):
    """One line per distinct FMU message, with how many runs logged it."""
    return [f"[status {status}] {category}: {message} ({len(sources)} runs)"
            for (status, category, message), sources in log.messages.items()]


def write_index(figures, runs, log, out, command, runtime):
    """index.md: how to regenerate, metric definitions, per figure its PNG, CSV and table."""
    lines = [
        "# PIGA FMU: section-3 scenarios", "",
        "Generated by `piga-fmu demo` from `piga_fmu/scenarios.json`. Regenerate with "
        "`make demo` (or `.venv/bin/piga-fmu demo --out build/report`; "
        "`--only fig6,fig7` selects figures, `--quick` shortens runs to "
        f"{QUICK_DURATION:g} s).", "",
        f"This run: `{command}`, {sum(len(r) for r in runs.values())} simulations, "
        f"{runtime:.1f} s wall clock.", "",
        METRIC_NOTES, "",
        "The error model and its derivation: docs/error-model.md. Its coefficients identified "
        "from FMU runs against the analytic values: [identification.md](identification.md) "
        "(written by `piga-fmu identify`, also part of `make demo`).", "",
    ]
    if log.messages:
        lines += ["FMU messages:", ""] + [f"- {m}" for m in message_lines(log)] + [""]
    for fig in figures:
        fid = fig["id"]
        header, body = table_rows([fig], runs)
        lines += [f"## {fid}: {fig['title']}", "",
                  f"Duration {fig['duration']:g} s, step {fig['step']:g} s, rtol "
                  f"{fig['rtol']:g}, params {json.dumps(fig.get('params', {}))}, inputs "
                  f"{json.dumps(fig.get('inputs', {}))}. Data: [{fid}.csv]({fid}.csv).", "",
                  f"![{fid}]({fid}.png)", ""]
        lines += markdown_table(header[1:], [row[1:] for row in body]) + [""]
    with open(os.path.join(out, "index.md"), "w") as f:
        f.write("\n".join(lines))


def write_figures(figures, runs, out):
    """PNG and CSV of every figure."""
    for fig in figures:
        plot_figure(fig, runs[fig["id"]], os.path.join(out, f"{fig['id']}.png"))
        write_csv(runs[fig["id"]], os.path.join(out, f"{fig['id']}.csv"))


# --- command line ---------------------------------------------------------------------------
def add_arguments(parser):
    parser.add_argument("--out", default=os.path.join("build", "report"),
                        help="output directory")
    parser.add_argument("--only", help="comma-separated figure ids, e.g. fig6,fig7")
    parser.add_argument("--quick", action="store_true",
                        help=f"shorten every run to {QUICK_DURATION:g} s")
    parser.add_argument("--scenarios", default=SCENARIOS, help="scenario file")
    parser.add_argument("--fmu", default=DEFAULT_FMU, help="FMU to run")


def run(args):
    """Run the figures, write the report and print the summary table."""
    only = [s.strip() for s in args.only.split(",")] if args.only else None
    figures = load_figures(args.scenarios, only, args.quick)
    os.makedirs(args.out, exist_ok=True)
    start = time.perf_counter()
    fmu, log = PigaFmu(args.fmu), MessageLog()
    try:
        runs = run_all(fmu, figures, log)
    finally:
        fmu.close()
    write_figures(figures, runs, args.out)
    runtime = time.perf_counter() - start
    command = getattr(args, "command_line", None) or shlex.join(["piga-fmu", "demo"])
    write_index(figures, runs, log, args.out, command, runtime)
    print()
    print("\n".join(text_table(*table_rows(figures, runs))))
    if log.messages:
        print("\nFMU messages:\n" + "\n".join(message_lines(log)))
    print(f"\n{sum(len(r) for r in runs.values())} runs, {runtime:.1f} s; "
          f"report in {os.path.join(args.out, 'index.md')}")
