/* Helpers shared by the benchmark programs (header-only: each program is one source file). */
#ifndef PIGA_BENCH_COMMON_H
#define PIGA_BENCH_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A "Field:  N kB" value of /proc/self/status, or -1. */
static long proc_status_kb(const char *field)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kb = -1;
    const size_t n = strlen(field);
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, field, n)) {
            kb = atol(line + n);
            break;
        }
    fclose(f);
    return kb;
}

/* Write one sample per line; returns 0, or 1 after reporting the error. */
static int write_samples(const char *path, const double *samples, long n)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        return 1;
    }
    for (long i = 0; i < n; i++)
        fprintf(f, "%.17g\n", samples[i]);
    fclose(f);
    return 0;
}

#endif
