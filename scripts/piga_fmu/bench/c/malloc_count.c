/* Malloc-counting interposer for the benchmark (LD_PRELOAD=build/bench/malloc_count.so).
 *
 * Every allocation entry point of the C library is wrapped and counted, then forwarded to
 * glibc's own implementation (__libc_*), so there is no dlsym(RTLD_NEXT) bootstrap problem.
 * bench_driver looks up bench_malloc_count() with dlsym(RTLD_DEFAULT) and reads the counter
 * around each FMI call; it self-tests the counter with one malloc before relying on it.
 * free() is not counted: the question is whether doStep allocates at all. Single-threaded
 * use; relaxed atomics keep it correct anyway. */
#define _GNU_SOURCE
#include <errno.h>
#include <stddef.h>

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);

static unsigned long long count;

static void bump(void) { __atomic_fetch_add(&count, 1, __ATOMIC_RELAXED); }

unsigned long long bench_malloc_count(void) { return __atomic_load_n(&count, __ATOMIC_RELAXED); }

void *malloc(size_t n) { bump(); return __libc_malloc(n); }
void *calloc(size_t k, size_t n) { bump(); return __libc_calloc(k, n); }
void *realloc(void *p, size_t n) { bump(); return __libc_realloc(p, n); }
void free(void *p) { __libc_free(p); }
void *memalign(size_t a, size_t n) { bump(); return __libc_memalign(a, n); }
void *aligned_alloc(size_t a, size_t n) { bump(); return __libc_memalign(a, n); }
void *valloc(size_t n) { bump(); return __libc_memalign(4096, n); }

int posix_memalign(void **out, size_t a, size_t n)
{
    bump();
    if (a % sizeof(void *) != 0 || (a & (a - 1)) != 0)
        return EINVAL;
    void *p = __libc_memalign(a, n);
    if (!p && n)
        return ENOMEM;
    *out = p;
    return 0;
}
