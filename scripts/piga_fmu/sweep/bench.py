"""Throughput of a study's first runs: in process and on LocalClusters of given worker counts,
one after another in one invocation, checking that every execution gives the same rows."""
import shutil
import tempfile
import time

import numpy as np

from .. import DEFAULT_FMU

from .execution import open_client, run_study
from .fmu_content import FmuContent, get_fmu
from .storage import read_results, same_rows
from .study import load_study


def _warm_up(content):
    """Import the modules of a run and unpack the FMU (on a worker, before the clock starts)."""
    get_fmu(content)


def bench(study, n_runs, worker_counts, fmu=DEFAULT_FMU, serial=True):
    """Throughput of the first n_runs of a study: in-process (serial) and on LocalClusters of
    each worker count, measured one after another in this process. Workers are warmed up
    (modules imported, FMU unpacked) before the clock starts; cluster start-up is reported
    separately. Returns a list of dicts, one per execution, each saying whether its rows are
    identical to the first execution's."""
    content = FmuContent.read(fmu)
    s = load_study(study, content)
    results, reference = [], None
    configs = (["serial"] if serial else []) + [int(n) for n in worker_counts]
    for cfg in configs:
        out = tempfile.mkdtemp(prefix="sweep_bench_")
        try:
            client = cluster = None
            t_start = 0.0
            if cfg != "serial":
                t0 = time.monotonic()
                client, cluster = open_client(None, cfg)
                client.run(_warm_up, content)
                t_start = time.monotonic() - t0
            else:
                _warm_up(content)
            r = run_study(s, out, fmu=content, serial=cfg == "serial", client=client,
                          limit=n_runs, progress=False, n_workers=1 if cfg == "serial" else cfg)
            rows = read_results(s, out)
            if reference is None:
                reference = rows
            results.append(dict(config=cfg, runs=r.executed, elapsed=r.elapsed,
                                rate=r.executed / r.elapsed, startup=t_start,
                                run_wall=float(np.mean([x["wall_s"] for x in rows])),
                                identical=same_rows(rows, reference)))
        finally:
            if client is not None:
                client.close()
                cluster.close()
            shutil.rmtree(out, ignore_errors=True)
    return results


def markdown_table(results):
    """The results of bench as a Markdown table."""
    lines = ["| execution | runs | wall [s] | runs/s | speed-up vs 1 worker | mean wall time "
             "of a run [s] | cluster start [s] | rows identical to serial |",
             "|---|---|---|---|---|---|---|---|"]
    one = next((r["rate"] for r in results if r["config"] == 1), None)
    for r in results:
        name = "in-process (serial)" if r["config"] == "serial" else \
            f"LocalCluster, {r['config']} worker{'s' if r['config'] != 1 else ''}"
        sp = f"{r['rate'] / one:.2f}" if one else ""
        lines.append(f"| {name} | {r['runs']} | {r['elapsed']:.1f} | {r['rate']:.3f} | {sp} | "
                     f"{r['run_wall']:.3f} | {r['startup']:.1f} | "
                     f"{'yes' if r['identical'] else 'NO'} |")
    return "\n".join(lines)
