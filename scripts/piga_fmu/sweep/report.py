"""The report of the studies that have results: build/report/sweeps.md with a section, a
summary and figures per study (histograms for a Monte Carlo of identified coefficients, heat
maps for a grid over two parameters)."""
import os

import numpy as np

from .. import DEFAULT_FMU, REPO, REPORT
from .. import identify as idf

from .storage import DEFAULT_OUT, read_results
from .study import STUDIES_LABEL, load_study
from .tasks import STATUS_ORDER

DEFAULT_REPORT = REPORT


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
            f"Study file `{STUDIES_LABEL}/{s['name']}.json` (hash {s['hash']}), design "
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
                 fmu=DEFAULT_FMU, command="piga-fmu sweep report"):
    """build/report/sweeps.md for the studies that have results; returns {name: summary}."""
    os.makedirs(report_dir, exist_ok=True)
    lines = ["# Parameter sweeps and Monte Carlo studies", "",
             f"Generated by `{command}` from the Parquet results in "
             f"`{os.path.relpath(out_dir, REPO)}/`; method in docs/sweeps.md.", ""]
    summaries = {}
    for study in studies:
        s = load_study(study, fmu)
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

