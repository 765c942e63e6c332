"""piga_fmu.sweep on a dask cluster that shares nothing with the checkout: a scheduler and two
workers started as separate processes (`python -m dask scheduler`, `python -m dask worker`)
from a virtual environment that has piga_fmu only as an installed wheel built from this
checkout, in empty working directories, without PYTHONPATH. The FMU reaches them only as
content: the file it was read from is deleted before the study runs. The rows must equal
the serial run's bit for bit."""
import json
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import time
import zipfile

import pytest

from piga_fmu import DEFAULT_FMU, REPO, sweep
from test_sweep import study


def run(cmd, **kw):
    """A setup command; its output is shown when it fails."""
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    assert p.returncode == 0, f"{cmd} failed:\n{p.stdout}\n{p.stderr}"
    return p.stdout


def build_wheel(tmp):
    """A wheel of the package, built from a copy of the checkout's packaging files (so no
    build/ or egg-info lands in the checkout), with the build tools of this environment."""
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(os.path.join(REPO, name), src / name)
    shutil.copytree(os.path.join(REPO, "scripts"), src / "scripts",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
         "--no-index", "-q", "-w", str(tmp / "wheels"), str(src)])
    (wheel,) = (tmp / "wheels").glob("piga_fmu-*.whl")
    return wheel


def worker_venv(tmp, wheel):
    """A virtual environment with the wheel installed and this environment's third-party
    packages on its path through a .pth line naming our site-packages: a directory named in
    a .pth file goes on sys.path, but its own .pth files (the editable install's path to
    scripts/) are not processed."""
    venv = tmp / "venv"
    run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    python = str(venv / "bin" / "python")
    purelib = run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"])
    with open(os.path.join(purelib.strip(), "third_party.pth"), "w") as f:
        f.write(sysconfig.get_paths()["purelib"] + "\n")
    run([python, "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)],
        env=clean_env())
    return python, purelib.strip()


def clean_env():
    """This environment without PYTHONPATH, PIGA_FMU or anything naming the checkout."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PIGA_FMU", "VIRTUAL_ENV") and REPO not in v}
    env["PATH"] = os.pathsep.join(p for p in os.environ.get("PATH", "").split(os.pathsep)
                                  if p and not p.startswith(REPO))
    return env


def start(cmd, cwd, log):
    """A process of its own session, so that stopping it stops its children too."""
    return subprocess.Popen(cmd, cwd=cwd, env=clean_env(), stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def signal_group(p, sig):
    try:
        os.killpg(p.pid, sig)
    except ProcessLookupError:
        pass


def stop(procs):
    """SIGTERM to each started process and its children (dask closes gracefully), then
    SIGKILL to whatever of them is left."""
    for p in procs:
        signal_group(p, signal.SIGTERM)
    deadline = time.monotonic() + 10
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            pass
        signal_group(p, signal.SIGKILL)
        p.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(scheduler address, the wheel, the worker venv's site-packages, the working
    directories of scheduler and workers)."""
    tmp = tmp_path_factory.mktemp("cluster")
    wheel = build_wheel(tmp)
    python, purelib = worker_venv(tmp, wheel)
    dirs = [tmp / d for d in ("scheduler_cwd", "worker1_cwd", "worker2_cwd")]
    for d in dirs:
        d.mkdir()
    sched_file = tmp / "scheduler.json"
    procs = []
    with open(tmp / "cluster.log", "w") as log:
        try:
            # idle and death timeouts: should this process die without stopping them, the
            # scheduler ends after 2 idle minutes and the workers a minute after it
            procs.append(start([python, "-m", "dask", "scheduler", "--host", "127.0.0.1",
                                "--port", "0", "--no-dashboard", "--idle-timeout", "120s",
                                "--scheduler-file", str(sched_file)], dirs[0], log))
            deadline = time.monotonic() + 60
            while not sched_file.exists() and procs[0].poll() is None \
                    and time.monotonic() < deadline:
                time.sleep(0.1)
            address = json.loads(sched_file.read_text())["address"]
            for d in dirs[1:]:
                procs.append(start([python, "-m", "dask", "worker", address, "--nworkers", "1",
                                    "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard",
                                    "--death-timeout", "60s"], d, log))
            from dask.distributed import Client
            with Client(address) as client:
                client.wait_for_workers(2, timeout=60)
            yield address, wheel, purelib, dirs
        finally:
            stop(procs)
            log.flush()
            print((tmp / "cluster.log").read_text())


def test_a_cluster_without_the_checkout_gives_the_serial_results(tmp_path, cluster):
    from dask.distributed import Client
    address, wheel, purelib, dirs = cluster
    # the shipped studies are package data of the wheel
    assert {f"piga_fmu/sweep/studies/{name}.json" for name in ("tolerance_mc", "servo_gain_map")} \
        <= set(zipfile.ZipFile(wheel).namelist())
    s = study()
    serial = sweep.run_study(s, str(tmp_path / "serial"), serial=True, progress=False)
    assert serial.executed == 6 and serial.complete

    copy = tmp_path / "copy.fmu"
    shutil.copy(DEFAULT_FMU, copy)
    content = sweep.FmuContent.read(str(copy))
    copy.unlink()                           # no worker can open a path now
    dist = sweep.run_study(s, str(tmp_path / "cluster"), fmu=content, scheduler=address,
                           progress=False)
    assert dist.executed == 6 and dist.complete
    a = sweep.read_results(s, str(tmp_path / "serial"))
    b = sweep.read_results(s, str(tmp_path / "cluster"))
    assert [r["status"] for r in a] == ["ok"] * 6
    assert sweep.same_rows(a, b)            # bit for bit, except wall time and worker name
    assert len({r["worker"] for r in b}) == 2

    with Client(address) as client:
        envs = sweep.check_cluster(client)
    assert len(envs) == 3                   # two workers and the scheduler
    repo = os.path.realpath(REPO)
    for name, env in envs.items():
        # piga_fmu is the wheel in the worker venv, not the checkout (editable or on a path)
        assert os.path.realpath(env["package"]).startswith(os.path.realpath(purelib) + os.sep)
        assert not os.path.realpath(env["package"]).startswith(repo + os.sep)
        assert not any(os.path.realpath(p) in (repo, os.path.join(repo, "scripts"))
                       for p in env["path"] if p), env["path"]
        assert env["cwd"] in {str(d) for d in dirs}
        assert env["identity"] == sweep.execution.package_identity()
        if name != "scheduler":             # the FMU unpacked from its content, not the copy
            (path,) = env["fmus"].values()
            assert list(env["fmus"]) == [content.sha256] and path != str(copy)
            assert not os.path.realpath(path).startswith(repo + os.sep)
    assert {env["cwd"] for name, env in envs.items() if name != "scheduler"} == \
        {str(d) for d in dirs[1:]}
