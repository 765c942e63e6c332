/* Benchmark-only, never part of the FMU: the accuracy and the cost of exprb43_phi
 * (fmu_src/ode/exprb43.c) on a file of matrices, one a line (N*N numbers row by row, further
 * numbers on the line ignored), such as the h J the held regime passes it. The reference is
 * the same scaling and squaring in __float128 (||B||_1 <= 1/16, Taylor degree 40: its own
 * error far below double's), so the figures are the kernel's forward errors in the 1-norm.
 * (exprb43_try takes the last doubling on its vectors; exprb43_phi, measured here, on the
 * matrices, in the same order of sums.)
 *
 *   gcc -O2 -std=c11 -Ifmu_src/piga -Ifmu_src/ode -Ibuild/third_party/linux64/src \
 *       -o phi_bench scripts/piga_fmu/bench/c/phi_bench.c fmu_src/ode/exprb43.c -lm
 *   phi_bench FILE [--repeat R]     (R passes over the file without the reference: for
 *                                    callgrind's count of exprb43_phi) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exprb43.h"

#define N EXPRB_N
typedef __float128 Q;
typedef Q QMat[N][N];

static void q_mul(QMat r, QMat a, QMat b)
{
    QMat t;
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) {
            Q s = 0;
            for (int k = 0; k < N; k++)
                s += a[i][k] * b[k][j];
            t[i][j] = s;
        }
    memcpy(r, t, sizeof t);
}

/* phi_1..phi_4 of A into P, phi_1, phi_2 of A/2 into Ph */
static void reference(ExprbMatrix A, QMat P[5], QMat Ph[3])
{
    double norm = 0.0;
    for (int j = 0; j < N; j++) {
        double c = 0.0;
        for (int i = 0; i < N; i++)
            c += fabs(A[i][j]);
        norm = fmax(norm, c);
    }
    int s = 1;
    while (norm / ldexp(1.0, s) > 1.0 / 16)
        s++;
    QMat B, T;
    const Q fac[5] = {1, 1, 2, 6, 24};
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++)
            B[i][j] = (Q)A[i][j] / (Q)ldexp(1.0, s);
    /* phi_4(B) = sum_i B^i / (i + 4)! by Horner */
    Q c[45];
    c[0] = 1;
    for (int k = 1; k < 45; k++)
        c[k] = c[k - 1] / k;
    memset(T, 0, sizeof T);
    for (int i = 0; i < N; i++)
        T[i][i] = c[44];
    for (int k = 39; k >= 0; k--) {
        q_mul(T, B, T);
        for (int i = 0; i < N; i++)
            T[i][i] += c[k + 4];
    }
    memcpy(P[4], T, sizeof T);
    for (int k = 3; k >= 0; k--) {
        q_mul(P[k], B, P[k + 1]);
        for (int i = 0; i < N; i++)
            P[k][i][i] += 1 / fac[k];
    }
    for (int level = 0; level < s; level++) {
        if (level == s - 1) {
            memcpy(Ph[1], P[1], sizeof(QMat));
            memcpy(Ph[2], P[2], sizeof(QMat));
        }
        QMat R[5];
        for (int k = 0; k <= 4; k++)
            q_mul(R[k], P[0], P[k]);
        for (int k = 4; k >= 1; k--)
            for (int i = 0; i < N; i++)
                for (int j = 0; j < N; j++) {
                    Q a = R[k][i][j] + P[k][i][j];
                    for (int m = 1; m < k; m++)
                        a += P[m][i][j] / fac[k - m];
                    P[k][i][j] = a / (Q)(1 << k);
                }
        memcpy(P[0], R[0], sizeof(QMat));
    }
}

static double rel_err(ExprbMatrix x, QMat ref)
{
    double num = 0.0, den = 0.0;
    for (int j = 0; j < N; j++) {
        double cn = 0.0, cd = 0.0;
        for (int i = 0; i < N; i++) {
            cn += fabs((double)((Q)x[i][j] - ref[i][j]));
            cd += fabs((double)ref[i][j]);
        }
        num = fmax(num, cn);
        den = fmax(den, cd);
    }
    return num / den;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: phi_bench FILE [--repeat R]\n");
        return 2;
    }
    long repeat = 0;
    if (argc >= 4 && strcmp(argv[2], "--repeat") == 0)
        repeat = atol(argv[3]);
    FILE *fp = fopen(argv[1], "r");
    if (!fp) {
        fprintf(stderr, "phi_bench: cannot open %s\n", argv[1]);
        return 2;
    }
    size_t cap = 1024, count = 0;
    ExprbMatrix *mats = malloc(cap * sizeof *mats);
    if (!mats) {
        fprintf(stderr, "phi_bench: out of memory\n");
        return 1;
    }
    char line[1 << 14];
    while (fgets(line, sizeof line, fp)) {
        char *p = line, *end;
        double v[N * N];
        int k = 0;
        for (; k < N * N; k++, p = end) {
            v[k] = strtod(p, &end);
            if (end == p)
                break;
        }
        if (k < N * N)
            continue;
        if (count == cap) {
            ExprbMatrix *more = realloc(mats, (cap *= 2) * sizeof *mats);
            if (!more) {
                fprintf(stderr, "phi_bench: out of memory\n");
                return 1;
            }
            mats = more;
        }
        memcpy(mats[count++], v, sizeof v);
    }
    fclose(fp);
    if (count == 0) {
        fprintf(stderr, "phi_bench: no matrix of %d numbers in %s\n", N * N, argv[1]);
        return 2;
    }
    if (repeat > 0) {
        double sink = 0.0;
        for (long r = 0; r < repeat; r++)
            for (size_t m = 0; m < count; m++) {
                ExprbMatrix P[5], Ph[5];
                exprb43_phi(mats[m], P, Ph);
                sink += P[4][0][0] + Ph[1][0][0];
            }
        printf("{\"matrices\": %zu, \"repeat\": %ld, \"sink\": %g}\n", count, repeat, sink);
        return 0;
    }
    /* errors of phi_1..phi_4 of A, phi_1 and phi_2 of A/2 */
    static const char *names[6] = {"phi1", "phi2", "phi3", "phi4", "phi1_half", "phi2_half"};
    double *errs[6];
    for (int f = 0; f < 6; f++)
        if (!(errs[f] = malloc(count * sizeof(double)))) {
            fprintf(stderr, "phi_bench: out of memory\n");
            return 1;
        }
    for (size_t m = 0; m < count; m++) {
        ExprbMatrix A, P[5], Ph[5];
        QMat RP[5], RPh[3];
        memcpy(A, mats[m], sizeof A);
        exprb43_phi(A, P, Ph);
        reference(mats[m], RP, RPh);
        for (int k = 1; k <= 4; k++)
            errs[k - 1][m] = rel_err(P[k], RP[k]);
        errs[4][m] = rel_err(Ph[1], RPh[1]);
        errs[5][m] = rel_err(Ph[2], RPh[2]);
    }
    printf("{\"matrices\": %zu", count);
    for (int f = 0; f < 6; f++) {
        qsort(errs[f], count, sizeof(double), cmp);
        double mean = 0.0;
        for (size_t m = 0; m < count; m++)
            mean += errs[f][m];
        printf(", \"%s\": {\"max\": %.3e, \"median\": %.3e, \"mean\": %.3e}", names[f],
               errs[f][count - 1], errs[f][count / 2], mean / (double)count);
    }
    printf("}\n");
    return 0;
}
