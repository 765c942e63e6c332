/* fuzz_fmu: libFuzzer harness of the PIGA FMU's FMI 2.0 and FMI 3.0 Co-Simulation APIs.
 *
 * Built by tests/fuzz/run_fuzz.sh from the C files of the model's FMU (without the platform
 * shims) and this file with clang -fsanitize=fuzzer,address,undefined; the fmi2 functions are called
 * directly. It is a white-box harness: it includes the core's instance.h and reads the instance
 * (state, enabled log categories, time, variable values, PIGA's model state) to check what
 * the API alone would not show. It knows the model only through the generated variable
 * table, so it also builds against the BaseMotion FMU (run_fuzz.sh --model basemotion).
 *
 * The same source fuzzes the FMI 3.0 adapter when built with -DFUZZ_FMI_VERSION=3 against
 * the FMU's FMI 3.0 sources (run_fuzz.sh --fmi 3). The op stream is the same; where the
 * standards differ, an op calls FMI 3.0's counterpart and the oracles below hold with FMI
 * 3.0's names (fmi3Error for fmi2Error, fmi3GetFloat64 for fmi2GetReal, ...), against the
 * state machine as fmu_src/fmi3/fmi3_functions.c implements it (Step Mode = stepComplete,
 * Step Discarded = stepFailed, Intermediate Update Mode only inside fmi3DoStep):
 *   - fmi3InstantiateCoSimulation gets the instantiation token (or a wrong one, the FMI 2.0
 *     guid, NULL), an intermediateUpdate callback or none, a logMessage callback or none
 *     (then no message is expected), eventModeUsed (must fail), earlyReturnAllowed,
 *     requiredIntermediateVariables (the continuous inputs: accepted; anything else or NULL:
 *     refused); fmi3InstantiateModelExchange/ScheduledExecution must fail with a message;
 *   - OP_SETUP sets the experiment the next fmi3EnterInitializationMode gets, which then has
 *     fmi2SetupExperiment's argument oracles;
 *   - Real is Float64, Integer is Int32 (an Enumeration through Int32 is an error), Boolean
 *     are bool bytes, and OP_SET_INT64/OP_GET_INT64 access the Enumerations (values beyond
 *     Int32 and outside [min, max] are discarded, the value set is the value held); nValues
 *     other than nValueReferences is an error; calls of more than 64 values (heap buffers
 *     in the adapter); every type without variables (String, Float32, ..., Binary, Clock);
 *   - fmi3DoStep: eventHandlingNeeded, terminateSimulation and earlyReturn false,
 *     lastSuccessfulTime the FMU's time after the step (t + h after fmi3OK), a NULL output
 *     argument an error that changes nothing;
 *   - OP_CALLBACK programs the slot's intermediateUpdate callback: on every call the FMU
 *     makes, it checks that the call comes from inside that instance's fmi3DoStep, in
 *     Intermediate Update Mode, at a time within [t, t + h] of the step being taken, with
 *     intermediateVariableSetRequested true and getAllowed, stepFinished, canReturnEarly
 *     false; on the calls the program selects it makes up to four calls of the master's:
 *     fmi3SetFloat64 of the continuous inputs (must be accepted when valid: finite, in
 *     range; parameters refused), the Get calls, the other Set calls, fmi3DoStep,
 *     fmi3Terminate, fmi3Reset, fmi3FreeInstance, the FMU-state calls, initialization, the
 *     derivative calls and the not-provided functions (all refused with fmi3Error, "not
 *     allowed in state", the instance unchanged and still in Intermediate Update Mode),
 *     fmi3SetDebugLogging (allowed), a step of the other instance; it may request an early
 *     return, which the FMU must ignore;
 *   - the functions FMI 3.0 has and this FMU does not provide (event mode, configuration
 *     mode, clocks, dependencies, Model Exchange, directional and adjoint derivatives):
 *     fmi3Error with a message and the instance unchanged (not even the error state);
 *     fmi3GetOutputDerivatives: accepted only for Real outputs and orders 1 ..
 *     maxOutputDerivativeOrder, and then finite;
 *   - messages: logMessage has no instance name and takes the text as it is (no '%'
 *     escapes), so those two checks are FMI 2.0's only;
 *   - no memory callbacks: linked with --wrap=calloc --wrap=free, the harness makes one of
 *     the FMU's own callocs fail (OP_FAIL_ALLOC) and counts its blocks, which must all be
 *     freed, as allocateMemory/freeMemory under FMI 2.0 (SUNDIALS' are not counted in
 *     either version);
 *   - the reference run at the end of an input runs twice for an instance with a callback:
 *     once with a callback that sets nothing (must equal a fresh instance's run, the same
 *     as without callback), once setting the inputs at every intermediate update (must
 *     equal a fresh instance's run doing the same).
 *
 * Input: the first byte selects the mode.
 *
 *   even: an API call sequence. Each op is one byte, opcode (low 5 bits, modulo N_OPS),
 *         instance slot (bit 5: two instances may live at once) and a variant (bits 6-7),
 *         followed by its operands (see the op_* functions; a Real operand is a tag byte:
 *         0-15 a table of special values incl. NaN, +-Inf, 1e300, DBL_MAX, denormals,
 *         16-127 m 10^e from two more bytes, 128-255 eight raw bytes). Calls go to an empty
 *         slot with a NULL instance. At most MAX_OPS ops, MAX_DOSTEPS communication steps and
 *         MAX_INSTANTIATIONS instances per input.
 *   odd:  a serialized FMU state (byte 1: flags, the rest: the blob). The harness drives an
 *         instance into the state the flags select, deserializes the blob (after rewriting
 *         its checksum if flag 0x10 is set and PIGA_FUZZ_FORGE is not 0, so that mutated
 *         payloads get past the checksum), and, if accepted, restores it and uses the
 *         instance. Seeds are valid blobs, so the fuzzer explores their mutations.
 *
 * Invariants checked on every call (any violation prints "PIGA_FUZZ FINDING" with the last
 * calls and aborts, which libFuzzer records as a crash; so does any sanitizer report):
 *   - the status is fmi2OK, fmi2Warning, fmi2Discard or fmi2Error (never fmi2Fatal or
 *     fmi2Pending); a call with a NULL instance returns fmi2Error and logs nothing;
 *   - the instance is in a state the FMU can reach (never stepInProgress/stepCanceled/fatal);
 *   - a call in a state where the standard (section 4.2.4) does not allow it returns
 *     fmi2Error, logs "not allowed in state" and changes nothing (the instance struct is
 *     byte-for-byte the same);
 *   - every fmi2Error, fmi2Discard and fmi2Warning is explained by at least one message
 *     of that status (when its category is enabled), fmi2OK by none above a warning;
 *   - every message comes from the instance called, with its instance name, a declared
 *     category matching the status, a category enabled at the time, every '%' escaped
 *     (FMI 2.0) and every '#' doubled or a variable reference (both);
 *   - a failed call (fmi2Error, fmi2Discard) changes nothing, unless it puts the instance
 *     into the error state or is a failed fmi2DoStep (stepFailed);
 *   - the state after a successful call is the one the standard prescribes;
 *   - argument checks: non-finite Real values and values outside the declared [min, max]
 *     are discarded, so are order-1 derivatives of omega_* outside domega_*'s range (a
 *     step whose derivatives take an input outside its range may be discarded, with a
 *     message, before anything changes), invalid value references, variables not settable in the state and
 *     NULL arrays are errors, valid ones succeed; invalid fmi2SetupExperiment and fmi2DoStep
 *     arguments are errors, ordinary ones accepted; fmi2SetDebugLogging enables/disables
 *     exactly the categories documented;
 *   - after an accepted fmi2ExitInitializationMode and an fmi2OK fmi2DoStep every Real
 *     output (and PIGA's model state) is finite; after fmi2DoStep fmi2OK the FMU's time and
 *     fmi2LastSuccessfulTime are t + h; after fmi2Discard the instance is in stepFailed with
 *     t <= fmi2LastSuccessfulTime = the FMU's time <= t + h;
 *   - a deserialized blob is accepted exactly when it is a well-formed FMU state (size,
 *     magic, version, size field, FNV-1a checksum, a single bit of a state the FMU can
 *     be in) holding what Set* accepts (inputs and parameters finite and in their
 *     declared ranges, Booleans 0 or 1), with the model's own refusals (non-finite data,
 *     a hold that does not fit the time, parameters that are not its variables'), and
 *     serializing it again gives the same bytes;
 *   - start times up to 1e12 s (OP_SETUP flag 4): no oracle beyond the ones above (no
 *     crash, no non-finite output with OK), none on the accuracy of long runs;
 *   - no single call takes longer than PIGA_FUZZ_CALL_LIMIT seconds (default 1);
 *   - at the end of every input, every live instance is reset and run (initialization and
 *     two 1 ms steps) and must give outputs bit-identical to a fresh instance's, whatever
 *     the input did to it before; and every block from allocateMemory is returned.
 *
 * Environment:
 *   PIGA_FUZZ_MAX_STEPS  CVODE internal steps per fmi2DoStep in this build (default 5000;
 *                        0: the FMU's own limit). fmi2DoStep's worst case is its internal
 *                        step limit (100000 steps: about 0.25 s natively, twice that in
 *                        this build); the cap keeps every input far below libFuzzer's
 *                        -timeout, so that a timeout means a hang.
 *   PIGA_FUZZ_CALL_LIMIT seconds a single fmi2/fmi3 call may take (default 1).
 *   PIGA_FUZZ_FORGE      0: never rewrite checksums (only corrupted blobs, no forged ones).
 *   PIGA_FUZZ_TRACE      1: print every call, its status and the FMU's messages to stderr.
 *   PIGA_FUZZ_SKIP=A|B   tolerate findings whose message contains A or B (for surveys of
 *                        several bugs at once; never in CI).
 *   PIGA_FUZZ_GEN=DIR    write the seed corpus into DIR and exit.
 */
#define _POSIX_C_SOURCE 200809L

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>

#ifndef FUZZ_FMI_VERSION
#define FUZZ_FMI_VERSION 2
#endif

/* --- the FMI version: types, names and the calls that only differ by name -------------- */

#if FUZZ_FMI_VERSION == 2
#include "fmi2Functions.h"
typedef fmi2Status FmiStatus;
typedef fmi2ValueReference FmiVR;
typedef fmi2Boolean FmiBool;
typedef fmi2String FmiString;
typedef fmi2Byte FmiByte;
typedef fmi2Component FmiInstance;
typedef fmi2FMUstate FmiFMUState;
#define FMI_OK fmi2OK
#define FMI_WARNING fmi2Warning
#define FMI_DISCARD fmi2Discard
#define FMI_ERROR fmi2Error
#define FMI_FATAL fmi2Fatal
#define FMI_TRUE fmi2True
#define FMI_FALSE fmi2False
#define FMI_FreeInstance fmi2FreeInstance
#define FMI_SetDebugLogging fmi2SetDebugLogging
#define FMI_ExitInitializationMode fmi2ExitInitializationMode
#define FMI_Terminate fmi2Terminate
#define FMI_Reset fmi2Reset
#define FMI_GetFMUState fmi2GetFMUstate
#define FMI_SetFMUState fmi2SetFMUstate
#define FMI_FreeFMUState fmi2FreeFMUstate
#define FMI_SerializedFMUStateSize fmi2SerializedFMUstateSize
#define FMI_SerializeFMUState fmi2SerializeFMUstate
#define FMI_DeserializeFMUState fmi2DeSerializeFMUstate
/* the API's names, for the trail and the findings */
#define N_OK "fmi2OK"
#define N_Warning "fmi2Warning"
#define N_Discard "fmi2Discard"
#define N_Error "fmi2Error"
#define N_Fatal "fmi2Fatal"
#define N_Pending "fmi2Pending"
#define N_Status "fmi2Status"
#define N_Instantiate "fmi2Instantiate"
#define N_FreeInstance "fmi2FreeInstance"
#define N_SetDebugLogging "fmi2SetDebugLogging"
#define N_SetupExperiment "fmi2SetupExperiment"
#define N_EnterInitializationMode "fmi2EnterInitializationMode"
#define N_ExitInitializationMode "fmi2ExitInitializationMode"
#define N_GetReal "fmi2GetReal"
#define N_SetReal "fmi2SetReal"
#define N_GetInteger "fmi2GetInteger"
#define N_SetInteger "fmi2SetInteger"
#define N_GetBoolean "fmi2GetBoolean"
#define N_SetBoolean "fmi2SetBoolean"
#define N_GetString "fmi2GetString"
#define N_SetString "fmi2SetString"
#define N_DoStep "fmi2DoStep"
#define N_Terminate "fmi2Terminate"
#define N_Reset "fmi2Reset"
#define N_GetFMUstate "fmi2GetFMUstate"
#define N_SetFMUstate "fmi2SetFMUstate"
#define N_FreeFMUstate "fmi2FreeFMUstate"
#define N_SerializedFMUstateSize "fmi2SerializedFMUstateSize"
#define N_SerializeFMUstate "fmi2SerializeFMUstate"
#define N_DeSerializeFMUstate "fmi2DeSerializeFMUstate"
#define N_LastSuccessfulTime "fmi2LastSuccessfulTime"
#define N_GetRealStatus "fmi2GetRealStatus"
#define N_GetStatus "fmi2GetStatus"
#define N_GetIntegerStatus "fmi2GetIntegerStatus"
#define N_GetBooleanStatus "fmi2GetBooleanStatus"
#define N_GetStringStatus "fmi2GetStringStatus"
#define N_GetDirectionalDerivative "fmi2GetDirectionalDerivative"
#define N_SetRealInputDerivatives "fmi2SetRealInputDerivatives"
#define N_GetRealOutputDerivatives "fmi2GetRealOutputDerivatives"
#define N_CancelStep "fmi2CancelStep"
#define N_GetTypesPlatform "fmi2GetTypesPlatform"
#define N_GetVersion "fmi2GetVersion"
#define N_ANY "fmi2"
#elif FUZZ_FMI_VERSION == 3
#include "fmi3Functions.h"
typedef fmi3Status FmiStatus;
typedef fmi3ValueReference FmiVR;
typedef fmi3Boolean FmiBool;
typedef fmi3String FmiString;
typedef fmi3Byte FmiByte;
typedef fmi3Instance FmiInstance;
typedef fmi3FMUState FmiFMUState;
#define FMI_OK fmi3OK
#define FMI_WARNING fmi3Warning
#define FMI_DISCARD fmi3Discard
#define FMI_ERROR fmi3Error
#define FMI_FATAL fmi3Fatal
#define FMI_TRUE fmi3True
#define FMI_FALSE fmi3False
#define FMI_FreeInstance fmi3FreeInstance
#define FMI_SetDebugLogging fmi3SetDebugLogging
#define FMI_ExitInitializationMode fmi3ExitInitializationMode
#define FMI_Terminate fmi3Terminate
#define FMI_Reset fmi3Reset
#define FMI_GetFMUState fmi3GetFMUState
#define FMI_SetFMUState fmi3SetFMUState
#define FMI_FreeFMUState fmi3FreeFMUState
#define FMI_SerializedFMUStateSize fmi3SerializedFMUStateSize
#define FMI_SerializeFMUState fmi3SerializeFMUState
#define FMI_DeserializeFMUState fmi3DeserializeFMUState
#define N_OK "fmi3OK"
#define N_Warning "fmi3Warning"
#define N_Discard "fmi3Discard"
#define N_Error "fmi3Error"
#define N_Fatal "fmi3Fatal"
#define N_Pending "(not an fmi3Status)"
#define N_Status "fmi3Status"
#define N_Instantiate "fmi3InstantiateCoSimulation"
#define N_FreeInstance "fmi3FreeInstance"
#define N_SetDebugLogging "fmi3SetDebugLogging"
#define N_SetupExperiment "the experiment of fmi3EnterInitializationMode"
#define N_EnterInitializationMode "fmi3EnterInitializationMode"
#define N_ExitInitializationMode "fmi3ExitInitializationMode"
#define N_GetReal "fmi3GetFloat64"
#define N_SetReal "fmi3SetFloat64"
#define N_GetInteger "fmi3GetInt32"
#define N_SetInteger "fmi3SetInt32"
#define N_GetInt64 "fmi3GetInt64"
#define N_SetInt64 "fmi3SetInt64"
#define N_GetBoolean "fmi3GetBoolean"
#define N_SetBoolean "fmi3SetBoolean"
#define N_GetString "fmi3GetString"
#define N_SetString "fmi3SetString"
#define N_DoStep "fmi3DoStep"
#define N_Terminate "fmi3Terminate"
#define N_Reset "fmi3Reset"
#define N_GetFMUstate "fmi3GetFMUState"
#define N_SetFMUstate "fmi3SetFMUState"
#define N_FreeFMUstate "fmi3FreeFMUState"
#define N_SerializedFMUstateSize "fmi3SerializedFMUStateSize"
#define N_SerializeFMUstate "fmi3SerializeFMUState"
#define N_DeSerializeFMUstate "fmi3DeserializeFMUState"
#define N_LastSuccessfulTime "lastSuccessfulTime"
#define N_GetOutputDerivatives "fmi3GetOutputDerivatives"
#define N_GetVersion "fmi3GetVersion"
#define N_ANY "fmi3"
#else
#error FUZZ_FMI_VERSION must be 2 or 3
#endif

#include "core.h"  /* the core's instance.h and its defaults */
#include "fmu_state.h"  /* the blob layout, for the plausibility checks below */

#define N_SLOTS 2
#define N_FMU_STATES 4
#define BLOB_MAX 16384
#define MAX_OPS 256
#define MAX_DOSTEPS 32
#define MAX_INSTANTIATIONS 8
#define MAX_VALUES 8
#define MAX_LONG_CALL 72  /* FMI 3.0: calls of more than 64 values take the heap there */

/* The states an instance can be in between calls (and in FMU states). */
#define REACHABLE                                                                           \
    (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED           \
     | ST_TERMINATED | ST_ERROR)
#define A_UNCHECKED 0u
#define A_NONE 0x40000000u /* allowed in no reachable state (fmi2CancelStep) */
#if FUZZ_FMI_VERSION == 2
/* The standard's table (section 4.2.4), restricted to the states this FMU can reach. */
#define A_ALL REACHABLE
#define A_GET (ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define A_SET (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE)
#define A_SET_REAL A_SET
#define A_STATUS (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED)
#define A_OUTPUT_DERIVATIVES (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define A_DEBUG_LOGGING A_ALL
#else
/* FMI 3.0 as fmu_src/fmi3/fmi3_functions.c implements it (docs/fmi3.md): Step Mode is the
 * core's stepComplete, Step Discarded its stepFailed, and Intermediate Update Mode
 * (ST_INTERMEDIATE_UPDATE) exists only inside fmi3DoStep's callback, where the master may set
 * the continuous inputs (fmi3SetFloat64: intermediateVariableSetRequested) and change the
 * logging, and nothing else: not even read (intermediateVariableGetAllowed is false). */
#define A_ALL REACHABLE  /* FMU states, fmi3Reset, fmi3FreeInstance, not-provided functions */
#define A_GET (ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED  \
               | ST_ERROR)
#define A_SET (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE)
#define A_SET_REAL (A_SET | ST_INTERMEDIATE_UPDATE)
#define A_OUTPUT_DERIVATIVES (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define A_DEBUG_LOGGING (REACHABLE | ST_INTERMEDIATE_UPDATE)
#endif

/* FMU state header (fmu_state.h; also read by tests/test_state_machine.py). */
#define HEADER_SIZE 24
#define STATE_OFFSET 24

/* --- configuration ------------------------------------------------------------------- */

static long g_max_steps = 5000;
static double g_call_limit = 1.0;
static int g_forge = 1;
static int g_trace = 0;

/* The FMU takes its internal steps one call at a time (CVode and ERKStepEvolve in one-step
 * mode); linked with --wrap=CVode and --wrap=ERKStepEvolve, this caps the calls per
 * fmi2DoStep (same code paths, a too-much-work failure sooner). do_step resets the count. */
static long g_solver_calls;
static int g_counting;  /* inside fmi2DoStep (instantiation warms the solvers up too) */

int __real_CVode(void *cvode_mem, sunrealtype tout, N_Vector yout, sunrealtype *tret,
                 int itask);
int __wrap_CVode(void *cvode_mem, sunrealtype tout, N_Vector yout, sunrealtype *tret,
                 int itask);
int __wrap_CVode(void *cvode_mem, sunrealtype tout, N_Vector yout, sunrealtype *tret,
                 int itask)
{
    if (g_counting && g_max_steps > 0 && ++g_solver_calls > g_max_steps)
        return CV_TOO_MUCH_WORK;
    return __real_CVode(cvode_mem, tout, yout, tret, itask);
}

int __real_ERKStepEvolve(void *arkode_mem, sunrealtype tout, N_Vector yout, sunrealtype *tret,
                         int itask);
int __wrap_ERKStepEvolve(void *arkode_mem, sunrealtype tout, N_Vector yout, sunrealtype *tret,
                         int itask);
int __wrap_ERKStepEvolve(void *arkode_mem, sunrealtype tout, N_Vector yout, sunrealtype *tret,
                         int itask)
{
    if (g_counting && g_max_steps > 0 && ++g_solver_calls > g_max_steps)
        return ARK_TOO_MUCH_WORK;
    return __real_ERKStepEvolve(arkode_mem, tout, yout, tret, itask);
}

/* exprb43's tries (the held regime's integrator; --wrap=exprb43_try): counted with the
 * solvers' calls, a failing right-hand side past the cap (a Discard sooner, as above). Weak:
 * a model without the ODE layer has no exprb43. J is the caller's matrix, passed on. */
typedef int (*ExprbRhsFn)(double t, const double *y, double *f, void *user);
__attribute__((weak)) int __real_exprb43_try(ExprbRhsFn rhs, void *user, double t, double h,
                                             const double *y, const double *f0, void *J,
                                             const double *ft, const double *ewt,
                                             double *y_new, double *err);
int __wrap_exprb43_try(ExprbRhsFn rhs, void *user, double t, double h, const double *y,
                       const double *f0, void *J, const double *ft, const double *ewt,
                       double *y_new, double *err);
int __wrap_exprb43_try(ExprbRhsFn rhs, void *user, double t, double h, const double *y,
                       const double *f0, void *J, const double *ft, const double *ewt,
                       double *y_new, double *err)
{
    if (g_counting && g_max_steps > 0 && ++g_solver_calls > g_max_steps)
        return -1;
    return __real_exprb43_try(rhs, user, t, h, y, f0, J, ft, ewt, y_new, err);
}

/* --- findings ------------------------------------------------------------------------ */

#define TRAIL 24
static char g_trail[TRAIL][320];
static unsigned g_trail_n;

static void trail_push(const char *text)
{
    snprintf(g_trail[g_trail_n % TRAIL], sizeof g_trail[0], "%s", text);
    g_trail_n++;
}

static const char *g_skip;  /* PIGA_FUZZ_SKIP: findings to tolerate, for surveys */
static long g_skipped;

static void finding(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void finding(const char *fmt, ...)
{
    char text[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    for (const char *p = g_skip; p && *p;) {
        const char *bar = strchr(p, '|');
        const size_t len = bar ? (size_t)(bar - p) : strlen(p);
        char token[256];
        if (len && len < sizeof token) {
            memcpy(token, p, len);
            token[len] = '\0';
            if (strstr(text, token)) {
                g_skipped++;
                return;
            }
        }
        p = bar ? bar + 1 : p + len;
    }
    fprintf(stderr, "\nPIGA_FUZZ FINDING: %s\nlast calls (oldest first):\n", text);
    unsigned first = g_trail_n > TRAIL ? g_trail_n - TRAIL : 0;
    for (unsigned i = first; i < g_trail_n; i++)
        fprintf(stderr, "  %s\n", g_trail[i % TRAIL]);
    fflush(stderr);
    abort();
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* --- input reader -------------------------------------------------------------------- */

typedef struct {
    const uint8_t *p;
    size_t n, i;
} Reader;

static unsigned u8(Reader *r) { return r->i < r->n ? r->p[r->i++] : 0u; }

static unsigned u16(Reader *r)
{
    unsigned lo = u8(r);
    return lo | u8(r) << 8;
}

static uint32_t u32(Reader *r)
{
    uint32_t v = 0;
    for (int k = 0; k < 4; k++)
        v |= (uint32_t)u8(r) << (8 * k);
    return v;
}

static const double SPECIAL[16] = {
    0.0, 1.0, -1.0, 1e-3, 9.81, NAN, INFINITY, -INFINITY,
    1e300, -1e300, DBL_MAX, DBL_MIN, 4.9406564584124654e-324, 1e6, 0.5, -0.0,
};

static double f64(Reader *r)
{
    unsigned tag = u8(r);
    if (tag < 16)
        return SPECIAL[tag];
    if (tag < 128) {
        int m = (int8_t)u8(r);
        int e = (int)(u8(r) % 128) - 64;
        return m * pow(10.0, e);
    }
    uint64_t bits = 0;
    for (int k = 0; k < 8; k++)
        bits |= (uint64_t)u8(r) << (8 * k);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

static FmiVR vr_operand(Reader *r)
{
    unsigned b = u8(r);
    return b < 0xF0 ? (FmiVR)(b % (MODEL_N_VR + 4)) : u32(r);
}

/* --- allocations ----------------------------------------------------------------------- */

static long g_live, g_alloc_calls, g_fail_at = -1, g_failed_allocs;
static int g_in_call;  /* inside a call of the FMU */

#if FUZZ_FMI_VERSION == 2
/* The allocator callbacks: OP_FAIL_ALLOC makes one fail; every block must come back. */
static void *fz_alloc(size_t n, size_t size)
{
    g_alloc_calls++;
    if (g_alloc_calls == g_fail_at) {
        g_fail_at = -1;
        g_failed_allocs++;
        return NULL;
    }
    void *p = calloc(n, size);
    if (p)
        g_live++;
    return p;
}

static void fz_free(void *p)
{
    if (p)
        g_live--;
    free(p);
}
#else
/* FMI 3.0 has no memory callbacks: the FMU calls the C library's calloc and free. Linked
 * with --wrap=calloc --wrap=free (run_fuzz.sh), the calls in the FMU's own object files (and
 * in this one) come here: inside the FMU's calls, OP_FAIL_ALLOC makes one of its callocs
 * fail, as it makes allocateMemory fail under FMI 2.0, and the blocks it allocates are
 * counted until they are freed (by the FMU, or by the harness for an FMU state no instance
 * is left to free), so that every block must come back as under FMI 2.0. SUNDIALS keeps the
 * C library's, as under FMI 2.0 (run_fuzz.sh links it so). Only the fuzzing thread is counted
 * (libFuzzer's own frees from its other threads pass through untouched). */
void *__real_calloc(size_t n, size_t size);
void __real_free(void *p);
void *__wrap_calloc(size_t n, size_t size);
void __wrap_free(void *p);
static _Thread_local int t_fuzzing_thread;
#define MAX_BLOCKS 256
static void *g_block[MAX_BLOCKS];
static int g_n_blocks, g_blocks_overflow;

void *__wrap_calloc(size_t n, size_t size)
{
    if (!t_fuzzing_thread || !g_in_call)
        return __real_calloc(n, size);
    g_alloc_calls++;
    if (g_alloc_calls == g_fail_at) {
        g_fail_at = -1;
        g_failed_allocs++;
        return NULL;
    }
    void *p = __real_calloc(n, size);
    if (p) {
        g_live++;
        if (g_n_blocks < MAX_BLOCKS)
            g_block[g_n_blocks++] = p;
        else
            g_blocks_overflow = 1;
    }
    return p;
}

void __wrap_free(void *p)
{
    if (p && t_fuzzing_thread)
        for (int i = g_n_blocks - 1; i >= 0; i--)
            if (g_block[i] == p) {
                g_block[i] = g_block[--g_n_blocks];
                g_live--;
                break;
            }
    __real_free(p);
}

static void fz_free(void *p) { free(p); }  /* an FMU state no instance is left to free */
#endif

/* --- slots, FMU states, the blob ----------------------------------------------------- */

#if FUZZ_FMI_VERSION == 3
/* What the intermediate-update callback of a slot does when the FMU calls it (OP_CALLBACK):
 * at which calls of a step (CB_NEVER: only the checks, CB_FIRST: the first call of each
 * step, CB_EVERY: every call, CB_NTH: every n-th), a few calls of the master's from inside
 * the callback, and whether it asks for an early return (which the FMU must ignore:
 * it says canReturnEarly = false). */
enum { CB_NEVER, CB_FIRST, CB_EVERY, CB_NTH };
enum {
    CBOP_SET_INPUTS,     /* fmi3SetFloat64 of every Float64 input: a + b (t - step start) */
    CBOP_SET,            /* fmi3SetFloat64/SetInt32/SetBoolean of fuzzed references and values */
    CBOP_GET,            /* fmi3GetFloat64 and the like: refused (getAllowed is false) */
    CBOP_DO_STEP,        /* the calls the FMU must refuse inside the callback, unchanged */
    CBOP_TERMINATE,
    CBOP_RESET,
    CBOP_FREE_INSTANCE,
    CBOP_GET_STATE,
    CBOP_SET_STATE,
    CBOP_SERIALIZE,
    CBOP_INIT,           /* fmi3EnterInitializationMode / fmi3ExitInitializationMode */
    CBOP_OUTPUT_DERIVATIVES,
    CBOP_UNSUPPORTED,    /* a not-provided function */
    CBOP_DEBUG_LOGGING,  /* allowed in every state */
    CBOP_OTHER_SLOT,     /* a step of the other instance, from inside this one's callback */
    N_CBOPS
};
#define MAX_CBOPS 4
#define MAX_CB_ACTIONS 48  /* callbacks that act, per fmi3DoStep (the others only check) */
typedef struct {
    unsigned op;
    unsigned variant;
    uint8_t bytes[40];   /* the operands, read by the op when it runs */
    size_t n_bytes;
} CbOp;
typedef struct {
    unsigned when, nth, early_return;
    double a[MODEL_N_VR], b[MODEL_N_VR];  /* CBOP_SET_INPUTS: input k at t is a[k] + b[k] dt */
    CbOp ops[MAX_CBOPS];
    int n_ops;
} CbProgram;
#endif

typedef struct {
    FmiInstance c;
    char name[64];       /* the name the logger must report */
#if FUZZ_FMI_VERSION == 2
    fmi2CallbackFunctions cb;
#else
    int logging;         /* a logMessage callback was given */
    int has_callback;    /* an intermediateUpdate callback was given */
    /* the experiment the next fmi3EnterInitializationMode gets (OP_SETUP) */
    int tol_def, stop_def;
    double tol, start, stop;
    CbProgram cb;
#endif
} Slot;

static Slot g_slot[N_SLOTS];
static FmiFMUState g_fmu_state[N_FMU_STATES];
static uint8_t g_blob[BLOB_MAX];
static size_t g_blob_len;
static size_t g_state_size;  /* fmi2SerializedFMUstateSize, learnt at start-up */
static int g_dosteps, g_instantiations;

static Instance *inst_of(const Slot *s) { return s ? (Instance *)s->c : NULL; }

/* --- the call context and the logger ------------------------------------------------- */

typedef struct {
    const char *fn;
    char desc[256];
    Slot *slot;
    Instance *inst;
    unsigned mask;         /* log categories enabled when the call began, or since */
    unsigned mask_all;     /* log categories enabled throughout the call */
    unsigned allowed;      /* states in which the standard allows the call */
    unsigned state_before;
    int n_msgs, n_status[5], n_not_allowed;
    char first_msg[200];   /* the first message, or the first of status >= fmi2Discard */
    double t0;
    unsigned char before[sizeof(Instance)];
} Call;

static Call g_call;

static const struct { const char *name; unsigned bit; } CATEGORY[] = {
    {"logStatusError", LOG_ERROR}, {"logStatusWarning", LOG_WARNING},
    {"logStatusDiscard", LOG_DISCARD}, {"logEvents", LOG_EVENTS}, {"logAll", LOG_ALL},
    {"logParameterNotes", LOG_NOTES},
};

/* Checks common to the loggers of both standards; text is the finished message. */
static void check_message(void *env, FmiString name, FmiStatus status, FmiString category,
                          FmiString message, const char *text)
{
    if (!g_in_call)
        finding("the FMU logged outside of any " N_ANY " call: %s", message ? message : "(NULL)");
    if (!g_call.slot || env != (void *)g_call.slot)
        finding("%s logged a message for another " N_ANY " instance environment: %s", g_call.fn,
                message ? message : "(NULL)");
    if ((int)status < (int)FMI_OK || (int)status > (int)FMI_ERROR)
        finding("%s logged with status %d", g_call.fn, (int)status);
    if (name && strcmp(name, g_call.slot->name) != 0)
        finding("%s logged with instance name \"%s\", expected \"%s\"", g_call.fn, name,
                g_call.slot->name);
    unsigned bit = 0;
    for (size_t i = 0; i < sizeof CATEGORY / sizeof CATEGORY[0]; i++)
        if (strcmp(category, CATEGORY[i].name) == 0)
            bit = CATEGORY[i].bit;
    if (!bit)
        finding("%s logged in the undeclared category \"%s\"", g_call.fn, category);
    const unsigned expected = status == FMI_ERROR ? LOG_ERROR
                            : status == FMI_WARNING ? LOG_WARNING
                            : status == FMI_DISCARD ? LOG_DISCARD : LOG_EVENTS | LOG_ALL | LOG_NOTES;
    if (!(bit & expected))
        finding("%s logged status %d in category %s", g_call.fn, (int)status, category);
    if (!(g_call.mask & bit))
        finding("%s logged in category %s, which is switched off (mask 0x%x): %s", g_call.fn,
                category, g_call.mask, message);
    /* both standards: '#' starts a variable reference (FMI 2.0 #r12#, FMI 3.0 #12#); a '#' of
     * the text is doubled */
    for (const char *q = message; *q; q++) {
        if (*q != '#')
            continue;
        if (q[1] == '#') {
            q++;
            continue;
        }
        const char *d = q + 1;
#if FUZZ_FMI_VERSION == 2
        if (*d && strchr("ribs", *d))
            d++;
#endif
        const char *digits = d;
        while (isdigit((unsigned char)*d))
            d++;
        if (d == digits || *d != '#')
            finding("%s logged a message with a '#' that is neither doubled nor a variable "
                    "reference: %s", g_call.fn, message);
        q = d;
    }
    if (g_call.n_msgs == 0
        || (status >= FMI_DISCARD && !g_call.n_status[FMI_DISCARD] && !g_call.n_status[FMI_ERROR]))
        snprintf(g_call.first_msg, sizeof g_call.first_msg, "%s", text);
    g_call.n_msgs++;
    g_call.n_status[status]++;
    if (strstr(message, "not allowed in state"))
        g_call.n_not_allowed++;
    if (g_trace)
        fprintf(stderr, "    [%s %d] %s\n", category, (int)status, text);
}

#if FUZZ_FMI_VERSION == 2
static void logger(fmi2ComponentEnvironment env, FmiString name, FmiStatus status,
                   FmiString category, FmiString message, ...)
{
    if (!name || !category || !message)
        finding("%s logged with a NULL instance name, category or message", g_call.fn);
    size_t len = strlen(message);
    for (size_t i = 0; i < len; i++)
        if (message[i] == '%') {
            if (message[i + 1] != '%')
                finding("%s logged a message with an unescaped %%: %s", g_call.fn, message);
            i++;
        }
    /* The logger's message is a printf format; with every % doubled it consumes no args. */
    char text[2048];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    check_message(env, name, status, category, message, text);
}

static void fill_callbacks(Slot *s, int variant)
{
    s->cb.logger = logger;
    s->cb.allocateMemory = fz_alloc;
    s->cb.freeMemory = fz_free;
    s->cb.stepFinished = NULL;
    s->cb.componentEnvironment = s;
    if (variant == 1)
        s->cb.logger = NULL;
    else if (variant == 2)
        s->cb.allocateMemory = NULL;
    else if (variant == 3)
        s->cb.freeMemory = NULL;
}
#else
/* FMI 3.0's logMessage: no instance name, and the message is taken as it is (no format). */
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message)
{
    if (!category || !message)
        finding("%s logged with a NULL category or message", g_call.fn);
    check_message(env, NULL, status, category, message, message);
}
#endif

static void begin(Slot *s, const char *fn, unsigned allowed, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void begin(Slot *s, const char *fn, unsigned allowed, const char *fmt, ...)
{
    Call *k = &g_call;
    k->fn = fn;
    k->slot = s;
    k->inst = inst_of(s);
    k->allowed = allowed;
    k->n_msgs = k->n_not_allowed = 0;
    memset(k->n_status, 0, sizeof k->n_status);
    k->first_msg[0] = '\0';
    k->mask = k->mask_all = k->inst ? k->inst->log_enabled : 0u;
#if FUZZ_FMI_VERSION == 3
    if (!s->logging)  /* no logMessage callback (allowed in FMI 3.0): no messages */
        k->mask = k->mask_all = 0u;
#endif
    k->state_before = k->inst ? (unsigned)k->inst->state : 0u;
    if (k->inst)
        memcpy(k->before, k->inst, sizeof(Instance));
    char args[200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    const int instantiation = strncmp(fn + 4, "Instantiate", 11) == 0;
    const char *who = instantiation ? "" : k->inst ? s->name : "NULL";
    snprintf(k->desc, sizeof k->desc, "%s(%s%s%s)", fn, who, args[0] && who[0] ? ", " : "",
             args);
    trail_push(k->desc);
    if (g_trace)
        fprintf(stderr, "%s\n", k->desc);
    g_in_call = 1;
    k->t0 = now();
}

static void check_time(void)
{
    const double dt = now() - g_call.t0;
    g_in_call = 0;
    if (dt > g_call_limit)
        finding("%s took %.2f s (limit %.2f s): %s", g_call.fn, dt, g_call_limit, g_call.desc);
}

static const char *status_name(FmiStatus st)
{
    static const char *names[] = {N_OK, N_Warning, N_Discard, N_Error,
                                  N_Fatal, N_Pending};
    return (unsigned)st < 6 ? names[st] : "(not an " N_Status ")";
}

/* The field of Instance at a byte offset, for reports. */
static const char *field_at(size_t off)
{
#define FIELD(f) {#f, offsetof(Instance, f), sizeof(((Instance *)0)->f)}
    static const struct { const char *name; size_t off, size; } fields[] = {
        FIELD(host), FIELD(name), FIELD(call), FIELD(state), FIELD(log_enabled), FIELD(real),
        FIELD(boolean), FIELD(integer), FIELD(time), FIELD(start_time), FIELD(stop_time),
        FIELD(last_successful_time), FIELD(stop_time_defined), FIELD(rtol), FIELD(model),
        FIELD(res),
    };
#undef FIELD
    for (size_t i = 0; i < sizeof fields / sizeof fields[0]; i++)
        if (off >= fields[i].off && off < fields[i].off + fields[i].size)
            return fields[i].name;
    return "(another field)";
}

/* Whether byte i of Instance may differ after a refused call: `call` names the API function
 * being served, for messages only; it is not instance state. */
static int message_context_byte(size_t i)
{
    return i >= offsetof(Instance, call) && i < offsetof(Instance, call) + sizeof(const char *);
}

static void check_unchanged(const char *why)
{
    const unsigned char *now_bytes = (const unsigned char *)g_call.inst;
    for (size_t i = 0; i < sizeof(Instance); i++)
        if (now_bytes[i] != g_call.before[i] && !message_context_byte(i))
            finding("%s failed (%s) but changed the instance (field %s, byte %zu): %s",
                    g_call.fn, why, field_at(i), i, g_call.desc);
}

#define SAME_STATE 0u

/* Checks common to every call with a status; next_ok is the state after fmi2OK/fmi2Warning
 * (SAME_STATE: unchanged), next_discard the state after fmi2Discard. */
static FmiStatus end(FmiStatus st, unsigned next_ok, unsigned next_discard)
{
    check_time();
    Call *k = &g_call;
    if (g_trace)
        fprintf(stderr, "  -> %s\n", status_name(st));
    if ((unsigned)st > (unsigned)FMI_ERROR)
        finding("%s returned %d (%s): %s", k->fn, (int)st, status_name(st), k->desc);
    if (!k->inst) {
        if (st != FMI_ERROR)
            finding("%s with a NULL instance returned %s", k->fn, status_name(st));
        if (k->n_msgs)
            finding("%s with a NULL instance logged: %s", k->fn, k->first_msg);
        return st;
    }
    const unsigned state = (unsigned)k->inst->state;
    if (!(state & REACHABLE) || (state & (state - 1))) {
        /* inside an intermediate update (FMI 3.0) the instance stays in it, whatever the
         * master calls; anywhere else the instance is never in it */
        if (k->state_before != ST_INTERMEDIATE_UPDATE || state != ST_INTERMEDIATE_UPDATE)
            finding("%s left the instance in state 0x%x, which this FMU must never enter "
                    "there: %s", k->fn, state, k->desc);
    } else if (k->state_before == ST_INTERMEDIATE_UPDATE) {
        finding("%s, called inside an intermediate update, moved the instance to state 0x%x: "
                "%s", k->fn, state, k->desc);
    }
    const int allowed = k->allowed == A_UNCHECKED || (k->state_before & k->allowed);
    if (!allowed) {
        if (st != FMI_ERROR)
            finding("%s in state 0x%x (not allowed there) returned %s: %s", k->fn,
                    k->state_before, status_name(st), k->desc);
        if ((k->mask_all & LOG_ERROR) && !k->n_not_allowed)
            finding("%s refused in state 0x%x without a \"not allowed in state\" message "
                    "(got: %s)", k->fn, k->state_before, k->first_msg);
        for (size_t i = 0; i < sizeof(Instance); i++)
            if (((unsigned char *)k->inst)[i] != k->before[i] && !message_context_byte(i))
                finding("%s refused for the state changed the instance (field %s)", k->fn,
                        field_at(i));
        return st;
    }
    if (k->n_not_allowed)
        finding("%s in state 0x%x, where the standard allows it, was refused for the state: "
                "%s", k->fn, k->state_before, k->first_msg);
    switch (st) {
    case FMI_OK:
        if (k->n_status[FMI_DISCARD] || k->n_status[FMI_ERROR])
            finding("%s returned " N_OK " but logged a discard/error: %s", k->fn, k->first_msg);
        break;
    case FMI_WARNING:
        if ((k->mask_all & LOG_WARNING) && !k->n_status[FMI_WARNING])
            finding("%s returned " N_Warning " without a warning message: %s", k->fn, k->desc);
        if (k->n_status[FMI_DISCARD] || k->n_status[FMI_ERROR])
            finding("%s returned " N_Warning " but logged a discard/error: %s", k->fn,
                    k->first_msg);
        break;
    case FMI_DISCARD:
        if ((k->mask_all & LOG_DISCARD) && !k->n_status[FMI_DISCARD])
            finding("%s returned " N_Discard " without a discard message: %s", k->fn, k->desc);
        if (k->n_status[FMI_ERROR])
            finding("%s returned " N_Discard " but logged an error: %s", k->fn, k->first_msg);
        break;
    default:
        if ((k->mask_all & LOG_ERROR) && !k->n_status[FMI_ERROR])
            finding("%s returned " N_Error " without an error message: %s", k->fn, k->desc);
        break;
    }
    if (st == FMI_OK || st == FMI_WARNING) {
        const unsigned want = next_ok == SAME_STATE ? k->state_before : next_ok;
        if (state != want)
            finding("%s returned %s in state 0x%x and went to state 0x%x, expected 0x%x: %s",
                    k->fn, status_name(st), k->state_before, state, want, k->desc);
    } else if (st == FMI_DISCARD) {
        const unsigned want = next_discard == SAME_STATE ? k->state_before : next_discard;
        if (state != want)
            finding("%s returned " N_Discard " and went from state 0x%x to 0x%x: %s", k->fn,
                    k->state_before, state, k->desc);
        if (next_discard == SAME_STATE)
            check_unchanged("a discard");
    } else {
        if (state != k->state_before && state != ST_ERROR)
            finding("%s returned " N_Error " and went from state 0x%x to 0x%x: %s", k->fn,
                    k->state_before, state, k->desc);
        if (state != ST_ERROR)
            check_unchanged("an error");
    }
    return st;
}

/* Whether the call just ended had an instance in a state where it is allowed. */
static int admitted(void)
{
    return g_call.inst && (g_call.allowed == A_UNCHECKED || (g_call.state_before & g_call.allowed));
}

/* --- the variable table -------------------------------------------------------------- */

/* The access types: the core's Real, Boolean and Integer and, in FMI 3.0, Int64 (the
 * Enumerations, which FMI 3.0 reads and writes as Int64; its Int32 is the Integers). */
#define TYPE_INT64 ((VariableType)(TYPE_INTEGER + 1))

/* The variable vr if it is accessed by `type`, else NULL. */
static const VariableInfo *var(FmiVR vr, VariableType type)
{
    const VariableType core = type == TYPE_INT64 ? TYPE_INTEGER : type;
    if (vr >= MODEL_N_VR || !MODEL_VARIABLES[vr].name || MODEL_VARIABLES[vr].type != core)
        return NULL;
#if FUZZ_FMI_VERSION == 3
    if (core == TYPE_INTEGER && (MODEL_VARIABLES[vr].enumeration != 0) != (type == TYPE_INT64))
        return NULL;
#endif
    return &MODEL_VARIABLES[vr];
}

/* The value a Get must give for vr: the FMU's time for the independent variable. */
static double real_value(const Instance *inst, FmiVR vr)
{
    return MODEL_VARIABLES[vr].causality == CAUS_INDEPENDENT ? inst->time : inst->real[vr];
}

/* Settable in a state, by the standard's footnotes to the table of section 4.2.4. */
static int settable(const VariableInfo *v, unsigned state)
{
    /* FMI 3.0, inside an intermediate update: the continuous inputs only (discrete ones
     * must not be set there); fmi3_functions.c admits only fmi3SetFloat64 there */
    if (state == ST_INTERMEDIATE_UPDATE)
        return v->causality == CAUS_INPUT && v->variability == VAR_CONTINUOUS;
    if (v->causality == CAUS_INPUT)
        return 1;
    if (v->causality != CAUS_PARAMETER)
        return 0;
    if (state & (ST_INSTANTIATED | ST_INITIALIZATION_MODE))
        return v->variability == VAR_FIXED || v->variability == VAR_TUNABLE;
    return v->variability == VAR_TUNABLE;
}

static void check_outputs_finite(const Slot *s, const char *after)
{
    const Instance *inst = inst_of(s);
    for (int vr = 0; vr < MODEL_N_VR; vr++)
        if (MODEL_VARIABLES[vr].name && MODEL_VARIABLES[vr].type == TYPE_REAL
            && MODEL_VARIABLES[vr].causality == CAUS_OUTPUT && !isfinite(inst->real[vr]))
            finding("output %s = %g is not finite after %s: %s", MODEL_VARIABLES[vr].name,
                    inst->real[vr], after, g_call.desc);
#ifdef PIGA_NX /* PIGA's continuous state */
    for (int i = 0; i < PIGA_NX; i++)
        if (!isfinite(inst->model.x[i]))
            finding("model state x[%d] = %g is not finite after %s: %s", i, inst->model.x[i],
                    after, g_call.desc);
#endif
}

/* The value reference of a variable by name and type, or an unused one (0) if the model has
 * none: the seeds and the reference run name variables, so they suit either model. */
static FmiVR vr_named(const char *name, VariableType type)
{
    for (int vr = 0; vr < MODEL_N_VR; vr++)
        if (var((FmiVR)vr, type) && strcmp(MODEL_VARIABLES[vr].name, name) == 0)
            return (FmiVR)vr;
    return 0;
}
static FmiVR R(const char *name) { return vr_named(name, TYPE_REAL); }

/* Whether order `order` of input vr may be `value` as the FMU declares it (independently of
 * its code): the slope of a rate input omega_* lies in its domega_*'s range. */
static int derivative_in_declared_range(FmiVR vr, int order, double value)
{
    if (vr >= MODEL_N_VR || !MODEL_VARIABLES[vr].name || order != 1
        || MODEL_VARIABLES[vr].causality != CAUS_INPUT
        || strncmp(MODEL_VARIABLES[vr].name, "omega_", 6) != 0)
        return 1;
    char name[64];
    snprintf(name, sizeof name, "d%s", MODEL_VARIABLES[vr].name);
    const FmiVR d = R(name);
    return !d || (value >= MODEL_VARIABLES[d].min && value <= MODEL_VARIABLES[d].max);
}

/* --- FMU state blobs ----------------------------------------------------------------- */

static uint64_t fnv1a(const uint8_t *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

static uint32_t rd32(const uint8_t *p) { uint32_t v; memcpy(&v, p, 4); return v; }
static uint64_t rd64(const uint8_t *p) { uint64_t v; memcpy(&v, p, 8); return v; }

/* 0 if blob[0..n) is a well-formed serialized FMU state, else why not. */
static const char *blob_invalid(const uint8_t *b, size_t n)
{
    if (n != g_state_size)
        return "size";
    if (rd32(b) != SNAPSHOT_MAGIC)
        return "magic";
    if (rd64(b + 8) != n)
        return "size field";
    if (rd64(b + 16) != fnv1a(b + HEADER_SIZE, n - HEADER_SIZE))
        return "checksum";
    const uint32_t state = rd32(b + STATE_OFFSET);  /* one of the states the FMU can be in */
    if (!state || (state & (state - 1)) || !(state & REACHABLE))
        return "state";
    return NULL;
}

/* Values a blob of this FMU cannot hold (the FMU refuses them since format 6, issue 13),
 * checked here on their own: NULL if the core's fields are plausible, else which. */
static const char *blob_implausible(const uint8_t *b)
{
    Snapshot s;
    memcpy(&s, b, sizeof s);
    if (!isfinite(s.time) || !isfinite(s.start_time) || !isfinite(s.last_successful_time)
        || !isfinite(s.rtol) || s.rtol < 1e-14 || s.rtol > 0.1)
        return "non-finite time or tolerance out of range";
    if (s.stop_time_defined != 0 && s.stop_time_defined != 1)
        return "stop-time flag";
    if (s.stop_time_defined && !(isfinite(s.stop_time) && s.stop_time >= s.start_time))
        return "stop time";
    for (int i = 0; i < MODEL_N_VR; i++) {
        const VariableInfo *v = &MODEL_VARIABLES[i];
        if (v->name && v->causality != CAUS_OUTPUT && !isfinite(s.real[i]))
            return "non-finite input or parameter";
        for (int k = 0; k < MAX_INPUT_DERIVATIVE_ORDER; k++)
            if (!isfinite(s.input_derivative[i][k]))
                return "non-finite input derivative";
        if (!derivative_in_declared_range((FmiVR)i, 1, s.input_derivative[i][0]))
            return "input derivative outside the declared range of its input";
        /* what Set* refuses (issue 21) */
        if (!v->name || (v->causality != CAUS_INPUT && v->causality != CAUS_PARAMETER))
            continue;
        if (v->type == TYPE_BOOLEAN && s.boolean[i] != 0 && s.boolean[i] != 1)
            return "Boolean neither 0 nor 1";
        if ((v->type == TYPE_REAL && (s.real[i] < v->min || s.real[i] > v->max))
            || (v->type == TYPE_INTEGER && (s.integer[i] < v->min || s.integer[i] > v->max)))
            return "input or parameter outside its declared range";
    }
    if (s.state != ST_STEP_COMPLETE)
        return NULL;
    const double eps = 1e-8 * fmax(1.0, fmax(fabs(s.time), fabs(s.start_time)));
    if (s.last_successful_time != s.time || s.time < s.start_time - eps)
        return "times disagree";
    if (s.stop_time_defined
        && s.time > s.stop_time + 1e-8 * fmax(1.0, fabs(s.stop_time)))
        return "time past the stop time";
    return NULL;
}

/* Whether the model data of a blob hold a non-finite double (at 8-byte alignment): what a
 * model's own check (model_state_invalid) may refuse besides the core's rules. */
static int blob_model_data_nonfinite(const uint8_t *b)
{
    const size_t off = offsetof(Snapshot, model);
    for (size_t i = 0; i + sizeof(double) <= sizeof(ModelData); i += sizeof(double)) {
        double v;
        memcpy(&v, b + off + i, sizeof v);
        if (!isfinite(v))
            return 1;
    }
    return 0;
}

static uint32_t g_version;  /* the FMU state format version, learnt at start-up */

static const char *blob_invalid_versioned(const uint8_t *b, size_t n)
{
    const char *why = blob_invalid(b, n);
    if (!why && rd32(b + 4) != g_version)
        return "version";
    return why;
}

static void forge_checksum(uint8_t *b, size_t n)
{
    if (n < HEADER_SIZE)
        return;
    const uint64_t h = fnv1a(b + HEADER_SIZE, n - HEADER_SIZE);
    memcpy(b + 16, &h, 8);
}

/* --- ops ----------------------------------------------------------------------------- */

/* The op codes, the same in both builds; FMI 3.0 maps some to its own calls (OP_SETUP: the
 * experiment the next fmi3EnterInitializationMode gets; OP_STATUS: the functions FMI 3.0
 * has and this FMU does not provide; OP_NOT_PROVIDED: the derivative calls; OP_STRINGS: every
 * type this FMU has no variables of; OP_PLATFORM: fmi3GetVersion) and has three more. */
enum {
    OP_INSTANTIATE, OP_FREE, OP_DEBUG_LOGGING, OP_SETUP, OP_ENTER_INIT, OP_EXIT_INIT,
    OP_SET_REAL, OP_GET_REAL, OP_SET_BOOLEAN, OP_GET_BOOLEAN, OP_SET_INTEGER, OP_GET_INTEGER,
    OP_STRINGS, OP_DO_STEP, OP_STEPS, OP_TERMINATE, OP_RESET, OP_GET_STATE, OP_SET_STATE,
    OP_FREE_STATE, OP_SERIALIZE, OP_MUTATE_BLOB, OP_DESERIALIZE, OP_STATUS, OP_NOT_PROVIDED,
    OP_START, OP_FAIL_ALLOC, OP_SET_INPUTS, OP_PLATFORM,
#if FUZZ_FMI_VERSION == 3
    OP_SET_INT64, OP_GET_INT64, OP_CALLBACK,
#endif
    N_OPS
};
#define OP_UNSUPPORTED OP_STATUS  /* FMI 3.0 */

static void op_instantiate(Slot *s, Reader *r, unsigned variant);
static void op_free(Slot *s);

static const char *guid_variant(unsigned g, char *buf, size_t size)
{
#if FUZZ_FMI_VERSION == 2
    snprintf(buf, size, "%s", MODEL_GUID);
#else
    snprintf(buf, size, "%s", g == 3 ? MODEL_GUID : MODEL_INSTANTIATION_TOKEN);
#endif
    size_t n = strlen(buf);
    switch (g) {
    case 4: buf[n - 2] ^= 1; return buf;        /* one character off */
    case 5: return NULL;
    case 6: return "";
    case 7: buf[n / 2] = '\0'; return buf;      /* truncated */
    default: return buf;                        /* (FMI 3.0, 3: the FMI 2.0 guid) */
    }
}

/* What both standards ask of an instance name: a non-empty string with at least one
 * character that is not white space. */
static int name_valid(const char *name)
{
    for (; name && *name; name++)
        if (!isspace((unsigned char)*name))
            return 1;
    return 0;
}

static const char *name_operand(Slot *s, Reader *r, unsigned kind, char fuzz_name[40])
{
    switch (kind & 3) {
    case 1: {
        const unsigned len = u8(r) % 32;
        for (unsigned i = 0; i < len; i++)
            fuzz_name[i] = (char)u8(r);
        fuzz_name[len] = '\0';
        return fuzz_name;
    }
    case 2: return "";
    case 3: return NULL;
    default: return s == &g_slot[0] ? "piga0" : "piga1";
    }
}

/* The checks after an instantiation: c is the new instance or NULL, args_ok whether the
 * arguments were valid, oom whether an allocation failed during the call. */
static void instantiated(Slot *s, FmiInstance c, int args_ok, int oom, int can_log,
                         int logging_on)
{
    if (g_trace)
        fprintf(stderr, "  -> %p\n", c);
    if (!c) {
        if (args_ok && !oom)
            finding(N_Instantiate " with valid arguments failed: %s (%s)", g_call.desc,
                    g_call.first_msg);
        if (can_log && !g_call.n_status[FMI_ERROR])
            finding("%s refused without an error message: %s", g_call.fn, g_call.desc);
        return;
    }
    if (!args_ok || oom)
        finding("%s accepted invalid arguments%s: %s", g_call.fn,
                oom ? " (an allocation failed)" : "", g_call.desc);
    s->c = c;
    Instance *inst = inst_of(s);
    if (inst->state != ST_INSTANTIATED)
        finding("a new instance is in state 0x%x", (unsigned)inst->state);
    if (inst->log_enabled != g_call.mask)
        finding("a new instance with loggingOn %d has log categories 0x%x, expected 0x%x",
                logging_on, inst->log_enabled, g_call.mask);
    if (g_call.n_status[FMI_ERROR] || g_call.n_status[FMI_DISCARD])
        finding("%s succeeded but logged an error: %s", g_call.fn, g_call.first_msg);
}

#if FUZZ_FMI_VERSION == 2
/* operands: a = name kind (bits 0-1), fmuType (bits 2-3), GUID (bits 4-6);
 *           b = callbacks (bits 0-2), loggingOn (bit 3), visible (bit 4) */
static void op_instantiate(Slot *s, Reader *r, unsigned variant)
{
    (void)variant;
    const unsigned a = u8(r), b = u8(r);
    char fuzz_name[40];
    const char *name = name_operand(s, r, a, fuzz_name);
    const unsigned tk = (a >> 2) & 3;
    const fmi2Type type = tk == 2 ? fmi2ModelExchange : tk == 3 ? (fmi2Type)7 : fmi2CoSimulation;
    char guid_buf[64];
    const char *guid = guid_variant((a >> 4) & 7, guid_buf, sizeof guid_buf);
    const unsigned cbv = b & 7;
    const FmiBool logging_on = (b >> 3) & 1, visible = (b >> 4) & 1;
    if (g_instantiations >= MAX_INSTANTIATIONS)
        return;
    g_instantiations++;
    if (s->c)
        op_free(s);
    fill_callbacks(s, cbv < 4 ? (int)cbv : 0);
    snprintf(s->name, sizeof s->name, "%s", name && name[0] ? name : MODEL_IDENTIFIER);
    const fmi2CallbackFunctions *functions = cbv == 7 ? NULL : &s->cb;
    const int args_ok = functions && s->cb.logger && s->cb.allocateMemory
                        && s->cb.freeMemory && name_valid(name) && type == fmi2CoSimulation
                        && guid && strcmp(guid, MODEL_GUID) == 0;
    begin(s, N_Instantiate, A_UNCHECKED, "name %s, type %d, GUID %s, callbacks %u, "
          "loggingOn %d", name ? name : "NULL", (int)type, guid ? guid : "NULL", cbv,
          (int)logging_on);
    g_call.inst = NULL;
    g_call.mask = g_call.mask_all = LOG_STATUS_CATEGORIES | (logging_on ? LOG_EVENTS | LOG_ALL : 0u);
    const long failed_before = g_failed_allocs;
    FmiInstance c = fmi2Instantiate(name, type, guid, "file:///nonexistent", functions,
                                      visible, logging_on);
    check_time();
    instantiated(s, c, args_ok, g_failed_allocs != failed_before, functions && s->cb.logger,
                 logging_on);
}
#else
static void intermediate_update(fmi3InstanceEnvironment env, fmi3Float64 t,
                                fmi3Boolean set_requested, fmi3Boolean get_allowed,
                                fmi3Boolean step_finished, fmi3Boolean can_return_early,
                                fmi3Boolean *early_return_requested,
                                fmi3Float64 *early_return_time);

/* operands: a = name kind (bits 0-1), interface (bits 2-3: Co-Simulation, Model Exchange,
 *               Scheduled Execution), instantiation token (bits 4-6);
 *           b = the rest (bits 0-2: 0 all callbacks, 1 no logMessage, 2 no intermediateUpdate,
 *               3 eventModeUsed, 4 earlyReturnAllowed, 5 requiredIntermediateVariables the
 *               continuous inputs, 6 one of them not such a variable, 7 NULL with n > 0),
 *               loggingOn (bit 3), visible (bit 4) */
static void op_instantiate(Slot *s, Reader *r, unsigned variant)
{
    (void)variant;
    const unsigned a = u8(r), b = u8(r);
    char fuzz_name[40];
    const char *name = name_operand(s, r, a, fuzz_name);
    const unsigned interface = ((a >> 2) & 3) % 3;
    char token_buf[64];
    const char *token = guid_variant((a >> 4) & 7, token_buf, sizeof token_buf);
    const unsigned rest = b & 7;
    const fmi3Boolean logging_on = (b >> 3) & 1, visible = (b >> 4) & 1;
    if (g_instantiations >= MAX_INSTANTIATIONS)
        return;
    g_instantiations++;
    if (s->c)
        op_free(s);
    snprintf(s->name, sizeof s->name, "%s", name && name[0] ? name : MODEL_IDENTIFIER);
    s->logging = rest != 1;
    s->has_callback = rest != 2;
    s->tol_def = s->stop_def = 0;
    s->tol = s->start = s->stop = 0.0;
    memset(&s->cb, 0, sizeof s->cb);
    fmi3ValueReference required[MODEL_N_VR + 1];
    size_t n_required = 0;
    if (rest >= 5) {
        for (int vr = 0; vr < MODEL_N_VR; vr++)
            if (MODEL_VARIABLES[vr].name && MODEL_VARIABLES[vr].causality == CAUS_INPUT
                && MODEL_VARIABLES[vr].variability == VAR_CONTINUOUS
                && MODEL_CAN_INTERPOLATE_INPUTS)
                required[n_required++] = (fmi3ValueReference)vr;
        if (rest == 6)  /* a parameter, an output or no variable at all */
            required[n_required++] = (fmi3ValueReference)(u8(r) % (MODEL_N_VR + 2));
        if (rest == 7 && n_required == 0)
            n_required = 1;
    }
    int required_ok = 1;
    for (size_t i = 0; rest == 6 && i < n_required; i++) {
        const fmi3ValueReference vr = required[i];
        required_ok &= MODEL_CAN_INTERPOLATE_INPUTS && vr < MODEL_N_VR && MODEL_VARIABLES[vr].name
                       && MODEL_VARIABLES[vr].causality == CAUS_INPUT
                       && MODEL_VARIABLES[vr].variability == VAR_CONTINUOUS;
    }
    const int args_ok = name_valid(name) && interface == 0 && token
                        && strcmp(token, MODEL_INSTANTIATION_TOKEN) == 0 && rest != 3
                        && rest != 7 && required_ok;
    static const char *fns[] = {N_Instantiate, "fmi3InstantiateModelExchange",
                                "fmi3InstantiateScheduledExecution"};
    begin(s, fns[interface], A_UNCHECKED, "name %s, token %s, variant %u, %zu required "
          "intermediate variables, loggingOn %d", name ? name : "NULL", token ? token : "NULL",
          rest, n_required, (int)logging_on);
    g_call.inst = NULL;
    /* FMI 3.0: loggingOn false silences the FMU altogether (also a refused instantiation);
     * true gives the status categories, fmi3SetDebugLogging the debug ones */
    g_call.mask = g_call.mask_all = logging_on ? LOG_STATUS_CATEGORIES : 0u;
    const long failed_before = g_failed_allocs;
    const fmi3LogMessageCallback log = s->logging ? logger : NULL;
    fmi3Instance c;
    if (interface == 1)
        c = fmi3InstantiateModelExchange(name, token, "file:///nonexistent", visible,
                                         logging_on, s, log);
    else if (interface == 2)
        c = fmi3InstantiateScheduledExecution(name, token, "file:///nonexistent", visible,
                                              logging_on, s, log, NULL, NULL, NULL);
    else
        c = fmi3InstantiateCoSimulation(name, token, "file:///nonexistent", visible,
                                        logging_on, rest == 3, rest == 4,
                                        rest == 7 ? NULL : required, n_required, s, log,
                                        s->has_callback ? intermediate_update : NULL);
    check_time();
    instantiated(s, c, args_ok, g_failed_allocs != failed_before, s->logging && logging_on,
                 logging_on);
}
#endif

static void op_free(Slot *s)
{
    begin(s, N_FreeInstance, A_ALL, "%s", "");
    FMI_FreeInstance(s->c);
    check_time();
    if (g_call.n_status[FMI_ERROR])
        finding(N_FreeInstance " logged an error: %s", g_call.first_msg);
    s->c = NULL;
}

static const char *category_operand(unsigned k)
{
    static const char *names[] = {"logStatusError", "logStatusWarning", "logStatusDiscard",
                                  "logEvents", "logAll", "logParameterNotes", "logNothing", "",
                                  NULL};
    return names[k % 9];
}

static void op_debug_logging(Slot *s, Reader *r, unsigned variant)
{
    const FmiBool on = u8(r) & 1;
    const size_t n = u8(r) % 5;
    FmiString cats[4];
    unsigned bits = 0;
    int all_known = 1;
    for (size_t i = 0; i < n; i++) {
        cats[i] = category_operand(u8(r));
        unsigned bit = 0;
        for (size_t j = 0; cats[i] && j < sizeof CATEGORY / sizeof CATEGORY[0]; j++)
            if (strcmp(cats[i], CATEGORY[j].name) == 0)
                bit = CATEGORY[j].bit;
        all_known &= bit != 0;
        bits |= bit;
    }
    const int null_array = (variant & 1) && n > 0;
    const unsigned enabled = inst_of(s) ? inst_of(s)->log_enabled : 0u;
    begin(s, N_SetDebugLogging, A_DEBUG_LOGGING, "%d, %zu categories%s", (int)on, n,
          null_array ? ", NULL array" : "");
    FmiStatus st = end(FMI_SetDebugLogging(s->c, on, n, null_array ? NULL : cats), SAME_STATE,
                        SAME_STATE);
    Instance *inst = inst_of(s);
    if (!inst)
        return;
    const int valid = n == 0 || (!null_array && all_known);
    if (valid != (st == FMI_OK))
        finding(N_SetDebugLogging " returned %s for %s arguments: %s", status_name(st),
                valid ? "valid" : "invalid", g_call.desc);
    if (st != FMI_OK)
        return;
    /* documented: no categories: all debug categories on/off, status categories stay on;
     * named categories: exactly those switched */
    unsigned want = n == 0 ? LOG_STATUS_CATEGORIES | (on ? LOG_EVENTS | LOG_ALL : 0u)
                  : on ? enabled | bits : enabled & ~bits;
    if (inst->log_enabled != want)
        finding(N_SetDebugLogging " left categories 0x%x, expected 0x%x: %s",
                inst->log_enabled, want, g_call.desc);
}

/* The experiment's oracles: invalid arguments are refused, ordinary ones accepted, and
 * an accepted start time is the FMU's time. */
static void check_experiment(FmiStatus st, int tol_def, double tol, double start, int stop_def,
                             double stop)
{
    Instance *inst = g_call.inst;
    const int bad = (tol_def && !(tol > 0.0 && isfinite(tol))) || !isfinite(start)
                    || (stop_def && !(stop >= start));
    const int ordinary = (!tol_def || (tol >= 1e-12 && tol <= 1e-2)) && isfinite(start)
                         && fabs(start) < 1e9 && (!stop_def || (stop >= start && isfinite(stop)));
    if (bad && st != FMI_ERROR)
        finding(N_SetupExperiment " accepted invalid arguments: %s", g_call.desc);
    if (ordinary && st != FMI_OK)
        finding(N_SetupExperiment " refused ordinary arguments: %s", g_call.desc);
    if (st == FMI_OK && memcmp(&inst->time, &start, sizeof start) != 0)
        finding("after " N_SetupExperiment " the time is %.17g, not the start time", inst->time);
}

#if FUZZ_FMI_VERSION == 2
static void setup(Slot *s, FmiBool tol_def, double tol, double start, FmiBool stop_def,
                  double stop)
{
    begin(s, N_SetupExperiment, ST_INSTANTIATED, "%d, %.17g, %.17g, %d, %.17g",
          (int)tol_def, tol, start, (int)stop_def, stop);
    const FmiStatus st =
        end(fmi2SetupExperiment(s->c, tol_def, tol, start, stop_def, stop), SAME_STATE,
            SAME_STATE);
    Instance *inst = inst_of(s);
    if (!inst || g_call.state_before != ST_INSTANTIATED)
        return;
    check_experiment(st, tol_def, tol, start, stop_def, stop);
}

static FmiStatus enter_init(Slot *s)
{
    begin(s, N_EnterInitializationMode, ST_INSTANTIATED, "%s", "");
    return end(fmi2EnterInitializationMode(s->c), ST_INITIALIZATION_MODE, SAME_STATE);
}
#else
/* FMI 3.0 has no fmi3SetupExperiment: the experiment is for the next
 * fmi3EnterInitializationMode of the slot. */
static void setup(Slot *s, FmiBool tol_def, double tol, double start, FmiBool stop_def,
                  double stop)
{
    s->tol_def = tol_def;
    s->stop_def = stop_def;
    s->tol = tol;
    s->start = start;
    s->stop = stop;
    char text[200];
    snprintf(text, sizeof text, "(experiment for " N_EnterInitializationMode ": %d, %.17g, "
             "%.17g, %d, %.17g)", (int)tol_def, tol, start, (int)stop_def, stop);
    trail_push(text);
}

static FmiStatus enter_init(Slot *s)
{
    begin(s, N_EnterInitializationMode, ST_INSTANTIATED, "%d, %.17g, %.17g, %d, %.17g",
          s->tol_def, s->tol, s->start, s->stop_def, s->stop);
    const FmiStatus st = end(fmi3EnterInitializationMode(s->c, s->tol_def, s->tol, s->start,
                                                         s->stop_def, s->stop),
                             ST_INITIALIZATION_MODE, SAME_STATE);
    if (inst_of(s) && g_call.state_before == ST_INSTANTIATED)
        check_experiment(st, s->tol_def, s->tol, s->start, s->stop_def, s->stop);
    return st;
}
#endif

/* Flag bit 2: a start time m 10^e up to 1e12 s (two bytes), with the stop time |stop| after
 * it: the times of long runs, where the ODE layer works far from t = 0. */
static void op_setup(Slot *s, Reader *r)
{
    const unsigned f = u8(r);
    const double tol = f64(r);
    double start, stop;
    if (f & 4) {
        const double m = (int8_t)u8(r) / 127.0;
        start = m * pow(10.0, u8(r) % 13);
        stop = start + fabs(f64(r));
    } else {
        start = f64(r);
        stop = f64(r);
    }
    setup(s, f & 1, tol, start, (f >> 1) & 1, stop);
}

static FmiStatus exit_init(Slot *s)
{
    begin(s, N_ExitInitializationMode, ST_INITIALIZATION_MODE, "%s", "");
    const FmiStatus st = end(FMI_ExitInitializationMode(s->c), ST_STEP_COMPLETE, SAME_STATE);
    if (inst_of(s) && (st == FMI_OK || st == FMI_WARNING))
        check_outputs_finite(s, "an accepted " N_ExitInitializationMode);
    return st;
}

/* The values of a Set* call, in order: the status the standard and the FMU's documented
 * checks demand (per element: unknown reference or not settable -> error, non-finite Real
 * or a value outside the declared [min, max] -> discard; the first failing element
 * decides). */
static FmiStatus expected_set_status(const FmiVR *vr, const void *values,
                                      size_t n, VariableType type, unsigned state)
{
    if (n == 0)
        return FMI_OK;
    if (!vr || !values)
        return FMI_ERROR;
    for (size_t i = 0; i < n; i++) {
        const VariableInfo *v = var(vr[i], type);
        if (!v || !settable(v, state))
            return FMI_ERROR;
        const double x = type == TYPE_REAL ? ((const double *)values)[i]
                       : type == TYPE_INTEGER ? (double)((const int32_t *)values)[i]
                       : type == TYPE_INT64 ? (double)((const int64_t *)values)[i] : 0.0;
        if (!isfinite(x) || x < v->min || x > v->max)
            return FMI_DISCARD;
    }
    return FMI_OK;
}

static const char *set_name(VariableType type)
{
    return type == TYPE_REAL ? N_SetReal : type == TYPE_BOOLEAN ? N_SetBoolean
#if FUZZ_FMI_VERSION == 3
         : type == TYPE_INT64 ? N_SetInt64
#endif
         : N_SetInteger;
}

static const char *get_name(VariableType type)
{
    return type == TYPE_REAL ? N_GetReal : type == TYPE_BOOLEAN ? N_GetBoolean
#if FUZZ_FMI_VERSION == 3
         : type == TYPE_INT64 ? N_GetInt64
#endif
         : N_GetInteger;
}

/* The Set and Get calls: values are double (Real), int32_t (Integer, and FMI 2.0's
 * Boolean), FmiBool (FMI 3.0's Boolean, bytes), int64_t (Int64); n_values is FMI 3.0's
 * nValues (FMI 2.0 has none). */
static FmiStatus call_set(Slot *s, VariableType type, const FmiVR *vr, const void *values,
                          size_t n, size_t n_values)
{
#if FUZZ_FMI_VERSION == 2
    (void)n_values;
    return type == TYPE_REAL ? fmi2SetReal(s->c, vr, n, values)
         : type == TYPE_BOOLEAN ? fmi2SetBoolean(s->c, vr, n, values)
         : fmi2SetInteger(s->c, vr, n, values);
#else
    return type == TYPE_REAL ? fmi3SetFloat64(s->c, vr, n, values, n_values)
         : type == TYPE_BOOLEAN ? fmi3SetBoolean(s->c, vr, n, values, n_values)
         : type == TYPE_INT64 ? fmi3SetInt64(s->c, vr, n, values, n_values)
         : fmi3SetInt32(s->c, vr, n, values, n_values);
#endif
}

static FmiStatus call_get(Slot *s, VariableType type, const FmiVR *vr, void *values, size_t n,
                          size_t n_values)
{
#if FUZZ_FMI_VERSION == 2
    (void)n_values;
    return type == TYPE_REAL ? fmi2GetReal(s->c, vr, n, values)
         : type == TYPE_BOOLEAN ? fmi2GetBoolean(s->c, vr, n, values)
         : fmi2GetInteger(s->c, vr, n, values);
#else
    return type == TYPE_REAL ? fmi3GetFloat64(s->c, vr, n, values, n_values)
         : type == TYPE_BOOLEAN ? fmi3GetBoolean(s->c, vr, n, values, n_values)
         : type == TYPE_INT64 ? fmi3GetInt64(s->c, vr, n, values, n_values)
         : fmi3GetInt32(s->c, vr, n, values, n_values);
#endif
}

static long long int_value(VariableType type, const void *values, size_t i)
{
    return type == TYPE_INT64 ? (long long)((const int64_t *)values)[i]
         : type == TYPE_BOOLEAN ? (long long)((const FmiBool *)values)[i]
         : (long long)((const int32_t *)values)[i];
}

static void set_values_n(Slot *s, VariableType type, const FmiVR *vr, const void *values,
                         size_t n, size_t n_values)
{
    char args[200] = "";
    size_t used = 0;
    for (size_t i = 0; i < n && vr && values && used < sizeof args - 40; i++) {
        if (type == TYPE_REAL)
            used += (size_t)snprintf(args + used, sizeof args - used, "%u=%.17g ", vr[i],
                                     ((const double *)values)[i]);
        else
            used += (size_t)snprintf(args + used, sizeof args - used, "%u=%lld ", vr[i],
                                     int_value(type, values, i));
    }
    const char *fn = set_name(type);
    const unsigned allowed = type == TYPE_REAL ? A_SET_REAL : A_SET;
    char count[40] = "";
    if (n_values != n)
        snprintf(count, sizeof count, ", nValues %zu", n_values);
    begin(s, fn, allowed, "n %zu%s%s%s: %s", n, count, vr ? "" : ", vr NULL",
          values ? "" : ", values NULL", args);
    const long failed_before = g_failed_allocs;
    const FmiStatus st = end(call_set(s, type, vr, values, n, n_values), SAME_STATE, SAME_STATE);
    Instance *inst = inst_of(s);
    if (!inst || !(g_call.state_before & allowed))
        return;
    if (st == FMI_ERROR && g_failed_allocs != failed_before)
        return;  /* FMI 3.0: out of memory for a long call */
    const FmiStatus want = n_values != n ? FMI_ERROR
                         : expected_set_status(vr, values, n, type, g_call.state_before);
    const int ok_pair = st == want || (want != FMI_OK && st != FMI_OK && st <= FMI_ERROR
                                       && (st == FMI_ERROR || st == FMI_DISCARD));
    if (!ok_pair)
        finding("%s returned %s, expected %s: %s", fn, status_name(st), status_name(want),
                g_call.desc);
    if (st != FMI_OK)
        return;
    for (size_t i = 0; i < n; i++) {
        size_t last = i;
        for (size_t j = i + 1; j < n; j++)
            if (vr[j] == vr[i])
                last = j;
        if (last != i)
            continue;
        if (type == TYPE_REAL) {
            if (memcmp(&inst->real[vr[i]], &((const double *)values)[i], sizeof(double)))
                finding(N_SetReal ": %s = %.17g, not the value set", MODEL_VARIABLES[vr[i]].name,
                        inst->real[vr[i]]);
        } else if (type == TYPE_BOOLEAN) {
            const int32_t b = ((const FmiBool *)values)[i] ? 1 : 0;
            if (inst->boolean[vr[i]] != b)
                finding(N_SetBoolean ": %s = %d after setting %lld", MODEL_VARIABLES[vr[i]].name,
                        inst->boolean[vr[i]], int_value(type, values, i));
        } else if (inst->integer[vr[i]] != int_value(type, values, i)) {
            finding("%s: %s = %d after setting %lld", fn, MODEL_VARIABLES[vr[i]].name,
                    inst->integer[vr[i]], int_value(type, values, i));
        }
    }
}

static void set_values(Slot *s, VariableType type, const FmiVR *vr, const void *values,
                       size_t n)
{
    set_values_n(s, type, vr, values, n, n);
}

static void get_values_n(Slot *s, VariableType type, const FmiVR *vr, void *values, size_t n,
                         size_t n_values)
{
    const char *fn = get_name(type);
    char count[40] = "";
    if (n_values != n)
        snprintf(count, sizeof count, ", nValues %zu", n_values);
    begin(s, fn, A_GET, "n %zu%s%s%s, first vr %u", n, count, vr ? "" : ", vr NULL",
          values ? "" : ", values NULL", vr && n ? vr[0] : 0u);
    const long failed_before = g_failed_allocs;
    const FmiStatus st = end(call_get(s, type, vr, values, n, n_values), SAME_STATE, SAME_STATE);
    Instance *inst = inst_of(s);
    if (!inst || !(g_call.state_before & A_GET))
        return;
    if (st == FMI_ERROR && g_failed_allocs != failed_before)
        return;  /* FMI 3.0: out of memory for a long call */
    int valid = n_values == n && (n == 0 || (vr && values));
    for (size_t i = 0; valid && i < n; i++)
        valid = var(vr[i], type) != NULL;
    if (valid != (st == FMI_OK))
        finding("%s returned %s for %s arguments: %s", fn, status_name(st),
                valid ? "valid" : "invalid", g_call.desc);
    if (st != FMI_OK)
        return;
    if (g_call.state_before == ST_INTERMEDIATE_UPDATE)  /* in the middle of a step */
        for (size_t i = 0; i < sizeof(Instance); i++)
            if (((unsigned char *)inst)[i] != g_call.before[i] && !message_context_byte(i))
                finding("%s inside an intermediate update changed the instance (field %s): %s",
                        fn, field_at(i), g_call.desc);
    for (size_t i = 0; i < n; i++) {
        if (type == TYPE_REAL) {
            const double want = real_value(inst, vr[i]);
            if (memcmp(&((double *)values)[i], &want, sizeof(double)))
                finding(N_GetReal " returned %.17g for %s, the instance holds %.17g",
                        ((double *)values)[i], MODEL_VARIABLES[vr[i]].name, want);
        } else if (type == TYPE_BOOLEAN) {
            unsigned char byte[sizeof(FmiBool)];
            memcpy(byte, &((FmiBool *)values)[i], sizeof byte);
            int ok = 1;
            for (size_t k = 1; k < sizeof byte; k++)
                ok &= byte[k] == 0;
            if (!ok || byte[0] > 1 || byte[0] != (inst->boolean[vr[i]] != 0))
                finding(N_GetBoolean " returned %d for %s, the instance holds %d", (int)byte[0],
                        MODEL_VARIABLES[vr[i]].name, inst->boolean[vr[i]]);
        } else if (int_value(type, values, i) != inst->integer[vr[i]]) {
            finding("%s returned %lld for %s, the instance holds %d", fn,
                    int_value(type, values, i), MODEL_VARIABLES[vr[i]].name,
                    inst->integer[vr[i]]);
        }
    }
}

static void get_values(Slot *s, VariableType type, const FmiVR *vr, void *values, size_t n)
{
    get_values_n(s, type, vr, values, n, n);
}

/* The value count: n values, and (FMI 3.0) sometimes an nValues that does not match, or
 * a long call (*repeat: 65 to 72 copies of one value reference and value). */
static size_t count_operand(Reader *r, size_t *n_values, int *repeat)
{
    const unsigned b = u8(r);
    size_t n = b % (MAX_VALUES + 1);
    *n_values = n;
    *repeat = 0;
#if FUZZ_FMI_VERSION == 3
    if (b >= 0xF8) {  /* one more or one less (than none: one) */
        *n_values = (b & 1) || n == 0 ? n + 1 : n - 1;
    } else if (b >= 0xF0) {
        *n_values = n = MAX_LONG_CALL - 7 + (b & 7);
        *repeat = 1;
    }
#endif
    return n;
}

static size_t vr_list(Reader *r, FmiVR *vr, size_t *n_values)
{
    int repeat;
    const size_t n = count_operand(r, n_values, &repeat);
    for (size_t i = 0; i < n; i++)
        vr[i] = repeat && i ? vr[0] : vr_operand(r);
    return n;
}

typedef struct {
    double reals[MAX_LONG_CALL + 1];
    int32_t ints[MAX_LONG_CALL + 1];
    int64_t longs[MAX_LONG_CALL + 1];
    FmiBool bools[MAX_LONG_CALL + 1];
} Values;

static void *values_of(Values *v, VariableType type)
{
    return type == TYPE_REAL ? (void *)v->reals : type == TYPE_BOOLEAN ? (void *)v->bools
         : type == TYPE_INT64 ? (void *)v->longs : (void *)v->ints;
}

static void op_set(Slot *s, Reader *r, unsigned variant, VariableType type)
{
    FmiVR vr[MAX_LONG_CALL];
    Values v;
    memset(&v, 0, sizeof v);
    size_t n_values;
    int repeat;
    const size_t n = count_operand(r, &n_values, &repeat);
    for (size_t i = 0; i < n; i++) {
        if (repeat && i) {
            vr[i] = vr[0];
            v.reals[i] = v.reals[0];
            v.ints[i] = v.ints[0];
            v.longs[i] = v.longs[0];
            v.bools[i] = v.bools[0];
            continue;
        }
        vr[i] = vr_operand(r);
        if (type == TYPE_REAL) {
            v.reals[i] = f64(r);
        } else if (type == TYPE_INT64) {
            static const int64_t special[] = {0, 1, 2, -1, INT64_MAX, INT64_MIN,
                                              (int64_t)1 << 32, (int64_t)INT32_MAX + 1};
            const unsigned b = u8(r);
            v.longs[i] = b >= 248 ? special[b - 248] : (int64_t)b - 64;
        } else {
            static const int special[] = {0, 1, 2, -1, INT32_MAX, INT32_MIN, 65536, 7};
            const unsigned b = u8(r);
            v.ints[i] = b >= 248 ? special[b - 248] : type == TYPE_BOOLEAN ? (int)(b & 1)
                                                                            : (int)b - 64;
            v.bools[i] = (FmiBool)v.ints[i];  /* FMI 3.0: a bool, true for any non-zero */
        }
    }
    set_values_n(s, type, (variant & 1) ? NULL : vr, (variant & 2) ? NULL : values_of(&v, type),
                 n, n_values);
}

static void op_get(Slot *s, Reader *r, unsigned variant, VariableType type)
{
    FmiVR vr[MAX_LONG_CALL];
    Values v;
    size_t n_values;
    const size_t n = vr_list(r, vr, &n_values);
    get_values_n(s, type, (variant & 1) ? NULL : vr, (variant & 2) ? NULL : values_of(&v, type),
                 n, n_values);
}

#if FUZZ_FMI_VERSION == 2
static void op_strings(Slot *s, Reader *r, unsigned variant)
{
    FmiVR vr[2];
    const size_t n = u8(r) % 3;
    for (size_t i = 0; i < n; i++)
        vr[i] = vr_operand(r);
    if (variant & 1) {
        FmiString values[2] = {"x", "%s%n"};
        begin(s, N_SetString, A_SET, "n %zu", n);
        const FmiStatus st = end(fmi2SetString(s->c, vr, n, values), SAME_STATE, SAME_STATE);
        if (inst_of(s) && (g_call.state_before & A_SET) && (st == FMI_OK) != (n == 0))
            finding(N_SetString " returned %s with %zu values (no String variables)",
                    status_name(st), n);
    } else {
        FmiString values[2] = {NULL, NULL};
        begin(s, N_GetString, A_GET, "n %zu", n);
        const FmiStatus st = end(fmi2GetString(s->c, vr, n, values), SAME_STATE, SAME_STATE);
        if (inst_of(s) && (g_call.state_before & A_GET) && (st == FMI_OK) != (n == 0))
            finding(N_GetString " returned %s with %zu values (no String variables)",
                    status_name(st), n);
    }
}

static double last_successful_time(Slot *s)
{
    double t = NAN;
    begin(s, N_GetRealStatus, A_STATUS, N_LastSuccessfulTime);
    const FmiStatus st = end(fmi2GetRealStatus(s->c, fmi2LastSuccessfulTime, &t), SAME_STATE,
                              SAME_STATE);
    if (st != FMI_OK)
        finding(N_GetRealStatus "(" N_LastSuccessfulTime ") returned %s in state 0x%x",
                status_name(st), g_call.state_before);
    return t;
}
#else
/* The types this FMU has no variables of: an empty call succeeds, any other is an error. */
static void op_strings(Slot *s, Reader *r, unsigned variant)
{
    FmiVR vr[2];
    const size_t n = u8(r) % 3;
    for (size_t i = 0; i < n; i++)
        vr[i] = vr_operand(r);
    const unsigned type = u8(r) % 10;
    static const char *types[] = {"String", "Float32", "Int8", "UInt8", "Int16", "UInt16",
                                  "UInt32", "UInt64", "Binary", "Clock"};
    const int set = variant & 1;
    union { double d; uint64_t u; const void *p; } buf[2];
    memset(buf, 0, sizeof buf);
    FmiString strings[2] = {"x", "%s%n"};
    const fmi3Binary binaries[2] = {(const fmi3Binary)"x", (const fmi3Binary)"yz"};
    size_t sizes[2] = {1, 2};
    const fmi3Clock clocks[2] = {fmi3ClockActive, fmi3ClockInactive};
    char fn[40];
    snprintf(fn, sizeof fn, "fmi3%s%s", set ? "Set" : "Get", types[type]);
    const unsigned allowed = set ? A_SET : A_GET;
    begin(s, set ? "fmi3Set(no variables)" : "fmi3Get(no variables)", allowed, "%s, n %zu",
          fn, n);
    FmiStatus st;
    void *v = buf;
    if (set) {
        switch (type) {
        case 0: st = fmi3SetString(s->c, vr, n, strings, n); break;
        case 1: st = fmi3SetFloat32(s->c, vr, n, v, n); break;
        case 2: st = fmi3SetInt8(s->c, vr, n, v, n); break;
        case 3: st = fmi3SetUInt8(s->c, vr, n, v, n); break;
        case 4: st = fmi3SetInt16(s->c, vr, n, v, n); break;
        case 5: st = fmi3SetUInt16(s->c, vr, n, v, n); break;
        case 6: st = fmi3SetUInt32(s->c, vr, n, v, n); break;
        case 7: st = fmi3SetUInt64(s->c, vr, n, v, n); break;
        case 8: st = fmi3SetBinary(s->c, vr, n, sizes, binaries, n); break;
        default: st = fmi3SetClock(s->c, vr, n, clocks); break;
        }
    } else {
        FmiString got[2] = {NULL, NULL};
        fmi3Binary got_bin[2] = {NULL, NULL};
        fmi3Clock got_clocks[2] = {fmi3ClockInactive, fmi3ClockInactive};
        switch (type) {
        case 0: st = fmi3GetString(s->c, vr, n, got, n); break;
        case 1: st = fmi3GetFloat32(s->c, vr, n, v, n); break;
        case 2: st = fmi3GetInt8(s->c, vr, n, v, n); break;
        case 3: st = fmi3GetUInt8(s->c, vr, n, v, n); break;
        case 4: st = fmi3GetInt16(s->c, vr, n, v, n); break;
        case 5: st = fmi3GetUInt16(s->c, vr, n, v, n); break;
        case 6: st = fmi3GetUInt32(s->c, vr, n, v, n); break;
        case 7: st = fmi3GetUInt64(s->c, vr, n, v, n); break;
        case 8: st = fmi3GetBinary(s->c, vr, n, sizes, got_bin, n); break;
        default: st = fmi3GetClock(s->c, vr, n, got_clocks); break;
        }
    }
    end(st, SAME_STATE, SAME_STATE);
    if (inst_of(s) && (g_call.state_before & allowed) && (st == FMI_OK) != (n == 0))
        finding("%s returned %s with %zu values (no such variables)", fn, status_name(st), n);
}
#endif

#if FUZZ_FMI_VERSION == 3
/* The fmi3DoStep calls under way (a callback may step the other instance): the slot and the
 * step's interval, for the intermediate-update callback's checks. */
typedef struct {
    Slot *slot;
    double t, t_end;
    int calls, actions;
} StepContext;
#define MAX_STEP_DEPTH 2
static StepContext g_steps[MAX_STEP_DEPTH];
static int g_step_depth;
#endif

/* One communication step; FMI 3.0: null_out 1 .. 4 makes one of fmi3DoStep's output
 * arguments NULL (an error). */
static FmiStatus do_step_args(Slot *s, double t, double h, FmiBool no_set_prior, int null_out)
{
    if (g_dosteps >= MAX_DOSTEPS)
        return FMI_ERROR;
    g_dosteps++;
    Instance *inst = inst_of(s);
    const double fmu_time = inst ? inst->time : 0.0;
    const int stop_def = inst ? inst->stop_time_defined : 0;
    const double stop = inst ? inst->stop_time : 0.0;
    const double t_end = t + h;
    begin(s, N_DoStep, ST_STEP_COMPLETE, "t %.17g, h %.17g (FMU time %.17g)%s", t, h, fmu_time,
          null_out ? ", an output argument NULL" : "");
    const long saved_calls = g_solver_calls;
    const int saved_counting = g_counting;
    g_solver_calls = 0;
    g_counting = 1;
#if FUZZ_FMI_VERSION == 2
    (void)null_out;
    const FmiStatus doStep_status = fmi2DoStep(s->c, t, h, no_set_prior);
#else
    /* true and NaN beforehand: an FMU that does not write them is seen */
    fmi3Boolean event = fmi3True, terminate_sim = fmi3True, early = fmi3True;
    double last = NAN;
    if (g_step_depth >= MAX_STEP_DEPTH)
        finding("fmi3DoStep nested deeper than %d", MAX_STEP_DEPTH);
    g_steps[g_step_depth++] = (StepContext){s, t, t_end, 0, 0};
    const FmiStatus doStep_status = fmi3DoStep(s->c, t, h, no_set_prior,
                                               null_out == 1 ? NULL : &event,
                                               null_out == 2 ? NULL : &terminate_sim,
                                               null_out == 3 ? NULL : &early,
                                               null_out == 4 ? NULL : &last);
    const StepContext step = g_steps[--g_step_depth];
    if (g_trace && step.calls)
        fprintf(stderr, "  (%d intermediate updates)\n", step.calls);
#endif
    g_counting = saved_counting;
    g_solver_calls = saved_calls;
    const FmiStatus st = end(doStep_status, ST_STEP_COMPLETE, ST_STEP_FAILED);
    if (!inst || g_call.state_before != ST_STEP_COMPLETE)
        return st;
#if FUZZ_FMI_VERSION == 3
    if (null_out) {
        if (st != FMI_ERROR || inst->state != ST_STEP_COMPLETE)
            finding("fmi3DoStep with a NULL output argument returned %s in state 0x%x",
                    status_name(st), (unsigned)inst->state);
        return st;
    }
    if (!MODEL_CAN_INTERPOLATE_INPUTS && step.calls)
        finding("fmi3DoStep called intermediateUpdate %d times, but the model has no "
                "intermediate inputs", step.calls);
    if (st != FMI_ERROR && (event || terminate_sim || early))
        finding("fmi3DoStep returned %s with eventHandlingNeeded %d, terminateSimulation %d, "
                "earlyReturn %d (none may be true): %s", status_name(st), event,
                terminate_sim, early, g_call.desc);
#endif
    const int bad = !isfinite(t) || !isfinite(h) || !(h > 0.0);
    /* an ordinary step: from the FMU's own time, any finite positive h (issue 13) */
    const int exact = t == fmu_time && isfinite(t_end) && h > 0.0
                      && (!stop_def || t_end <= stop);
    if (bad && st != FMI_ERROR)
        finding(N_DoStep " accepted t %.17g, h %.17g", t, h);
    if (exact && st == FMI_ERROR && inst->state != ST_ERROR)
        finding(N_DoStep " refused a valid step from the FMU's own time: %s (%s)",
                g_call.desc, g_call.first_msg);
    if (st == FMI_OK) {
        if (memcmp(&inst->time, &t_end, sizeof t_end))
            finding("after " N_DoStep "(t %.17g, h %.17g) " N_OK " the time is %.17g", t, h,
                    inst->time);
        check_outputs_finite(s, N_DoStep " returned " N_OK);
#if FUZZ_FMI_VERSION == 2
        const double last = last_successful_time(s);
#endif
        if (memcmp(&last, &t_end, sizeof last))
            finding(N_LastSuccessfulTime " %.17g after a step to %.17g", last, t_end);
    } else if (st == FMI_DISCARD) {
#if FUZZ_FMI_VERSION == 2
        const double last = last_successful_time(s);
#endif
        if (!(last >= t && last <= t_end) || last != inst->time)
            finding("after a discarded step [%.17g, %.17g] " N_LastSuccessfulTime " is %.17g "
                    "and the FMU's time %.17g", t, t_end, last, inst->time);
    }
#if FUZZ_FMI_VERSION == 3
    else if (st == FMI_WARNING && memcmp(&last, &inst->time, sizeof last)) {
        finding(N_LastSuccessfulTime " %.17g, the FMU's time %.17g: %s", last, inst->time,
                g_call.desc);
    }
#endif
    return st;
}

static FmiStatus do_step(Slot *s, double t, double h, FmiBool no_set_prior)
{
    return do_step_args(s, t, h, no_set_prior, 0);
}

/* t operand: mostly the FMU's own time, sometimes off by rounding, sometimes anything */
static double time_operand(Slot *s, Reader *r)
{
    const Instance *inst = inst_of(s);
    const double t = inst ? inst->time : 0.0;
    const unsigned sel = u8(r);
    if (sel < 0xC0)
        return t;
    if (sel < 0xE0)
        return t + (int8_t)u8(r) * 1e-10 * fmax(1.0, fabs(t));
    return f64(r);
}

static void op_do_step(Slot *s, Reader *r, unsigned variant)
{
    const double t = time_operand(s, r);
    const double h = f64(r);
    /* FMI 3.0, variant bit 1: one of the output arguments NULL */
    do_step_args(s, t, h, variant & 1, (variant & 2) ? 1 + g_dosteps % 4 : 0);
}

static void op_steps(Slot *s, Reader *r)
{
    const unsigned k = 1 + u8(r) % 8;
    const double h = f64(r);
    for (unsigned i = 0; i < k; i++) {
        const Instance *inst = inst_of(s);
        if (do_step(s, inst ? inst->time : 0.0, h, 1) != FMI_OK)
            break;
    }
}

static FmiStatus terminate(Slot *s)
{
    begin(s, N_Terminate, ST_STEP_COMPLETE | ST_STEP_FAILED, "%s", "");
    return end(FMI_Terminate(s->c), ST_TERMINATED, SAME_STATE);
}

static FmiStatus reset(Slot *s)
{
    begin(s, N_Reset, A_ALL, "%s", "");
    const FmiStatus st = end(FMI_Reset(s->c), ST_INSTANTIATED, SAME_STATE);
    if (admitted() && st != FMI_OK)
        finding(N_Reset " returned %s in state 0x%x", status_name(st), g_call.state_before);
    return st;
}

static uint32_t snapshot_state(const void *fmu_state)
{
    return rd32((const uint8_t *)fmu_state + STATE_OFFSET);
}

/* Releases an FMU state object the harness holds, through the FMU if an instance lives. */
static void drop_fmu_state(int idx)
{
    if (!g_fmu_state[idx])
        return;
    for (int i = 0; i < N_SLOTS; i++)
        if (g_slot[i].c && inst_of(&g_slot[i])->state != ST_INTERMEDIATE_UPDATE) {
            begin(&g_slot[i], N_FreeFMUstate, A_ALL, "state %d", idx);
            const FmiStatus st = end(FMI_FreeFMUState(g_slot[i].c, &g_fmu_state[idx]),
                                      SAME_STATE, SAME_STATE);
            if (st != FMI_OK || g_fmu_state[idx])
                finding(N_FreeFMUstate " returned %s, state %p", status_name(st),
                        g_fmu_state[idx]);
            return;
        }
    fz_free(g_fmu_state[idx]);
    g_fmu_state[idx] = NULL;
}

static void op_get_state(Slot *s, Reader *r, unsigned variant)
{
    const int idx = (int)(u8(r) % N_FMU_STATES);
    if ((variant & 1) && !(variant & 2)) {
        begin(s, N_GetFMUstate, A_ALL, "NULL");
        const FmiStatus st = end(FMI_GetFMUState(s->c, NULL), SAME_STATE, SAME_STATE);
        if (st != FMI_ERROR)
            finding(N_GetFMUstate "(NULL) returned %s", status_name(st));
        return;
    }
    const int reuse = (variant & 2) && g_fmu_state[idx];
    if (!reuse)
        drop_fmu_state(idx);
    void *const old = g_fmu_state[idx];
    const long failed_before = g_failed_allocs;
    begin(s, N_GetFMUstate, A_ALL, "state %d%s", idx, reuse ? " (reused)" : "");
    const FmiStatus st = end(FMI_GetFMUState(s->c, &g_fmu_state[idx]), SAME_STATE, SAME_STATE);
    Instance *inst = inst_of(s);
    if (!admitted())
        return;
    if (st == FMI_OK) {
        if (!g_fmu_state[idx] || (reuse && g_fmu_state[idx] != old))
            finding(N_GetFMUstate " gave state %p (had %p)", g_fmu_state[idx], old);
        if (snapshot_state(g_fmu_state[idx]) != (uint32_t)inst->state)
            finding(N_GetFMUstate " recorded state 0x%x, the instance is in 0x%x",
                    snapshot_state(g_fmu_state[idx]), (unsigned)inst->state);
    } else {
        if (g_fmu_state[idx] != old)
            finding("a failed " N_GetFMUstate " changed the state pointer");
        if (g_failed_allocs == failed_before)
            finding(N_GetFMUstate " failed without an allocation failure: %s",
                    g_call.first_msg);
    }
}

static void op_set_state(Slot *s, Reader *r)
{
    const int idx = (int)(u8(r) % N_FMU_STATES);
    void *fs = g_fmu_state[idx];
    const uint32_t want = fs ? snapshot_state(fs) : 0;
    begin(s, N_SetFMUstate, A_ALL, "state %d%s (records state 0x%x)", idx,
          fs ? "" : " = NULL", want);
    const FmiStatus st = end(FMI_SetFMUState(s->c, fs), want ? want : SAME_STATE, SAME_STATE);
    Instance *inst = inst_of(s);
    if (!admitted())
        return;
    if (!fs && st != FMI_ERROR)
        finding(N_SetFMUstate "(NULL) returned %s", status_name(st));
    if (fs && st != FMI_OK && inst->state != ST_ERROR)
        finding(N_SetFMUstate " refused a state the FMU gave out: %s", g_call.first_msg);
}

static void op_free_state(Slot *s, Reader *r, unsigned variant)
{
    const int idx = (int)(u8(r) % N_FMU_STATES);
    if (variant & 1) {
        begin(s, N_FreeFMUstate, A_ALL, "NULL");
        const FmiStatus st = end(FMI_FreeFMUState(s->c, NULL), SAME_STATE, SAME_STATE);
        if (inst_of(s) && st != FMI_OK)
            finding(N_FreeFMUstate "(NULL) returned %s", status_name(st));
        return;
    }
    begin(s, N_FreeFMUstate, A_ALL, "state %d%s", idx, g_fmu_state[idx] ? "" : " = NULL");
    const FmiStatus st = end(FMI_FreeFMUState(s->c, &g_fmu_state[idx]), SAME_STATE, SAME_STATE);
    if (inst_of(s) && (st != FMI_OK || g_fmu_state[idx]))
        finding(N_FreeFMUstate " returned %s and left %p", status_name(st), g_fmu_state[idx]);
}

static void op_serialize(Slot *s, Reader *r, unsigned variant)
{
    const int idx = (int)(u8(r) % N_FMU_STATES);
    const unsigned sub = u8(r), extra = u8(r);
    void *fs = g_fmu_state[idx];
    size_t size = 0;
    begin(s, N_SerializedFMUstateSize, A_ALL, "state %d%s%s", idx, fs ? "" : " = NULL",
          (variant & 1) ? ", size NULL" : "");
    FmiStatus st = end(FMI_SerializedFMUStateSize(s->c, fs, (variant & 1) ? NULL : &size),
                        SAME_STATE, SAME_STATE);
    if (!admitted())
        return;
    if ((st == FMI_OK) != (fs && !(variant & 1)))
        finding(N_SerializedFMUstateSize " returned %s: %s", status_name(st), g_call.desc);
    if (st == FMI_OK && size != g_state_size)
        finding(N_SerializedFMUstateSize " gave %zu, before %zu", size, g_state_size);
    size_t n = g_state_size;
    uint8_t *buf = g_blob;
    switch (sub % 4) {
    case 1: n = g_state_size > 1 + extra % 32 ? g_state_size - 1 - extra % 32 : 0; break;
    case 2: n = g_state_size + extra; break;
    case 3: buf = NULL; break;
    default: break;
    }
    begin(s, N_SerializeFMUstate, A_ALL, "state %d%s, buffer %s, size %zu", idx,
          fs ? "" : " = NULL", buf ? "blob" : "NULL", n);
    st = end(FMI_SerializeFMUState(s->c, fs, (FmiByte *)buf, n), SAME_STATE, SAME_STATE);
    const int valid = fs && buf && n >= g_state_size;
    if ((st == FMI_OK) != valid)
        finding(N_SerializeFMUstate " returned %s: %s", status_name(st), g_call.desc);
    if (st == FMI_OK) {
        g_blob_len = g_state_size;
        const char *why = blob_invalid_versioned(g_blob, g_blob_len);
        if (why)
            finding(N_SerializeFMUstate " wrote a blob that is not well-formed (%s)", why);
    }
}

static void op_mutate_blob(Reader *r)
{
    const unsigned kind = u8(r) % 6;
    const unsigned off = u16(r);
    switch (kind) {
    case 0:
        if (g_blob_len)
            g_blob[off % g_blob_len] ^= (uint8_t)(u8(r) | 1);
        break;
    case 1: {
        const double d = f64(r);
        if (g_blob_len >= 8)
            memcpy(g_blob + off % (g_blob_len - 7), &d, 8);
        break;
    }
    case 2: {
        const uint32_t v = u32(r);
        if (g_blob_len >= 4)
            memcpy(g_blob + off % (g_blob_len - 3), &v, 4);
        break;
    }
    case 3:
        g_blob_len = off % (g_blob_len + 1);
        break;
    case 4: {
        const size_t add = u8(r);
        if (g_blob_len + add <= BLOB_MAX) {
            memset(g_blob + g_blob_len, 0, add);
            g_blob_len += add;
        }
        break;
    }
    default:
        if (g_forge)
            forge_checksum(g_blob, g_blob_len);
        break;
    }
    char text[64];
    snprintf(text, sizeof text, "(blob mutation %u at %u, length now %zu)", kind, off,
             g_blob_len);
    trail_push(text);
}

static FmiStatus deserialize(Slot *s, int idx, int reuse, const uint8_t *buf, size_t n)
{
    if (!reuse)
        drop_fmu_state(idx);
    void *const old = g_fmu_state[idx];
    const long failed_before = g_failed_allocs;
    begin(s, N_DeSerializeFMUstate, A_ALL, "%zu bytes%s into state %d%s", n,
          buf ? "" : " (NULL)", idx, old ? " (reused)" : "");
    const FmiStatus st = end(FMI_DeserializeFMUState(s->c, (const FmiByte *)buf, n,
                                                              &g_fmu_state[idx]),
                              SAME_STATE, SAME_STATE);
    if (!inst_of(s))
        return st;
    const char *why = buf ? blob_invalid_versioned(buf, n) : "NULL buffer";
    const char *odd = why ? NULL : blob_implausible(buf);
    const int oom = g_failed_allocs != failed_before;
    if (st == FMI_OK && why)
        finding(N_DeSerializeFMUstate " accepted a malformed blob (%s): %s", why, g_call.desc);
    if (st == FMI_OK && odd)
        finding(N_DeSerializeFMUstate " accepted an implausible blob (%s): %s", odd,
                g_call.desc);
    /* beyond the core's rules, a model refuses non-finite data, holds that do not fit the
     * state's time, and a negative last step size (its message says which); nothing else */
    const int model_refusal = !why && g_call.first_msg[0]
        && (strstr(g_call.first_msg, "holds a base-motion hold that does not fit")
            || strstr(g_call.first_msg, "holds invalid flags")
            || strstr(g_call.first_msg, "holds an invalid step size")
            || strstr(g_call.first_msg, "holds parameters that are not those its variables")
            || (blob_model_data_nonfinite(buf) && strstr(g_call.first_msg, "holds")));
    /* (only a logged refusal says whose it is: with errors not logged it cannot be told) */
    const int explained = (g_call.mask_all & LOG_ERROR) != 0;
    if (st != FMI_OK && !why && !odd && !oom && !model_refusal && explained)
        finding(N_DeSerializeFMUstate " refused a well-formed blob: %s", g_call.first_msg);
    if (st != FMI_OK && g_fmu_state[idx] != old)
        finding("a refused " N_DeSerializeFMUstate " changed the state pointer");
    if (st == FMI_OK) {
        if (!g_fmu_state[idx] || (old && g_fmu_state[idx] != old))
            finding(N_DeSerializeFMUstate " gave state %p (had %p)", g_fmu_state[idx], old);
        /* serializing it again gives the same bytes */
        static uint8_t again[BLOB_MAX];
        begin(s, N_SerializeFMUstate, A_ALL, "state %d (round trip)", idx);
        const FmiStatus st2 = end(FMI_SerializeFMUState(s->c, g_fmu_state[idx], (FmiByte *)again,
                                                         sizeof again), SAME_STATE, SAME_STATE);
        if (st2 != FMI_OK || memcmp(again, buf, n) != 0)
            finding("a deserialized FMU state does not serialize to the same bytes (%s)",
                    status_name(st2));
    }
    return st;
}

static void op_deserialize(Slot *s, Reader *r, unsigned variant)
{
    const int idx = (int)(u8(r) % N_FMU_STATES);
    const unsigned sub = u8(r), extra = u8(r);
    size_t n = g_blob_len;
    const uint8_t *buf = g_blob;
    switch (sub % 4) {
    case 1: n = g_blob_len > 1 + extra % 8 ? g_blob_len - 1 - extra % 8 : 0; break;
    case 2: n = g_blob_len + extra <= BLOB_MAX ? g_blob_len + extra : g_blob_len; break;
    case 3: buf = NULL; break;
    default: break;
    }
    deserialize(s, idx, (variant & 1) && g_fmu_state[idx], buf, n);
}

#if FUZZ_FMI_VERSION == 2
static void op_status(Slot *s, Reader *r, unsigned variant)
{
    const unsigned which = u8(r) % 5;
    const fmi2StatusKind kind = (fmi2StatusKind)((int)(u8(r) % 6) - 1);
    const int null_value = variant & 1;
    FmiStatus st, sv = FMI_OK;
    double rv = NAN;
    int32_t iv = 0;
    FmiBool bv = 7;
    FmiString strv = NULL;
    static const char *names[] = {N_GetStatus, N_GetRealStatus, N_GetIntegerStatus,
                                  N_GetBooleanStatus, N_GetStringStatus};
    begin(s, names[which], A_STATUS, "kind %d%s", (int)kind, null_value ? ", value NULL" : "");
    switch (which) {
    case 0: st = fmi2GetStatus(s->c, kind, null_value ? NULL : &sv); break;
    case 1: st = fmi2GetRealStatus(s->c, kind, null_value ? NULL : &rv); break;
    case 2: st = fmi2GetIntegerStatus(s->c, kind, null_value ? NULL : &iv); break;
    case 3: st = fmi2GetBooleanStatus(s->c, kind, null_value ? NULL : &bv); break;
    default: st = fmi2GetStringStatus(s->c, kind, null_value ? NULL : &strv); break;
    }
    end(st, SAME_STATE, SAME_STATE);
    const Instance *inst = inst_of(s);
    if (!inst || !(g_call.state_before & A_STATUS) || st != FMI_OK)
        return;
    if (which == 1 && kind == fmi2LastSuccessfulTime
        && memcmp(&rv, &inst->last_successful_time, sizeof rv))
        finding(N_LastSuccessfulTime " %.17g, the instance holds %.17g", rv,
                inst->last_successful_time);
    if (which == 3 && bv != FMI_FALSE && bv != FMI_TRUE)
        finding(N_GetBooleanStatus " returned %d", bv);
}

#endif

static int real_of_causality(FmiVR vr, Causality causality)
{
    return vr < MODEL_N_VR && MODEL_VARIABLES[vr].name && MODEL_VARIABLES[vr].type == TYPE_REAL
           && MODEL_VARIABLES[vr].causality == causality;
}

#if FUZZ_FMI_VERSION == 2
/* Input derivatives at and past the edges the FMU checks: omega's slope against domega's
 * range (+-1e5), and values that take a rate input (+-20) to its edge or past it within
 * steps of 1e-4 .. 1e-3 s. */
static const double DERIVATIVE_EDGES[16] = {
    1e5, -1e5, 100000.00000000001, -100000.00000000001, 1e4, -1e4, 2e4, 4e4,
    2e5, 1e12, -1e12, 1e8, 2e10, 4e7, 20.0, 1e300,
};

/* The derivative calls (claimed as modelDescription.xml says: canInterpolateInputs,
 * maxOutputDerivativeOrder) and the capabilities not claimed. */
static void op_not_provided(Slot *s, Reader *r)
{
    const unsigned which = u8(r) % 4;
    FmiVR vr[2] = {vr_operand(r), vr_operand(r)};
    double in[2] = {1.0, 2.0}, out[2] = {0.0, 0.0};
    int32_t order[2] = {1, 1};
    FmiStatus st;
    unsigned allowed;
    int claimed = 0, valid = 0;
    switch (which) {
    case 0:
        begin(s, N_GetDirectionalDerivative, allowed = A_GET, "%s", "");
        st = fmi2GetDirectionalDerivative(s->c, vr, 1, vr + 1, 1, in, out);
        break;
    case 1:
        order[0] = (int32_t)(u8(r) % 4);
        order[1] = (int32_t)(u8(r) % 4);
        in[0] = f64(r);
        const unsigned edge = u8(r);
        if (edge & 0x80)
            in[0] = (edge & 0x40 ? -1.0 : 1.0) * DERIVATIVE_EDGES[edge % 16];
        claimed = MODEL_CAN_INTERPOLATE_INPUTS;
        valid = real_of_causality(vr[0], CAUS_INPUT) && real_of_causality(vr[1], CAUS_INPUT)
                && order[0] >= 1 && order[0] <= 2 && order[1] >= 1 && order[1] <= 2
                && isfinite(in[0]) && derivative_in_declared_range(vr[0], order[0], in[0])
                && derivative_in_declared_range(vr[1], order[1], in[1]);
        begin(s, N_SetRealInputDerivatives, allowed = A_SET, "orders %d %d, value %g",
              (int)order[0], (int)order[1], in[0]);
        st = fmi2SetRealInputDerivatives(s->c, vr, 2, order, in);
        break;
    case 2:
        claimed = MODEL_MAX_OUTPUT_DERIVATIVE_ORDER >= 1;
        begin(s, N_GetRealOutputDerivatives, allowed = A_OUTPUT_DERIVATIVES, "%s", "");
        st = fmi2GetRealOutputDerivatives(s->c, vr, 2, order, out);
        if (st == FMI_OK && !(isfinite(out[0]) && isfinite(out[1])))
            finding(N_GetRealOutputDerivatives " returned " N_OK " with %g, %g", out[0], out[1]);
        if (st == FMI_OK && !(real_of_causality(vr[0], CAUS_OUTPUT)
                              && real_of_causality(vr[1], CAUS_OUTPUT)))
            finding(N_GetRealOutputDerivatives " returned " N_OK " for vr %u, %u", vr[0], vr[1]);
        valid = -1;  /* which outputs have derivatives is the model's: not judged here */
        break;
    default:
        begin(s, N_CancelStep, allowed = A_NONE, "%s", "");
        st = fmi2CancelStep(s->c);
        break;
    }
    end(st, SAME_STATE, SAME_STATE);
    if (!inst_of(s) || !(g_call.state_before & allowed))
        return;
    if (!claimed && st != FMI_ERROR)
        finding("%s, a capability the FMU does not claim, returned %s", g_call.fn,
                status_name(st));
    if (claimed && valid == 1 && st != FMI_OK)
        finding("%s refused valid arguments: %s", g_call.fn, g_call.first_msg);
    if (claimed && valid == 0 && st == FMI_OK)
        finding("%s accepted invalid arguments: %s", g_call.fn, g_call.desc);
}
#else
/* The functions of FMI 3.0 that this FMU does not provide (event mode, configuration mode,
 * clocks, dependencies, Model Exchange on a Co-Simulation instance): fmi3Error, and the
 * instance as it was (not even the error state). */
static void op_unsupported(Slot *s, Reader *r, unsigned variant)
{
    enum { N_UNSUPPORTED = 27 };
    static const char *names[N_UNSUPPORTED] = {
        "fmi3EnterEventMode", "fmi3EnterStepMode", "fmi3EvaluateDiscreteStates",
        "fmi3UpdateDiscreteStates", "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode",
        "fmi3GetNumberOfVariableDependencies", "fmi3GetVariableDependencies",
        "fmi3GetIntervalDecimal", "fmi3GetIntervalFraction", "fmi3GetShiftDecimal",
        "fmi3GetShiftFraction", "fmi3SetIntervalDecimal", "fmi3SetIntervalFraction",
        "fmi3SetShiftDecimal", "fmi3SetShiftFraction", "fmi3ActivateModelPartition",
        "fmi3EnterContinuousTimeMode", "fmi3CompletedIntegratorStep", "fmi3SetTime",
        "fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives",
        "fmi3GetEventIndicators", "fmi3GetContinuousStates",
        "fmi3GetNominalsOfContinuousStates", "fmi3GetNumberOfEventIndicators",
        "fmi3GetNumberOfContinuousStates",
    };
    const unsigned which = u8(r) % N_UNSUPPORTED;
    const int null_args = variant & 1;  /* NULL output arguments instead of real ones */
    fmi3ValueReference vr[2] = {vr_operand(r), vr_operand(r)};
    const size_t n = u8(r) % 3;
    fmi3Boolean b[6] = {0};
    double d[4] = {0};
    fmi3UInt64 u[4] = {0};
    size_t sz[2] = {0};
    fmi3IntervalQualifier q[2];
    fmi3DependencyKind kinds[2];
    fmi3ValueReference deps[2];
    fmi3Instance c = s->c;
#define P(x) (null_args ? NULL : (x))
    begin(s, names[which], A_ALL, "n %zu%s", n, null_args ? ", NULL arguments" : "");
    FmiStatus st;
    switch (which) {
    case 0: st = fmi3EnterEventMode(c); break;
    case 1: st = fmi3EnterStepMode(c); break;
    case 2: st = fmi3EvaluateDiscreteStates(c); break;
    case 3: st = fmi3UpdateDiscreteStates(c, P(b), P(b + 1), P(b + 2), P(b + 3), P(b + 4),
                                          P(d)); break;
    case 4: st = fmi3EnterConfigurationMode(c); break;
    case 5: st = fmi3ExitConfigurationMode(c); break;
    case 6: st = fmi3GetNumberOfVariableDependencies(c, vr[0], P(sz)); break;
    case 7: st = fmi3GetVariableDependencies(c, vr[0], P(sz), P(deps), P(sz + 1), P(kinds), n);
        break;
    case 8: st = fmi3GetIntervalDecimal(c, vr, n, P(d), P(q)); break;
    case 9: st = fmi3GetIntervalFraction(c, vr, n, P(u), P(u + 2), P(q)); break;
    case 10: st = fmi3GetShiftDecimal(c, vr, n, P(d)); break;
    case 11: st = fmi3GetShiftFraction(c, vr, n, P(u), P(u + 2)); break;
    case 12: st = fmi3SetIntervalDecimal(c, vr, n, P(d)); break;
    case 13: st = fmi3SetIntervalFraction(c, vr, n, P(u), P(u + 2)); break;
    case 14: st = fmi3SetShiftDecimal(c, vr, n, P(d)); break;
    case 15: st = fmi3SetShiftFraction(c, vr, n, P(u), P(u + 2)); break;
    case 16: st = fmi3ActivateModelPartition(c, vr[0], 0.0); break;
    case 17: st = fmi3EnterContinuousTimeMode(c); break;
    case 18: st = fmi3CompletedIntegratorStep(c, fmi3True, P(b), P(b + 1)); break;
    case 19: st = fmi3SetTime(c, 1.0); break;
    case 20: st = fmi3SetContinuousStates(c, P(d), n); break;
    case 21: st = fmi3GetContinuousStateDerivatives(c, P(d), n); break;
    case 22: st = fmi3GetEventIndicators(c, P(d), n); break;
    case 23: st = fmi3GetContinuousStates(c, P(d), n); break;
    case 24: st = fmi3GetNominalsOfContinuousStates(c, P(d), n); break;
    case 25: st = fmi3GetNumberOfEventIndicators(c, P(sz)); break;
    default: st = fmi3GetNumberOfContinuousStates(c, P(sz)); break;
    }
#undef P
    end(st, SAME_STATE, SAME_STATE);
    if (!admitted())
        return;
    if (st != FMI_ERROR || g_call.inst->state != g_call.state_before)
        finding("%s, which this FMU does not provide, returned %s and left state 0x%x "
                "(was 0x%x)", g_call.fn, status_name(st), (unsigned)g_call.inst->state,
                g_call.state_before);
    check_unchanged("not provided");
}

/* The derivative calls: fmi3GetOutputDerivatives (claimed as modelDescription.xml says:
 * maxOutputDerivativeOrder), directional and adjoint derivatives (not provided). */
static void op_not_provided(Slot *s, Reader *r)
{
    const unsigned which = u8(r) % 4;
    FmiVR vr[2] = {vr_operand(r), vr_operand(r)};
    double in[2] = {1.0, 2.0}, out[2] = {0.0, 0.0};
    int32_t order[2] = {1, 1};
    FmiStatus st;
    unsigned allowed = A_OUTPUT_DERIVATIVES;
    if (which == 0) {
        begin(s, "fmi3GetDirectionalDerivative", allowed = A_ALL, "%s", "");
        st = fmi3GetDirectionalDerivative(s->c, vr, 1, vr + 1, 1, in, 1, out, 1);
    } else if (which == 1) {
        begin(s, "fmi3GetAdjointDerivative", allowed = A_ALL, "%s", "");
        st = fmi3GetAdjointDerivative(s->c, vr, 1, vr + 1, 1, in, 1, out, 1);
    } else {
        order[0] = (int32_t)(u8(r) % 4);
        order[1] = (int32_t)(u8(r) % 4);
        const size_t n_values = which == 3 ? 1 : 2;  /* 3: nValues != nValueReferences */
        begin(s, N_GetOutputDerivatives, allowed, "vr %u %u, orders %d %d%s", vr[0], vr[1],
              (int)order[0], (int)order[1], which == 3 ? ", nValues 1" : "");
        st = fmi3GetOutputDerivatives(s->c, vr, 2, order, out, n_values);
    }
    end(st, SAME_STATE, SAME_STATE);
    if (!admitted())
        return;
    if (which < 2) {
        if (st != FMI_ERROR || g_call.inst->state != g_call.state_before)
            finding("%s, a capability the FMU does not claim, returned %s", g_call.fn,
                    status_name(st));
        check_unchanged("not provided");
        return;
    }
    const int valid = which == 2 && real_of_causality(vr[0], CAUS_OUTPUT)
                      && real_of_causality(vr[1], CAUS_OUTPUT)
                      && order[0] >= 1 && order[0] <= MODEL_MAX_OUTPUT_DERIVATIVE_ORDER
                      && order[1] >= 1 && order[1] <= MODEL_MAX_OUTPUT_DERIVATIVE_ORDER;
    if (st == FMI_OK && !valid)  /* which outputs have derivatives is the model's */
        finding(N_GetOutputDerivatives " accepted invalid arguments: %s", g_call.desc);
    if (st == FMI_OK && !(isfinite(out[0]) && isfinite(out[1])))
        finding(N_GetOutputDerivatives " returned " N_OK " with %g, %g", out[0], out[1]);
    if (st != FMI_OK)
        check_unchanged("a refused call");
}
#endif


static void start(Slot *s)
{
    if (!s->c) {
        Reader none = {NULL, 0, 0};
        op_instantiate(s, &none, 0);
    }
    setup(s, 0, 0.0, 0.0, 0, 0.0);
    enter_init(s);
    exit_init(s);
}

/* Every Real input k (in value-reference order) set to 0.1 (k + 1). */
static void set_ref_inputs(Slot *s)
{
    FmiVR vr[MODEL_N_VR];
    double v[MODEL_N_VR];
    size_t n = 0;
    for (int k = 0; k < MODEL_N_VR; k++)
        if (MODEL_VARIABLES[k].name && MODEL_VARIABLES[k].type == TYPE_REAL
            && MODEL_VARIABLES[k].causality == CAUS_INPUT) {
            vr[n] = (FmiVR)k;
            v[n] = 0.1 * (double)(n + 1);
            n++;
        }
    set_values(s, TYPE_REAL, vr, v, n);
}

static void op_set_inputs(Slot *s, Reader *r)
{
    FmiVR vr[MODEL_N_VR];
    double v[MODEL_N_VR];
    size_t n = 0;
    for (int k = 0; k < MODEL_N_VR; k++)
        if (MODEL_VARIABLES[k].name && MODEL_VARIABLES[k].type == TYPE_REAL
            && MODEL_VARIABLES[k].causality == CAUS_INPUT) {
            vr[n] = (FmiVR)k;
            v[n++] = f64(r);
        }
    set_values(s, TYPE_REAL, vr, v, n);
}

static void op_platform(void)
{
#if FUZZ_FMI_VERSION == 2
    if (strcmp(fmi2GetTypesPlatform(), fmi2TypesPlatform) != 0
        || strcmp(fmi2GetVersion(), fmi2Version) != 0)
        finding(N_GetTypesPlatform "/" N_GetVersion ": %s %s", fmi2GetTypesPlatform(),
                fmi2GetVersion());
#else
    if (strcmp(fmi3GetVersion(), fmi3Version) != 0)
        finding(N_GetVersion ": %s", fmi3GetVersion());
#endif
}

#if FUZZ_FMI_VERSION == 3
/* --- FMI 3.0's intermediate update ------------------------------------------------------ */

/* 0: the callbacks act as their slot's program says; 1: they only check (the reference run
 * of a slot as if it had no callback); 2: they set the reference inputs at every call. */
static int g_callback_reference;

static int input_vrs(FmiVR vr[MODEL_N_VR])
{
    int n = 0;
    for (int k = 0; k < MODEL_N_VR; k++)
        if (MODEL_VARIABLES[k].name && MODEL_VARIABLES[k].type == TYPE_REAL
            && MODEL_VARIABLES[k].causality == CAUS_INPUT)
            vr[n++] = (FmiVR)k;
    return n;
}

/* A call of the master's inside the callback of slot s, at time t of the step from t0. */
static void callback_op(Slot *s, const CbOp *op, double t, double t0)
{
    Reader r = {op->bytes, op->n_bytes, 0};
    static const VariableType types[4] = {TYPE_REAL, TYPE_INTEGER, TYPE_BOOLEAN, TYPE_INT64};
    Instance *inst = inst_of(s);
    switch (op->op) {
    case CBOP_SET_INPUTS: {
        FmiVR vr[MODEL_N_VR];
        double v[MODEL_N_VR];
        const int n = input_vrs(vr);
        for (int k = 0; k < n; k++)
            v[k] = s->cb.a[k] + s->cb.b[k] * (t - t0);
        set_values(s, TYPE_REAL, vr, v, (size_t)n);
        break;
    }
    case CBOP_SET: op_set(s, &r, op->variant & 3, types[(op->variant >> 2) & 3]); break;
    case CBOP_GET: op_get(s, &r, op->variant & 3, types[(op->variant >> 2) & 3]); break;
    case CBOP_DO_STEP:
        do_step_args(s, inst->time, 1e-3, op->variant & 1, 0);
        break;
    case CBOP_TERMINATE: terminate(s); break;
    case CBOP_RESET: reset(s); break;
    case CBOP_FREE_INSTANCE:
        /* refused: the instance lives on, unchanged (end() checks the refusal) */
        begin(s, N_FreeInstance, A_ALL, "inside an intermediate update");
        fmi3FreeInstance(s->c);
        end(FMI_ERROR, SAME_STATE, SAME_STATE);
        break;
    case CBOP_GET_STATE: {
        FmiFMUState fs = NULL;
        begin(s, N_GetFMUstate, A_ALL, "inside an intermediate update");
        end(fmi3GetFMUState(s->c, &fs), SAME_STATE, SAME_STATE);
        if (fs)
            finding(N_GetFMUstate " inside an intermediate update gave a state");
        break;
    }
    case CBOP_SET_STATE: op_set_state(s, &r); break;
    case CBOP_SERIALIZE: {
        const int idx = (int)(u8(&r) % N_FMU_STATES);
        static uint8_t buf[BLOB_MAX];
        size_t size = 0;
        FmiFMUState fs = NULL;
        switch (op->variant % 4) {
        case 0:
            begin(s, N_SerializedFMUstateSize, A_ALL, "inside an intermediate update");
            end(fmi3SerializedFMUStateSize(s->c, g_fmu_state[idx], &size), SAME_STATE,
                SAME_STATE);
            break;
        case 1:
            begin(s, N_SerializeFMUstate, A_ALL, "inside an intermediate update");
            end(fmi3SerializeFMUState(s->c, g_fmu_state[idx], buf, g_state_size), SAME_STATE,
                SAME_STATE);
            break;
        case 2:
            begin(s, N_DeSerializeFMUstate, A_ALL, "inside an intermediate update");
            end(fmi3DeserializeFMUState(s->c, g_blob, g_blob_len, &fs), SAME_STATE,
                SAME_STATE);
            if (fs)
                finding(N_DeSerializeFMUstate " inside an intermediate update gave a state");
            break;
        default:
            begin(s, N_FreeFMUstate, A_ALL, "inside an intermediate update");
            end(fmi3FreeFMUState(s->c, &g_fmu_state[idx]), SAME_STATE, SAME_STATE);
            break;
        }
        break;
    }
    case CBOP_INIT:
        if (op->variant & 1)
            exit_init(s);
        else
            enter_init(s);
        break;
    case CBOP_OUTPUT_DERIVATIVES: op_not_provided(s, &r); break;
    case CBOP_UNSUPPORTED: op_unsupported(s, &r, op->variant); break;
    case CBOP_DEBUG_LOGGING: op_debug_logging(s, &r, op->variant); break;
    default: {  /* a step of the other instance, whose callbacks then only check */
        Slot *other = &g_slot[s == &g_slot[0] ? 1 : 0];
        const Instance *o = inst_of(other);
        if (o && o->state == ST_STEP_COMPLETE && g_step_depth < MAX_STEP_DEPTH)
            do_step(other, o->time, f64(&r), 1);
        break;
    }
    }
}

static void intermediate_update(fmi3InstanceEnvironment env, fmi3Float64 t,
                                fmi3Boolean set_requested, fmi3Boolean get_allowed,
                                fmi3Boolean step_finished, fmi3Boolean can_return_early,
                                fmi3Boolean *early_return_requested,
                                fmi3Float64 *early_return_time)
{
    Slot *s = env;
    StepContext *k = g_step_depth ? &g_steps[g_step_depth - 1] : NULL;
    if (!g_in_call || !k || k->slot != s || strcmp(g_call.fn, N_DoStep) != 0)
        finding("intermediateUpdate called outside the fmi3DoStep of its instance (in %s)",
                g_in_call ? g_call.fn : "no call");
    Instance *inst = inst_of(s);
    if (!k || !inst)
        return;
    if (!s->has_callback || !MODEL_CAN_INTERPOLATE_INPUTS)
        finding("intermediateUpdate called for an instance %s",
                s->has_callback ? "of a model without intermediate inputs" : "without one");
    if (!inst || inst->state != ST_INTERMEDIATE_UPDATE)
        finding("intermediateUpdate called with the instance in state 0x%x, not "
                "IntermediateUpdateMode", inst ? (unsigned)inst->state : 0u);
    if (!(t >= k->t && t <= k->t_end))
        finding("intermediateUpdate at t = %.17g, outside the step [%.17g, %.17g] being taken",
                t, k->t, k->t_end);
    /* what the FMU documents (docs/fmi3.md): inputs may be set, nothing else */
    if (set_requested != fmi3True || get_allowed != fmi3False || step_finished != fmi3False
        || can_return_early != fmi3False || !early_return_requested || !early_return_time)
        finding("intermediateUpdate with setRequested %d, getAllowed %d, stepFinished %d, "
                "canReturnEarly %d, earlyReturnRequested %p, earlyReturnTime %p",
                (int)set_requested, (int)get_allowed, (int)step_finished,
                (int)can_return_early, (void *)early_return_requested,
                (void *)early_return_time);
    const int call = k->calls++;
    if (g_trace)
        fprintf(stderr, "  intermediateUpdate(t %.17g)\n", t);
    const CbProgram *p = &s->cb;
    int act = 0;
    switch (g_callback_reference ? CB_NEVER : p->when) {
    case CB_FIRST: act = call == 0; break;
    case CB_EVERY: act = 1; break;
    case CB_NTH: act = call % (int)p->nth == 0; break;
    default: break;
    }
    if (g_step_depth > 1)  /* inside the step of another instance's callback */
        act = 0;
    if (act && k->actions++ >= MAX_CB_ACTIONS)
        act = 0;
    if (!act && g_callback_reference != 2)
        return;
    /* the master's calls, each a call of its own; then back to the fmi3DoStep under way */
    static Call saved[MAX_STEP_DEPTH];
    const int depth = g_step_depth - 1;
    saved[depth] = g_call;
    const unsigned mask_before = inst->log_enabled;
    if (g_callback_reference == 2) {
        set_ref_inputs(s);
    } else {
        char text[64];
        snprintf(text, sizeof text, "(intermediateUpdate at t %.17g)", t);
        trail_push(text);
        for (int i = 0; i < p->n_ops; i++)
            callback_op(s, &p->ops[i], t, k->t);
        if (p->early_return) {  /* to be ignored: canReturnEarly is false */
            *early_return_requested = fmi3True;
            *early_return_time = p->early_return == 1 ? t : k->t;
        }
    }
    g_call = saved[depth];
    g_in_call = 1;
    if (inst->state != ST_INTERMEDIATE_UPDATE)
        finding("after the master's calls in intermediateUpdate the instance is in state 0x%x",
                (unsigned)inst->state);
    /* the logging may have been switched inside: the step's messages follow the new mask */
    g_call.mask |= inst->log_enabled;
    g_call.mask_all &= inst->log_enabled & mask_before;
}

/* OP_CALLBACK: what the slot's intermediate-update callback does from now on. */
static void op_callback(Slot *s, Reader *r, unsigned variant)
{
    CbProgram *p = &s->cb;
    memset(p, 0, sizeof *p);
    const unsigned w = u8(r);
    p->when = w % 4;
    p->nth = 1 + (w >> 2) % 8;
    p->early_return = variant;  /* 1: at the time asked, 2, 3: at the step's start */
    FmiVR vr[MODEL_N_VR];
    const int n_inputs = input_vrs(vr);
    p->n_ops = (int)(u8(r) % (MAX_CBOPS + 1));
    char text[160];
    static const char *whens[] = {"never", "first call", "every call", "every n-th call"};
    int used = snprintf(text, sizeof text, "(intermediateUpdate program of slot %d: %s, n %u, "
                        "early return %u, ops", s == &g_slot[0] ? 0 : 1, whens[p->when], p->nth,
                        p->early_return);
    for (int i = 0; i < p->n_ops; i++) {
        CbOp *op = &p->ops[i];
        op->op = u8(r) % N_CBOPS;
        op->variant = u8(r);
        if (op->op == CBOP_SET_INPUTS) {
            for (int k = 0; k < n_inputs; k++) {
                p->a[k] = f64(r);
                p->b[k] = f64(r);
            }
        } else {
            op->n_bytes = u8(r) % (sizeof op->bytes + 1);
            for (size_t j = 0; j < op->n_bytes; j++)
                op->bytes[j] = (uint8_t)u8(r);
        }
        if (used < (int)sizeof text)
            used += snprintf(text + used, sizeof text - (size_t)used, " %u", op->op);
    }
    if (used < (int)sizeof text)
        snprintf(text + used, sizeof text - (size_t)used, ")");
    trail_push(text);
}
#endif

/* --- inputs -------------------------------------------------------------------------- */

static double g_reference[MODEL_N_VR];
static int g_have_reference;
#if FUZZ_FMI_VERSION == 3
/* the reference of an instance whose callback sets the inputs (the same values) at every
 * intermediate update */
static double g_reference_intermediate[MODEL_N_VR];
#endif

/* Reset, initialize with defaults and two 1 ms steps: the outputs must be those of a fresh
 * instance, whatever happened to this one before. FMI 3.0: `callbacks` is what the slot's
 * intermediate-update callback does meanwhile (g_callback_reference). */
static void reference_run(Slot *s, double out[MODEL_N_VR], int callbacks)
{
    g_fail_at = -1;
    const int saved_dosteps = g_dosteps;
    g_dosteps = 0;
    if (reset(s) != FMI_OK)
        return;
#if FUZZ_FMI_VERSION == 3
    g_callback_reference = callbacks;
#else
    (void)callbacks;
#endif
    setup(s, 0, 0.0, 0.0, 0, 0.0);
    if (enter_init(s) != FMI_OK)
        finding(N_EnterInitializationMode " failed after " N_Reset);
    FmiStatus st = exit_init(s);
    if (st != FMI_OK && st != FMI_WARNING)
        finding("default initialization failed after " N_Reset ": %s", g_call.first_msg);
    set_ref_inputs(s);
    for (int k = 0; k < 2; k++)
        if ((st = do_step(s, k * 1e-3, 1e-3, 1)) != FMI_OK)
            finding("a default 1 ms step after " N_Reset " returned %s: %s", status_name(st),
                    g_call.first_msg);
#if FUZZ_FMI_VERSION == 3
    g_callback_reference = 0;
#endif
    g_dosteps = saved_dosteps;
    memcpy(out, inst_of(s)->real, sizeof(double) * MODEL_N_VR);
}

static void compare_reference(const double out[MODEL_N_VR], const double ref[MODEL_N_VR],
                              const char *how)
{
    for (int vr = 0; vr < MODEL_N_VR; vr++)
        if (MODEL_VARIABLES[vr].name && MODEL_VARIABLES[vr].causality == CAUS_OUTPUT
            && MODEL_VARIABLES[vr].type == TYPE_REAL
            && memcmp(&out[vr], &ref[vr], sizeof(double)))
            finding("after " N_Reset " a default run%s gives %s = %.17g, a fresh instance "
                    "%.17g", how, MODEL_VARIABLES[vr].name, out[vr], ref[vr]);
}

static void finish(void)
{
    for (int i = 0; i < N_SLOTS; i++) {
        Slot *s = &g_slot[i];
        if (!s->c)
            continue;
        if (g_have_reference) {
            double out[MODEL_N_VR];
            reference_run(s, out, 1);
            compare_reference(out, g_reference, "");
#if FUZZ_FMI_VERSION == 3
            if (s->has_callback && MODEL_CAN_INTERPOLATE_INPUTS) {
                reference_run(s, out, 2);
                compare_reference(out, g_reference_intermediate,
                                  " with inputs set at every intermediate update");
            }
#endif
        }
        op_free(s);
    }
    for (int i = 0; i < N_FMU_STATES; i++)
        drop_fmu_state(i);
    g_fail_at = -1;
    if (g_live != 0)
        finding("%ld blocks the FMU allocated were not freed", g_live);
#if FUZZ_FMI_VERSION == 3
    if (g_blocks_overflow)
        finding("more than %d blocks of the FMU's alive at once", MAX_BLOCKS);
#endif
    g_blob_len = 0;
    g_dosteps = g_instantiations = 0;
}

static void run_api(Reader *r)
{
    for (int ops = 0; ops < MAX_OPS && r->i < r->n; ops++) {
        const unsigned b = u8(r);
        const unsigned op = (b & 31) % N_OPS, variant = b >> 6;
        Slot *s = &g_slot[(b >> 5) & 1];
        switch (op) {
        case OP_INSTANTIATE: op_instantiate(s, r, variant); break;
        case OP_FREE: op_free(s); break;
        case OP_DEBUG_LOGGING: op_debug_logging(s, r, variant); break;
        case OP_SETUP: op_setup(s, r); break;
        case OP_ENTER_INIT: enter_init(s); break;
        case OP_EXIT_INIT: exit_init(s); break;
        case OP_SET_REAL: op_set(s, r, variant, TYPE_REAL); break;
        case OP_GET_REAL: op_get(s, r, variant, TYPE_REAL); break;
        case OP_SET_BOOLEAN: op_set(s, r, variant, TYPE_BOOLEAN); break;
        case OP_GET_BOOLEAN: op_get(s, r, variant, TYPE_BOOLEAN); break;
        case OP_SET_INTEGER: op_set(s, r, variant, TYPE_INTEGER); break;
        case OP_GET_INTEGER: op_get(s, r, variant, TYPE_INTEGER); break;
        case OP_STRINGS: op_strings(s, r, variant); break;
        case OP_DO_STEP: op_do_step(s, r, variant); break;
        case OP_STEPS: op_steps(s, r); break;
        case OP_TERMINATE: terminate(s); break;
        case OP_RESET: reset(s); break;
        case OP_GET_STATE: op_get_state(s, r, variant); break;
        case OP_SET_STATE: op_set_state(s, r); break;
        case OP_FREE_STATE: op_free_state(s, r, variant); break;
        case OP_SERIALIZE: op_serialize(s, r, variant); break;
        case OP_MUTATE_BLOB: op_mutate_blob(r); break;
        case OP_DESERIALIZE: op_deserialize(s, r, variant); break;
#if FUZZ_FMI_VERSION == 2
        case OP_STATUS: op_status(s, r, variant); break;
#else
        case OP_UNSUPPORTED: op_unsupported(s, r, variant); break;
        case OP_SET_INT64: op_set(s, r, variant, TYPE_INT64); break;
        case OP_GET_INT64: op_get(s, r, variant, TYPE_INT64); break;
        case OP_CALLBACK: op_callback(s, r, variant); break;
#endif
        case OP_NOT_PROVIDED: op_not_provided(s, r); break;
        case OP_START: start(s); break;
        case OP_FAIL_ALLOC: {
            const unsigned k = u8(r);
            g_fail_at = k ? g_alloc_calls + 1 + k % 4 : -1;
            break;
        }
        case OP_SET_INPUTS: op_set_inputs(s, r); break;
        case OP_PLATFORM: op_platform(); break;
        default: break;
        }
    }
}

/* Blob mode flags: bits 0-2 the state of the instance that takes the blob (instantiated,
 * initializationMode, stepComplete, stepComplete after 3 steps with inputs, terminated,
 * stepFailed, error, instantiated with loggingOn), bit 3 restore into a second, fresh
 * instance, bit 4 rewrite the checksum, bit 5 deserialize into an existing state object. */
static void drive(Slot *s, unsigned which)
{
    const uint8_t args[] = {0, which == 7 ? 0x08 : 0x00};  /* loggingOn for 7 */
    Reader r = {args, sizeof args, 0};
    op_instantiate(s, &r, 0);
    if (!s->c)
        finding("a default instantiation failed");
    if (which == 0 || which == 7)
        return;
    if (which == 6) {  /* PIGA: H = -1; BaseMotion: profile = 99 */
        FmiVR vr = R("H");
        double v = -1.0;
        int bad_profile = 99;
        setup(s, 0, 0, 0, 0, 0);
        if (vr)
            set_values(s, TYPE_REAL, &vr, &v, 1);
        else if ((vr = vr_named("profile", TYPE_INTEGER)))
            set_values(s, TYPE_INTEGER, &vr, &bad_profile, 1);
        enter_init(s);
        if (exit_init(s) != FMI_ERROR)
            finding("an invalid parameter was accepted");
        return;
    }
    setup(s, 1, 1e-8, 0.0, 0, 0.0);
    enter_init(s);
    if (which == 1)
        return;
    exit_init(s);
    if (which == 3 || which == 4) {
        set_ref_inputs(s);
        for (int k = 0; k < 3; k++)
            do_step(s, inst_of(s)->time, 1e-3, 1);
    }
    if (which == 4)
        terminate(s);
    if (which == 5) {
        /* inputs at the edge of their ranges and a step of 1000 s: CVODE runs out of steps */
        FmiVR vr[4] = {R("a_x0"), R("omega_x0"), R("omega_y0"), R("omega_z0")};
        double v[4] = {1000.0, 20.0, 20.0, 20.0};
        set_values(s, TYPE_REAL, vr, v, 4);
        do_step(s, 0.0, 1000.0, 1);
    }
}

static void run_blob(Reader *r)
{
    const unsigned flags = u8(r);
    size_t n = r->n - r->i;
    if (n > BLOB_MAX)
        n = BLOB_MAX;
    memcpy(g_blob, r->p + r->i, n);
    g_blob_len = n;
    if ((flags & 0x10) && g_forge)
        forge_checksum(g_blob, n);
    Slot *a = &g_slot[0];
    drive(a, flags & 7);
    Slot *target = a;
    if (flags & 0x08) {
        Reader none = {NULL, 0, 0};
        target = &g_slot[1];
        op_instantiate(target, &none, 0);
    }
    int reuse = 0;
    if (flags & 0x20) {
        begin(target, N_GetFMUstate, A_ALL, "state 0 (to be overwritten)");
        end(FMI_GetFMUState(target->c, &g_fmu_state[0]), SAME_STATE, SAME_STATE);
        reuse = g_fmu_state[0] != NULL;
    }
    if (deserialize(target, 0, reuse, g_blob, g_blob_len) != FMI_OK)
        return;
    Reader zero = {(const uint8_t *)"\0", 1, 0};
    op_set_state(target, &zero);
    Instance *inst = inst_of(target);
    if (!inst)
        return;
    /* use the restored instance */
    FmiVR all[MODEL_N_VR];
    double values[MODEL_N_VR];
    size_t k = 0;
    for (int vr = 0; vr < MODEL_N_VR; vr++)
        if (MODEL_VARIABLES[vr].name && MODEL_VARIABLES[vr].type == TYPE_REAL)
            all[k++] = (FmiVR)vr;
    get_values(target, TYPE_REAL, all, values, k);
    switch (inst->state) {
    case ST_INSTANTIATED:
        setup(target, 0, 0, 0, 0, 0);
        enter_init(target);
        /* fall through */
    case ST_INITIALIZATION_MODE:
        exit_init(target);
        break;
    default:
        break;
    }
    for (int i = 0; i < 3 && inst->state == ST_STEP_COMPLETE; i++)
        do_step(target, inst->time, 1e-3, 1);
#if FUZZ_FMI_VERSION == 2
    if (inst->state & (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED))
        last_successful_time(target);
#endif
}

static void run_input(const uint8_t *data, size_t size)
{
    if (size == 0)
        return;
    Reader r = {data, size, 1};
    g_trail_n = 0;
    if (data[0] & 1)
        run_blob(&r);
    else
        run_api(&r);
    finish();
}

/* --- seed corpus --------------------------------------------------------------------- */

typedef struct {
    uint8_t b[BLOB_MAX + 64];
    size_t n;
} Seed;

static void e8(Seed *s, unsigned v) { s->b[s->n++] = (uint8_t)v; }
static void eop(Seed *s, int op, int slot, unsigned variant)
{
    e8(s, (unsigned)op | (unsigned)slot << 5 | variant << 6);
}
static void esp(Seed *s, int i) { e8(s, (unsigned)i); }  /* SPECIAL[i] */
static void eraw(Seed *s, double d)
{
    uint64_t bits;
    memcpy(&bits, &d, 8);
    e8(s, 128);
    for (int k = 0; k < 8; k++)
        e8(s, (unsigned)(bits >> (8 * k)) & 0xFF);
}
static void esci(Seed *s, int m, int e)  /* m 10^e */
{
    e8(s, 16);
    e8(s, (unsigned)(uint8_t)(int8_t)m);
    e8(s, (unsigned)(e + 64));
}
static void einst(Seed *s, int slot, unsigned a, unsigned b)
{
    eop(s, OP_INSTANTIATE, slot, 0);
    e8(s, a);
    e8(s, b);
}
static void estart(Seed *s, int slot) { eop(s, OP_START, slot, 0); }
static void esteps(Seed *s, int slot, unsigned k, double h)
{
    eop(s, OP_STEPS, slot, 0);
    e8(s, k - 1);
    eraw(s, h);
}
static void eset1(Seed *s, int slot, unsigned vr, double v)
{
    eop(s, OP_SET_REAL, slot, 0);
    e8(s, 1);
    e8(s, vr);
    eraw(s, v);
}
static void egetouts(Seed *s, int slot)
{
    eop(s, OP_GET_REAL, slot, 0);
    e8(s, 4);
    e8(s, R("alpha"));
    e8(s, R("beta"));
    e8(s, R("M_D"));
    e8(s, R("V_ind"));
}
static void einputs(Seed *s, int slot, const double v[9])
{
    eop(s, OP_SET_INPUTS, slot, 0);
    for (int i = 0; i < 9; i++)
        eraw(s, v[i]);
}

#if FUZZ_FMI_VERSION == 3
/* OP_CALLBACK and the master's calls it holds (op_callback) */
static void ecallback(Seed *s, int slot, unsigned when, unsigned nth, unsigned early,
                      unsigned n_ops)
{
    eop(s, OP_CALLBACK, slot, early);
    e8(s, when | (nth - 1) << 2);
    e8(s, n_ops);
}
static void ecbop(Seed *s, unsigned op, unsigned variant, const uint8_t *bytes, size_t n)
{
    e8(s, op);
    e8(s, variant);
    e8(s, (unsigned)n);
    for (size_t i = 0; i < n; i++)
        e8(s, bytes[i]);
}
/* CBOP_SET_INPUTS: input k at t is a[k] + b[k] (t - step start) */
static void ecbinputs(Seed *s, const double a[9], const double b[9])
{
    FmiVR vr[MODEL_N_VR];
    const int n = input_vrs(vr);
    e8(s, CBOP_SET_INPUTS);
    e8(s, 0);
    for (int k = 0; k < n; k++) {
        eraw(s, a[k % 9]);
        eraw(s, b[k % 9]);
    }
}
#endif

static void write_seed(const char *dir, const char *name, const Seed *s)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(s->b, 1, s->n, f) != s->n || fclose(f) != 0) {
        fprintf(stderr, "cannot write %s: %s\n", path, strerror(errno));
        exit(1);
    }
}

static void generate(const char *dir)
{
    mkdir(dir, 0777);
    Seed s;
    const double motion[9] = {9.81, 0.5, -0.3, 0.2, 0.1, -0.4, 0.05, 0.0, 0.02};
#define SEED(name, ...)                                                                     \
    do {                                                                                    \
        s.n = 0;                                                                            \
        e8(&s, 0);                                                                          \
        __VA_ARGS__;                                                                        \
        write_seed(dir, name, &s);                                                          \
    } while (0)
    SEED("api-basic-run", {
        estart(&s, 0); einputs(&s, 0, motion); esteps(&s, 0, 8, 1e-3); egetouts(&s, 0);
        eop(&s, OP_TERMINATE, 0, 0); eop(&s, OP_FREE, 0, 0);
    });
    SEED("api-variable-steps", {
        estart(&s, 0); eset1(&s, 0, R("a_x0"), 9.81);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); eraw(&s, 4e-3);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); eraw(&s, 6e-3);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); eraw(&s, 0.25);
        eop(&s, OP_STATUS, 0, 0); e8(&s, 1); e8(&s, 3);
    });
    SEED("api-stop-time", {
        einst(&s, 0, 0, 0);
        eop(&s, OP_SETUP, 0, 0); e8(&s, 3); eraw(&s, 1e-6); esp(&s, 0); eraw(&s, 0.01);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
        esteps(&s, 0, 5, 2e-3);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); eraw(&s, 1e-3);   /* past the stop time */
        eop(&s, OP_TERMINATE, 0, 0);
    });
    SEED("api-clock-rounding", {
        estart(&s, 0);
        for (int k = 0; k < 4; k++) {
            eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0xC0); e8(&s, (unsigned)(k * 3 - 4) & 0xFF);
            eraw(&s, 1e-4);
        }
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0xC0); e8(&s, 100); eraw(&s, 1e-4);
    });
    SEED("api-bad-step-args", {
        estart(&s, 0);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0xE0); esp(&s, 5); esp(&s, 3);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 0);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 2);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 6);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0xE0); esp(&s, 13); esp(&s, 3);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); eraw(&s, 1e-300);
    });
    SEED("api-nonfinite-inputs", {
        estart(&s, 0);
        const double bad[9] = {NAN, 1.0, 2.0, INFINITY, 0, 0, -INFINITY, 0, 0};
        einputs(&s, 0, bad);
        eset1(&s, 0, R("omega_y0"), NAN); esteps(&s, 0, 2, 1e-2); egetouts(&s, 0);
    });
    SEED("api-huge-inputs", {
        estart(&s, 0);
        const double huge[9] = {1e30, -1e30, 1e10, 1e6, 1e6, -1e6, 1e8, 0, 1e30};
        einputs(&s, 0, huge); esteps(&s, 0, 3, 1e-3);
        eop(&s, OP_STATUS, 0, 0); e8(&s, 1); e8(&s, 3);
        eop(&s, OP_RESET, 0, 0); estart(&s, 0); esteps(&s, 0, 1, 1e-3);
    });
    SEED("api-step-failure", {
        estart(&s, 0);
        eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
        eop(&s, OP_SET_REAL, 0, 0); e8(&s, 2); e8(&s, R("omega_y0")); esp(&s, 13);
        e8(&s, R("omega_z0")); esp(&s, 13);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 1);
        eop(&s, OP_STATUS, 0, 0); e8(&s, 1); e8(&s, 3);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 3);
        eop(&s, OP_SET_STATE, 0, 0); e8(&s, 0);
        esteps(&s, 0, 2, 1e-3); eop(&s, OP_TERMINATE, 0, 0);
    });
    SEED("api-bad-parameters", {
        einst(&s, 0, 0, 0);
        eset1(&s, 0, R("H"), -6e-4);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
        egetouts(&s, 0); eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 3);
        eop(&s, OP_RESET, 0, 0);
        eset1(&s, 0, R("I_Y2"), 0.0); eset1(&s, 0, R("servo_tau"), 1e-300);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
    });
    SEED("api-extreme-parameters", {
        einst(&s, 0, 0, 0);
        eset1(&s, 0, R("m"), 1e-150); eset1(&s, 0, R("l"), 1e-150); eset1(&s, 0, R("H"), 1e-3);
        eop(&s, OP_ENTER_INIT, 0, 0); egetouts(&s, 0); eop(&s, OP_EXIT_INIT, 0, 0);
        esteps(&s, 0, 2, 1e-3);
    });
    SEED("api-start-state", {
        einst(&s, 0, 0, 0);
        eset1(&s, 0, R("alpha_start"), 1.0); eset1(&s, 0, R("beta_start"), 0.01);
        eset1(&s, 0, R("alpha_dot_start"), 2.0); eset1(&s, 0, R("beta_dot_start"), -0.5);
        eop(&s, OP_ENTER_INIT, 0, 0); egetouts(&s, 0); eop(&s, OP_EXIT_INIT, 0, 0);
        esteps(&s, 0, 4, 1e-3); egetouts(&s, 0);
    });
    SEED("api-servo-off", {
        einst(&s, 0, 0, 0);
        eop(&s, OP_SET_BOOLEAN, 0, 0); e8(&s, 1); e8(&s, vr_named("servo_on", TYPE_BOOLEAN)); e8(&s, 0);
        eop(&s, OP_GET_BOOLEAN, 0, 0); e8(&s, 1); e8(&s, vr_named("servo_on", TYPE_BOOLEAN));
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
        eset1(&s, 0, R("a_x0"), 9.81); esteps(&s, 0, 3, 1e-2);
        eop(&s, OP_SET_BOOLEAN, 0, 0); e8(&s, 1); e8(&s, vr_named("servo_on", TYPE_BOOLEAN)); e8(&s, 1);
    });
    SEED("api-unstable-servo", {
        einst(&s, 0, 0, 0);
        eset1(&s, 0, R("servo_kp"), -300.0); eset1(&s, 0, R("c_Y2"), 0.0);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0); esteps(&s, 0, 3, 1e-2);
    });
    SEED("api-integers", {
        einst(&s, 0, 0, 0);
        const unsigned cpr = vr_named("counts_per_rev", TYPE_INTEGER);
        const unsigned pulses = vr_named("pulses", TYPE_INTEGER);
        eop(&s, OP_GET_INTEGER, 0, 0); e8(&s, 2); e8(&s, cpr); e8(&s, pulses);
        eop(&s, OP_SET_INTEGER, 0, 0); e8(&s, 1); e8(&s, cpr); e8(&s, 250);
        eop(&s, OP_SET_INTEGER, 0, 0); e8(&s, 1); e8(&s, cpr); e8(&s, 254);
        estart(&s, 0); esteps(&s, 0, 2, 1e-3);
        eop(&s, OP_GET_INTEGER, 0, 0); e8(&s, 1); e8(&s, pulses);
        eop(&s, OP_STRINGS, 0, 1); e8(&s, 1); e8(&s, 1);
        eop(&s, OP_STRINGS, 0, 0); e8(&s, 0);
    });
    SEED("api-value-references", {
        estart(&s, 0);
        eop(&s, OP_GET_REAL, 0, 0); e8(&s, 3); e8(&s, 0); e8(&s, 0xF0);
        e8(&s, 0x0F); e8(&s, 0x27); e8(&s, 0); e8(&s, 0); e8(&s, R("alpha"));
        eop(&s, OP_GET_REAL, 0, 1); e8(&s, 1); e8(&s, R("alpha"));
        eop(&s, OP_SET_REAL, 0, 2); e8(&s, 1); e8(&s, R("a_x0")); esp(&s, 4);
        eset1(&s, 0, R("alpha"), 1.0); eset1(&s, 0, R("H"), 1e-3);
        eop(&s, OP_GET_BOOLEAN, 0, 0); e8(&s, 1); e8(&s, R("alpha"));
        eop(&s, OP_SET_REAL, 0, 0); e8(&s, 2); e8(&s, R("a_x0")); esp(&s, 5);
        e8(&s, MODEL_N_VR + 2); esp(&s, 1);
    });
    SEED("api-wrong-states", {
        einst(&s, 0, 0, 0);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 3);
        eop(&s, OP_EXIT_INIT, 0, 0); eop(&s, OP_TERMINATE, 0, 0);
        eop(&s, OP_GET_REAL, 0, 0); e8(&s, 1); e8(&s, R("alpha"));
        eop(&s, OP_STATUS, 0, 0); e8(&s, 1); e8(&s, 3);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_SETUP, 0, 0); e8(&s, 0); esp(&s, 0);
        esp(&s, 0); esp(&s, 0);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
        eop(&s, OP_EXIT_INIT, 0, 0); eop(&s, OP_TERMINATE, 0, 0);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 3);
        eset1(&s, 0, R("a_x0"), 1.0); eop(&s, OP_TERMINATE, 0, 0);
        eop(&s, OP_NOT_PROVIDED, 0, 0); e8(&s, 3); e8(&s, 1); e8(&s, 37);
    });
    SEED("api-null-instance", {
        eop(&s, OP_SETUP, 1, 0); e8(&s, 0); esp(&s, 0); esp(&s, 0); esp(&s, 0);
        eop(&s, OP_DO_STEP, 1, 0); e8(&s, 0); esp(&s, 3);
        eop(&s, OP_GET_REAL, 1, 0); e8(&s, 1); e8(&s, R("alpha"));
        eop(&s, OP_GET_STATE, 1, 0); e8(&s, 0);
        eop(&s, OP_STATUS, 1, 0); e8(&s, 0); e8(&s, 1);
        eop(&s, OP_DEBUG_LOGGING, 1, 0); e8(&s, 1); e8(&s, 0);
        eop(&s, OP_FREE, 1, 0); eop(&s, OP_RESET, 1, 0); eop(&s, OP_PLATFORM, 1, 0);
    });
    SEED("api-instantiate-args", {
        einst(&s, 0, 0x02, 0);          /* empty name */
        einst(&s, 0, 0x03, 0);          /* NULL name */
        einst(&s, 0, 0x08, 0);          /* Model Exchange */
        einst(&s, 0, 0x0C, 0);          /* fmuType 7 */
        einst(&s, 0, 0x40, 0);          /* GUID one character off */
        einst(&s, 0, 0x50, 0);          /* GUID NULL */
        einst(&s, 0, 0x70, 0);          /* GUID truncated */
        einst(&s, 0, 0x00, 1);          /* no logger */
    });
    SEED("api-instantiate-callbacks", {
        einst(&s, 0, 0x00, 2);          /* no allocateMemory */
        einst(&s, 0, 0x00, 3);          /* no freeMemory */
        einst(&s, 0, 0x00, 7);          /* functions NULL */
        einst(&s, 1, 0x01, 0x18);       /* fuzz name with %, loggingOn, visible */
        e8(&s, 6); e8(&s, 'p'); e8(&s, '%'); e8(&s, 's'); e8(&s, '%'); e8(&s, 'n'); e8(&s, 'x');
        estart(&s, 1); esteps(&s, 1, 1, 1e-3);
    });
    SEED("api-out-of-memory", {
        eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4); einst(&s, 0, 0, 0);  /* first allocation */
        eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 1); einst(&s, 0, 0, 0);  /* the name */
        estart(&s, 0);
        eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4); eop(&s, OP_GET_STATE, 0, 0); e8(&s, 1);
        eop(&s, OP_GET_STATE, 0, 0); e8(&s, 1);
        eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 1); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4); eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 2);
        e8(&s, 0); e8(&s, 0);
    });
    SEED("api-logging", {
        einst(&s, 0, 0, 0x08);
        eop(&s, OP_DEBUG_LOGGING, 0, 0); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_DEBUG_LOGGING, 0, 0); e8(&s, 1); e8(&s, 1); e8(&s, 4);
        eop(&s, OP_DEBUG_LOGGING, 0, 0); e8(&s, 0); e8(&s, 3); e8(&s, 0); e8(&s, 1); e8(&s, 2);
        eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 3);   /* refused, silently */
        eop(&s, OP_DEBUG_LOGGING, 0, 0); e8(&s, 1); e8(&s, 2); e8(&s, 3); e8(&s, 5);
        eop(&s, OP_DEBUG_LOGGING, 0, 1); e8(&s, 1); e8(&s, 1); e8(&s, 0);
        eop(&s, OP_DEBUG_LOGGING, 0, 0); e8(&s, 1); e8(&s, 1); e8(&s, 7);
        eop(&s, OP_DEBUG_LOGGING, 0, 0); e8(&s, 1); e8(&s, 0);
        estart(&s, 0); esteps(&s, 0, 2, 1e-3);
    });
    SEED("api-fmu-state-round-trip", {
        estart(&s, 0); einputs(&s, 0, motion); esteps(&s, 0, 3, 1e-3);
        eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
        eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 0); e8(&s, 0); e8(&s, 0);
        esteps(&s, 0, 3, 1e-3);
        eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 1); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_SET_STATE, 0, 0); e8(&s, 1);
        esteps(&s, 0, 3, 1e-3);
        eop(&s, OP_GET_STATE, 0, 2); e8(&s, 0);   /* reuse */
        eop(&s, OP_FREE_STATE, 0, 0); e8(&s, 0); eop(&s, OP_FREE_STATE, 0, 1); e8(&s, 0);
    });
    /* input derivatives at and past the edges (issue 21): omega_x0 from 19 rad/s at 1e4
     * rad/s^2 reaches 20 in 1e-4 s (accepted) and 29 in 1e-3 s (the step refused); slopes
     * of 1e5 (accepted), just past it and 1e12 (refused at the call) */
    SEED("api-derivative-edges", {
        estart(&s, 0); eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
        eset1(&s, 0, R("omega_x0"), 19.0);
        const unsigned edges[] = {0x80 | 4, 0x80 | 4, 0x80 | 9, 0x80 | 0, 0x80 | 2, 0xC0 | 0};
        const double steps[] = {1e-4, 1e-3, 1e-4, 1e-4, 1e-4, 1e-4};
        for (int k = 0; k < 6; k++) {
            eop(&s, OP_NOT_PROVIDED, 0, 0); e8(&s, 1);
            e8(&s, R("omega_x0")); e8(&s, R("a_x0")); e8(&s, 1); e8(&s, 1);
            esp(&s, 0); e8(&s, edges[k]);
            eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); eraw(&s, steps[k]);
            if (k == 1) {
                eop(&s, OP_SET_STATE, 0, 0); e8(&s, 0);
            }
        }
        egetouts(&s, 0);
    });
    /* long runs: start times of 1e9 and 1e12 s */
    SEED("api-large-start-times", {
        for (int e = 9; e <= 12; e += 3) {
            einst(&s, 0, 0, 0);
            eop(&s, OP_SETUP, 0, 0); e8(&s, 4); esp(&s, 0); e8(&s, 127); e8(&s, (unsigned)e);
            esp(&s, 0);
            eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
            einputs(&s, 0, motion); esteps(&s, 0, 4, 1e-3); egetouts(&s, 0);
            eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
            eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 0); e8(&s, 0); e8(&s, 0);
            eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 1); e8(&s, 0); e8(&s, 0);
            eop(&s, OP_SET_STATE, 0, 0); e8(&s, 1); esteps(&s, 0, 2, 1e-3);
            eop(&s, OP_FREE, 0, 0);
        }
    });
    SEED("api-fmu-state-bad-buffers", {
        estart(&s, 0); eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
        eop(&s, OP_SERIALIZE, 0, 1); e8(&s, 0); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 0); e8(&s, 1); e8(&s, 0);
        eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 0); e8(&s, 3); e8(&s, 0);
        eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 0); e8(&s, 2); e8(&s, 40);
        eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 2); e8(&s, 0); e8(&s, 0);   /* NULL state */
        eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 1); e8(&s, 1); e8(&s, 0);
        eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 1); e8(&s, 2); e8(&s, 8);
        eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 1); e8(&s, 3); e8(&s, 0);
        eop(&s, OP_SET_STATE, 0, 0); e8(&s, 3);
        eop(&s, OP_GET_STATE, 0, 1); e8(&s, 0);   /* NULL argument */
    });
    SEED("api-blob-mutations", {
        estart(&s, 0); esteps(&s, 0, 2, 1e-3);
        eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
        eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 0); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_MUTATE_BLOB, 0, 0); e8(&s, 0); e8(&s, 30); e8(&s, 0); e8(&s, 1);
        eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 1); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_MUTATE_BLOB, 0, 0); e8(&s, 5); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_DESERIALIZE, 0, 1); e8(&s, 0); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_SET_STATE, 0, 0); e8(&s, 0); esteps(&s, 0, 2, 1e-3);
        eop(&s, OP_MUTATE_BLOB, 0, 0); e8(&s, 1); e8(&s, 48); e8(&s, 0); esp(&s, 5);
        eop(&s, OP_MUTATE_BLOB, 0, 0); e8(&s, 5); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 2); e8(&s, 0); e8(&s, 0);
        eop(&s, OP_MUTATE_BLOB, 0, 0); e8(&s, 3); e8(&s, 20); e8(&s, 0);
        eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 3); e8(&s, 0); e8(&s, 0);
    });
    SEED("api-two-instances", {
        estart(&s, 0); estart(&s, 1); einputs(&s, 0, motion);
        esteps(&s, 0, 2, 1e-3); esteps(&s, 1, 2, 1e-3);
        eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
        eop(&s, OP_SET_STATE, 1, 0); e8(&s, 0);       /* another instance's state */
        esteps(&s, 1, 2, 1e-3); eop(&s, OP_FREE, 0, 0);
        eop(&s, OP_SET_STATE, 1, 0); e8(&s, 0); eop(&s, OP_FREE_STATE, 1, 0); e8(&s, 0);
    });
    SEED("api-error-recovery", {
        einst(&s, 0, 0, 0); eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
        eset1(&s, 0, R("H"), -1.0); eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
        egetouts(&s, 0); eop(&s, OP_GET_STATE, 0, 0); e8(&s, 1);
        eop(&s, OP_SET_STATE, 0, 0); e8(&s, 0);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0); esteps(&s, 0, 1, 1e-3);
        eop(&s, OP_SET_STATE, 0, 0); e8(&s, 1); eop(&s, OP_RESET, 0, 0);
    });
    SEED("api-reset-rerun", {
        estart(&s, 0); einputs(&s, 0, motion); esteps(&s, 0, 4, 1e-3);
        eop(&s, OP_TERMINATE, 0, 0); eop(&s, OP_RESET, 0, 0);
        eop(&s, OP_SETUP, 0, 0); e8(&s, 1); esci(&s, 1, -10); esci(&s, 5, 0); esp(&s, 0);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0); esteps(&s, 0, 4, 1e-3);
    });
    SEED("api-status-queries", {
        estart(&s, 0); esteps(&s, 0, 1, 1e-3);
        for (unsigned w = 0; w < 5; w++)
            for (unsigned k = 0; k < 6; k += 2) {
                eop(&s, OP_STATUS, 0, 0); e8(&s, w); e8(&s, k);
            }
        eop(&s, OP_STATUS, 0, 1); e8(&s, 1); e8(&s, 3);
        for (unsigned w = 0; w < 4; w++) {
            eop(&s, OP_NOT_PROVIDED, 0, 0); e8(&s, w); e8(&s, R("alpha")); e8(&s, R("a_x0"));
        }
        eop(&s, OP_PLATFORM, 0, 0);
    });
    SEED("api-tolerances", {
        einst(&s, 0, 0, 0);
        eop(&s, OP_SETUP, 0, 0); e8(&s, 1); esci(&s, 1, -20); esp(&s, 0); esp(&s, 0);
        eop(&s, OP_SETUP, 0, 0); e8(&s, 1); esp(&s, 2); esp(&s, 0); esp(&s, 0);
        eop(&s, OP_SETUP, 0, 0); e8(&s, 3); esp(&s, 5); esp(&s, 1); esp(&s, 0);
        eop(&s, OP_SETUP, 0, 0); e8(&s, 1); esci(&s, 1, -14); esp(&s, 8); esp(&s, 0);
        eop(&s, OP_SETUP, 0, 0); e8(&s, 1); esci(&s, 1, -1); esp(&s, 0); esp(&s, 0);
        eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0); esteps(&s, 0, 2, 0.1);
    });
#if FUZZ_FMI_VERSION == 3
    {
        const double slope[9] = {0.5, -1.0, 2.0, 0.1, -0.2, 0.3, 1.0, 0.0, -1.0};
        const double none[9] = {0};
        const uint8_t alpha = (uint8_t)R("alpha"), beta = (uint8_t)R("beta");
        const uint8_t a_x0 = (uint8_t)R("a_x0"), H = (uint8_t)R("H");
        const uint8_t solver = (uint8_t)vr_named("solver", TYPE_INT64);
        SEED("fmi3-intermediate-every-call", {
            estart(&s, 0); einputs(&s, 0, motion);
            ecallback(&s, 0, CB_EVERY, 1, 0, 1); ecbinputs(&s, motion, slope);
            esteps(&s, 0, 4, 1e-3); egetouts(&s, 0);
            eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); eraw(&s, 0.05);
        });
        SEED("fmi3-intermediate-first-call", {
            estart(&s, 0); einputs(&s, 0, motion);
            ecallback(&s, 0, CB_FIRST, 1, 0, 1); ecbinputs(&s, motion, none);
            esteps(&s, 0, 4, 1e-3);
            ecallback(&s, 0, CB_NTH, 3, 0, 1); ecbinputs(&s, motion, slope);
            esteps(&s, 0, 4, 1e-2); egetouts(&s, 0);
        });
        SEED("fmi3-intermediate-servo-off", {
            einst(&s, 0, 0, 0);
            eop(&s, OP_SET_BOOLEAN, 0, 0); e8(&s, 1); e8(&s, vr_named("servo_on", TYPE_BOOLEAN)); e8(&s, 0);
            eop(&s, OP_ENTER_INIT, 0, 0); eop(&s, OP_EXIT_INIT, 0, 0);
            ecallback(&s, 0, CB_EVERY, 1, 0, 1); ecbinputs(&s, motion, slope);
            esteps(&s, 0, 3, 1e-2);
        });
        SEED("fmi3-intermediate-set-get", {
            estart(&s, 0);
            const uint8_t set_input[] = {1, a_x0, 4};       /* a_x0 = 9.81: accepted */
            const uint8_t set_param[] = {1, H, 3};          /* H: refused there */
            const uint8_t set_nan[] = {1, a_x0, 5};         /* NaN: discarded */
            const uint8_t get[] = {3, alpha, beta, a_x0};
            ecallback(&s, 0, CB_EVERY, 1, 0, 4);
            ecbop(&s, CBOP_SET, 0, set_input, sizeof set_input);
            ecbop(&s, CBOP_SET, 0, set_param, sizeof set_param);
            ecbop(&s, CBOP_SET, 0, set_nan, sizeof set_nan);
            ecbop(&s, CBOP_GET, 0, get, sizeof get);
            esteps(&s, 0, 2, 1e-3);
            const uint8_t set_int[] = {1, (uint8_t)vr_named("counts_per_rev", TYPE_INTEGER), 100};
            const uint8_t set_bool[] = {1, (uint8_t)vr_named("servo_on", TYPE_BOOLEAN), 1};
            const uint8_t set_long[] = {1, solver, 65};
            ecallback(&s, 0, CB_FIRST, 1, 0, 4);
            ecbop(&s, CBOP_SET, 1 << 2, set_int, sizeof set_int);
            ecbop(&s, CBOP_SET, 2 << 2, set_bool, sizeof set_bool);
            ecbop(&s, CBOP_SET, 3 << 2, set_long, sizeof set_long);
            ecbop(&s, CBOP_GET, 3 << 2, set_long, 2);
            esteps(&s, 0, 2, 1e-3);
        });
        SEED("fmi3-intermediate-refused", {
            estart(&s, 0); eop(&s, OP_GET_STATE, 0, 0); e8(&s, 0);
            eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 0); e8(&s, 0); e8(&s, 0);
            ecallback(&s, 0, CB_FIRST, 1, 0, 4);
            ecbop(&s, CBOP_DO_STEP, 0, NULL, 0); ecbop(&s, CBOP_TERMINATE, 0, NULL, 0);
            ecbop(&s, CBOP_RESET, 0, NULL, 0); ecbop(&s, CBOP_FREE_INSTANCE, 0, NULL, 0);
            esteps(&s, 0, 2, 1e-3);
            const uint8_t zero[] = {0};
            ecallback(&s, 0, CB_NTH, 2, 0, 4);
            ecbop(&s, CBOP_GET_STATE, 0, NULL, 0); ecbop(&s, CBOP_SET_STATE, 0, zero, 1);
            ecbop(&s, CBOP_SERIALIZE, 1, zero, 1); ecbop(&s, CBOP_SERIALIZE, 2, zero, 1);
            esteps(&s, 0, 2, 1e-3);
            const uint8_t derivatives[] = {2, alpha, beta, 1, 1};
            const uint8_t unsupported[] = {0, alpha, alpha, 0};
            const uint8_t logging[] = {1, 2, 3, 4};
            ecallback(&s, 0, CB_FIRST, 1, 0, 4);
            ecbop(&s, CBOP_INIT, 1, NULL, 0);
            ecbop(&s, CBOP_OUTPUT_DERIVATIVES, 0, derivatives, sizeof derivatives);
            ecbop(&s, CBOP_UNSUPPORTED, 0, unsupported, sizeof unsupported);
            ecbop(&s, CBOP_DEBUG_LOGGING, 0, logging, sizeof logging);
            esteps(&s, 0, 2, 1e-3);
            eop(&s, OP_SET_STATE, 0, 0); e8(&s, 0); esteps(&s, 0, 1, 1e-3);
        });
        SEED("fmi3-intermediate-other-instance", {
            estart(&s, 0); estart(&s, 1); einputs(&s, 0, motion); einputs(&s, 1, motion);
            const uint8_t h[] = {3};
            ecallback(&s, 0, CB_FIRST, 1, 0, 2);
            ecbinputs(&s, motion, slope); ecbop(&s, CBOP_OTHER_SLOT, 0, h, 1);
            ecallback(&s, 1, CB_EVERY, 1, 0, 1); ecbinputs(&s, motion, none);
            esteps(&s, 0, 3, 1e-3); esteps(&s, 1, 2, 1e-3);
        });
        SEED("fmi3-intermediate-early-return", {
            estart(&s, 0);
            ecallback(&s, 0, CB_EVERY, 1, 1, 1); ecbinputs(&s, motion, slope);
            esteps(&s, 0, 2, 1e-3);
            ecallback(&s, 0, CB_NTH, 2, 2, 0); esteps(&s, 0, 2, 1e-3);
        });
        SEED("fmi3-int64-and-int32", {
            einst(&s, 0, 0, 0);
            eop(&s, OP_GET_INT64, 0, 0); e8(&s, 1); e8(&s, solver);
            for (unsigned v = 64; v <= 67; v++) {  /* 0 .. 3: 3 is outside [0, 2] */
                eop(&s, OP_SET_INT64, 0, 0); e8(&s, 1); e8(&s, solver); e8(&s, v);
            }
            eop(&s, OP_SET_INT64, 0, 0); e8(&s, 1); e8(&s, solver); e8(&s, 252);  /* INT64_MAX */
            eop(&s, OP_SET_INT64, 0, 0); e8(&s, 1); e8(&s, solver); e8(&s, 255);  /* 2^31 */
            eop(&s, OP_SET_INT64, 0, 0); e8(&s, 1); e8(&s, solver); e8(&s, 254);  /* 2^32 */
            eop(&s, OP_SET_INT64, 0, 0); e8(&s, 1); e8(&s, solver); e8(&s, 253);  /* INT64_MIN */
            eop(&s, OP_SET_INTEGER, 0, 0); e8(&s, 1); e8(&s, solver); e8(&s, 65);   /* Int32 */
            eop(&s, OP_GET_INTEGER, 0, 0); e8(&s, 1); e8(&s, solver);
            eop(&s, OP_GET_INT64, 0, 0); e8(&s, 1); e8(&s, (uint8_t)vr_named("pulses", TYPE_INTEGER));
            eop(&s, OP_SET_INT64, 0, 0); e8(&s, 1); e8(&s, solver); e8(&s, 65);
            estart(&s, 0); esteps(&s, 0, 2, 1e-3);
            eop(&s, OP_GET_INT64, 0, 0); e8(&s, 1); e8(&s, solver);
        });
        SEED("fmi3-value-counts", {
            estart(&s, 0);
            /* count bytes 0xF8 .. 0xFF: n = byte % 9, nValues n + 1 (odd byte or n 0) or n - 1 */
            eop(&s, OP_GET_REAL, 0, 0); e8(&s, 0xFD); e8(&s, alpha);        /* n 1, nValues 2 */
            eop(&s, OP_GET_REAL, 0, 0); e8(&s, 0xFC);                       /* n 0, nValues 1 */
            eop(&s, OP_SET_REAL, 0, 0); e8(&s, 0xFD); e8(&s, a_x0); esp(&s, 1);
            eop(&s, OP_GET_BOOLEAN, 0, 0); e8(&s, 0xFE); e8(&s, 0); e8(&s, 0);  /* n 2, 1 */
            eop(&s, OP_SET_INT64, 0, 0); e8(&s, 0xF8);                       /* n 5, nValues 4 */
            for (int i = 0; i < 5; i++) { e8(&s, solver); e8(&s, 65); }
        });
        SEED("fmi3-unsupported", {
            estart(&s, 0);
            for (unsigned w = 0; w < 27; w++) {
                eop(&s, OP_UNSUPPORTED, 0, w & 1); e8(&s, w); e8(&s, alpha); e8(&s, beta);
                e8(&s, w % 3);
            }
            for (unsigned w = 0; w < 4; w++) {
                eop(&s, OP_NOT_PROVIDED, 0, 0); e8(&s, w); e8(&s, alpha); e8(&s, beta);
                if (w >= 2) {  /* the orders */
                    e8(&s, 1);
                    e8(&s, w == 2 ? 1 : 2);
                }
            }
            eop(&s, OP_PLATFORM, 0, 0);
            for (unsigned t = 0; t < 10; t++) {
                eop(&s, OP_STRINGS, 0, t & 1); e8(&s, t % 3);
                for (unsigned k = 0; k < t % 3; k++)
                    e8(&s, alpha);
                e8(&s, t);  /* the type */
            }
        });
        SEED("fmi3-instantiate-args", {
            einst(&s, 0, 0x04, 0);          /* Model Exchange */
            einst(&s, 0, 0x08, 0);          /* Scheduled Execution */
            einst(&s, 0, 0x30, 0);          /* the FMI 2.0 guid as token */
            einst(&s, 0, 0x40, 0);          /* token one character off */
            einst(&s, 0, 0x00, 3);          /* eventModeUsed */
            einst(&s, 0, 0x00, 6); e8(&s, H);   /* a parameter as intermediate variable */
            einst(&s, 0, 0x00, 7);          /* required variables NULL */
            einst(&s, 0, 0x00, 5);          /* the continuous inputs: accepted */
            einst(&s, 1, 0x00, 4);          /* earlyReturnAllowed */
            einst(&s, 1, 0x01, 0x08); e8(&s, 3); e8(&s, ' '); e8(&s, '\t'); e8(&s, ' ');
            einst(&s, 1, 0x01, 0x18); e8(&s, 4); e8(&s, '#'); e8(&s, '%'); e8(&s, 's'); e8(&s, '#');
            estart(&s, 1); esteps(&s, 1, 1, 1e-3);
        });
        SEED("fmi3-no-logger-no-callback", {
            einst(&s, 0, 0x00, 1); estart(&s, 0); esteps(&s, 0, 2, 1e-3);
            eop(&s, OP_DO_STEP, 0, 0); e8(&s, 0); esp(&s, 5);
            einst(&s, 1, 0x00, 2); estart(&s, 1);
            ecallback(&s, 1, CB_EVERY, 1, 0, 1); ecbinputs(&s, motion, slope);
            esteps(&s, 1, 2, 1e-3);
        });
        SEED("fmi3-long-calls", {
            const uint8_t servo = (uint8_t)vr_named("servo_on", TYPE_BOOLEAN);
            estart(&s, 0);
            eop(&s, OP_GET_BOOLEAN, 0, 0); e8(&s, 0xF0); e8(&s, servo);
            eop(&s, OP_SET_BOOLEAN, 0, 0); e8(&s, 0xF1); e8(&s, servo); e8(&s, 1);
            eop(&s, OP_GET_INT64, 0, 0); e8(&s, 0xF2); e8(&s, solver);
            eop(&s, OP_SET_INT64, 0, 0); e8(&s, 0xF3); e8(&s, solver); e8(&s, 65);
            eop(&s, OP_GET_REAL, 0, 0); e8(&s, 0xF7); e8(&s, alpha);
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4);
            eop(&s, OP_GET_INT64, 0, 0); e8(&s, 0xF4); e8(&s, solver);
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4);
            eop(&s, OP_SET_BOOLEAN, 0, 0); e8(&s, 0xF5); e8(&s, servo); e8(&s, 0);
        });
        SEED("fmi3-out-of-memory", {
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4); einst(&s, 0, 0, 0);
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 1); einst(&s, 0, 0, 0);
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 2); einst(&s, 0, 0, 0);
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 3); einst(&s, 0, 0, 0);
            estart(&s, 0);
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4); eop(&s, OP_GET_STATE, 0, 0); e8(&s, 1);
            eop(&s, OP_GET_STATE, 0, 0); e8(&s, 1);
            eop(&s, OP_SERIALIZE, 0, 0); e8(&s, 1); e8(&s, 0); e8(&s, 0);
            eop(&s, OP_FAIL_ALLOC, 0, 0); e8(&s, 4); eop(&s, OP_DESERIALIZE, 0, 0); e8(&s, 2);
            e8(&s, 0); e8(&s, 0);
        });
        SEED("fmi3-dostep-null-outputs", {
            estart(&s, 0);
            for (int k = 0; k < 4; k++) {
                eop(&s, OP_DO_STEP, 0, 2); e8(&s, 0); esp(&s, 3);
                eop(&s, OP_GET_REAL, 0, 0); e8(&s, 1); e8(&s, 0);   /* the time */
            }
            esteps(&s, 0, 1, 1e-3);
        });
    }
#endif
#undef SEED
    /* serialized FMU states, one per state and flag combination */
    static const unsigned flags[] = {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07,
                                     0x0B, 0x13, 0x23, 0x2A, 0x3B, 0x1C};
    for (size_t i = 0; i < sizeof flags / sizeof flags[0]; i++) {
        drive(&g_slot[0], flags[i] & 7);
        void *fs = NULL;
        size_t size = 0;
        s.n = 0;
        e8(&s, 1);
        e8(&s, flags[i]);
        Slot *a = &g_slot[0];
        begin(a, N_GetFMUstate, A_ALL, "for a seed");
        FmiStatus st = end(FMI_GetFMUState(a->c, &fs), SAME_STATE, SAME_STATE);
        begin(a, N_SerializedFMUstateSize, A_ALL, "for a seed");
        if (st == FMI_OK)
            st = end(FMI_SerializedFMUStateSize(a->c, fs, &size), SAME_STATE, SAME_STATE);
        begin(a, N_SerializeFMUstate, A_ALL, "for a seed");
        if (st == FMI_OK)
            st = end(FMI_SerializeFMUState(a->c, fs, (FmiByte *)(s.b + 2), size), SAME_STATE,
                     SAME_STATE);
        if (st != FMI_OK) {
            fprintf(stderr, "cannot serialize a state for the seed corpus\n");
            exit(1);
        }
        begin(a, N_FreeFMUstate, A_ALL, "for a seed");
        end(FMI_FreeFMUState(a->c, &fs), SAME_STATE, SAME_STATE);
        s.n += size;
        finish();
        char name[64];
        snprintf(name, sizeof name, "blob-flags-%02x", flags[i]);
        write_seed(dir, name, &s);
    }
}

/* --- libFuzzer entry points ---------------------------------------------------------- */

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *e;
    if ((e = getenv("PIGA_FUZZ_MAX_STEPS")) && *e)
        g_max_steps = atol(e);
    if ((e = getenv("PIGA_FUZZ_CALL_LIMIT")) && *e)
        g_call_limit = atof(e);
    if ((e = getenv("PIGA_FUZZ_FORGE")) && *e)
        g_forge = atoi(e) != 0;
    const int trace = (e = getenv("PIGA_FUZZ_TRACE")) && *e && atoi(e) != 0;
    g_skip = getenv("PIGA_FUZZ_SKIP");
#if FUZZ_FMI_VERSION == 3
    t_fuzzing_thread = 1;
#endif
    /* the FMU state size and format version, and the reference run */
    Slot *s = &g_slot[0];
    Reader none = {NULL, 0, 0};
    op_instantiate(s, &none, 0);
    void *fs = NULL;
    begin(s, N_GetFMUstate, A_ALL, "at start-up");
    FmiStatus st = end(FMI_GetFMUState(s->c, &fs), SAME_STATE, SAME_STATE);
    begin(s, N_SerializedFMUstateSize, A_ALL, "at start-up");
    if (st == FMI_OK)
        st = end(FMI_SerializedFMUStateSize(s->c, fs, &g_state_size), SAME_STATE, SAME_STATE);
    if (st != FMI_OK || g_state_size < HEADER_SIZE + 4 || g_state_size > BLOB_MAX) {
        fprintf(stderr, "fuzz_fmu: cannot learn the FMU state size\n");
        exit(1);
    }
    g_version = rd32((const uint8_t *)fs + 4);
    begin(s, N_FreeFMUstate, A_ALL, "at start-up");
    end(FMI_FreeFMUState(s->c, &fs), SAME_STATE, SAME_STATE);
    reference_run(s, g_reference, 1);
#if FUZZ_FMI_VERSION == 3
    if (MODEL_CAN_INTERPOLATE_INPUTS) {  /* on a fresh instance too */
        op_free(s);
        op_instantiate(s, &none, 0);
        reference_run(s, g_reference_intermediate, 2);
    }
#endif
    g_have_reference = 1;
    finish();
    char cap[64] = "the FMU's own limit";
    if (g_max_steps > 0)
        snprintf(cap, sizeof cap, "<= %ld", g_max_steps);
    fprintf(stderr, "fuzz_fmu: FMU state %zu bytes (format %u); CVODE steps per call %s; "
            "call limit %.2f s; forged checksums %s\n", g_state_size, g_version, cap,
            g_call_limit, g_forge ? "on" : "off");
    g_trace = trace;  /* from here on: the start-up calls are not traced */
    if ((e = getenv("PIGA_FUZZ_GEN")) && *e) {
        generate(e);
        fprintf(stderr, "fuzz_fmu: seed corpus written to %s\n", e);
        exit(0);
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    run_input(data, size);
    return 0;
}
