"""piga_fmu: Python tools around PIGA.fmu, the FMI 2.0 Co-Simulation FMU of a pendulous
integrating gyro accelerometer.

The fmpy driver's names are re-exported here (``from piga_fmu import PigaFmu, simulate``);
the other tools are modules of their own (reference_model, error_model, identify,
servo_design, derive_eom, scenarios, ssp, system, bench, bench_versions, sweep) and the
``piga-fmu`` command (piga_fmu.cli) runs them.
"""
from .driver import (G, INPUTS, OUTPUTS, STATUS, PigaFmu, Result, make_callbacks,
                     print_once, simulate)
from .paths import BUILD, DEFAULT_FMU, REPO, REPORT

__all__ = ["BUILD", "DEFAULT_FMU", "G", "INPUTS", "OUTPUTS", "REPO", "REPORT", "STATUS",
           "PigaFmu", "Result", "make_callbacks", "print_once", "simulate"]
