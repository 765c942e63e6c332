"""Memory errors, leaks, undefined behaviour and thread safety of the FMU: tests/c/
run_memory_checks.sh (valgrind memcheck on the built PIGA.so, ASan + UBSan on the sources)
with cycle counts small enough for CI. The full run is `bash tests/c/run_memory_checks.sh`."""
import os
import shutil
import subprocess

import pytest

from piga_fmu import REPO

SCRIPT = os.path.join(REPO, "tests", "c", "run_memory_checks.sh")
CI_ARGS = ["--cycles", "300", "--full-cycles", "5", "--threads", "3", "--asan-cycles", "50"]
CHECKS = 8  # two builds, three valgrind runs, three sanitizer runs


def test_memory_checks_pass():
    if shutil.which("valgrind") is None:
        pytest.fail("valgrind is not installed, so the memory checks cannot run: install it "
                    "(Debian: apt-get install valgrind)")
    proc = subprocess.run(["bash", SCRIPT, *CI_ARGS], capture_output=True, text=True,
                          timeout=600)
    report = proc.stdout + proc.stderr
    print(report)
    assert proc.returncode == 0, report
    lines = [line for line in proc.stdout.splitlines() if line.startswith(("PASS", "FAIL"))]
    assert len(lines) == CHECKS and all(line.startswith("PASS") for line in lines), report
    threads = [line for line in lines if "threads" in line]
    assert threads and all("bit-identical to the single-instance runs" in line
                           for line in threads), report
