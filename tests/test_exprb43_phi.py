"""The held regime's phi functions (fmu_src/ode/exprb43.c) against a __float128 reference
(scripts/piga_fmu/bench/c/phi_bench.c), on matrices like those the regime passes them."""
import json
import os
import subprocess

import numpy as np
import pytest

from piga_fmu.paths import REPO

# The Jacobian exprb43 differenced on the synchronous centrifuge's held loop (t = 11.58 s,
# three digits): the momenta's fast closed-loop modes and the servo filter's -8000 1/s
HELD_JACOBIAN = np.array([
    [1.35e-09, 1.99e+03, -49.8, -0.348, 0, 0],
    [-0.000203, -0.00398, -6.49e+03, 4.84e-05, -5.01e+03, 6.41e+03],
    [-4.77e-05, -0.349, 0.00881, 8.77e+03, 0, 0],
    [4.77e-06, 49.8, -1.25, -877, 0, 0],
    [0, 0, 1, 0, 0, 0],
    [0, 0, 8e+03, 0, 0, -8e+03]])


@pytest.fixture(scope="module")
def phi_bench(tmp_path_factory):
    exe = tmp_path_factory.mktemp("phi") / "phi_bench"
    src = os.path.join(REPO, "fmu_src")
    subprocess.run(["gcc", "-O2", "-std=c11", f"-I{src}/piga", f"-I{src}/ode",
                    f"-I{REPO}/build/third_party/linux64/src", "-o", str(exe),
                    os.path.join(REPO, "scripts/piga_fmu/bench/c/phi_bench.c"),
                    os.path.join(src, "ode/exprb43.c"), "-lm"], check=True)
    return exe


def errors(exe, matrices, tmp_path):
    path = tmp_path / "matrices.txt"
    np.savetxt(path, np.array([m.ravel() for m in matrices]), fmt="%.17g")
    r = json.loads(subprocess.run([str(exe), str(path)], capture_output=True, text=True,
                                  check=True).stdout)
    assert r["matrices"] == len(matrices)
    return {name: v["max"] for name, v in r.items() if name != "matrices"}


def test_the_held_regimes_matrices(phi_bench, tmp_path):
    """h J over steps of 1e-5 to 2e-2 s (1 to 9 doublings), with copies whose entries are
    perturbed by 20 %: every phi function within 1e-14 of the reference in the 1-norm (the
    kernel's worst is 6.6e-15, at the longest steps; 1/6! off by 1e-10 of itself shows as
    2e-10 to 1e-8)."""
    rng = np.random.default_rng(1)
    matrices = []
    for h in np.geomspace(1e-5, 2e-2, 12):
        matrices.append(h * HELD_JACOBIAN)
        matrices += [h * HELD_JACOBIAN * (1 + 0.2 * rng.standard_normal((6, 6)))
                     for _ in range(20)]
    worst = errors(phi_bench, matrices, tmp_path)
    assert max(worst.values()) <= 1e-14, worst


def test_dense_matrices(phi_bench, tmp_path):
    """Dense random matrices of 1-norm 0.01 to 100 (no structure for the balancing to use):
    within 1e-14 too (worst 3.6e-15)."""
    rng = np.random.default_rng(2)
    matrices = []
    for _ in range(100):
        a = rng.standard_normal((6, 6))
        matrices.append(a * 10 ** rng.uniform(-2, 2) / np.abs(a).sum(axis=0).max())
    worst = errors(phi_bench, matrices, tmp_path)
    assert max(worst.values()) <= 1e-14, worst
