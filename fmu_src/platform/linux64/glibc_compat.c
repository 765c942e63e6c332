/* Keep the FMU loadable on glibc 2.17 (the manylinux2014 baseline many simulation tools still
 * run on). pow (called by Debian's static CVODE) and log (the noise generator) bind to
 * pow@GLIBC_2.29 and log@GLIBC_2.29. The Makefile links with --wrap=pow,--wrap=log so that
 * every such call lands here, and this file binds its own calls to the x86-64 baseline
 * versions @GLIBC_2.2.5 (--wrap leaves versioned references alone). The old versions differ
 * from the new ones only in the errno/matherr handling of domain errors.
 * (memcpy@GLIBC_2.14, the newest other version used, is within the baseline.) */
#include <limits.h> /* defines __GLIBC__ */

#if defined(__x86_64__) && defined(__GLIBC__)
__asm__(".symver pow,pow@GLIBC_2.2.5");
__asm__(".symver log,log@GLIBC_2.2.5");
#else
/* Without the binding, __wrap_pow would call itself. */
#error "glibc_compat.c binds pow to GLIBC_2.2.5: x86-64 glibc only (see the Makefile's --wrap)"
#endif

double pow(double x, double y);
double log(double x);
double __wrap_pow(double x, double y);
double __wrap_log(double x);

double __wrap_pow(double x, double y)
{
    return pow(x, y);
}

double __wrap_log(double x)
{
    return log(x);
}
