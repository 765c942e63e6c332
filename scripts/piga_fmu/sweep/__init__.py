"""Parameter sweeps and Monte Carlo studies of PIGA.fmu on dask.distributed.

A study is one JSON file (the shipped ones in studies/; format in docs/sweeps.md): the FMU
parameters to vary, what each run computes, the outputs to record and a seed. Every run is
one point of parameter space, evaluated by FMU simulations in a dask worker (or in process);
its inputs and outputs become one row of a Parquet file, <out>/<name>.parquet.

Modules, by concept:
- study: the study file, its defaults and hash, the sampling of every run's parameters;
- tasks: what a run computes (simulate scenarios, identify eq. (6) coefficients), the row;
- fmu_content: the FMU as content (bytes named by their SHA-256), unpacked once per worker;
- execution: in process, on a LocalCluster or an existing cluster without a shared file
  system; progress with tqdm;
- storage: Parquet part files while a study runs, merged at the end, resumable;
- report: build/report/sweeps.md with figures; bench: throughput vs workers;
- cli: `piga-fmu sweep run | report | bench`.

Guarantees:
- determinism: run i draws its parameters from SeedSequence(seed, spawn_key=(i,)), in the
  driver, so results do not depend on worker count, scheduling order or resumption;
- every run is recorded: an FMU error (fmpy's FMICallException, an invalid parameter, a
  CVODE failure) gives status "failed" with the exception and the FMU's logged errors in
  `message`; a servo that loses the null (|beta| > abort_beta) "diverged"; a run over its
  wall-clock budget "timeout";
- resume: finished rows are flushed as Parquet part files while the study runs
  (<out>/<name>.parts/), merged into <out>/<name>.parquet at the end; a restarted study
  skips every run already in either. A lost dask worker's tasks are rescheduled by dask.
"""
from .bench import bench
from .execution import StudyRun, check_cluster, open_client, run_study, worker_environment
from .fmu_content import FmuContent, fmu_fingerprint, get_fmu
from .report import write_report
from .storage import (DEFAULT_OUT, ResultWriter, read_results, read_rows, result_path,
                      same_rows)
from .study import STUDIES, default_studies, design, fmu_seed, load_study, run_seed
from .tasks import METRICS, execute_run, worker_info

__all__ = ["DEFAULT_OUT", "METRICS", "STUDIES", "FmuContent", "ResultWriter", "StudyRun",
           "bench", "check_cluster", "default_studies", "design", "execute_run",
           "fmu_fingerprint", "fmu_seed", "get_fmu", "load_study", "open_client",
           "read_results", "read_rows", "result_path", "run_seed", "run_study", "same_rows",
           "worker_environment", "worker_info", "write_report"]
