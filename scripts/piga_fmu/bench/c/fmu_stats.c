/* Benchmark-only instrumentation, never part of the FMU: compiled by piga_fmu.bench
 * together with the FMU's own sources (from the snapshot's sources/ directory) into
 * build/bench/PIGA_stats.so, which exports, besides the fmi2* API, this one function so that
 * bench_driver can report the CVODE work counters (solver_stats in solver.c) of the FMU it
 * runs. The benchmarked timings come from the unmodified PIGA.so; this copy only supplies
 * the counts. */
#include "instance.h"

__attribute__((visibility("default"))) void bench_fmu_stats(void *component, long out[4])
{
    const Instance *inst = component;
    SolverStats st;
    solver_stats(inst->res.solver, &st);
    out[0] = st.steps;
    out[1] = st.rhs_evals;
    out[2] = st.jac_evals;
    out[3] = st.reinits;
}
