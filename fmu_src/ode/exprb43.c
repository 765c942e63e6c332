#include <math.h>
#include <float.h>
#include <stdint.h>
#include <string.h>

#include "exprb43.h"

/* The element-wise loops over 6x6 matrices are a third of the phi functions' cost: gcc -O2's
 * very cheap cost model leaves them scalar. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("tree-vectorize")
#endif

#define N EXPRB_N
#define NN (N * N)

/* r = w (a b + c), c NULL for none (r distinct from a and b; r may be c): 3 + q + 4 a try
 * (the powers, Paterson-Stockmeyer's steps, phi_3..phi_0; 5 more a further doubling), half
 * the phi functions' cost; with an even state length in pairs of GCC's vector
 * extension (gcc -O2 does not vectorise the plain loop), unrolled completely (two rows at a
 * time, each pair of b loaded once for both, took 8 % more instructions: spills), c and w
 * folded into the stores */
#if (defined(__GNUC__) || defined(__clang__)) && N % 2 == 0
typedef double Pair __attribute__((vector_size(16)));
/* the addend of Paterson-Stockmeyer's block, pc[0] I + pc[1] p[0] + pc[2] p[1] + pc[3] p[2],
 * row i, columns 2j and 2j + 1 */
static inline __attribute__((always_inline)) Pair poly_pair(ExprbMatrix p[3], const double *pc,
                                                           int i, int j)
{
    Pair p1, p2, p3;
    memcpy(&p1, &p[0][i][2 * j], sizeof p1);
    memcpy(&p2, &p[1][i][2 * j], sizeof p2);
    memcpy(&p3, &p[2][i][2 * j], sizeof p3);
    Pair sum = pc[1] * p1 + pc[2] * p2 + pc[3] * p3;
    if (j == i / 2) {
        const Pair diag = {i % 2 == 0 ? pc[0] : 0.0, i % 2 == 0 ? 0.0 : pc[0]};
        sum += diag;
    }
    return sum;
}

/* r = the block's polynomial (poly_pair) */
static void poly_block(ExprbMatrix r, ExprbMatrix p[3], const double *pc)
{
    SMALL_UNROLL
    for (int i = 0; i < N; i++)
        SMALL_UNROLL
        for (int j = 0; j < N / 2; j++) {
            const Pair v = poly_pair(p, pc, i, j);
            memcpy(&r[i][2 * j], &v, sizeof v);
        }
}

/* (with p and pc, the addend is the block's polynomial in place of c) */
static inline __attribute__((always_inline)) void mat_fma_(ExprbMatrix r, ExprbMatrix a,
                                                           ExprbMatrix b, ExprbMatrix c,
                                                           double w, ExprbMatrix *p,
                                                           const double *pc)
{
    SMALL_UNROLL
    for (int i = 0; i < N; i++) {
        Pair acc[N / 2];
        SMALL_UNROLL
        for (int k = 0; k < N; k++) {
            const Pair x = {a[i][k], a[i][k]};
            SMALL_UNROLL
            for (int j = 0; j < N / 2; j++) {
                Pair b_kj;
                memcpy(&b_kj, &b[k][2 * j], sizeof b_kj);
                acc[j] = k == 0 ? x * b_kj : acc[j] + x * b_kj;  /* (no zeros to add to) */
            }
        }
        SMALL_UNROLL
        for (int j = 0; j < N / 2; j++) {
            if (c) {
                Pair cij;
                memcpy(&cij, &c[i][2 * j], sizeof cij);
                acc[j] += cij;
            }
            if (pc)
                acc[j] += poly_pair(p, pc, i, j);
            if (w != 1.0)
                acc[j] *= w;
            memcpy(&r[i][2 * j], &acc[j], sizeof acc[j]);
        }
    }
}
#else
static double poly_elem(ExprbMatrix p[3], const double *pc, int i, int j)
{
    const double sum = pc[1] * p[0][i][j] + pc[2] * p[1][i][j] + pc[3] * p[2][i][j];
    return i == j ? sum + pc[0] : sum;
}

static void poly_block(ExprbMatrix r, ExprbMatrix p[3], const double *pc)
{
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++)
            r[i][j] = poly_elem(p, pc, i, j);
}

static inline void mat_fma_(ExprbMatrix r, ExprbMatrix a, ExprbMatrix b, ExprbMatrix c,
                            double w, ExprbMatrix *p, const double *pc)
{
    for (int i = 0; i < N; i++) {
        double row[N] = {0};
        SMALL_UNROLL
        for (int k = 0; k < N; k++) {
            const double x = a[i][k];
            SMALL_UNROLL
            for (int j = 0; j < N; j++)
                row[j] += x * b[k][j];
        }
        SMALL_UNROLL
        for (int j = 0; j < N; j++)
            r[i][j] = (c ? row[j] + c[i][j] : pc ? row[j] + poly_elem(p, pc, i, j) : row[j]) * w;
    }
}
#endif

static void mat_mul(ExprbMatrix r, ExprbMatrix a, ExprbMatrix b)
{
    mat_fma_(r, a, b, NULL, 1.0, NULL, NULL);
}

/* r = a b + the block's polynomial (poly_block) */
static void mat_fma_poly(ExprbMatrix r, ExprbMatrix a, ExprbMatrix b, ExprbMatrix p[3],
                         const double *pc)
{
    mat_fma_(r, a, b, NULL, 1.0, p, pc);
}

static void mat_fma(ExprbMatrix r, ExprbMatrix a, ExprbMatrix b, ExprbMatrix c)
{
    mat_fma_(r, a, b, c, 1.0, NULL, NULL);
}

/* 2^e for |e| < 1000, and the exponent of x (x = m 2^e, 0.5 <= m < 1, x > 0 normal), without
 * libm's calls (the balancing asks for them at every row of every sweep) */
static double pow2(int e)
{
    const uint64_t bits = (uint64_t)(e + 1023) << 52;
    double x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

static int exponent_of(double x)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    return (int)((bits >> 52) & 0x7ff) - 1022;
}

/* the 1-norm: column sums row by row, in pairs where the products are (5 a call) */
static double norm1(ExprbMatrix a)
{
    double c[N], norm = 0.0;
#if (defined(__GNUC__) || defined(__clang__)) && N % 2 == 0
    typedef long long Bits __attribute__((vector_size(16)));
    const Bits magnitude = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
    Pair sum[N / 2];
    SMALL_UNROLL
    for (int i = 0; i < N; i++)
        SMALL_UNROLL
        for (int j = 0; j < N / 2; j++) {
            Bits x;
            memcpy(&x, &a[i][2 * j], sizeof x);
            x &= magnitude;
            Pair ax;
            memcpy(&ax, &x, sizeof ax);
            sum[j] = i == 0 ? ax : sum[j] + ax;
        }
    memcpy(c, sum, sizeof c);
#else
    for (int j = 0; j < N; j++)
        c[j] = 0.0;
    SMALL_UNROLL
    for (int i = 0; i < N; i++)
        SMALL_UNROLL
        for (int j = 0; j < N; j++)
            c[j] += fabs(a[i][j]);
#endif
    SMALL_UNROLL
    for (int j = 0; j < N; j++)
        norm = c[j] > norm ? c[j] : norm;
    return norm;
}

/* r = a v: 14 to 18 of them per step; in pairs two rows at a time where the products are */
static void mat_vec(double *r, ExprbMatrix a, const double *v)
{
#if (defined(__GNUC__) || defined(__clang__)) && N % 2 == 0
    Pair vp[N / 2];
    memcpy(vp, v, sizeof vp);
    SMALL_UNROLL
    for (int i = 0; i < N; i += 2) {
        Pair s0, s1;
        SMALL_UNROLL
        for (int j = 0; j < N / 2; j++) {
            Pair a0, a1;
            memcpy(&a0, &a[i][2 * j], sizeof a0);
            memcpy(&a1, &a[i + 1][2 * j], sizeof a1);
            s0 = j == 0 ? a0 * vp[0] : s0 + a0 * vp[j];
            s1 = j == 0 ? a1 * vp[0] : s1 + a1 * vp[j];
        }
        const Pair lo = {s0[0], s1[0]}, hi = {s0[1], s1[1]}, sum = lo + hi;
        memcpy(&r[i], &sum, sizeof sum);
    }
#else
    SMALL_UNROLL
    for (int i = 0; i < N; i++) {
        double sum = 0.0;
        SMALL_UNROLL
        for (int j = 0; j < N; j++)
            sum += a[i][j] * v[j];
        r[i] = sum;
    }
#endif
}

/* Balancing by powers of two (exact): A becomes D^-1 A D with rows and columns of similar
 * 1-norms; d holds D. The held regime's h J spans 2.3e5 in 1-norm at 1 ms, balanced 15.8,
 * which saves most of the scaling and squaring's doublings. The phi functions' arithmetic
 * commutes exactly with such a scaling (every term of every sum scaled by the same power
 * of two), so the balancing moves only the norms that choose the doublings and the degree:
 * one sweep, where on the held sine's h J the later ones (up to 8 before) changed neither
 * and cost 850 Ir a call. */
#define BALANCE_SWEEPS 1
static void balance(ExprbMatrix A, double *d)
{
    for (int i = 0; i < N; i++)
        d[i] = 1.0;
    for (int sweep = 0, done = 0; !done && sweep < BALANCE_SWEEPS; sweep++) {
        done = 1;
        for (int i = 0; i < N; i++) {
            double c = -fabs(A[i][i]), r = c;  /* the off-diagonal sums */
            SMALL_UNROLL
            for (int j = 0; j < N; j++) {
                c += fabs(A[j][i]);
                r += fabs(A[i][j]);
            }
            const double ratio = r / c;
            if (!(ratio >= DBL_MIN && ratio <= DBL_MAX))  /* (also a zero row or column) */
                continue;
            const int e = exponent_of(ratio) / 2;
            if (e == 0)
                continue;
            const double f = pow2(e);  /* column i times f, row i over f */
            if (c * f + r / f < 0.95 * (c + r)) {
                done = 0;
                d[i] *= f;
                for (int j = 0; j < N; j++) {
                    A[j][i] *= f;
                    A[i][j] /= f;
                }
            }
        }
    }
}

static const double inv_fact[36] = {  /* 1 / k! */
        1, 1, 0.5, 0.16666666666666666, 0.041666666666666664, 0.0083333333333333332,
        0.0013888888888888889, 0.00019841269841269841, 2.4801587301587302e-05,
        2.7557319223985893e-06, 2.7557319223985888e-07, 2.505210838544172e-08,
        2.08767569878681e-09, 1.6059043836821613e-10, 1.1470745597729725e-11,
        7.6471637318198164e-13, 4.7794773323873853e-14, 2.8114572543455206e-15,
        1.5619206968586225e-16, 8.2206352466243295e-18, 4.1103176233121648e-19,
        1.9572941063391263e-20, 8.8967913924505741e-22, 3.8681701706306835e-23,
        1.6117375710961184e-24, 6.4469502843844736e-26, 2.4795962632247972e-27,
        9.183689863795546e-29, 3.279889237069838e-30, 1.1309962886447716e-31,
        3.7699876288159054e-33, 1.216125041553518e-34, 3.8003907548547434e-36,
        1.151633562077195e-37, 3.387157535521162e-39, 9.67759295863189e-41};

/* phi_k(z) = 2^-k (phi_0(z/2) phi_k(z/2) + sum_(j=1..k) phi_j(z/2) / (k-j)!), for k = 1..4
 * and, with with0, phi_0(z) = phi_0(z/2)^2: of cur's matrices into nxt's */
static void phi_double(ExprbMatrix nxt[5], ExprbMatrix cur[5], int with0)
{
    for (int k = 4; k >= 1; k--) {
        /* (the product first: the sums in this order are the most accurate measured) */
        mat_fma(nxt[k], cur[0], cur[k], cur[k]);
        double *acc = &nxt[k][0][0];
        for (int j = 1; j < k; j++) {
            const double c = inv_fact[k - j], *pj = &cur[j][0][0];
            for (int e = 0; e < NN; e++)
                acc[e] += c * pj[e];
        }
        const double w = 1.0 / (double)(1 << k);
        for (int e = 0; e < NN; e++)
            acc[e] *= w;
    }
    if (with0)
        mat_mul(nxt[0], cur[0], cur[0]);
}

/* phi_0..phi_4 of the half of D^-1 A0 D (D from the balancing, into d) into H: the matrices
 * of the first stage; exprb43_try takes the last doubling on its vectors. Returns 0, or -1
 * if A0 is not finite. */
#if defined(__GNUC__) || defined(__clang__)
__attribute__((noinline))  /* (bench instructions counts it by its name) */
#endif
static int exprb43_phi_balanced(ExprbMatrix A0, ExprbMatrix H[5], double *d)
{
    ExprbMatrix A;
    const double *a0 = &A0[0][0];
    if (!small_all_finite(a0, NN))
        return -1;
    memcpy(A, A0, sizeof A);
    balance(A, d);
    const double norm = norm1(A);
    /* B = A / 2^s with ||B|| <= 4 (at least one doubling: phi(A/2) is a by-product) */
    int s = 1;
    while (norm > ldexp(4.0, s))
        s++;
    ExprbMatrix P3[3], B4, T, other[5];  /* P3: B, B^2, B^3 */
    double(*B)[N] = P3[0], (*B2)[N] = P3[1], (*B3)[N] = P3[2];
    /* s - 1 doublings in the matrices, alternating between H and other, ending in H */
    ExprbMatrix *cur = (s - 1) % 2 == 0 ? H : other, *nxt = (s - 1) % 2 == 0 ? other : H;
    const double scale = ldexp(1.0, -s);  /* (s may exceed pow2's range for a huge h J) */
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++)
            B[i][j] = A[i][j] * scale;
    mat_mul(B2, B, B);
    mat_mul(B3, B2, B);
    mat_mul(B4, B2, B2);
    /* phi_4(B) = sum_(i <= 4 q + 3) B^i / (i + 4)!, Paterson-Stockmeyer in B^4: 3 + q products.
     * The degree from the powers' norms (||B^i|| <= ||B^4||^(i/4) ||B^(i mod 4)||): the
     * tail's bound, two blocks of four terms (each next block is ||B^4|| / 1e4 or less of
     * its predecessor), at most 2^-53 of phi_4(0) = 1/24. The held regime's ||B^4|| is about
     * 12 where ||B||^4 is 30, and its degree 19 in place of 23; q = 5 is the degree for
     * ||B|| <= 4 by the norm alone. */
    const double n1 = norm1(B), n2 = norm1(B2), n3 = norm1(B3), n4 = norm1(B4);
    int q = 1;
    for (; q < 5; q++) {
        double tail = 0.0, pw = 1.0;
        for (int j = 0; j <= q + 2; j++, pw *= n4)
            if (j > q)
                tail += pw * (inv_fact[4 * j + 4] + inv_fact[4 * j + 5] * n1
                              + inv_fact[4 * j + 6] * n2 + inv_fact[4 * j + 7] * n3);
        if (24.0 * tail <= 0x1p-53)
            break;
    }
    /* the Horner steps alternate between T and cur[4], ending in cur[4] */
    double(*t)[N] = q % 2 == 0 ? cur[4] : T, (*u)[N] = q % 2 == 0 ? T : cur[4];
    poly_block(t, P3, &inv_fact[4 * q + 4]);
    for (int j = q - 1; j >= 0; j--) {
        mat_fma_poly(u, B4, t, P3, &inv_fact[4 * j + 4]);  /* u = B^4 t + the block */
        double(*swap)[N] = t;
        t = u;
        u = swap;
    }
    for (int k = 3; k >= 0; k--) {  /* phi_k = B phi_(k+1) + I / k! */
        mat_mul(cur[k], B, cur[k + 1]);
        for (int i = 0; i < N; i++)
            cur[k][i][i] += inv_fact[k];
    }
    for (int level = 1; level < s; level++) {
        phi_double(nxt, cur, 1);
        ExprbMatrix *swap = cur;
        cur = nxt;
        nxt = swap;
    }
    return 0;
}

int exprb43_phi(ExprbMatrix A0, ExprbMatrix P[5], ExprbMatrix Ph[5])
{
    double d[N];
    if (exprb43_phi_balanced(A0, Ph, d) != 0)
        return -1;
    phi_double(P, Ph, 0);
    /* undo the balancing, phi(A0) = D phi(A) D^-1 */
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) {
            const double ratio = d[i] / d[j];
            for (int k = 1; k <= 4; k++)
                P[k][i][j] *= ratio;
            Ph[1][i][j] *= ratio;
            Ph[2][i][j] *= ratio;
        }
    return 0;
}

int exprb43_try(ExprbRhs rhs, void *user, double t, double h, const double *y,
                const double *f0, ExprbMatrix J, const double *ft, const double *ewt,
                double *y_new, double *err)
{
    /* H = phi_k(B), B = D^-1 (h J / 2) D balanced: phi_k(h J / 2) x = D H_k D^-1 x, and
     * phi_k(h J) x by the doubling formula on vectors, phi_k(2B) x = 2^-k (H_0 H_k x
     * + sum_(j=1..k) H_j x / (k-j)!), two to five products with a vector in place of a
     * product of matrices per phi function. Vectors in the balanced frame (D^-1 x) end in s. */
    ExprbMatrix hJ, H[5];
    double d[N], dinv[N];
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++)
            hJ[i][j] = h * J[i][j];
    if (exprb43_phi_balanced(hJ, H, d) != 0)
        return 1;
    /* the terms in ft only where f moves with t (an exactly zero ft leaves them zero) */
    int has_ft = 0;
    for (int i = 0; i < N; i++) {
        dinv[i] = 1.0 / d[i];  /* (powers of two: exact) */
        has_ft |= ft[i] != 0.0;
    }
    /* the non-autonomous form: the linear part in t too (f_t = ft), else the remainders
     * carry an O(h) term wherever f moves with t and the method is of order 1.
     * Stages U2 = y + h/2 phi_1(hJ/2) f0 + (h/2)^2 phi_2(hJ/2) ft,
     * U3 = y + h phi_1(hJ) (f0 + D2) + h^2 phi_2(hJ) ft, with the nonlinear remainders
     * D = f(t + c h, U) - f0 - J (U - y) - c h ft */
    double fs[N], a1[N], fts[N], g2[N], q[N] = {0}, q_half[N] = {0};
    double u[N], dy[N], g[N], jd[N], d2[N], d3[N], vs[N], x[N], z[N];
    for (int i = 0; i < N; i++)
        fs[i] = f0[i] * dinv[i];
    mat_vec(a1, H[1], fs);
    if (has_ft) {  /* q_half = phi_2(hJ/2) ft, q = phi_2(hJ) ft */
        for (int i = 0; i < N; i++)
            fts[i] = ft[i] * dinv[i];
        mat_vec(g2, H[2], fts);
        mat_vec(x, H[0], g2);
        mat_vec(z, H[1], fts);
        for (int i = 0; i < N; i++) {
            q_half[i] = d[i] * g2[i];
            q[i] = d[i] * ((x[i] + g2[i] + z[i]) * 0.25);
        }
    }
    for (int i = 0; i < N; i++) {
        u[i] = y[i] + 0.5 * h * (d[i] * a1[i]) + 0.25 * h * h * q_half[i];
        dy[i] = u[i] - y[i];
    }
    int flag = rhs(t + 0.5 * h, u, g, user);
    if (flag != 0)
        return flag;
    mat_vec(jd, J, dy);
    for (int i = 0; i < N; i++) {
        d2[i] = g[i] - f0[i] - jd[i] - 0.5 * h * ft[i];
        vs[i] = (f0[i] + d2[i]) * dinv[i];
    }
    /* phi_1(hJ) (f0 + D2) = D (H_0 z + z) / 2, z = H_1 vs */
    mat_vec(z, H[1], vs);
    mat_vec(x, H[0], z);
    for (int i = 0; i < N; i++) {
        u[i] = y[i] + h * (d[i] * ((x[i] + z[i]) * 0.5)) + h * h * q[i];
        dy[i] = u[i] - y[i];
    }
    flag = rhs(t + h, u, g, user);
    if (flag != 0)
        return flag;
    mat_vec(jd, J, dy);
    for (int i = 0; i < N; i++)
        d3[i] = g[i] - f0[i] - jd[i] - h * ft[i];
    /* y_new = y + h (phi_1 f0 + phi_3 (16 D2 - 2 D3) + phi_4 (-48 D2 + 12 D3)) + h^2 phi_2 ft
     * (all of hJ); the order-3 solution leaves out the phi_4 term, which is the error
     * estimate. The sums in the order of the matrices' doubling (phi_double: the product
     * first), a1 = H_1 f0 the first stage's */
    double w3[N], w4[N], e4[N], b3[N], r1[N], r2[N], r3[N], x3[N];
    for (int i = 0; i < N; i++) {
        w3[i] = (16.0 * d2[i] - 2.0 * d3[i]) * dinv[i];
        w4[i] = (12.0 * (d3[i] - 4.0 * d2[i])) * dinv[i];
    }
    mat_vec(e4, H[4], w4);
    mat_vec(x, H[0], e4);
    mat_vec(r1, H[1], w4);
    mat_vec(r2, H[2], w4);
    mat_vec(r3, H[3], w4);
    double p4[N];
    for (int i = 0; i < N; i++)
        p4[i] = d[i] * ((x[i] + e4[i] + inv_fact[3] * r1[i] + 0.5 * r2[i] + r3[i]) * 0.0625);
    mat_vec(b3, H[3], w3);
    mat_vec(x3, H[0], b3);
    mat_vec(r1, H[1], w3);
    mat_vec(r2, H[2], w3);
    mat_vec(x, H[0], a1);
    double sum = 0.0;
    for (int i = 0; i < N; i++) {
        const double base = d[i] * ((x[i] + a1[i]) * 0.5),
                     p3 = d[i] * ((x3[i] + b3[i] + 0.5 * r1[i] + r2[i]) * 0.125);
        y_new[i] = y[i] + h * (base + p3 + p4[i]) + h * h * q[i];
        const double e = h * p4[i] * ewt[i];
        sum += e * e;
    }
    *err = sqrt(sum / N);
    return 0;
}
