"""Test plans: every setting and seed of a lab procedure in one JSON file that a user can copy
(`piga-fmu lab tumble --write-plan FILE`), edit and run (`--plan FILE`).

A plan is a nested dict. The shipped defaults are scripts/piga_fmu/lab/plans/PROCEDURE.json;
a user's file may name only what it changes (it is overlaid on the defaults, section by
section), but an unknown key or a value of the wrong type is refused in one line naming it, so
that a typo never runs silently with the default.

Common sections (every procedure):
  procedure   "tumble", "centrifuge", "rate-table"
  instrument  {"preset": NAME, "set": {PIGA variable: value}}: the simulated instrument
  seeds       {"noise": int, "fixture": int}: PIGA's noise_seed and the fixture's random
              errors (index_seed); a Monte Carlo repetition r adds r to each
  simulation  communication steps and tolerance of the co-simulation loop
  fit         what the least-squares fit estimates (procedure-specific keys)
The procedure's own sections (the tumble: fixture, poses, dwell) are described in its file.
"""
import copy
import json
import os
from pathlib import Path

from ..errors import UserError

PLAN_DIR = Path(__file__).parent / "plans"
PROCEDURES = ("tumble", "centrifuge", "rate-table")


def default_path(procedure):
    return PLAN_DIR / f"{procedure}.json"


def default_plan(procedure):
    """The shipped plan of a procedure (a fresh copy)."""
    with open(default_path(procedure)) as f:
        return json.load(f)


def _kind(value):
    """The JSON kind a value must keep: int and float are both numbers, except that a bool is
    not a number."""
    if isinstance(value, bool):
        return "true or false"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return "null"


# Sections whose keys are free (PIGA variables, fixture parameters): only their values' kinds
# are checked against the defaults where the default names them.
FREE_SECTIONS = {("instrument", "set"), ("fixture", "set")}


def overlay(default, given, where=()):
    """default with `given` laid over it, key by key; UserError on an unknown key or a value of
    another kind than the default's (a list replaces the default's list whole)."""
    out = copy.deepcopy(default)
    for key, value in given.items():
        here = where + (key,)
        name = ".".join(here)
        if key not in default:
            if where in FREE_SECTIONS:
                if not isinstance(value, (int, float)) or isinstance(value, bool):
                    raise UserError(f"{name} must be a number, not {json.dumps(value)}")
                out[key] = value
                continue
            known = ", ".join(sorted(default)) or "none"
            raise UserError(f"unknown plan key {name!r} (known here: {known})")
        want, have = _kind(default[key]), _kind(value)
        if default[key] is not None and want != have:
            raise UserError(f"plan key {name!r} must be {want}, not {json.dumps(value)}")
        if isinstance(value, dict):
            out[key] = overlay(default[key], value, here)
        else:
            out[key] = copy.deepcopy(value)
    return out


def shipped(procedure):
    """The names of a procedure's shipped plans: its default and variants such as
    centrifuge-synchronous (a name that --plan takes instead of a file)."""
    return sorted(p.stem for p in PLAN_DIR.glob(f"{procedure}*.json"))


def load(procedure, path=None):
    """The plan to run: the shipped default, or a user's file (or a shipped plan's name, where
    no such file exists) overlaid on it. UserError (one line, naming the file) on an
    unreadable file, bad JSON, another procedure's plan, an unknown key or a wrong kind."""
    plan = default_plan(procedure)
    if path is None:
        return plan
    if not os.path.exists(path) and path in shipped(procedure):
        path = str(PLAN_DIR / f"{path}.json")
    try:
        with open(path) as f:
            given = json.load(f)
    except OSError as exc:
        names = ", ".join(shipped(procedure))
        raise UserError(f"plan {path}: {exc.strerror or exc} (shipped plans, by name: "
                        f"{names})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"plan {path}: not a JSON file ({exc})") from None
    if not isinstance(given, dict):
        raise UserError(f"plan {path}: a plan is a JSON object, not {_kind(given)}")
    if given.get("procedure", procedure) != procedure:
        raise UserError(f"plan {path}: a plan of procedure {given['procedure']!r}, "
                        f"not {procedure!r}")
    try:
        return overlay(plan, given)
    except UserError as exc:
        raise UserError(f"plan {path}: {exc}") from None


def text(plan):
    """The plan as the JSON text --write-plan writes (what load reads back unchanged)."""
    return json.dumps(plan, indent=2) + "\n"


def with_repetition(plan, repetition):
    """The plan of Monte Carlo repetition r: every seed advanced by r, nothing else changed."""
    out = copy.deepcopy(plan)
    out["seeds"] = {k: v + repetition for k, v in plan["seeds"].items()}
    return out
