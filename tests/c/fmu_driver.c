/* fmu_driver: exercises the PIGA FMU's whole FMI 2.0 Co-Simulation API from C, for memory
 * checkers (valgrind, ASan/UBSan) and for concurrency.
 *
 *   fmu_driver [--so PATH] [--cycles N] [--steps S] [--threads T] [--per-thread K]
 *              [--rounds R] [--keep-loaded] [--verbose]
 *
 * --cycles N   N cycles, one after another, each: instantiate (and a refused instantiation),
 *              calls in a wrong state, setup, parameters, a bad value reference and a NaN
 *              input, initialization, S communication steps with time-varying inputs, an FMU
 *              state taken at S/2, serialized and deserialized, the second half replayed from
 *              it and compared bit for bit, bad FMU-state blobs, terminate, a call after it,
 *              reset, free; and an instance driven into the error state and freed there.
 *              Every cycle's outputs must equal the first cycle's of the same variant.
 * --threads T  afterwards, T threads at once, each stepping K instances round-robin, R
 *              rounds; every instance's outputs must be bit-identical to a single-instance
 *              run of its variant.
 *
 * Every call's status is checked, and so is the logger: an expected failure must log exactly
 * one message (containing a given fragment) and anything else none above a warning. Memory
 * from the allocateMemory callback must all be returned. Exit status 0 only if all held.
 *
 * Built normally it dlopens the FMU's shared library (--so, default
 * build/fmi2/PIGA/binaries/linux64/PIGA.so; --keep-loaded: no dlclose at the end, so that
 * valgrind can still name the library's functions in its reports); with
 * -DFMU_DRIVER_STATIC it calls the fmi2 functions linked into the same executable (for the
 * sanitizer build). */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef FMU_DRIVER_STATIC
#include <dlfcn.h>
#endif

#include "fmi2Functions.h"
#include "variables.h" /* PIGA_GUID and VR_* from the generated piga_variables.h */

#define PI 3.14159265358979323846
#define MAX_STEPS 10000
#define N_OUT 7
#define N_IN 9

/* --- the FMI API, from the library or linked in --------------------------------------- */

#define FMI_FUNCTIONS(X)                                                                    \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance)     \
    X(SetupExperiment) X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate)    \
    X(Reset) X(GetReal) X(GetBoolean) X(SetReal) X(SetBoolean) X(GetFMUstate)              \
    X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize) X(SerializeFMUstate)          \
    X(DeSerializeFMUstate) X(DoStep) X(CancelStep) X(GetRealStatus)

typedef struct {
#define DECLARE(name) fmi2##name##TYPE *name;
    FMI_FUNCTIONS(DECLARE)
#undef DECLARE
    void *handle;
} Api;

static int load_api(Api *api, const char *so_path)
{
    memset(api, 0, sizeof *api);
#ifdef FMU_DRIVER_STATIC
    (void)so_path;
#define LINK(name) api->name = fmi2##name;
    FMI_FUNCTIONS(LINK)
#undef LINK
#else
    api->handle = dlopen(so_path, RTLD_NOW | RTLD_LOCAL);
    if (!api->handle) {
        fprintf(stderr, "fmu_driver: cannot load %s: %s\n", so_path, dlerror());
        return -1;
    }
#define LOOKUP(name)                                                                        \
    {                                                                                       \
        void *sym = dlsym(api->handle, "fmi2" #name);                                       \
        if (!sym) {                                                                         \
            fprintf(stderr, "fmu_driver: %s has no fmi2" #name "\n", so_path);              \
            return -1;                                                                      \
        }                                                                                   \
        memcpy(&api->name, &sym, sizeof sym); /* POSIX: object to function pointer */      \
    }
    FMI_FUNCTIONS(LOOKUP)
#undef LOOKUP
#endif
    return 0;
}

static void unload_api(Api *api)
{
#ifndef FMU_DRIVER_STATIC
    if (api->handle)
        dlclose(api->handle);
#endif
    api->handle = NULL;
}

/* --- callbacks: a counting logger per instance, a counting allocator --------------------- */

static long live_allocations; /* updated atomically */

static void *counting_calloc(size_t n, size_t size)
{
    void *p = calloc(n, size);
    if (p)
        __atomic_add_fetch(&live_allocations, 1, __ATOMIC_RELAXED);
    return p;
}

static void counting_free(void *p)
{
    if (p)
        __atomic_sub_fetch(&live_allocations, 1, __ATOMIC_RELAXED);
    free(p);
}

typedef struct {
    const char *label;
    int verbose;
    long count[6]; /* messages by fmi2Status */
    long total;
    char last[1024];
} Env;

static void logger(fmi2ComponentEnvironment e, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    Env *env = e;
    va_list args;
    va_start(args, message);
    vsnprintf(env->last, sizeof env->last, message, args);  /* undoes the FMU's '%%' */
    va_end(args);
    if (status >= fmi2OK && status <= fmi2Pending)
        env->count[status]++;
    env->total++;
    if (env->verbose)
        fprintf(stderr, "[%s %s %d %s] %s\n", env->label, instance, (int)status, category,
                env->last);
}

/* --- one instance's run -------------------------------------------------------------- */

typedef struct {
    const Api *api;
    Env env;
    fmi2CallbackFunctions cb;
    fmi2Component c;
    int variant, steps, replaying;
    double h;
    double (*out)[N_OUT];    /* [steps], the caller's */
    double (*replay)[N_OUT]; /* [steps], the caller's */
    fmi2Byte *blob;
    size_t blob_size;
    fmi2FMUstate restored;
    long failures, calls, do_steps;
    char label[48];
} Run;

#define BIT(s) (1u << (s))
#define OK_ONLY BIT(fmi2OK)
#define OK_OR_WARNING (BIT(fmi2OK) | BIT(fmi2Warning))

static long bad_messages(const Env *env)
{
    return env->count[fmi2Discard] + env->count[fmi2Error] + env->count[fmi2Fatal];
}

static void fail(Run *r, int line, const char *what, const char *fmt, ...)
{
    va_list args;
    r->failures++;
    fprintf(stderr, "fmu_driver: FAIL %s line %d: %s: ", r->label, line, what);
    va_start(args, fmt);
    vfprintf(stderr, fmt, args);
    va_end(args);
    fprintf(stderr, " (last message: \"%s\")\n", r->env.last);
}

/* A call that must succeed with one of the statuses in `allowed` and log nothing above a
 * warning. */
static void expect_ok(Run *r, int line, const char *what, fmi2Status status, unsigned allowed)
{
    r->calls++;
    if (!(BIT(status) & allowed))
        fail(r, line, what, "status %d", (int)status);
}

/* A call that must fail with `want` and log exactly one message containing `fragment`. */
static void expect_fail(Run *r, int line, const char *what, long before, fmi2Status status,
                        fmi2Status want, const char *fragment)
{
    r->calls++;
    if (status != want)
        fail(r, line, what, "status %d, expected %d", (int)status, (int)want);
    else if (bad_messages(&r->env) != before + 1)
        fail(r, line, what, "%ld messages logged, expected 1", bad_messages(&r->env) - before);
    else if (fragment && !strstr(r->env.last, fragment))
        fail(r, line, what, "message lacks \"%s\"", fragment);
}

#define OK(call, allowed)                                                                   \
    do {                                                                                    \
        long before_ = bad_messages(&r->env);                                               \
        expect_ok(r, __LINE__, #call, (call), (allowed));                                   \
        if (bad_messages(&r->env) != before_)                                               \
            fail(r, __LINE__, #call, "logged an error");                                    \
    } while (0)
#define FAILS(call, want, fragment)                                                         \
    do {                                                                                    \
        long before_ = bad_messages(&r->env);                                               \
        expect_fail(r, __LINE__, #call, before_, (call), (want), (fragment));               \
    } while (0)

static const fmi2ValueReference VR_IN[N_IN] = {VR_a_x0, VR_a_y0, VR_a_z0,
                                               VR_omega_x0, VR_omega_y0, VR_omega_z0,
                                               VR_domega_x0, VR_domega_y0, VR_domega_z0};
static const fmi2ValueReference VR_OUT[N_OUT] = {VR_alpha, VR_alpha_dot, VR_beta, VR_beta_dot,
                                                 VR_M_D, VR_V_ind, VR_a_ind};

/* Base motion of a variant: sampled rates with their derivatives, specific force. */
static void inputs(int variant, double t, double u[N_IN])
{
    const double w = 2.0 * PI * (2.0 + variant), a = 0.5 + 0.1 * variant;
    u[0] = 9.80665 * (1.0 + 0.05 * sin(w * t));
    u[1] = 0.3;
    u[2] = -0.2;
    u[3] = a * sin(w * t);
    u[4] = 0.2 * cos(w * t);
    u[5] = 0.1;
    u[6] = a * w * cos(w * t);
    u[7] = -0.2 * w * sin(w * t);
    u[8] = 0.0;
}

typedef struct {
    double out[MAX_STEPS][N_OUT], replay[MAX_STEPS][N_OUT];
} Buffers;

static void run_init(Run *r, Buffers *b, const Api *api, int variant, int steps, int verbose,
                     const char *label)
{
    memset(r, 0, sizeof *r);
    r->out = b->out;
    r->replay = b->replay;
    r->api = api;
    r->variant = variant;
    r->steps = steps;
    r->h = 1e-3;
    snprintf(r->label, sizeof r->label, "%s/v%d", label, variant);
    r->env.label = r->label;
    r->env.verbose = verbose;
    r->cb.logger = logger;
    r->cb.allocateMemory = counting_calloc;
    r->cb.freeMemory = counting_free;
    r->cb.componentEnvironment = &r->env;
}

static void run_begin(Run *r)
{
    const Api *a = r->api;
    if (strcmp(a->GetVersion(), "2.0") != 0 || strcmp(a->GetTypesPlatform(), "default") != 0)
        fail(r, __LINE__, "versions", "%s / %s", a->GetVersion(), a->GetTypesPlatform());

    /* A refused instantiation says why. */
    long before = bad_messages(&r->env);
    fmi2Component bad = a->Instantiate("bad", fmi2CoSimulation, "{not-the-guid}", "",
                                       &r->cb, fmi2False, fmi2False);
    if (bad || bad_messages(&r->env) != before + 1 || !strstr(r->env.last, "does not match"))
        fail(r, __LINE__, "Instantiate(wrong GUID)", "accepted or not logged");

    r->c = a->Instantiate(r->label, fmi2CoSimulation, PIGA_GUID,
                          "file:///nonexistent/resources", &r->cb, fmi2False, fmi2False);
    if (!r->c) {
        fail(r, __LINE__, "Instantiate", "returned NULL");
        return;
    }
    fmi2Component c = r->c;
    fmi2Real x;
    const fmi2ValueReference vr_bad = 9999, vr_alpha = VR_alpha, vr_a = VR_a_x0;
    const fmi2Real nan_value = NAN;

    /* Wrong state. */
    FAILS(a->DoStep(c, 0.0, r->h, fmi2True), fmi2Error, "not allowed in state instantiated");
    FAILS(a->ExitInitializationMode(c), fmi2Error, "not allowed in state instantiated");
    FAILS(a->GetReal(c, &vr_alpha, 1, &x), fmi2Error, "not allowed in state instantiated");
    FAILS(a->CancelStep(c), fmi2Error, "not allowed in state instantiated");

    OK(a->SetupExperiment(c, fmi2True, 1e-8, 0.0, fmi2True, r->steps * r->h), OK_ONLY);
    const fmi2ValueReference vr_par[2] = {VR_c_Y2, VR_M_Y2R};
    const fmi2Real par[2] = {0.06, 1e-7 * r->variant};
    OK(a->SetReal(c, vr_par, 2, par), OK_ONLY);
    const fmi2ValueReference vr_servo = VR_servo_on;
    const fmi2Boolean on = fmi2True;
    OK(a->SetBoolean(c, &vr_servo, 1, &on), OK_ONLY);

    /* Bad value reference, NaN input: refused, nothing taken. */
    FAILS(a->SetReal(c, &vr_bad, 1, par), fmi2Error, "9999");
    FAILS(a->SetReal(c, &vr_a, 1, &nan_value), fmi2Discard, "not a finite number");

    OK(a->EnterInitializationMode(c), OK_ONLY);
    OK(a->GetReal(c, &vr_alpha, 1, &x), OK_ONLY);
    OK(a->ExitInitializationMode(c), OK_OR_WARNING);
    FAILS(a->GetReal(c, &vr_bad, 1, &x), fmi2Error, "9999");
    OK(a->GetReal(c, &vr_a, 1, &x), OK_ONLY);
    if (x != 0.0)
        fail(r, __LINE__, "a_x0", "%g: the NaN or another value was taken", x);
}

/* Snapshot at the middle: take, serialize, free, deserialize into a fresh FMU state. */
static void take_snapshot(Run *r)
{
    const Api *a = r->api;
    fmi2Component c = r->c;
    fmi2FMUstate s = NULL;
    OK(a->GetFMUstate(c, &s), OK_ONLY);
    OK(a->GetFMUstate(c, &s), OK_ONLY); /* a second time into the same object */
    OK(a->SerializedFMUstateSize(c, s, &r->blob_size), OK_ONLY);
    r->blob = malloc(r->blob_size);
    if (!r->blob) {
        fail(r, __LINE__, "malloc", "out of memory");
        return;
    }
    OK(a->SerializeFMUstate(c, s, r->blob, r->blob_size), OK_ONLY);
    OK(a->FreeFMUstate(c, &s), OK_ONLY);
    if (s)
        fail(r, __LINE__, "FreeFMUstate", "did not set the state to NULL");
    r->restored = NULL;
    OK(a->DeSerializeFMUstate(c, r->blob, r->blob_size, &r->restored), OK_ONLY);
}

static void run_step(Run *r, int k)
{
    const Api *a = r->api;
    if (!r->c)
        return;
    if (k == r->steps / 2 && !r->replaying)
        take_snapshot(r);
    const double t = k * r->h;
    double u[N_IN];
    inputs(r->variant, t, u);
    OK(a->SetReal(r->c, VR_IN, N_IN, u), OK_ONLY);
    OK(a->DoStep(r->c, t, r->h, fmi2True), OK_ONLY);
    r->do_steps++;
    OK(a->GetReal(r->c, VR_OUT, N_OUT, r->replaying ? r->replay[k] : r->out[k]), OK_ONLY);
}

static void bad_blobs(Run *r)
{
    const Api *a = r->api;
    fmi2Component c = r->c;
    fmi2FMUstate s = NULL;
    size_t n = r->blob_size;
    fmi2Byte *copy = malloc(n);
    if (!copy) {
        fail(r, __LINE__, "malloc", "out of memory");
        return;
    }
    FAILS(a->DeSerializeFMUstate(c, r->blob, n - 8, &s), fmi2Error, "size does not match");
    FAILS(a->DeSerializeFMUstate(c, r->blob, 10, &s), fmi2Error, "shorter than its header");
    FAILS(a->DeSerializeFMUstate(c, r->blob, 0, &s), fmi2Error, "refused");
    FAILS(a->DeSerializeFMUstate(c, NULL, n, &s), fmi2Error, "NULL");
    memcpy(copy, r->blob, n);
    copy[n / 2] ^= 1;
    FAILS(a->DeSerializeFMUstate(c, copy, n, &s), fmi2Error, "checksum");
    memset(copy, 'x', n);
    FAILS(a->DeSerializeFMUstate(c, copy, n, &s), fmi2Error, "not a PIGA FMU state");
    if (s)
        fail(r, __LINE__, "DeSerializeFMUstate", "a refused blob produced a state");
    FAILS(a->SetFMUstate(c, NULL), fmi2Error, "refused");
    free(copy);
}

static void run_end(Run *r)
{
    const Api *a = r->api;
    fmi2Component c = r->c;
    if (!c)
        return;
    fmi2Real t_last = -1.0;
    OK(a->GetRealStatus(c, fmi2LastSuccessfulTime, &t_last), OK_ONLY);
    if (fabs(t_last - r->steps * r->h) > 1e-12)
        fail(r, __LINE__, "LastSuccessfulTime", "%.17g", t_last);

    /* Past the stop time: refused, the instance stays usable. */
    FAILS(a->DoStep(c, r->steps * r->h, r->h, fmi2True), fmi2Error, "past the stop time");

    /* Replay the second half from the deserialized state: bit-identical. */
    if (r->restored) {
        OK(a->SetFMUstate(c, r->restored), OK_ONLY);
        r->replaying = 1;
        for (int k = r->steps / 2; k < r->steps; k++)
            run_step(r, k);
        r->replaying = 0;
        if (memcmp(r->replay[r->steps / 2], r->out[r->steps / 2],
                   sizeof r->out[0] * (size_t)(r->steps - r->steps / 2)) != 0)
            fail(r, __LINE__, "replay", "outputs differ from the first run");
        bad_blobs(r);
        OK(a->FreeFMUstate(c, &r->restored), OK_ONLY);
    }
    free(r->blob);
    r->blob = NULL;

    OK(a->Terminate(c), OK_ONLY);
    FAILS(a->DoStep(c, r->steps * r->h, r->h, fmi2True), fmi2Error,
          "not allowed in state terminated");
    FAILS(a->Terminate(c), fmi2Error, "not allowed in state terminated");
    OK(a->Reset(c), OK_ONLY);
    a->FreeInstance(c);
    r->c = NULL;

    /* An instance in the error state, freed there. */
    fmi2Component e = a->Instantiate("err", fmi2CoSimulation, PIGA_GUID, "", &r->cb,
                                     fmi2False, fmi2False);
    if (!e) {
        fail(r, __LINE__, "Instantiate", "returned NULL");
        return;
    }
    const fmi2ValueReference vr_h = VR_H;
    const fmi2Real h_bad = -1.0;
    OK(a->SetReal(e, &vr_h, 1, &h_bad), OK_ONLY);
    OK(a->EnterInitializationMode(e), OK_ONLY);
    FAILS(a->ExitInitializationMode(e), fmi2Error, "must be positive");
    FAILS(a->DoStep(e, 0.0, r->h, fmi2True), fmi2Error, "not allowed in state error");
    a->FreeInstance(e);
}

static void run_all(Run *r)
{
    run_begin(r);
    for (int k = 0; k < r->steps; k++)
        run_step(r, k);
    run_end(r);
}

/* --- modes ---------------------------------------------------------------------------- */

typedef struct {
    const Api *api;
    int steps, per_thread, rounds, verbose, index;
    pthread_barrier_t *barrier;
    double (*reference)[MAX_STEPS][N_OUT]; /* [variant] */
    long failures, do_steps, messages;
} Worker;

#define N_VARIANTS 8

static void *worker_main(void *arg)
{
    Worker *w = arg;
    Run *runs = calloc((size_t)w->per_thread, sizeof *runs);
    Buffers *buffers = calloc((size_t)w->per_thread, sizeof *buffers);
    if (!runs || !buffers) {
        w->failures++;
        free(runs);
        free(buffers);
        return NULL;
    }
    char label[32];
    snprintf(label, sizeof label, "thread%d", w->index);
    pthread_barrier_wait(w->barrier);
    for (int round = 0; round < w->rounds; round++) {
        for (int j = 0; j < w->per_thread; j++) {
            run_init(&runs[j], &buffers[j], w->api, (w->index * w->per_thread + j) % N_VARIANTS, w->steps,
                     w->verbose, label);
            run_begin(&runs[j]);
        }
        for (int k = 0; k < w->steps; k++)
            for (int j = 0; j < w->per_thread; j++)
                run_step(&runs[j], k);
        for (int j = 0; j < w->per_thread; j++) {
            Run *r = &runs[j];
            run_end(r);
            if (memcmp(r->out, w->reference[r->variant],
                       sizeof r->out[0] * (size_t)w->steps) != 0)
                fail(r, __LINE__, "threads", "outputs differ from the single-instance run");
            w->failures += r->failures;
            w->do_steps += r->do_steps;
            w->messages += r->env.total;
        }
    }
    free(runs);
    free(buffers);
    return NULL;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void usage(void)
{
    fprintf(stderr, "usage: fmu_driver [--so PATH] [--cycles N] [--steps S (even, 2..%d)] "
            "[--threads T] [--per-thread K] [--rounds R] [--keep-loaded] [--verbose]\n", MAX_STEPS);
    exit(2);
}

int main(int argc, char **argv)
{
    const char *so = "build/fmi2/PIGA/binaries/linux64/PIGA.so";
    long cycles = 1;
    int steps = 100, threads = 0, per_thread = 2, rounds = 1, verbose = 0, keep = 0;
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        if (!strcmp(o, "--verbose") || !strcmp(o, "--keep-loaded")) {
            *(o[2] == 'v' ? &verbose : &keep) = 1;
            continue;
        }
        if (i + 1 >= argc)
            usage();
        const char *v = argv[++i];
        if (!strcmp(o, "--so")) so = v;
        else if (!strcmp(o, "--cycles")) cycles = atol(v);
        else if (!strcmp(o, "--steps")) steps = atoi(v);
        else if (!strcmp(o, "--threads")) threads = atoi(v);
        else if (!strcmp(o, "--per-thread")) per_thread = atoi(v);
        else if (!strcmp(o, "--rounds")) rounds = atoi(v);
        else usage();
    }
    if (cycles < 0 || steps < 2 || steps > MAX_STEPS || steps % 2 || threads < 0
        || per_thread < 1 || rounds < 1)
        usage();

    static Api api;
    if (load_api(&api, so) != 0)
        return 1;

    /* Reference outputs of every variant from single-instance runs. */
    double (*reference)[MAX_STEPS][N_OUT] = calloc(N_VARIANTS, sizeof *reference);
    int *have_reference = calloc(N_VARIANTS, sizeof *have_reference);
    Run *r = malloc(sizeof *r);
    Buffers *buffers = malloc(sizeof *buffers);
    if (!reference || !have_reference || !r || !buffers) {
        fprintf(stderr, "fmu_driver: out of memory\n");
        return 1;
    }
    long failures = 0, do_steps = 0, messages = 0;
    double t0 = now();
    long n_single = cycles > 0 ? cycles : 0;
    if (threads > 0 && n_single < N_VARIANTS)
        n_single = N_VARIANTS; /* the references the threads compare with */
    for (long i = 0; i < n_single; i++) {
        int variant = (int)(i % N_VARIANTS);
        run_init(r, buffers, &api, variant, steps, verbose, "cycle");
        run_all(r);
        if (!have_reference[variant]) {
            memcpy(reference[variant], r->out, sizeof r->out[0] * (size_t)steps);
            have_reference[variant] = 1;
        } else if (memcmp(reference[variant], r->out, sizeof r->out[0] * (size_t)steps)) {
            fail(r, __LINE__, "cycles", "outputs differ from the first run of the variant");
        }
        long live = __atomic_load_n(&live_allocations, __ATOMIC_RELAXED);
        if (live != 0) {
            fail(r, __LINE__, "allocateMemory", "%ld blocks not freed after a cycle", live);
            __atomic_store_n(&live_allocations, 0, __ATOMIC_RELAXED);
        }
        failures += r->failures;
        do_steps += r->do_steps;
        messages += r->env.total;
        if (failures > 20)
            break;
    }
    for (int v = 1; v < N_VARIANTS && n_single >= N_VARIANTS; v++)
        if (!memcmp(reference[v], reference[0], sizeof r->out[0] * (size_t)steps)) {
            fprintf(stderr, "fmu_driver: FAIL variants 0 and %d give the same outputs\n", v);
            failures++;
        }
    printf("fmu_driver: %ld cycles of %d steps: %ld doSteps, %ld messages logged, %ld "
           "failures, %.2f s\n", n_single, steps, do_steps, messages, failures, now() - t0);

    if (threads > 0 && failures == 0) {
        t0 = now();
        pthread_t *tid = calloc((size_t)threads, sizeof *tid);
        Worker *workers = calloc((size_t)threads, sizeof *workers);
        pthread_barrier_t barrier;
        if (!tid || !workers || pthread_barrier_init(&barrier, NULL, (unsigned)threads)) {
            fprintf(stderr, "fmu_driver: cannot set up threads\n");
            return 1;
        }
        int started = 0;
        for (int i = 0; i < threads; i++) {
            workers[i] = (Worker){&api, steps, per_thread, rounds, verbose, i, &barrier,
                                  reference, 0, 0, 0};
            if (pthread_create(&tid[i], NULL, worker_main, &workers[i]) != 0) {
                fprintf(stderr, "fmu_driver: pthread_create failed\n");
                return 1; /* the started threads wait at the barrier forever */
            }
            started++;
        }
        long t_failures = 0, t_steps = 0, t_messages = 0;
        for (int i = 0; i < started; i++) {
            pthread_join(tid[i], NULL);
            t_failures += workers[i].failures;
            t_steps += workers[i].do_steps;
            t_messages += workers[i].messages;
        }
        pthread_barrier_destroy(&barrier);
        long live = __atomic_load_n(&live_allocations, __ATOMIC_RELAXED);
        if (live != 0) {
            fprintf(stderr, "fmu_driver: FAIL %ld blocks not freed after the threads\n", live);
            t_failures++;
        }
        printf("fmu_driver: %d threads x %d instances x %d rounds: %ld doSteps, %ld messages, "
               "%ld failures (outputs %s the single-instance runs), %.2f s\n", threads,
               per_thread, rounds, t_steps, t_messages, t_failures,
               t_failures ? "checked against" : "bit-identical to", now() - t0);
        failures += t_failures;
        free(tid);
        free(workers);
    }
    free(r);
    free(buffers);
    free(reference);
    free(have_reference);
    if (!keep)
        unload_api(&api);
    return failures ? 1 : 0;
}
