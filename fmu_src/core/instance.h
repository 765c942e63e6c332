/* The interface between the version-neutral core and a model: one FMU instance (its life-cycle
 * state, variable values and the model's own data), logging, and the hooks a model
 * implements (its model_glue.c, some through its layer, e.g. ../ode). Nothing here names an
 * FMI version: the adapters (fmi2/) translate the standard's calls into core.h, and the core
 * calls the hooks below.
 *
 * Each model's folder is on the include path of its build and provides model_config.h (the
 * optional hooks it writes, below) and model_data.h (its ModelData and, if it has any,
 * ModelResources); the generated model_variables.h is its variable table. Nothing is
 * global: any number of instances may live in one process. */
#ifndef FMU_INSTANCE_H
#define FMU_INSTANCE_H

#include <stddef.h>
#include <stdint.h>

#include "model_config.h"
#include "model_data.h"
#include "variables.h"

#ifndef MODEL_HAS_RESOURCES
typedef struct {
    int unused;  /* a model without per-instance resources */
} ModelResources;
#endif

/* Status of a call, numbered as fmi2Status and fmi3Status are. */
typedef enum { STATUS_OK, STATUS_WARNING, STATUS_DISCARD, STATUS_ERROR, STATUS_FATAL } Status;

/* Life-cycle states of a Co-Simulation instance, as bits for the adapters' call masks.
 * The bit values are part of the FMU state format (fmu_state.c). Names as in FMI 2.0. */
typedef enum {
    ST_START_END = 1 << 0,
    ST_INSTANTIATED = 1 << 1,
    ST_INITIALIZATION_MODE = 1 << 2,
    ST_STEP_COMPLETE = 1 << 3,     /* stepping: between communication steps */
    ST_STEP_IN_PROGRESS = 1 << 4,  /* asynchronous step only: never entered */
    ST_STEP_FAILED = 1 << 5,       /* the last step was discarded */
    ST_STEP_CANCELED = 1 << 6,     /* asynchronous step only: never entered */
    ST_TERMINATED = 1 << 7,
    ST_ERROR = 1 << 8,
    ST_FATAL = 1 << 9,
    /* inside the host's intermediate update during a step (FMI 3.0): inputs may be set */
    ST_INTERMEDIATE_UPDATE = 1 << 10,
} InstanceState;

/* Log categories (names in logging.c, declared in <LogCategories> of modelDescription.xml). */
typedef enum {
    LOG_ERROR = 1 << 0,    /* logStatusError */
    LOG_WARNING = 1 << 1,  /* logStatusWarning */
    LOG_EVENTS = 1 << 2,   /* logEvents */
    LOG_ALL = 1 << 3,      /* logAll */
    LOG_DISCARD = 1 << 4,  /* logStatusDiscard */
    LOG_NOTES = 1 << 5,    /* logParameterNotes: said with status OK, changes no status */
} LogCategory;

/* What the core needs of the importing tool, supplied by the adapter: memory (zero-filled;
 * NULL when out of memory) and a logger that receives finished messages. env is the
 * adapter's and comes back with every call. */
typedef struct {
    void *env;
    void *(*allocate)(void *env, size_t count, size_t size);
    void (*release)(void *env, void *pointer);
    void (*log)(void *env, const char *instance_name, Status status, const char *category,
                const char *message);
    /* Optional (NULL where the standard or the master has none): let the master set the
     * inputs at time t inside the communication step being taken; the instance is in state
     * ST_INTERMEDIATE_UPDATE meanwhile. */
    void (*intermediate_update)(void *env, double t);
    /* Optional: the standard's name of a state, for messages (NULL: FMI 2.0's names). */
    const char *(*state_name)(InstanceState state);
} Host;

/* The highest order of input derivatives a master may set (where the model claims
 * canInterpolateInputs). */
#define MAX_INPUT_DERIVATIVE_ORDER 2

typedef struct {
    Host host;
    char *name;
    const char *call;  /* the API function being served, for messages */
    InstanceState state;
    unsigned log_enabled;  /* LogCategory bits */

    double real[MODEL_N_VR];
    int32_t boolean[MODEL_N_VR];  /* 0 or 1 */
    int32_t integer[MODEL_N_VR];

    /* Input derivatives (fmi2SetRealInputDerivatives): order k of Real input vr is
     * input_derivative[vr][k - 1] where bit k - 1 of input_derivative_set[vr] is set. They
     * describe the inputs over the next communication step only and are cleared after it. */
    double input_derivative[MODEL_N_VR][MAX_INPUT_DERIVATIVE_ORDER];
    uint8_t input_derivative_set[MODEL_N_VR];
    uint8_t input_set[MODEL_N_VR];  /* 1: the master has set this input since (re)start */
    /* 1: the master set this input in the last intermediate update (not part of FMU states:
     * it lives inside one step) */
    uint8_t intermediate_set[MODEL_N_VR];
    double step_start, step_end;  /* the communication step being taken (intermediate update) */
    /* Set by the model when it takes a step's inputs and wants to know at the next step whether
     * they are still those (a constant hold's fast path); the core clears it whenever a
     * variable's value, an input's set flag or an input derivative changes, and at
     * instantiation, reset and restore. Not part of FMU states. */
    int32_t inputs_as_loaded;
    /* From the variable table at instantiation, for the masters' per-step calls: the range a
     * Real input may be set to (finite; an empty one, +inf to -inf, for any other value
     * reference, which takes the checks of the general path), and whether vr is a Real that
     * reads its value (not the independent variable). */
    double real_input_lo[MODEL_N_VR], real_input_hi[MODEL_N_VR];
    uint8_t real_readable[MODEL_N_VR];

    double time, start_time, stop_time, last_successful_time;
    int stop_time_defined;
    double rtol;

    ModelData model;          /* all of the model's state: part of FMU states, no pointers */
    ModelResources res;       /* created once per instance, not part of FMU states */
} Instance;

void log_message(Instance *inst, Status status, LogCategory category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
#define log_error(inst, ...) log_message((inst), STATUS_ERROR, LOG_ERROR, __VA_ARGS__)
#define log_warning(inst, ...) log_message((inst), STATUS_WARNING, LOG_WARNING, __VA_ARGS__)
#define log_discard(inst, ...) log_message((inst), STATUS_DISCARD, LOG_DISCARD, __VA_ARGS__)
#define log_event(inst, ...) log_message((inst), STATUS_OK, LOG_EVENTS, __VA_ARGS__)
#define log_note(inst, ...) log_message((inst), STATUS_OK, LOG_NOTES, __VA_ARGS__)
/* API call traces: checked here, as every call makes one */
#define log_call(inst, ...)                                                                \
    do {                                                                                   \
        if ((inst)->log_enabled & LOG_ALL)                                                 \
            log_message((inst), STATUS_OK, LOG_ALL, __VA_ARGS__);                          \
    } while (0)

/* --- what the core offers a model ------------------------------------------------------ */

/* Inside model_do_step: whether the master can be asked for inputs (it gave an intermediate
 * update callback; FMI 2.0 has none), so that a model pays nothing for asking where not. */
int instance_offers_intermediate_update(const Instance *inst);
/* Inside model_do_step: ask the master for the inputs at time t in [step start, t_end] (an
 * intermediate update, where the standard and the master have one). Returns how many inputs
 * it set; those have intermediate_set[vr] = 1 and their new values in the variable arrays.
 * 0 (nothing asked) without an intermediate update, and for a t outside the step (an
 * integrator's trial time beyond it, or an overflow to inf: the standard allows only times
 * inside it). */
int instance_intermediate_inputs(Instance *inst, double t);

/* --- model hooks: what the core asks of a model ---------------------------------------- */

/* Required: model_reset, model_exit_initialization, model_do_step (an integrating model gets
 * model_do_step from the ODE layer, ../ode). The others are optional: a model (or its layer)
 * that writes one defines MODEL_HAS_<NAME> in model_config.h (or the layer's header), else
 * core/model_defaults.c gives the default named with it. */

/* Create / free the per-instance resources; create returns 0, or -1 when out of memory.
 * Default (MODEL_HAS_CREATE, MODEL_HAS_FREE): nothing to create or free. */
int model_create(Instance *inst);
void model_free(Instance *inst);
/* The model's part of the start values (instantiation, reset). */
void model_reset(Instance *inst);
/* Bring outputs up to date before values are read (e.g. in initialization mode). Default
 * (MODEL_HAS_REFRESH): nothing, the outputs are always up to date. */
void model_refresh(Instance *inst);
/* Check the parameters and prepare the first step; logs, returns OK, Warning or Error. */
Status model_exit_initialization(Instance *inst);
/* Advance from inst->time to t_end; *reached is where the model got to. Logs its failures
 * and returns STATUS_OK, STATUS_DISCARD (stopped early) or STATUS_ERROR (unusable). */
Status model_do_step(Instance *inst, double t_end, double *reached);
/* After an FMU state was taken (called before the copy) and after one was restored;
 * restored returns 0, or -1 after logging. Defaults (MODEL_HAS_SNAPSHOT_TAKEN,
 * MODEL_HAS_RESTORED): nothing to do, restored. */
void model_snapshot_taken(Instance *inst);
int model_restored(Instance *inst);
/* The derivative of order `order` (1 .. MODEL_MAX_OUTPUT_DERIVATIVE_ORDER) of the Real output
 * vr at the instance's time, as the model knows it exactly; returns 0, or -1 (nothing logged)
 * if it does not know that one. Default (MODEL_HAS_OUTPUT_DERIVATIVE): knows none. */
int model_output_derivative(Instance *inst, unsigned vr, int order, double *value);
/* The variable whose declared range bounds the derivative of order `order` of the Real input
 * vr (e.g. an angular-acceleration input for the order-1 derivative of a rate input), or
 * NULL where none does: the core refuses input derivatives outside it. Default
 * (MODEL_HAS_INPUT_DERIVATIVE_RANGE): none. */
const VariableInfo *model_input_derivative_range(unsigned vr, int order);
/* NULL if what the model derived from its variables when it left initialization (its
 * parameters) is what the variable values real, integer, boolean of an FMU state blob say,
 * else what is wrong; asked of blobs in the states after initialization only. Default
 * (MODEL_HAS_VARIABLES_DISAGREE): it derives nothing. */
const char *model_variables_disagree(const ModelData *m, const double real[],
                                     const int32_t integer[], const int32_t boolean[]);
/* NULL if the model's data m, taken from an FMU state blob at time t, are plausible (finite,
 * consistent with t), else what is wrong with them. Default (MODEL_HAS_STATE_INVALID): its
 * data are plausible (the core checks its own part of the blob). */
const char *model_state_invalid(const ModelData *m, double t);

#endif
