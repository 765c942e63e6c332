/* Keep the FMU loadable on glibc 2.17 (the manylinux2014 baseline many simulation tools still
 * run on). Debian's static CVODE calls pow, which binds to pow@GLIBC_2.29. The Makefile links
 * with --wrap=pow so that every such call lands here, and this file binds its own call to
 * the x86-64 baseline version pow@GLIBC_2.2.5 (--wrap leaves versioned references alone).
 * The old pow differs from the new one only in the errno/matherr handling of domain errors.
 * (memcpy@GLIBC_2.14, the newest other version used, is within the baseline.) */
#include <limits.h> /* defines __GLIBC__ */

#if defined(__x86_64__) && defined(__GLIBC__)
__asm__(".symver pow,pow@GLIBC_2.2.5");
#else
/* Without the binding, __wrap_pow would call itself. */
#error "glibc_compat.c binds pow to GLIBC_2.2.5: x86-64 glibc only (see the Makefile's --wrap)"
#endif

double pow(double x, double y);
double __wrap_pow(double x, double y);

double __wrap_pow(double x, double y)
{
    return pow(x, y);
}
