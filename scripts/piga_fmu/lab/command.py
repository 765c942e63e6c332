"""What every `piga-fmu lab PROCEDURE` command shares: its options and how it runs (plan,
overrides, the test or its Monte Carlo, the report, the JSON). A procedure's module gives
add_arguments(parser) = command.add_arguments(parser, PROCEDURE) and run(args) =
command.run(args, PROCEDURE, run_test); the Monte Carlo runs run_test by the module's name."""
import importlib
import os
import shlex

from ..errors import UserError, non_negative_int, positive_int
from . import plan as plans


def default_out(procedure):
    """The report folder of a procedure: build/report/lab-PROCEDURE."""
    return os.path.join("build", "report", f"lab-{procedure}")


def add_arguments(parser, procedure):
    parser.add_argument("--plan", metavar="FILE",
                        help=f"the test plan (JSON; default: the shipped "
                        f"piga_fmu/lab/plans/{procedure}.json; a file may name only what it "
                        "changes), or a shipped plan's name: "
                        + ", ".join(plans.shipped(procedure)))
    parser.add_argument("--write-plan", metavar="FILE",
                        help="write the plan that would run (the default or --plan with the "
                        "options below) to FILE for editing, and stop")
    parser.add_argument("--preset", metavar="NAME",
                        help="the instrument (overrides the plan's instrument.preset): "
                        "realistic, paper")
    parser.add_argument("--seed", type=non_negative_int, metavar="N",
                        help="set every seed of the plan (noise and fixture) to N")
    parser.add_argument("--json", metavar="FILE",
                        help='write {"coefficients": [{"name", "unit", "estimate", "sigma", '
                        '"truth", ...}, ...], ...} to FILE')
    parser.add_argument("--out", default=None,
                        help=f"report folder (default {default_out(procedure)})")
    parser.add_argument("--no-report", action="store_true",
                        help="no Markdown report or plots (the table and --json only)")
    parser.add_argument("--monte-carlo", type=positive_int, metavar="N",
                        help="N seeded repetitions on a Dask LocalCluster: the 2-sigma "
                        "coverage (repetition r adds r to every seed)")
    parser.add_argument("--workers", type=positive_int, default=2,
                        help="Dask worker processes of --monte-carlo (default 2)")


def plan_of(args, procedure):
    plan = plans.load(procedure, args.plan)
    if args.preset is not None:
        from .. import presets
        if args.preset not in presets.names():
            raise UserError(f"--preset {args.preset!r}: the presets are "
                            f"{', '.join(presets.names())}")
        plan["instrument"]["preset"] = args.preset
    if args.seed is not None:
        plan["seeds"] = {k: args.seed for k in plan["seeds"]}
    return plan


def print_table(result):
    width = max(len(c.name) for c in result.coefficients)
    print(f"{'coefficient':<{width}}  {'estimate':>14}  {'1 sigma':>9}  {'truth':>14}  "
          f"{'z':>6}  unit")
    for c in result.coefficients:
        print(f"{c.name:<{width}}  {c.estimate:>+14.7e}  {c.sigma:>9.2e}  {c.truth:>+14.7e}  "
              f"{c.normalised_error:>+6.2f}  {c.unit}")


def run(args, procedure, run_test, summary_lines=None):
    plan = plan_of(args, procedure)
    if args.write_plan:
        from ..report_files import write_atomically
        write_atomically(args.write_plan, plans.text(plan))
        print(f"written {args.write_plan}")
        return 0
    command = getattr(args, "command_line", None) or shlex.join(["piga-fmu", "lab", procedure])
    if args.monte_carlo:
        from .montecarlo import run_monte_carlo, write_monte_carlo
        mc = run_monte_carlo(plan, procedure, args.monte_carlo, args.workers)
        out = args.out or default_out(procedure) + "-montecarlo"
        write_monte_carlo(mc, out, command, args.json)
        return 0
    result = run_test(plan)
    print_table(result)
    for line in (summary_lines(result) if summary_lines else []):
        print(line)
    if not args.no_report:
        from . import report  # matplotlib: only when a report is written
        out = args.out or default_out(procedure)
        path = report.write(result, out, command,
                            [f"- {line}" for line in summary_lines(result)] + [""]
                            if summary_lines else ())
        print(f"written {path}")
    if args.json:
        from ..report_files import write_atomically
        from .report import json_text
        write_atomically(args.json, json_text(result))
        print(f"written {args.json}")
    return 0


def procedure_module(procedure):
    return importlib.import_module(f"piga_fmu.lab.{procedure.replace('-', '_')}")
