/* What an FMI adapter (fmi2/, fmi3/) calls: the version-neutral work of each API call.
 * The adapter checks the call against its standard's state machine first; the core then
 * checks the arguments, logs what it refuses under the adapter's function name `call`,
 * and leaves the instance as it was when it refuses. */
#ifndef FMU_CORE_H
#define FMU_CORE_H

#include "instance.h"

#define DEFAULT_RELATIVE_TOLERANCE 1e-8

/* How far a master's clock may be from the FMU's, relative to max(1, |t|): 1e8 accumulated
 * steps of 1e-6 .. 0.1 s drift by up to 1.9e-9 relative (measured); the bound of N ulp/2 for
 * 1e8 steps, 1.1e-8, assumes every rounding in one direction. */
#define TIME_ROUNDING 1e-8

/* Logged unless switched off by name: without them a refused call would be unexplained, and
 * an accepted parameter set that no real instrument has would pass unremarked. */
#define LOG_STATUS_CATEGORIES (LOG_ERROR | LOG_WARNING | LOG_DISCARD | LOG_NOTES)

/* The bit of a log category's name (logging.c), 0 if unknown. */
unsigned log_category_from_name(const char *name);
/* message into out (size bytes, truncated), with every character of `doubled` written twice:
 * the escapes of the standards' loggers (FMI 2.0: '%' of its printf format; both: '#', which
 * otherwise starts a variable reference #<valueReference>#). */
void log_escape(const char *message, const char *doubled, char *out, size_t size);

/* 1 (with a logged error) if inst is NULL or its state is not in the mask `allowed`; else
 * sets inst->call for the messages of the call it admits. */
int instance_call_checked(Instance *inst, const char *call, unsigned allowed);
/* The same, inline where it admits a call without a trace to log (every master's per-step
 * calls): the adapters' per-call cost. */
static inline int instance_call_refused(Instance *inst, const char *call, unsigned allowed)
{
    if (inst && !(inst->log_enabled & LOG_ALL) && (inst->state & allowed)) {
        inst->call = call;
        return 0;
    }
    return instance_call_checked(inst, call, allowed);
}
/* 1 (with a logged error) if p is NULL. */
int instance_null_argument(Instance *inst, const char *call, const char *arg, const void *p);

/* The first Real output that is not a finite number, or NULL: never handed to a master with
 * OK. */
const char *instance_nonfinite_output(const Instance *inst);

/* Whether name is what both standards ask of an instance name: not NULL, with at least one
 * character that is not white space. */
int instance_name_valid(const char *name);
/* An instance with only a host and a name, to explain a refused instantiation in `call`. */
void instance_probe(Instance *probe, const Host *host, const char *name, const char *call);
/* Set up *inst (allocated by the adapter) in state instantiated: its name, the model's
 * resources and the start values. Returns 0, or -1 after logging through `probe`. */
int instance_init(Instance *inst, const Host *host, const char *name, int logging_on,
                  Instance *probe);
/* Free what instance_init allocated (not inst itself). */
void instance_release(Instance *inst);
/* Start values again, state instantiated. */
void instance_reset(Instance *inst);

Status instance_set_debug_logging(Instance *inst, int logging_on, size_t n_categories,
                                  const char *const categories[]);
Status instance_setup_experiment(Instance *inst, int tolerance_defined, double tolerance,
                                 double start_time, int stop_time_defined, double stop_time);
/* Initialization mode; exit goes to stepComplete, or to error. */
void instance_enter_initialization(Instance *inst);
Status instance_exit_initialization(Instance *inst);

/* Variable access by value reference; values are double (Real), int32_t (Boolean 0/1 and
 * Integer). A refused call changes nothing. */
Status instance_get(Instance *inst, VariableType type, const unsigned vr[], size_t nvr,
                    void *values);
Status instance_set(Instance *inst, VariableType type, const unsigned vr[], size_t nvr,
                    const void *values);

/* Derivatives of Real inputs for the next step (order 1 .. MAX_INPUT_DERIVATIVE_ORDER),
 * and derivatives of Real outputs at the current time (model_output_derivative). A refused
 * call changes nothing. */
Status instance_set_input_derivatives(Instance *inst, const unsigned vr[], size_t nvr,
                                      const int32_t order[], const double value[]);
Status instance_get_output_derivatives(Instance *inst, const unsigned vr[], size_t nvr,
                                       const int32_t order[], double value[]);

/* One communication step from t to t + h; sets the state after it (stepFailed on a
 * discard, error on an error). */
Status instance_do_step(Instance *inst, double t, double h);

/* FMU states (fmu_state.c): opaque snapshots of everything that determines an instance's
 * future, with a fixed layout that is also their serialized form. */
Status instance_get_fmu_state(Instance *inst, void **state);
Status instance_set_fmu_state(Instance *inst, const void *state);
void instance_free_fmu_state(Instance *inst, void **state);
Status instance_fmu_state_size(Instance *inst, const void *state, size_t *size);
Status instance_serialize_fmu_state(Instance *inst, const void *state, void *bytes,
                                    size_t size);
Status instance_deserialize_fmu_state(Instance *inst, const void *bytes, size_t size,
                                      void **state);

#endif
