"""fmi2DoStep, fmi2SetReal and fmi2GetReal allocate no memory, from the first step on, with
constant and with changing inputs: the C master of the benchmark (scripts/bench/
bench_driver.c) runs the built PIGA.so with the malloc-counting interposer
(scripts/bench/malloc_count.c) preloaded, which counts every malloc, calloc, realloc and
aligned allocation between the calls. A count, not a timing."""
import json
import os
import subprocess

import pytest

from piga_fmu import REPO

BENCH = os.path.join(REPO, "scripts", "bench")
SO = os.path.join(REPO, "build", "fmu", "binaries", "linux64", "PIGA.so")


@pytest.fixture(scope="module")
def programs(tmp_path_factory):
    out = tmp_path_factory.mktemp("alloc")
    fmi = os.path.join(os.path.dirname(__import__("fmpy").__file__), "c-code")
    driver, shim = str(out / "bench_driver"), str(out / "malloc_count.so")
    for cmd in (["gcc", "-O2", "-std=c11", f"-I{fmi}", f"-I{os.path.join(REPO, 'build', 'gen')}",
                 f"-I{os.path.join(REPO, 'fmu_src')}", "-o", driver,
                 os.path.join(BENCH, "bench_driver.c"), "-ldl", "-lm"],
                ["gcc", "-O2", "-shared", "-fPIC", "-o", shim,
                 os.path.join(BENCH, "malloc_count.c")]):
        subprocess.run(cmd, check=True)
    return driver, shim


@pytest.mark.parametrize("extra", [[], ["--sine", "0.5,1.5"]], ids=["constant", "changing"])
def test_steps_allocate_nothing(programs, extra):
    driver, shim = programs
    proc = subprocess.run([driver, "--so", SO, "--step", "1e-3", "--tend", "2", *extra],
                          capture_output=True, text=True, env=dict(os.environ, LD_PRELOAD=shim),
                          timeout=120, check=True)
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    assert r["malloc_counter"] == "ok"  # the interposer counted a malloc of its own
    assert r["malloc_instantiate"] > 0  # and sees the FMU's allocations at all
    assert r["malloc_dostep"] == 0 and r["malloc_setget"] == 0, r
